//! Manual input from the messages that carry it: MANUAL_CONTROL (a joystick, ±1000 per axis),
//! RC_CHANNELS_OVERRIDE (PWM µs, 1500 centre, throttle 1000–2000) and
//! SET_ACTUATOR_CONTROL_TARGET (normalised controls). An axis left out (the message's "unused"
//! value, or a non-finite control) is `None`: its last value stays.

use mavlink::dialects::ardupilotmega::*;

use crate::sim::flight::ManualInput;

/// MANUAL_CONTROL for system `sysid`: x forward (pitch down), y right (roll), z thrust,
/// r yaw; `None` if it is for another system.
pub fn from_manual_control(m: &MANUAL_CONTROL_DATA, sysid: u8) -> Option<ManualInput> {
    if m.target != sysid {
        return None;
    }
    let axis = |v: i16| (v != i16::MAX).then_some(v as f64 / 1000.0);
    Some(ManualInput {
        thrust: axis(m.z),
        pitch: axis(m.x).map(|x| -x),
        roll: axis(m.y),
        yaw: axis(m.r),
    })
}

/// RC_CHANNELS_OVERRIDE: channels 1–4 as roll, pitch, throttle, yaw (0 and 65535 = unused).
pub fn from_rc_override(rc: &RC_CHANNELS_OVERRIDE_DATA) -> ManualInput {
    let used = |v: u16| v != 0 && v != u16::MAX;
    let centred = |v: u16| used(v).then(|| (v as f64 - 1500.0) / 500.0);
    ManualInput {
        roll: centred(rc.chan1_raw),
        pitch: centred(rc.chan2_raw),
        thrust: used(rc.chan3_raw).then(|| (rc.chan3_raw as f64 - 1000.0) / 1000.0),
        yaw: centred(rc.chan4_raw),
    }
}

/// SET_ACTUATOR_CONTROL_TARGET: controls 0–3 as roll, pitch, yaw, thrust.
pub fn from_actuator_target(a: &SET_ACTUATOR_CONTROL_TARGET_DATA) -> ManualInput {
    let c = a.controls.map(|v| v as f64);
    ManualInput {
        roll: Some(c[0]).filter(|v| v.is_finite()),
        pitch: Some(c[1]).filter(|v| v.is_finite()),
        yaw: Some(c[2]).filter(|v| v.is_finite()),
        thrust: Some(c[3]).filter(|v| v.is_finite()),
    }
}

/// The manual input `msg` carries for system `sysid`, if it is one of the three messages (and,
/// for MANUAL_CONTROL, for this system).
pub fn input(msg: &MavMessage, sysid: u8) -> Option<ManualInput> {
    match msg {
        MavMessage::MANUAL_CONTROL(m) => from_manual_control(m, sysid),
        MavMessage::RC_CHANNELS_OVERRIDE(rc) => Some(from_rc_override(rc)),
        MavMessage::SET_ACTUATOR_CONTROL_TARGET(a) => Some(from_actuator_target(a)),
        _ => None,
    }
}
