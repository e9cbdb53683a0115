//! COMMAND_LONG / COMMAND_INT. Every command addressed to us gets exactly one COMMAND_ACK:
//! unknown → UNSUPPORTED; NaN in an unused field means "not set" (as MAVSDK sends it); NaN or
//! out-of-range in a used field → DENIED, state unchanged. The handler returns the ACK and the
//! messages that follow it, all for the command's sender.

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;

use crate::link::telemetry::messages::{self, Context};
use crate::link::telemetry::streams::Schedules;
use crate::link::vehicle::modes::{self, Identity};
use crate::link::vehicle::physics::Physics;
use crate::link::wire::routes::LinkId;
use crate::model::Params;
use crate::sim::flight::ManualInput;
use crate::sim::geo::Home;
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

/// What commands act on: the vehicle, its home and parameters, and the stream schedules of the
/// link the command came on.
pub struct Commands<'a> {
    /// Who we are.
    pub id: &'a Identity,
    /// The vehicle.
    pub physics: &'a Physics,
    /// Home.
    pub home: Home,
    /// Parameters in force.
    pub params: &'a Params,
    /// Stream schedules (SET_MESSAGE_INTERVAL changes the command's link's).
    pub streams: &'a mut Schedules,
    /// The settings behind ArduPilot's names (DO_CHANGE_SPEED changes the speeds).
    pub ap: &'a mut crate::link::params::ardupilot::ApValues,
    /// The link the command arrived on.
    pub link: Option<LinkId>,
    /// When it arrived.
    pub now: Instant,
}

/// A COMMAND_ACK for `command` with `result`, to `peer`.
pub fn ack(command: MavCmd, result: MavResult, peer: (u8, u8)) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: peer.0,
        target_component: peer.1,
    })
}

