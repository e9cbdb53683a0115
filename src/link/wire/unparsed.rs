//! Answers owed to valid frames that the dialect cannot represent ([`Unparsed`]: an enum field
//! with a value newer than our message definitions). The MAVLink command protocol requires a
//! COMMAND_ACK for every command (UNSUPPORTED for one we do not know, as ArduPilot answers), and
//! the mission protocol a MISSION_ACK for an item or request it cannot take
//! (MAV_MISSION_UNSUPPORTED_FRAME for an unknown frame, MAV_MISSION_UNSUPPORTED for an unknown
//! command or mission type). Field offsets are those of the MAVLink wire order (fields sorted by
//! size, extensions last), in bytes from the payload's start.

use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame, MavMissionResult, MavMissionType};
use num_traits::FromPrimitive;

use super::codec::Unparsed;

/// What an unparsed frame is owed, and by whom it was sent to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Owed {
    /// Its target (system, component).
    pub target: (u8, u8),
    /// The answer.
    pub reply: OwedReply,
}

/// The answer owed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OwedReply {
    /// COMMAND_ACK with this (raw) command number and MAV_RESULT_UNSUPPORTED.
    CommandAck {
        /// The command as sent.
        command: u16,
    },
    /// MISSION_ACK with this result for this (raw) mission type.
    MissionAck {
        /// The result.
        result: MavMissionResult,
        /// The mission type as sent.
        mission_type: u8,
    },
}

/// Message ids answered here.
const COMMAND_INT: u32 = 75;
const COMMAND_LONG: u32 = 76;
const MISSION_ITEM: u32 = 39;
const MISSION_REQUEST: u32 = 40;
const MISSION_REQUEST_LIST: u32 = 43;
const MISSION_COUNT: u32 = 44;
const MISSION_CLEAR_ALL: u32 = 45;
const MISSION_REQUEST_INT: u32 = 51;
const MISSION_ITEM_INT: u32 = 73;

/// The answer `u` is owed, if the protocol requires one; `None` for frames that need none
/// (they are counted and dropped).
pub fn owed(u: &Unparsed) -> Option<Owed> {
    let at = |ts: usize| (u.byte(ts), u.byte(ts + 1));
    let mission_ack = |target, mission_type: u8| Owed {
        target,
        reply: OwedReply::MissionAck {
            result: MavMissionResult::MAV_MISSION_UNSUPPORTED,
            mission_type,
        },
    };
    match u.msg_id {
        COMMAND_LONG => Some(Owed {
            target: at(30),
            reply: OwedReply::CommandAck {
                command: u.u16_at(28),
            },
        }),
        COMMAND_INT => Some(Owed {
            target: at(30),
            reply: OwedReply::CommandAck {
                command: u.u16_at(28),
            },
        }),
        MISSION_ITEM_INT | MISSION_ITEM => {
            // Both: 7 four-byte fields, seq u16 at 28, command u16 at 30, target at 32/33,
            // frame at 34, mission_type (extension) at 37.
            let mission_type = u.byte(37);
            let result = if MavMissionType::from_u8(mission_type).is_none() {
                MavMissionResult::MAV_MISSION_UNSUPPORTED
            } else if MavFrame::from_u8(u.byte(34)).is_none() {
                MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
            } else if MavCmd::from_u16(u.u16_at(30)).is_none() {
                MavMissionResult::MAV_MISSION_UNSUPPORTED
            } else {
                MavMissionResult::MAV_MISSION_ERROR
            };
            Some(Owed {
                target: at(32),
                reply: OwedReply::MissionAck {
                    result,
                    mission_type,
                },
            })
        }
        MISSION_COUNT | MISSION_REQUEST_INT | MISSION_REQUEST => {
            Some(mission_ack(at(2), u.byte(4)))
        }
        MISSION_REQUEST_LIST | MISSION_CLEAR_ALL => Some(mission_ack(at(0), u.byte(2))),
        _ => None,
    }
}

/// The payload of a COMMAND_ACK (id 77, extra CRC 143) for `command` with `result` to `target`.
pub fn command_ack_payload(command: u16, result: u8, target: (u8, u8)) -> Vec<u8> {
    let c = command.to_le_bytes();
    // command u16, result u8; extensions: progress u8, result_param2 i32, target sys, comp.
    vec![c[0], c[1], result, 0, 0, 0, 0, 0, target.0, target.1]
}

/// The payload of a MISSION_ACK (id 47, extra CRC 153) with `result` for `mission_type`.
pub fn mission_ack_payload(
    result: MavMissionResult,
    mission_type: u8,
    target: (u8, u8),
) -> Vec<u8> {
    // target sys, comp, type; extensions: mission_type u8, opaque_id u32.
    vec![target.0, target.1, result as u8, mission_type, 0, 0, 0, 0]
}

