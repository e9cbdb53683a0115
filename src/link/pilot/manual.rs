//! Manual input from the messages that carry it: MANUAL_CONTROL (a joystick, ±1000 per axis),
//! RC_CHANNELS_OVERRIDE (PWM µs, by the radio's `RCMAP_*` and `RCn_*` calibration: see
//! [`super::rc`]) and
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
/// for MANUAL_CONTROL, for this system); an override is read through `radio`.
pub fn input(msg: &MavMessage, sysid: u8, radio: &super::rc::Radio) -> Option<ManualInput> {
    match msg {
        MavMessage::MANUAL_CONTROL(m) => from_manual_control(m, sysid),
        MavMessage::RC_CHANNELS_OVERRIDE(rc) => Some(radio.input(rc)),
        MavMessage::SET_ACTUATOR_CONTROL_TARGET(a) => Some(from_actuator_target(a)),
        _ => None,
    }
}
