//! Identity and modes on the wire: HEARTBEAT, AUTOPILOT_VERSION, AVAILABLE_MODES, CURRENT_MODE,
//! and the mapping of DO_SET_MODE / SET_MODE / DO_SET_STANDARD_MODE requests onto our modes.

use mavlink::dialects::ardupilotmega::*;

use crate::sim::port::Status;
use crate::sim::Mode;

/// Which autopilot the vehicle presents as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutopilotKind {
    /// `MAV_AUTOPILOT_ARDUPILOTMEGA` with ArduCopter mode numbers (seq 0 of a mission is home).
    ArduPilot,
    /// `MAV_AUTOPILOT_GENERIC` (seq 0 of a mission is the first item).
    Generic,
}

/// Who we are on the link.
#[derive(Debug, Clone, Copy)]
pub struct Identity {
    /// System id.
    pub sysid: u8,
    /// Component id (1, the autopilot).
    pub compid: u8,
    /// Autopilot type presented.
    pub autopilot: AutopilotKind,
}

/// The standard mode a mode corresponds to.
pub fn standard_mode(m: Mode) -> MavStandardMode {
    match m {
        Mode::Loiter => MavStandardMode::MAV_STANDARD_MODE_POSITION_HOLD,
        Mode::Auto => MavStandardMode::MAV_STANDARD_MODE_MISSION,
        Mode::Land => MavStandardMode::MAV_STANDARD_MODE_LAND,
        Mode::Rtl => MavStandardMode::MAV_STANDARD_MODE_SAFE_RECOVERY,
        Mode::Stabilize | Mode::Guided | Mode::Brake | Mode::SmartRtl => {
            MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD
        }
    }
}

/// HEARTBEAT for the current status (flags written explicitly, never defaulted).
pub fn heartbeat(id: &Identity, s: &Status) -> MavMessage {
    if s.external {
        return external_heartbeat(s);
    }
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
    if matches!(
        s.mode,
        Mode::Guided
            | Mode::Auto
            | Mode::Loiter
            | Mode::Rtl
            | Mode::Land
            | Mode::Brake
            | Mode::SmartRtl
    ) {
        base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
    }
    if s.mode == Mode::Auto {
        base |= MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
    }
    if s.armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    let system_status = if !s.finite {
        MavState::MAV_STATE_CRITICAL
    } else if s.armed {
        MavState::MAV_STATE_ACTIVE
    } else {
        MavState::MAV_STATE_STANDBY
    };
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: s.mode as u32,
        mavtype: MavType::MAV_TYPE_COAXIAL,
        autopilot: match id.autopilot {
            AutopilotKind::ArduPilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            AutopilotKind::Generic => MavAutopilot::MAV_AUTOPILOT_GENERIC,
        },
        base_mode: base,
        system_status,
        mavlink_version: 3,
    })
}

/// The heartbeat of a vehicle an external autopilot flies (the SITL true-state link): no
/// custom mode (the custom-mode flag clear, number 0), the armed flag from the rotors turning,
/// autopilot "invalid" (this link is not the flight controller: ArduPilot's own link is).
fn external_heartbeat(s: &Status) -> MavMessage {
    let mut base = MavModeFlag::empty();
    if s.armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_COAXIAL,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: base,
        system_status: if !s.finite {
            MavState::MAV_STATE_CRITICAL
        } else if s.armed {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        },
        mavlink_version: 3,
    })
}

/// Capability bits we honestly support.
pub fn capabilities() -> MavProtocolCapability {
    type C = MavProtocolCapability;
    C::MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
        | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
}

/// AUTOPILOT_VERSION.
pub fn autopilot_version(id: &Identity) -> MavMessage {
    #[allow(deprecated)]
    let caps = capabilities() | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT;
    let v: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split('.')
        .map(|x| x.parse().unwrap_or(0))
        .collect();
    // flight_sw_version: major<<24 | minor<<16 | patch<<8 | type (255 = official release).
    let sw = (v[0] << 24)
        | (v.get(1).copied().unwrap_or(0) << 16)
        | (v.get(2).copied().unwrap_or(0) << 8)
        | 255;
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: caps,
        uid: 0xC0A5_0000_0000_0000 | id.sysid as u64,
        flight_sw_version: sw,
        middleware_sw_version: 0,
        os_sw_version: 0,
        board_version: 0,
        vendor_id: 0,
        product_id: 0,
        flight_custom_version: *b"coaxsim\0",
        middleware_custom_version: [0; 8],
        os_custom_version: [0; 8],
        uid2: [0; 18],
    })
}

