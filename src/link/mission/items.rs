//! The mission protocol: upload (vehicle-driven MISSION_REQUEST_INT, asked again on timeout), download,
//! clear, set current; and conversion of stored MAVLink items into flyable [`NavItem`]s.
//!
//! Items are stored exactly as received so that downloads round-trip every field. With the
//! ArduPilot personality seq 0 is home (a client's seq 0 is kept but home is reported on download,
//! as ArduPilot does); with the generic one seq 0 is the first item.

use mavlink::dialects::ardupilotmega::*;

use super::retry::Retry;
use crate::link::vehicle::modes::AutopilotKind;
use crate::sim::geo::Home;
use crate::sim::{MissionEntry, NavItem};

/// Largest mission accepted.
pub const MAX_ITEMS: u16 = 1000;

/// An upload in progress.
#[derive(Debug, Clone)]
pub struct Upload {
    /// Items announced.
    pub count: u16,
    /// Items received so far.
    pub items: Vec<MISSION_ITEM_INT_DATA>,
    /// Who is uploading (system, component).
    pub peer: (u8, u8),
    /// When to ask again, and when to give up ([`super::retry`]).
    pub retry: Retry,
    /// What is being uploaded: the mission, the fence or the rally points.
    pub mission_type: MavMissionType,
}

/// A finished upload, remembered to answer its last item again (its ACK may have been lost).
#[derive(Debug, Clone)]
pub struct Finished {
    /// Who uploaded.
    pub peer: (u8, u8),
    /// What was uploaded.
    pub mission_type: MavMissionType,
    /// The last item's seq.
    pub last: u16,
    /// The MISSION_ACK it was answered with.
    pub ack: MavMessage,
}

/// The mission and any transfer in progress.
#[derive(Debug, Clone, Default)]
pub struct MissionStore {
    /// Stored items (seq = index).
    pub items: Vec<MISSION_ITEM_INT_DATA>,
    /// Upload in progress.
    pub upload: Option<Upload>,
}

/// A request for item `seq` of a mission upload.
pub fn request(seq: u16, peer: (u8, u8)) -> MavMessage {
    request_of(seq, peer, MavMissionType::MAV_MISSION_TYPE_MISSION)
}

/// A request for item `seq` of an upload of `mission_type`.
pub fn request_of(seq: u16, peer: (u8, u8), mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: peer.0,
        target_component: peer.1,
        mission_type,
    })
}

/// A MISSION_ACK.
pub fn ack(peer: (u8, u8), result: MavMissionResult, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: peer.0,
        target_component: peer.1,
        mavtype: result,
        mission_type,
        opaque_id: 0,
    })
}

/// The home item (seq 0), at home, as ArduPilot's slot 0 — but in the frame
/// GLOBAL_RELATIVE_ALT_INT at 0 m (the same point) rather than GLOBAL at its AMSL altitude:
/// MAVSDK's mission plugin refuses a whole download ("Waypoint frame 0 not supported") when any
/// waypoint is not relative-altitude.
pub fn home_item(home: &Home, peer: (u8, u8)) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: 0.0,
        x: (home.lat_deg * 1e7).round() as i32,
        y: (home.lon_deg * 1e7).round() as i32,
        z: 0.0,
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: peer.0,
        target_component: peer.1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

/// MISSION_ITEM (float) converted to MISSION_ITEM_INT.
pub fn from_float(m: &MISSION_ITEM_DATA) -> MISSION_ITEM_INT_DATA {
    let global = matches!(
        m.frame,
        MavFrame::MAV_FRAME_GLOBAL
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
    );
    let scale = if global { 1e7 } else { 1e4 };
    let frame = match m.frame {
        MavFrame::MAV_FRAME_GLOBAL => MavFrame::MAV_FRAME_GLOBAL_INT,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT => MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
        f => f,
    };
    MISSION_ITEM_INT_DATA {
        param1: m.param1,
        param2: m.param2,
        param3: m.param3,
        param4: m.param4,
        x: (m.x as f64 * scale).round() as i32,
        y: (m.y as f64 * scale).round() as i32,
        z: m.z,
        seq: m.seq,
        command: m.command,
        target_system: m.target_system,
        target_component: m.target_component,
        frame,
        current: m.current,
        autocontinue: m.autocontinue,
        mission_type: m.mission_type,
    }
}

