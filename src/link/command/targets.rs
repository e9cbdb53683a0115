//! Position targets: SET_POSITION_TARGET_LOCAL_NED and SET_POSITION_TARGET_GLOBAL_INT, taken
//! in GUIDED while armed (as ArduCopter does); velocity-only targets and targets below home are
//! ignored. No reply is owed.

use mavlink::dialects::ardupilotmega::*;

use crate::link::vehicle::physics::Physics;
use crate::sim::geo::Home;
use crate::sim::port::Request;
use crate::sim::Mode;

/// SET_POSITION_TARGET_LOCAL_NED: position targets in LOCAL_NED, LOCAL_OFFSET_NED or
/// BODY_OFFSET_NED (or BODY_FRD), metres, yaw in radians.
pub async fn local(physics: &Physics, t: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
    let st = physics.status();
    if st.mode != Mode::Guided || !st.armed || !position_used(t.type_mask) {
        return;
    }
    let v = [t.x as f64, t.y as f64, t.z as f64];
    if !v.iter().all(|x| x.is_finite()) {
        return;
    }
    let cur = st.snap.pos_n;
    let yaw_now = st.snap.euler[2];
    let pos = match t.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED => v,
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => [cur[0] + v[0], cur[1] + v[1], cur[2] + v[2]],
        MavFrame::MAV_FRAME_BODY_OFFSET_NED | MavFrame::MAV_FRAME_BODY_FRD => {
            let (s, c) = yaw_now.sin_cos();
            [
                cur[0] + c * v[0] - s * v[1],
                cur[1] + s * v[0] + c * v[1],
                cur[2] + v[2],
            ]
        }
        _ => return,
    };
    let yaw = yaw_of(t.type_mask, t.yaw);
    if pos[2] <= 0.0 {
        let _ = physics.ask(|r| Request::Goto(pos, yaw, r)).await;
    }
}

/// SET_POSITION_TARGET_GLOBAL_INT: position targets in GLOBAL_INT (altitude AMSL) or
/// GLOBAL_RELATIVE_ALT_INT (above home), degrees ·1e7 and metres, yaw in radians.
pub async fn global(physics: &Physics, home: Home, t: &SET_POSITION_TARGET_GLOBAL_INT_DATA) {
    let st = physics.status();
    if st.mode != Mode::Guided || !st.armed || !position_used(t.type_mask) || !t.alt.is_finite() {
        return;
    }
    let (lat, lon) = (t.lat_int as f64 * 1e-7, t.lon_int as f64 * 1e-7);
    if lat.abs() > 90.0 || lon.abs() > 180.0 {
        return;
    }
    let amsl = match t.coordinate_frame {
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => t.alt as f64,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
            home.alt_m + t.alt as f64
        }
        _ => return,
    };
    let pos = home.to_ned(lat, lon, amsl);
    let yaw = yaw_of(t.type_mask, t.yaw);
    if pos[2] <= 0.0 {
        let _ = physics.ask(|r| Request::Goto(pos, yaw, r)).await;
    }
}

fn position_used(mask: PositionTargetTypemask) -> bool {
    let pos = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE;
    !mask.intersects(pos)
}

fn yaw_of(mask: PositionTargetTypemask, yaw: f32) -> Option<f64> {
    (!mask.contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE) && yaw.is_finite())
        .then_some(yaw as f64)
}
