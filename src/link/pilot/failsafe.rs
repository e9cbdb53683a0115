//! The ground-station link-loss failsafe, by the rule ArduPilot's `FS_GCS_ENABLE`,
//! `FS_GCS_TIMEOUT` and `MAV_GCS_SYSID` follow, adapted so that it never fights a script:
//!
//! - the **ground station in control** is the last peer (system and component id) that
//!   commanded the vehicle (a command, a mode change, a position target, manual input); a new
//!   peer that commands takes control;
//! - the failsafe watches that peer only, and only if it is a ground station (it has sent a
//!   HEARTBEAT of type GCS): a script that never sends heartbeats is not watched, as before;
//! - **any** frame from it counts as link (not only heartbeats);
//! - lost for `timeout` while armed in GUIDED or STABILIZE (the modes that need a ground
//!   station): hold (LOITER); still lost `timeout` later: land. Traffic from the peer in control,
//!   or a command from any peer (which takes control), ends it.
//!
//! Pure: the caller passes `now`.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;

use crate::sim::Mode;

/// A peer: (system id, component id).
pub type Peer = (u8, u8);

/// Progress of the failsafe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Link fine (or nobody to watch).
    Idle,
    /// Link lost: holding since the instant.
    Holding(Instant),
    /// Link lost: landing.
    Landing,
}

/// What the failsafe asks for after [`GcsFailsafe::check`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// The link to the ground station in control is lost: hold (LOITER).
    Hold,
    /// Still lost: land.
    Land,
    /// The link is back (or another ground station has taken control).
    Regained,
}

/// The failsafe's state.
#[derive(Debug, Clone)]
pub struct GcsFailsafe {
    /// How long the link may be silent; `None` = off (`FS_GCS_ENABLE` 0).
    pub timeout: Option<Duration>,
    /// The peer in control and when it was last heard from.
    controller: Option<(Peer, Instant)>,
    /// Peers that have sent a GCS heartbeat.
    gcs: HashMap<Peer, Instant>,
    stage: Stage,
}

/// Bound on remembered ground stations (oldest forgotten first).
const MAX_GCS: usize = 64;

impl GcsFailsafe {
    /// A failsafe with `timeout` (`None` = off).
    pub fn new(timeout: Option<Duration>) -> Self {
        GcsFailsafe {
            timeout,
            controller: None,
            gcs: HashMap::new(),
            stage: Stage::Idle,
        }
    }

    /// The peer in control, if any.
    pub fn controller(&self) -> Option<Peer> {
        self.controller.map(|c| c.0)
    }

    /// The current stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Notes a frame from `peer`: `gcs_heartbeat` if it is a HEARTBEAT of type GCS, `commands`
    /// if it commands the vehicle (then `peer` takes control).
    pub fn on_frame(&mut self, peer: Peer, gcs_heartbeat: bool, commands: bool, now: Instant) {
        if gcs_heartbeat {
            if self.gcs.len() >= MAX_GCS && !self.gcs.contains_key(&peer) {
                if let Some(oldest) = self.gcs.iter().min_by_key(|(_, t)| **t).map(|(p, _)| *p) {
                    self.gcs.remove(&oldest);
                }
            }
            self.gcs.insert(peer, now);
        }
        match &mut self.controller {
            Some((p, t)) if *p == peer => *t = now,
            _ if commands => self.controller = Some((peer, now)),
            _ => {}
        }
    }

    /// Whether the peer in control is a ground station whose link has been silent longer
    /// than the timeout.
    fn lost(&self, now: Instant) -> bool {
        match (self.timeout, self.controller) {
            (Some(timeout), Some((peer, last))) => {
                self.gcs.contains_key(&peer) && now.saturating_duration_since(last) > timeout
            }
            _ => false,
        }
    }

    /// Advances the failsafe; returns what to do, if anything.
    pub fn check(&mut self, now: Instant, armed: bool, mode: Mode) -> Option<Action> {
        let lost = self.lost(now);
        let timeout = self.timeout.unwrap_or(Duration::MAX);
        match self.stage {
            Stage::Idle if lost && armed && matches!(mode, Mode::Guided | Mode::Stabilize) => {
                self.stage = Stage::Holding(now);
                Some(Action::Hold)
            }
            Stage::Holding(t0) if lost && now.saturating_duration_since(t0) > timeout => {
                self.stage = Stage::Landing;
                Some(Action::Land)
            }
            Stage::Holding(_) | Stage::Landing if !lost => {
                self.stage = Stage::Idle;
                Some(Action::Regained)
            }
            _ => None,
        }
    }
}