/// Whether an owed answer's target (system, component) is us (0 = any).
pub fn for_us(o: &Owed, sysid: u8, compid: u8) -> bool {
    let (sys, comp) = o.target;
    (sys == 0 || sys == sysid) && (comp == 0 || comp == compid)
}

/// The frame answering `r` to `peer`: message id and extra CRC, and payload.
pub fn answer(r: OwedReply, peer: (u8, u8)) -> ((u32, u8), Vec<u8>) {
    match r {
        OwedReply::CommandAck { command } => {
            let unsupported = mavlink::dialects::ardupilotmega::MavResult::MAV_RESULT_UNSUPPORTED;
            (
                COMMAND_ACK,
                command_ack_payload(command, unsupported as u8, peer),
            )
        }
        OwedReply::MissionAck {
            result,
            mission_type,
        } => (MISSION_ACK, mission_ack_payload(result, mission_type, peer)),
    }
}

/// Message id and extra CRC of COMMAND_ACK.
pub const COMMAND_ACK: (u32, u8) = (77, 143);
/// Message id and extra CRC of MISSION_ACK.
pub const MISSION_ACK: (u32, u8) = (47, 153);

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{MavMessage, COMMAND_ACK_DATA, MISSION_ACK_DATA};
    use mavlink::{MavlinkVersion, Message};

    #[test]
    fn offsets_match_the_crates_serialisation() {
        use mavlink::dialects::ardupilotmega::{
            COMMAND_INT_DATA, COMMAND_LONG_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA,
            MISSION_REQUEST_LIST_DATA,
        };
        let ser = |m: &MavMessage| {
            let mut b = [0u8; 255];
            let n = m.ser(MavlinkVersion::V2, &mut b);
            Unparsed {
                header: Default::default(),
                msg_id: m.message_id(),
                payload: b[..n].to_vec(),
            }
        };
        let cmd = MavCmd::MAV_CMD_DO_SET_MODE;
        let l = ser(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: cmd,
            target_system: 7,
            target_component: 9,
            ..Default::default()
        }));
        assert_eq!((l.u16_at(28), l.byte(30), l.byte(31)), (cmd as u16, 7, 9));
        let i = ser(&MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            command: cmd,
            target_system: 7,
            target_component: 9,
            ..Default::default()
        }));
        assert_eq!((i.u16_at(28), i.byte(30), i.byte(31)), (cmd as u16, 7, 9));
        let it = ser(&MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            seq: 3,
            command: MavCmd::MAV_CMD_NAV_LAND,
            target_system: 7,
            target_component: 9,
            frame: MavFrame::MAV_FRAME_LOCAL_NED,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..Default::default()
        }));
        assert_eq!(it.u16_at(28), 3);
        assert_eq!(it.u16_at(30), MavCmd::MAV_CMD_NAV_LAND as u16);
        assert_eq!((it.byte(32), it.byte(33)), (7, 9));
        assert_eq!(it.byte(34), MavFrame::MAV_FRAME_LOCAL_NED as u8);
        assert_eq!(it.byte(37), MavMissionType::MAV_MISSION_TYPE_FENCE as u8);
        let c = ser(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 5,
            target_system: 7,
            target_component: 9,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
            opaque_id: 0,
        }));
        assert_eq!((c.byte(2), c.byte(3), c.byte(4)), (7, 9, 2));
        let r = ser(&MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 7,
                target_component: 9,
                mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
            },
        ));
        assert_eq!((r.byte(0), r.byte(1), r.byte(2)), (7, 9, 2));
        // An item with an unknown frame is owed UNSUPPORTED_FRAME.
        let mut bad = it.clone();
        bad.payload[34] = 200;
        bad.payload[37] = 0;
        assert_eq!(
            owed(&bad).unwrap().reply,
            OwedReply::MissionAck {
                result: MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                mission_type: 0
            }
        );
    }

    #[test]
    fn raw_acks_parse_as_the_crate_would_write_them() {
        let p = command_ack_payload(400, 3, (255, 190));
        let m = MavMessage::parse(MavlinkVersion::V2, COMMAND_ACK.0, &p).unwrap();
        let MavMessage::COMMAND_ACK(a) = m else {
            panic!("{m:?}")
        };
        let want = COMMAND_ACK_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            result: mavlink::dialects::ardupilotmega::MavResult::MAV_RESULT_UNSUPPORTED,
            progress: 0,
            result_param2: 0,
            target_system: 255,
            target_component: 190,
        };
        assert_eq!(a, want);
        assert_eq!(MavMessage::extra_crc(COMMAND_ACK.0), COMMAND_ACK.1);
        let p = mission_ack_payload(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME, 0, (1, 2));
        let m = MavMessage::parse(MavlinkVersion::V2, MISSION_ACK.0, &p).unwrap();
        assert!(matches!(
            m,
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                mavtype: MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                target_system: 1,
                target_component: 2,
                ..
            })
        ));
        assert_eq!(MavMessage::extra_crc(MISSION_ACK.0), MISSION_ACK.1);
    }
}
