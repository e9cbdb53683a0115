//! COMMAND_LONG / COMMAND_INT and position targets. Every command addressed to us gets exactly
//! one COMMAND_ACK: unknown → UNSUPPORTED; NaN in an unused field means "not set" (as MAVSDK sends
//! it); NaN or out-of-range in a used field → DENIED, state unchanged.

use std::time::Duration;

use mavlink::dialects::ardupilotmega::*;

use super::modes;
use super::protocol::Protocol;
use crate::sim::flight::ManualInput;
use crate::sim::port::Request;
use crate::sim::Mode;

/// The magic param2 of COMPONENT_ARM_DISARM that forces a disarm in the air.
pub const FORCE_DISARM: f32 = 21196.0;
/// Longest message interval accepted, µs (one hour).
pub const MAX_INTERVAL_US: f32 = 3.6e9;
/// Highest take-off altitude accepted, m above home.
pub const MAX_TAKEOFF_ALT: f32 = 500.0;

/// A command's parameters, uniform over COMMAND_LONG and COMMAND_INT.
#[derive(Debug, Clone, Copy)]
struct Cmd {
    command: MavCmd,
    p: [f32; 4],
    /// Latitude/longitude, degrees (COMMAND_INT x, y ·1e−7; COMMAND_LONG param5, param6).
    lat: f64,
    lon: f64,
    /// Altitude (param7 / z), m.
    alt: f32,
    /// Whether the altitude is AMSL (COMMAND_INT in a GLOBAL frame) rather than above home.
    amsl: bool,
    /// COMMAND_INT x, y raw (for "0 means unset").
    xy_zero: bool,
}

fn is_meaningful(v: f32) -> bool {
    v.is_finite()
}

impl Protocol {
    /// Handles COMMAND_LONG.
    pub async fn command_long(&mut self, c: COMMAND_LONG_DATA, peer: (u8, u8)) {
        let cmd = Cmd {
            command: c.command,
            p: [c.param1, c.param2, c.param3, c.param4],
            lat: c.param5 as f64,
            lon: c.param6 as f64,
            alt: c.param7,
            amsl: false,
            xy_zero: !(c.param5.is_finite() && c.param6.is_finite())
                || (c.param5 == 0.0 && c.param6 == 0.0),
        };
        let r = self.command(cmd, peer).await;
        self.ack(c.command, r, peer);
        self.after_ack(cmd);
    }

    /// Handles COMMAND_INT.
    pub async fn command_int(&mut self, c: COMMAND_INT_DATA, peer: (u8, u8)) {
        let amsl = matches!(
            c.frame,
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT
        );
        let cmd = Cmd {
            command: c.command,
            p: [c.param1, c.param2, c.param3, c.param4],
            lat: c.x as f64 * 1e-7,
            lon: c.y as f64 * 1e-7,
            alt: c.z,
            amsl,
            xy_zero: c.x == 0 && c.y == 0,
        };
        let r = self.command(cmd, peer).await;
        self.ack(c.command, r, peer);
        self.after_ack(cmd);
    }