/// Whether a message commands the vehicle (its sender takes control).
pub fn takes_control(msg: &mavlink::dialects::ardupilotmega::MavMessage) -> bool {
    use mavlink::dialects::ardupilotmega::MavMessage as M;
    matches!(
        msg,
        M::COMMAND_LONG(_)
            | M::COMMAND_INT(_)
            | M::SET_MODE(_)
            | M::SET_POSITION_TARGET_LOCAL_NED(_)
            | M::SET_POSITION_TARGET_GLOBAL_INT(_)
            | M::MANUAL_CONTROL(_)
            | M::RC_CHANNELS_OVERRIDE(_)
            | M::SET_ACTUATOR_CONTROL_TARGET(_)
            | M::MISSION_SET_CURRENT(_)
    )
}

impl Action {
    /// What the vehicle says about the action (a STATUSTEXT severity and text) and the mode it
    /// asks the physics for; logged for system `sysid`.
    pub fn notice(self, sysid: u8) -> (MavSeverity, &'static str, Option<Mode>) {
        use MavSeverity::*;
        match self {
            Action::Hold => {
                tracing::warn!("system {sysid}: ground-station link lost, holding (LOITER)");
                let t = "Failsafe: GCS link lost, LOITER";
                (MAV_SEVERITY_CRITICAL, t, Some(Mode::Loiter))
            }
            Action::Land => {
                tracing::warn!("system {sysid}: ground-station link still lost, landing");
                let t = "Failsafe: GCS link lost, LAND";
                (MAV_SEVERITY_CRITICAL, t, Some(Mode::Land))
            }
            Action::Regained => {
                tracing::info!("system {sysid}: ground-station link regained");
                let t = "GCS link regained: ground station in control";
                (MAV_SEVERITY_INFO, t, None)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const QGC: Peer = (255, 190);
    const SCRIPT: Peer = (255, 0);

    #[test]
    fn watches_the_ground_station_in_control_and_lets_a_script_take_over() {
        let t0 = Instant::now();
        let s = |x: f64| t0 + Duration::from_secs_f64(x);
        let mut f = GcsFailsafe::new(Some(Duration::from_secs(5)));
        // QGC heartbeats and arms: it is in control and watched.
        f.on_frame(QGC, true, false, s(0.0));
        f.on_frame(QGC, false, true, s(0.5));
        assert_eq!(f.controller(), Some(QGC));
        assert_eq!(f.check(s(4.0), true, Mode::Guided), None);
        // QGC disconnects; a script (no heartbeats) commands at 2 s: it takes control.
        f.on_frame(SCRIPT, false, true, s(2.0));
        assert_eq!(f.controller(), Some(SCRIPT));
        // The script stays quiet for a long time: it is not a ground station, not watched.
        assert_eq!(f.check(s(60.0), true, Mode::Guided), None);
        // QGC comes back and commands: watched again; then it goes silent.
        f.on_frame(QGC, true, true, s(61.0));
        assert_eq!(f.check(s(65.0), true, Mode::Guided), None);
        assert_eq!(f.check(s(66.5), true, Mode::Guided), Some(Action::Hold));
        assert_eq!(f.check(s(70.0), true, Mode::Loiter), None);
        assert_eq!(f.check(s(72.0), true, Mode::Loiter), Some(Action::Land));
        // Any traffic from the peer in control is link.
        f.on_frame(QGC, false, false, s(73.0));
        assert_eq!(f.check(s(73.1), true, Mode::Land), Some(Action::Regained));
    }

    #[test]
    fn a_watcher_that_never_commands_does_not_take_control_and_off_is_off() {
        let t0 = Instant::now();
        let s = |x: f64| t0 + Duration::from_secs_f64(x);
        let mut f = GcsFailsafe::new(Some(Duration::from_secs(5)));
        f.on_frame(SCRIPT, false, true, s(0.0));
        f.on_frame(QGC, true, false, s(0.0));
        assert_eq!(f.controller(), Some(SCRIPT));
        assert_eq!(f.check(s(30.0), true, Mode::Guided), None);
        let mut off = GcsFailsafe::new(None);
        off.on_frame(QGC, true, true, s(0.0));
        assert_eq!(off.check(s(30.0), true, Mode::Guided), None);
        // Disarmed or in an autonomous mode: nothing to do.
        let mut f = GcsFailsafe::new(Some(Duration::from_secs(1)));
        f.on_frame(QGC, true, true, s(0.0));
        assert_eq!(f.check(s(5.0), false, Mode::Guided), None);
        assert_eq!(f.check(s(5.0), true, Mode::Auto), None);
    }
}