/// Why an item cannot be flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ItemError {
    /// The frame is not one we interpret.
    #[error("item {0}: unsupported frame {1:?}")]
    Frame(u16, MavFrame),
    /// A coordinate is not finite or out of range.
    #[error("item {0}: invalid coordinates")]
    Coordinates(u16),
}

/// NED position (m) of an item's coordinates.
fn position(it: &MISSION_ITEM_INT_DATA, home: &Home) -> Result<[f64; 3], ItemError> {
    if !it.z.is_finite() {
        return Err(ItemError::Coordinates(it.seq));
    }
    let (lat, lon) = (it.x as f64 * 1e-7, it.y as f64 * 1e-7);
    let global = |alt_amsl: f64| -> Result<[f64; 3], ItemError> {
        if lat.abs() > 90.0 || lon.abs() > 180.0 {
            return Err(ItemError::Coordinates(it.seq));
        }
        // ArduPilot reads 0/0 as "here"; we read it as above home.
        if it.x == 0 && it.y == 0 {
            return Ok([0.0, 0.0, home.alt_m - alt_amsl]);
        }
        Ok(home.to_ned(lat, lon, alt_amsl))
    };
    match it.frame {
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => global(it.z as f64),
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => global(home.alt_m + it.z as f64),
        MavFrame::MAV_FRAME_LOCAL_NED => Ok([it.x as f64 * 1e-4, it.y as f64 * 1e-4, it.z as f64]),
        MavFrame::MAV_FRAME_LOCAL_ENU => {
            Ok([it.y as f64 * 1e-4, it.x as f64 * 1e-4, -(it.z as f64)])
        }
        f => Err(ItemError::Frame(it.seq, f)),
    }
}

/// The highest speed a DO_CHANGE_SPEED may set, m/s.
pub const MAX_SPEED_M_S: f64 = 20.0;

/// Converts stored items into mission entries (skipping home for the ArduPilot personality).
pub fn to_entries(
    items: &[MISSION_ITEM_INT_DATA],
    home: &Home,
    kind: AutopilotKind,
) -> Result<Vec<MissionEntry>, ItemError> {
    let skip = usize::from(kind == AutopilotKind::ArduPilot);
    let mut out = Vec::new();
    for it in items.iter().skip(skip) {
        let finite = |v: f32| if v.is_finite() { v as f64 } else { 0.0 };
        let item = match it.command {
            MavCmd::MAV_CMD_NAV_WAYPOINT => NavItem::Waypoint {
                pos_n: position(it, home)?,
                hold_s: finite(it.param1).max(0.0),
                radius_m: if finite(it.param2) > 0.0 {
                    finite(it.param2)
                } else {
                    1.0
                },
            },
            MavCmd::MAV_CMD_NAV_TAKEOFF => NavItem::Takeoff {
                alt_m: -position(it, home)?[2],
            },
            MavCmd::MAV_CMD_NAV_LOITER_TIME => NavItem::LoiterTime {
                pos_n: position(it, home)?,
                secs: finite(it.param1).max(0.0),
            },
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM => NavItem::LoiterTime {
                pos_n: position(it, home)?,
                secs: f64::INFINITY,
            },
            MavCmd::MAV_CMD_NAV_LAND => {
                let p = position(it, home)?;
                NavItem::Land {
                    pos_n: if it.x == 0 && it.y == 0 {
                        None
                    } else {
                        Some([p[0], p[1]])
                    },
                }
            }
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => NavItem::ReturnToLaunch,
            // param1 speed type (airspeed or ground speed: the same here, in still air),
            // param2 the speed, m/s (−1 or less: no change).
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => NavItem::ChangeSpeed {
                speed_m_s: (finite(it.param2) > 0.0).then(|| finite(it.param2).min(MAX_SPEED_M_S)),
            },
            // param1 the item to jump to, param2 the repeat count (−1: for ever).
            MavCmd::MAV_CMD_DO_JUMP => NavItem::Jump {
                seq: finite(it.param1).clamp(0.0, u16::MAX as f64) as u16,
                repeat: finite(it.param2).clamp(-1.0, 10_000.0) as i32,
            },
            c => NavItem::Skip { command: c as u16 },
        };
        out.push(MissionEntry { seq: it.seq, item });
    }
    Ok(out)
}
