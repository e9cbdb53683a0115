//! The lockstep rules of ArduPilot's JSON backend (`libraries/SITL/SIM_JSON.cpp` in ArduPilot):
//! a new frame_count → one physics step and one reply; the same frame_count again → the cached
//! reply, no step (skipping it can deadlock both sides); a smaller frame_count → SITL restarted,
//! reset the vehicle; a malformed datagram → counted and ignored. Pure: no sockets, no clock.

use super::mapping::ChannelMap;
use super::packet::ServoPacket;
use super::reply::{format_into, SitlState};
use crate::model::{Disturbance, Vehicle};

/// Step-size policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepSize {
    /// 1/frame_rate of each packet, clamped to [`MIN_DT`, `MAX_DT`].
    FrameRate,
    /// A fixed step, s.
    Fixed(f64),
}

/// Smallest step taken from a frame rate, s (5 kHz).
pub const MIN_DT: f64 = 1.0 / 5000.0;
/// Largest step taken from a frame rate, s (100 Hz; ArduCopter's 400 Hz loop needs < 2.5 ms).
pub const MAX_DT: f64 = 1.0 / 100.0;

/// Counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LockstepStats {
    /// Valid servo packets.
    pub packets: u64,
    /// Physics steps taken.
    pub steps: u64,
    /// Repeated frame counts answered from the cache.
    pub duplicates: u64,
    /// Resets (frame count went back).
    pub resets: u64,
    /// Frames skipped by SITL (frame count jumped).
    pub missed: u64,
    /// Malformed datagrams ignored.
    pub malformed: u64,
}

/// The lockstep state machine around a vehicle.
#[derive(Debug, Clone)]
pub struct Lockstep {
    /// The vehicle.
    pub vehicle: Vehicle,
    start: Vehicle,
    map: ChannelMap,
    step: StepSize,
    no_time_sync: bool,
    last: Option<u32>,
    /// The last reply (its allocation reused for the next); empty until a step has been taken.
    cached: String,
    /// Counters.
    pub stats: LockstepStats,
}

impl Lockstep {
    /// Lockstep around `vehicle` (its state now is the reset state).
    pub fn new(vehicle: Vehicle, map: ChannelMap, step: StepSize, no_time_sync: bool) -> Self {
        Lockstep {
            start: vehicle.clone(),
            vehicle,
            map,
            step,
            no_time_sync,
            last: None,
            cached: String::with_capacity(320),
            stats: LockstepStats::default(),
        }
    }

    /// The reply for a datagram, or `None` if it is not a servo packet.
    pub fn handle(&mut self, datagram: &[u8]) -> Option<&str> {
        let pkt = match ServoPacket::parse(datagram) {
            Ok(p) => p,
            Err(_) => {
                self.stats.malformed += 1;
                return None;
            }
        };
        self.stats.packets += 1;
        match self.last {
            Some(last) if pkt.frame_count == last && !self.cached.is_empty() => {
                self.stats.duplicates += 1;
                return Some(&self.cached);
            }
            Some(last) if pkt.frame_count < last => {
                self.stats.resets += 1;
                self.vehicle = self.start.clone();
            }
            Some(last) if pkt.frame_count > last.wrapping_add(1) => self.stats.missed += 1,
            _ => {}
        }
        let dt = match self.step {
            StepSize::Fixed(dt) => dt,
            StepSize::FrameRate if pkt.frame_rate > 0 => {
                (1.0 / pkt.frame_rate as f64).clamp(MIN_DT, MAX_DT)
            }
            StepSize::FrameRate => self.vehicle.dt(),
        };
        let cmd = self.map.command(&pkt.pwm);
        self.vehicle.step_dt(&cmd, &Disturbance::default(), dt);
        self.stats.steps += 1;
        self.last = Some(pkt.frame_count);
        let state = self.state();
        format_into(&mut self.cached, &state, self.no_time_sync);
        Some(&self.cached)
    }

    /// The vehicle's state in SITL's frames.
    pub fn state(&self) -> SitlState {
        let v = &self.vehicle;
        let s = &v.state;
        let (r, p, y) = s.euler();
        SitlState {
            timestamp: v.time_s,
            gyro: s.w_b.into(),
            accel_body: v.accel_b().into(),
            position: s.p_n.into(),
            velocity: s.v_n.into(),
            quaternion: [s.q_nb.w, s.q_nb.i, s.q_nb.j, s.q_nb.k],
            attitude: [r, p, y],
        }
    }
}