/// AVAILABLE_MODES for 1-based `index`.
pub fn available_mode(index: usize) -> Option<MavMessage> {
    let m = *Mode::ALL.get(index.checked_sub(1)?)?;
    Some(MavMessage::AVAILABLE_MODES(AVAILABLE_MODES_DATA {
        custom_mode: m as u32,
        properties: if m == Mode::Auto {
            MavModeProperty::MAV_MODE_PROPERTY_AUTO_MODE
        } else {
            MavModeProperty::empty()
        },
        number_modes: Mode::ALL.len() as u8,
        mode_index: index as u8,
        standard_mode: standard_mode(m),
        mode_name: m.name().into(),
    }))
}

/// CURRENT_MODE.
pub fn current_mode(m: Mode) -> MavMessage {
    MavMessage::CURRENT_MODE(CURRENT_MODE_DATA {
        custom_mode: m as u32,
        intended_custom_mode: m as u32,
        standard_mode: standard_mode(m),
    })
}

/// Maps DO_SET_MODE (param1 base mode, param2 custom mode, param3 custom sub-mode) to a mode,
/// refusing anything ambiguous: the custom-mode flag must be set, the number must be one of ours,
/// and a non-zero sub-mode (PX4's layout, as MAVSDK sends for non-ArduPilot vehicles) is refused.
pub fn mode_from_do_set_mode(p1: f32, p2: f32, p3: f32) -> Option<Mode> {
    if !p1.is_finite()
        || !p2.is_finite()
        || !(0.0..=255.0).contains(&p1)
        || p1.fract() != 0.0
        || p2.fract() != 0.0
    {
        return None;
    }
    if (p1 as u32) & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32 == 0 {
        return None;
    }
    if p3.is_finite() && p3 != 0.0 {
        return None;
    }
    if p2 < 0.0 || p2 > u32::MAX as f32 {
        return None;
    }
    Mode::from_number(p2 as u32)
}

/// Maps a standard mode (DO_SET_STANDARD_MODE param1) to a mode.
pub fn mode_from_standard(p1: f32) -> Option<Mode> {
    [
        (1.0, Mode::Loiter),
        (5.0, Mode::Rtl),
        (6.0, Mode::Auto),
        (7.0, Mode::Land),
    ]
    .iter()
    .find(|(n, _)| *n == p1)
    .map(|(_, m)| *m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_set_mode_is_never_guessed() {
        assert_eq!(mode_from_do_set_mode(1.0, 4.0, 0.0), Some(Mode::Guided));
        assert_eq!(
            mode_from_do_set_mode(1.0, 5.0, f32::NAN),
            Some(Mode::Loiter)
        );
        assert_eq!(
            mode_from_do_set_mode(129.0, 4.0, 4.0),
            None,
            "MAVSDK PX4 layout"
        );
        assert_eq!(mode_from_do_set_mode(0.0, 4.0, 0.0), None, "no custom flag");
        assert_eq!(
            mode_from_do_set_mode(1.0, 7.0, 0.0),
            None,
            "not one of ours"
        );
        assert_eq!(mode_from_do_set_mode(f32::NAN, 4.0, 0.0), None);
        assert_eq!(mode_from_do_set_mode(1.0, 4.5, 0.0), None);
    }

    #[test]
    fn available_modes_are_indexed_from_one() {
        assert!(available_mode(0).is_none());
        assert!(available_mode(Mode::ALL.len() + 1).is_none());
        match available_mode(1) {
            Some(MavMessage::AVAILABLE_MODES(m)) => {
                assert_eq!((m.mode_index, m.number_modes, m.custom_mode), (1, 8, 0));
                assert_eq!(m.mode_name.to_str().unwrap(), "STABILIZE");
            }
            other => panic!("{other:?}"),
        }
    }
}
