//! What the mission transfer handler returns for one message or tick: messages with their
//! destination, warnings, and a new mission, fence or rally points for the physics.

use std::sync::Arc;

use mavlink::dialects::ardupilotmega::*;

use crate::link::vehicle::outbox::{Say, To};
use crate::sim::geofence::Shapes;
use crate::sim::MissionEntry;

/// What handling one message (or one tick) produced.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Messages to send and to whom.
    pub send: Vec<(To, MavMessage)>,
    /// Warnings for the ground station (STATUSTEXT).
    pub warnings: Vec<String>,
    /// A new mission for the physics (empty: cleared).
    pub mission: Option<Vec<MissionEntry>>,
    /// New fence zones and rally points for the physics.
    pub plan: Option<Plan>,
}

/// The fence's zones and the rally points (north, east, altitude above home, m).
pub type Plan = (Arc<Shapes>, Arc<[[f64; 3]]>);

impl Outcome {
    /// Whether it says nothing and changes no mission (most ticks).
    pub fn is_empty(&self) -> bool {
        self.send.is_empty()
            && self.warnings.is_empty()
            && self.mission.is_none()
            && self.plan.is_none()
    }

    /// What to say (messages, then warnings to the requester) and the mission for the physics.
    pub fn say(self) -> (Vec<(To, Say)>, Option<Vec<MissionEntry>>) {
        let warn = MavSeverity::MAV_SEVERITY_WARNING;
        let mut out: Vec<(To, Say)> = self
            .send
            .into_iter()
            .map(|(to, m)| (to, Say::Msg(m)))
            .collect();
        out.extend(
            self.warnings
                .into_iter()
                .map(|w| (To::Requester, Say::Text(warn, w))),
        );
        (out, self.mission)
    }

    /// One reply to the requester.
    pub(crate) fn reply(m: MavMessage) -> Outcome {
        Outcome {
            send: vec![(To::Requester, m)],
            ..Outcome::default()
        }
    }
}
