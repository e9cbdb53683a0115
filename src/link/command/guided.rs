//! A MISSION_ITEM_INT with `current` 2 (fly there: QGroundControl's "Go to location" for
//! ArduPilot) or 3 (change altitude only), taken in GUIDED as ArduCopter takes it.

use mavlink::dialects::ardupilotmega::*;

use crate::link::mission::items;
use crate::link::vehicle::physics::Physics;
use crate::sim::geo::Home;
use crate::sim::port::Request;
use crate::sim::Mode;

/// Whether a MISSION_ITEM_INT is a guided "go to" rather than an upload's item.
pub fn is_guided(it: &MISSION_ITEM_INT_DATA) -> bool {
    it.current == 2 || it.current == 3
}

/// Flies to the item's position (`current` 2) or altitude (3), frame global (AMSL, m) or
/// relative to home; answered by MISSION_ACK to `peer`: ACCEPTED, or ERROR outside GUIDED or
/// for a bad position.
pub async fn item(
    physics: &Physics,
    home: Home,
    it: &MISSION_ITEM_INT_DATA,
    peer: (u8, u8),
) -> MavMessage {
    use MavMissionResult::*;
    let t = it.mission_type;
    let s = physics.status();
    let amsl = matches!(
        it.frame,
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT
    );
    let relative = matches!(
        it.frame,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    );
    if s.mode != Mode::Guided || !(amsl || relative) || !it.z.is_finite() {
        return items::ack(peer, MAV_MISSION_ERROR, t);
    }
    let mut pos = s.target_n;
    if it.current == 2 {
        let (lat, lon) = (f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7);
        if lat.abs() > 90.0 || lon.abs() > 180.0 {
            return items::ack(peer, MAV_MISSION_INVALID_PARAM5_X, t);
        }
        let ned = home.to_ned(lat, lon, home.alt_m);
        pos[0] = ned[0];
        pos[1] = ned[1];
    }
    pos[2] = if amsl {
        home.alt_m - f64::from(it.z)
    } else {
        -f64::from(it.z)
    };
    let r = physics.ask(|r| Request::Goto(pos, None, r)).await;
    let result = if r == MavResult::MAV_RESULT_ACCEPTED {
        MAV_MISSION_ACCEPTED
    } else {
        MAV_MISSION_ERROR
    };
    items::ack(peer, result, t)
}
