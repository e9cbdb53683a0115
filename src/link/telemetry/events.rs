//! What the vehicle tells every link when something happens in flight: a text for people, and
//! the messages ground stations update their state from (CURRENT_MODE and HEARTBEAT on a mode
//! change, MISSION_ITEM_REACHED, MISSION_CURRENT).

use mavlink::dialects::ardupilotmega::*;

use super::messages;
use crate::link::vehicle::modes::{self, Identity};
use crate::link::vehicle::outbox::Say;
use crate::sim::flight::FlightEvent;
use crate::sim::port::Status;

/// What to say about `e`, given the vehicle's latest published `status` (which may lag the
/// event: the event's own values win).
pub fn say(e: FlightEvent, id: &Identity, status: Status) -> Vec<Say> {
    use MavSeverity::*;
    let text = |sev, t: &str| Say::Text(sev, t.to_string());
    match e {
        FlightEvent::Armed => vec![text(MAV_SEVERITY_INFO, "Armed")],
        FlightEvent::Disarmed(why) => vec![text(MAV_SEVERITY_INFO, &format!("Disarmed ({why})"))],
        FlightEvent::ModeChanged(m) => vec![
            text(MAV_SEVERITY_INFO, &format!("Mode {}", m.name())),
            Say::Msg(modes::current_mode(m)),
            Say::Msg(modes::heartbeat(id, &Status { mode: m, ..status })),
        ],
        FlightEvent::ItemReached(seq) => vec![
            Say::Msg(MavMessage::MISSION_ITEM_REACHED(
                MISSION_ITEM_REACHED_DATA { seq },
            )),
            text(MAV_SEVERITY_INFO, &format!("Reached command #{seq}")),
        ],
        FlightEvent::CurrentItem(seq) => {
            let s = Status {
                mission_seq: seq,
                ..status
            };
            vec![Say::Msg(messages::mission_current(&s))]
        }
        FlightEvent::MissionComplete => vec![text(MAV_SEVERITY_INFO, "Mission complete")],
        FlightEvent::Landed => vec![text(MAV_SEVERITY_INFO, "Landed")],
        FlightEvent::Skipped(seq, cmd) => vec![text(
            MAV_SEVERITY_WARNING,
            &format!("Skipped item {seq}: command {cmd} not flown"),
        )],
        FlightEvent::PreArm(why) => vec![text(MAV_SEVERITY_CRITICAL, &format!("PreArm: {why}"))],
        FlightEvent::Alarm(a) => {
            let t = crate::sim::safety::alarm_text(a);
            tracing::warn!("system {}: {t}", id.sysid);
            vec![text(MAV_SEVERITY_CRITICAL, t)]
        }
    }
}