    /// Messages that follow the ACK (REQUEST_MESSAGE and friends).
    fn after_ack(&mut self, c: Cmd) {
        match c.command {
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                let id = c.p[0] as u32;
                for m in self.requested(id, c.p[1]) {
                    self.send(m);
                }
            }
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                self.send(modes::autopilot_version(&self.id))
            }
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => {
                let id = c.p[0] as u32;
                let interval_us = self.interval_us(id);
                self.send(MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: id as u16,
                }));
            }
            _ => {}
        }
    }

    /// The messages REQUEST_MESSAGE(id, param2) answers with (empty when unsupported).
    fn requested(&self, id: u32, p2: f32) -> Vec<MavMessage> {
        match id {
            148 => vec![modes::autopilot_version(&self.id)],
            435 => {
                let idx = if p2.is_finite() { p2 as usize } else { 0 };
                if idx == 0 {
                    (1..=Mode::ALL.len())
                        .filter_map(modes::available_mode)
                        .collect()
                } else {
                    modes::available_mode(idx).into_iter().collect()
                }
            }
            _ => self.build(id),
        }
    }

    async fn command(&mut self, c: Cmd, peer: (u8, u8)) -> MavResult {
        use MavCmd::*;
        use MavResult::*;
        let [p1, p2, p3, p4] = c.p;
        match c.command {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                let arm = if p1 == 1.0 {
                    true
                } else if p1 == 0.0 {
                    false
                } else {
                    return MAV_RESULT_DENIED;
                };
                let force = p2 == FORCE_DISARM;
                self.ask(|r| Request::Arm {
                    arm,
                    force,
                    reply: r,
                })
                .await
            }
            MAV_CMD_DO_SET_MODE => match modes::mode_from_do_set_mode(p1, p2, p3) {
                Some(m) => self.ask(|r| Request::SetMode(m, r)).await,
                None => MAV_RESULT_DENIED,
            },
            MAV_CMD_DO_SET_STANDARD_MODE => match modes::mode_from_standard(p1) {
                Some(m) => self.ask(|r| Request::SetMode(m, r)).await,
                None => MAV_RESULT_DENIED,
            },
            MAV_CMD_NAV_TAKEOFF => {
                let alt = c.alt;
                if !alt.is_finite() || alt <= 0.0 || alt > MAX_TAKEOFF_ALT {
                    return MAV_RESULT_DENIED;
                }
                self.ask(|r| Request::Takeoff(alt as f64, r)).await
            }
            MAV_CMD_NAV_LAND => self.ask(|r| Request::SetMode(Mode::Land, r)).await,
            MAV_CMD_NAV_RETURN_TO_LAUNCH => self.ask(|r| Request::SetMode(Mode::Rtl, r)).await,
            MAV_CMD_MISSION_START => {
                let first = (p1.is_finite() && p1 >= 1.0).then_some(p1 as u16);
                self.ask(|r| Request::MissionStart(first, r)).await
            }
            MAV_CMD_DO_SET_MISSION_CURRENT => {
                if !is_meaningful(p1) || p1 < 0.0 {
                    return MAV_RESULT_DENIED;
                }
                let seq = p1 as u16;
                self.ask(|r| Request::SetCurrent(seq, r)).await
            }
            MAV_CMD_DO_REPOSITION => self.reposition(c).await,
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                if !is_meaningful(p1) || !is_meaningful(p2) || p1 < 0.0 {
                    return MAV_RESULT_DENIED;
                }
                let id = p1 as u32;
                let iv = if p2 == -1.0 {
                    None
                } else if p2 == 0.0 {
                    Some(None)
                } else if p2 > 0.0 && p2 <= MAX_INTERVAL_US {
                    Some(Some(Duration::from_micros(p2 as u64)))
                } else {
                    return MAV_RESULT_DENIED;
                };
                let too_slow = matches!(iv, Some(Some(d)) if d > Duration::from_secs(1));
                if id == 0 && (iv.is_none() || too_slow) {
                    return MAV_RESULT_DENIED; // the heartbeat stays at 1 Hz or faster
                }
                if self.set_interval(id, iv) {
                    MAV_RESULT_ACCEPTED
                } else {
                    MAV_RESULT_UNSUPPORTED
                }
            }
            MAV_CMD_GET_MESSAGE_INTERVAL => {
                if is_meaningful(p1) {
                    MAV_RESULT_ACCEPTED
                } else {
                    MAV_RESULT_DENIED
                }
            }
            MAV_CMD_REQUEST_MESSAGE => {
                if !is_meaningful(p1) || p1 < 0.0 {
                    return MAV_RESULT_DENIED;
                }
                if self.requested(p1 as u32, p2).is_empty() {
                    MAV_RESULT_UNSUPPORTED
                } else {
                    MAV_RESULT_ACCEPTED
                }
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => MAV_RESULT_ACCEPTED,
            MAV_CMD_DO_SET_ACTUATOR => {
                let vals = [p1, p2, p3, p4];
                if vals
                    .iter()
                    .any(|v| v.is_finite() && !(-1.0..=1.0).contains(v))
                {
                    return MAV_RESULT_DENIED;
                }
                let f = |v: f32| v.is_finite().then_some(v as f64);
                self.tell(Request::Manual(ManualInput {
                    roll: f(p1),
                    pitch: f(p2),
                    thrust: f(p3),
                    yaw: f(p4),
                }));
                MAV_RESULT_ACCEPTED
            }
            _ => {
                let _ = peer;
                MAV_RESULT_UNSUPPORTED
            }
        }
    }

    async fn reposition(&mut self, c: Cmd) -> MavResult {
        let s = self.status().snap;
        let home = self.home();
        let mut pos = s.pos_n;
        if !c.xy_zero {
            if !(c.lat.is_finite()
                && c.lon.is_finite()
                && c.lat.abs() <= 90.0
                && c.lon.abs() <= 180.0)
            {
                return MavResult::MAV_RESULT_DENIED;
            }
            let ned = home.to_ned(c.lat, c.lon, home.alt_m);
            pos[0] = ned[0];
            pos[1] = ned[1];
        }
        if c.alt.is_finite() {
            pos[2] = if c.amsl {
                home.alt_m - c.alt as f64
            } else {
                -(c.alt as f64)
            };
        }
        if pos[2] > 0.0 {
            return MavResult::MAV_RESULT_DENIED;
        }
        let yaw = c.p[3].is_finite().then(|| (c.p[3] as f64).to_radians());
        self.ask(|r| Request::Goto(pos, yaw, r)).await
    }

    /// SET_POSITION_TARGET_LOCAL_NED: position targets in LOCAL_NED, LOCAL_OFFSET_NED or
    /// BODY_OFFSET_NED, in GUIDED only; velocity-only targets are ignored.
    pub async fn position_target_local(&mut self, t: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        let st = self.status();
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
            let _ = self.ask(|r| Request::Goto(pos, yaw, r)).await;
        }
    }

    /// SET_POSITION_TARGET_GLOBAL_INT: position targets in GLOBAL_INT (AMSL) or
    /// GLOBAL_RELATIVE_ALT_INT, in GUIDED only.
    pub async fn position_target_global(&mut self, t: &SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        let st = self.status();
        if st.mode != Mode::Guided || !st.armed || !position_used(t.type_mask) || !t.alt.is_finite()
        {
            return;
        }
        let home = self.home();
        let (lat, lon) = (t.lat_int as f64 * 1e-7, t.lon_int as f64 * 1e-7);
        if lat.abs() > 90.0 || lon.abs() > 180.0 {
            return;
        }
        let amsl = match t.coordinate_frame {
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => t.alt as f64,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => home.alt_m + t.alt as f64,
            _ => return,
        };
        let pos = home.to_ned(lat, lon, amsl);
        let yaw = yaw_of(t.type_mask, t.yaw);
        if pos[2] <= 0.0 {
            let _ = self.ask(|r| Request::Goto(pos, yaw, r)).await;
        }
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
