//! Figures of merit of a replayed flight, taken sample by sample from one craft: how far it
//! flew from where its guidance sent it and how soon it got there, its peak tilt and gimbal,
//! and the energy it drew. Two replays of the same inputs on changed vehicles compare by these.

use serde::Serialize;

use crate::sim::craft::Craft;

/// How near the goal counts as arrived, m.
pub const ARRIVED_M: f64 = 0.5;

/// The figures of one vehicle's flight.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FlightMerit {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Time armed, s.
    pub armed_s: f64,
    /// Highest altitude above home, m.
    pub max_altitude_m: f64,
    /// Largest tilt from vertical, degrees.
    pub max_tilt_deg: f64,
    /// Largest gimbal deflection, degrees.
    pub max_gimbal_deg: f64,
    /// Largest ground-relative speed, m/s.
    pub max_speed_m_s: f64,
    /// RMS distance from the guidance's goal while armed and off the ground, m.
    pub goal_error_rms_m: f64,
    /// For each move of the goal by more than [`ARRIVED_M`]: when, and how long until the
    /// vehicle came within [`ARRIVED_M`] of it (`None`: it never did), s.
    pub settle_times_s: Vec<(f64, Option<f64>)>,
    /// Electrical energy drawn, Wh.
    pub energy_wh: f64,
    /// Battery charge used, mAh.
    pub consumed_mah: f64,
    /// Where it ended, NED from its home, m.
    pub final_position_ned: [f64; 3],
    /// Its mode at the end.
    pub final_mode: String,
    /// Armed at the end.
    pub armed_at_end: bool,
}

/// Accumulates a [`FlightMerit`].
#[derive(Debug, Clone)]
pub struct MeritRecorder {
    m: FlightMerit,
    err2: f64,
    err_n: u64,
    goal: Option<[f64; 3]>,
    last_t: Option<f64>,
}

impl Default for MeritRecorder {
    fn default() -> Self {
        MeritRecorder {
            m: FlightMerit {
                duration_s: 0.0,
                armed_s: 0.0,
                max_altitude_m: 0.0,
                max_tilt_deg: 0.0,
                max_gimbal_deg: 0.0,
                max_speed_m_s: 0.0,
                goal_error_rms_m: 0.0,
                settle_times_s: Vec::new(),
                energy_wh: 0.0,
                consumed_mah: 0.0,
                final_position_ned: [0.0; 3],
                final_mode: String::new(),
                armed_at_end: false,
            },
            err2: 0.0,
            err_n: 0,
            goal: None,
            last_t: None,
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl MeritRecorder {
    /// Takes a sample of `c`.
    pub fn push(&mut self, c: &Craft) {
        let v = &c.vehicle;
        let s = crate::sim::Plant::snapshot_of(v);
        let dt = self.last_t.map_or(0.0, |t| s.t - t);
        self.last_t = Some(s.t);
        let m = &mut self.m;
        m.duration_s = s.t;
        let armed = c.flight.armed;
        if armed {
            m.armed_s += dt;
        }
        m.max_altitude_m = m.max_altitude_m.max(-s.pos_n[2]);
        let tilt = (s.euler[0].cos() * s.euler[1].cos())
            .clamp(-1.0, 1.0)
            .acos();
        m.max_tilt_deg = m.max_tilt_deg.max(tilt.to_degrees());
        let gim = s.gimbal[0].abs().max(s.gimbal[1].abs()).to_degrees();
        m.max_gimbal_deg = m.max_gimbal_deg.max(gim);
        let speed = (s.vel_n[0].powi(2) + s.vel_n[1].powi(2) + s.vel_n[2].powi(2)).sqrt();
        m.max_speed_m_s = m.max_speed_m_s.max(speed);
        m.energy_wh += s.batt_voltage * s.batt_current * dt / 3600.0;
        m.consumed_mah = s.batt_consumed_mah;
        m.final_position_ned = s.pos_n;
        m.final_mode = c.flight.mode.name().to_string();
        m.armed_at_end = armed;
        let g = c.flight.goal.pos_n;
        let goal = [g.x, g.y, g.z];
        let err = dist(s.pos_n, goal);
        if armed && !v.landed {
            self.err2 += err * err;
            self.err_n += 1;
        }
        if armed && self.goal.is_none_or(|old| dist(old, goal) > ARRIVED_M) {
            self.goal = Some(goal);
            m.settle_times_s.push((s.t, None));
        }
        if let Some(last) = m.settle_times_s.last_mut() {
            if last.1.is_none() && err <= ARRIVED_M {
                last.1 = Some(s.t - last.0);
            }
        }
    }

    /// The figures so far.
    pub fn finish(&self) -> FlightMerit {
        let mut m = self.m.clone();
        if self.err_n > 0 {
            m.goal_error_rms_m = (self.err2 / self.err_n as f64).sqrt();
        }
        m
    }
}

/// The differences `changed − baseline` of the figures that are numbers.
pub fn difference(baseline: &FlightMerit, changed: &FlightMerit) -> serde_json::Value {
    let (a, b) = (
        serde_json::to_value(baseline).unwrap_or_default(),
        serde_json::to_value(changed).unwrap_or_default(),
    );
    let mut out = serde_json::Map::new();
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (k, va) in a {
            if let (Some(x), Some(y)) = (va.as_f64(), b.get(k).and_then(|v| v.as_f64())) {
                out.insert(k.clone(), serde_json::json!(y - x));
            }
        }
    }
    serde_json::Value::Object(out)
}