impl Commands<'_> {
    /// COMMAND_LONG: its ACK, then what follows it.
    pub async fn long(&mut self, c: COMMAND_LONG_DATA, peer: (u8, u8)) -> Vec<MavMessage> {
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
        self.answer(cmd, peer).await
    }

    /// COMMAND_INT: its ACK, then what follows it.
    pub async fn int(&mut self, c: COMMAND_INT_DATA, peer: (u8, u8)) -> Vec<MavMessage> {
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
        self.answer(cmd, peer).await
    }

    async fn answer(&mut self, cmd: Cmd, peer: (u8, u8)) -> Vec<MavMessage> {
        let r = self.command(cmd, peer).await;
        let mut out = vec![ack(cmd.command, r, peer)];
        out.extend(self.after_ack(cmd));
        out
    }

    /// Messages that follow the ACK (REQUEST_MESSAGE and friends).
    fn after_ack(&self, c: Cmd) -> Vec<MavMessage> {
        match c.command {
            MavCmd::MAV_CMD_REQUEST_MESSAGE => self.requested(c.p[0] as u32, c.p[1]),
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                vec![modes::autopilot_version(self.id)]
            }
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => {
                let id = c.p[0] as u32;
                let interval_us = self.streams.interval_us(self.link, id);
                vec![MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: id as u16,
                })]
            }
            _ => Vec::new(),
        }
    }

    /// The messages of stream `id` now.
    fn build(&self, id: u32) -> Vec<MavMessage> {
        let c = Context {
            id: self.id,
            params: self.params,
            home: &self.home,
        };
        messages::build(id, &c, &self.physics.status())
            .into_iter()
            .collect()
    }

    /// The messages REQUEST_MESSAGE(id, param2) answers with (empty when unsupported).
    fn requested(&self, id: u32, p2: f32) -> Vec<MavMessage> {
        match id {
            148 => vec![modes::autopilot_version(self.id)],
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
                self.physics
                    .ask(|r| Request::Arm {
                        arm,
                        force,
                        reply: r,
                    })
                    .await
            }
            MAV_CMD_DO_SET_MODE => match modes::mode_from_do_set_mode(p1, p2, p3) {
                Some(m) => self.physics.ask(|r| Request::SetMode(m, r)).await,
                None => MAV_RESULT_DENIED,
            },
            MAV_CMD_DO_SET_STANDARD_MODE => match modes::mode_from_standard(p1) {
                Some(m) => self.physics.ask(|r| Request::SetMode(m, r)).await,
                None => MAV_RESULT_DENIED,
            },
            MAV_CMD_NAV_TAKEOFF => {
                let alt = c.alt;
                if !alt.is_finite() || alt <= 0.0 || alt > MAX_TAKEOFF_ALT {
                    return MAV_RESULT_DENIED;
                }
                self.physics.ask(|r| Request::Takeoff(alt as f64, r)).await
            }
            MAV_CMD_NAV_LAND => self.physics.ask(|r| Request::SetMode(Mode::Land, r)).await,
            MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                self.physics.ask(|r| Request::SetMode(Mode::Rtl, r)).await
            }
            MAV_CMD_MISSION_START => {
                let first = (p1.is_finite() && p1 >= 1.0).then_some(p1 as u16);
                self.physics.ask(|r| Request::MissionStart(first, r)).await
            }
            MAV_CMD_DO_SET_MISSION_CURRENT => {
                if !is_meaningful(p1) || p1 < 0.0 {
                    return MAV_RESULT_DENIED;
                }
                let seq = p1 as u16;
                self.physics.ask(|r| Request::SetCurrent(seq, r)).await
            }
            MAV_CMD_DO_REPOSITION => self.reposition(c).await,
            MAV_CMD_CONDITION_YAW => self.condition_yaw(c).await,
            MAV_CMD_DO_CHANGE_SPEED => self.change_speed(p1, p2),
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
                if self.streams.set(self.link, id, iv, self.now) {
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
                self.physics.tell(Request::Manual(ManualInput {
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

    /// CONDITION_YAW in GUIDED: param1 the heading (deg), param3 the direction of a relative
    /// turn (−1 counter-clockwise, 1 clockwise), param4 1 relative, 0 absolute (param2, the
    /// rate, is the trajectory's).
    async fn condition_yaw(&mut self, c: Cmd) -> MavResult {
        let [angle, _rate, dir, relative] = c.p;
        let s = self.physics.status();
        if !(angle.is_finite() && (0.0..=360.0).contains(&angle))
            || s.mode != Mode::Guided
            || !s.armed
        {
            return MavResult::MAV_RESULT_DENIED;
        }
        let yaw = if relative == 1.0 {
            let sign = if dir < 0.0 { -1.0 } else { 1.0 };
            s.snap.euler[2] + sign * f64::from(angle).to_radians()
        } else {
            f64::from(angle).to_radians()
        };
        let target = s.target_n;
        self.physics
            .ask(|r| Request::Goto(target, Some(yaw), r))
            .await
    }

    /// DO_CHANGE_SPEED: param1 0/1 the horizontal speed (as `WPNAV_SPEED`), 2 the climb, 3 the
    /// descent; param2 the speed, m/s (−1 no change, −2 the default).
    fn change_speed(&mut self, kind: f32, speed: f32) -> MavResult {
        use crate::sim::trajectory::Limits;
        let d = Limits::default();
        let (field, default, range) = match kind as i32 {
            0 | 1 => (&mut self.ap.limits.horizontal, d.horizontal, 0.2..=20.0),
            2 => (&mut self.ap.limits.up, d.up, 0.1..=10.0),
            3 => (&mut self.ap.limits.down, d.down, 0.1..=5.0),
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        let v = f64::from(speed);
        if speed == -1.0 {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        *field = if speed == -2.0 {
            default
        } else if range.contains(&v) {
            v
        } else {
            return MavResult::MAV_RESULT_DENIED;
        };
        let ap = &self.ap;
        self.physics.tell(Request::Guidance(
            ap.limits,
            ap.rtl_alt_m,
            ap.fence,
            ap.safety,
        ));
        MavResult::MAV_RESULT_ACCEPTED
    }

    async fn reposition(&mut self, c: Cmd) -> MavResult {
        let s = self.physics.status().snap;
        let home = self.home;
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
        self.physics.ask(|r| Request::Goto(pos, yaw, r)).await
    }
}
