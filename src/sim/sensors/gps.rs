//! The GPS receiver: samples of the true position and velocity at its rate, delivered after
//! its lag, with its noise, a glitch's offset and its failure; satellites and HDOP as set.

use nalgebra::Vector3;

use super::channel::{Channel, Ranges};
use super::SensorRng;
use crate::model::noise::standard_normal;
use crate::model::sim_params::{FailureKind, SimParams};

/// Metres per degree of latitude (the flat earth of `sim::geo`).
const M_PER_DEG: f64 = 111_319.5;

/// One measurement on its way: when it is due, what it says, and the estimate when it was
/// taken (so that the estimator compares like with like).
#[derive(Debug, Clone, Copy)]
pub struct Pending {
    /// Due time, s.
    pub due: f64,
    /// Measured position, NED, m, and velocity, m/s.
    pub pos: Vector3<f64>,
    /// See `pos`.
    pub vel: Vector3<f64>,
    /// The estimate's position and velocity at the sample's time.
    pub est_pos: Vector3<f64>,
    /// See `est_pos`.
    pub est_vel: Vector3<f64>,
}

/// The truth and the estimate at one instant, as the receiver samples them.
#[derive(Debug, Clone, Copy)]
pub struct Instant {
    /// Time, s.
    pub t: f64,
    /// True position, NED from home, m, and velocity, m/s.
    pub pos: Vector3<f64>,
    /// See `pos`.
    pub vel: Vector3<f64>,
    /// The estimate's position and velocity.
    pub est: (Vector3<f64>, Vector3<f64>),
}

/// The receiver's state.
#[derive(Debug, Clone, Default)]
pub struct GpsModel {
    next_sample: f64,
    /// Measurements on their way, oldest first (one at a time with the defaults: the lag is
    /// shorter than the period).
    queue: Vec<Pending>,
    /// The position's and velocity's failure memories, made at the first failure.
    channels: Option<Box<[Channel; 2]>>,
    /// When the last measurement was delivered, s (NEG_INFINITY: never).
    pub last_delivered: Option<f64>,
    /// The last measurement delivered.
    pub last: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl GpsModel {
    /// A receiver with a fix at `t` s (the vehicle starts as if powered up long ago).
    pub fn fixed_at(t: f64) -> GpsModel {
        GpsModel {
            last_delivered: Some(t),
            ..GpsModel::default()
        }
    }

    /// Whether the receiver reports a 3D fix: enabled, enough satellites, not off, and a
    /// measurement within the last second.
    pub fn has_fix(&self, p: &SimParams, t: f64) -> bool {
        p.gps_disable == 0
            && p.gps_numsats >= 6
            && p.failure(p.fail_gps) != FailureKind::Off
            && self.last_delivered.is_some_and(|d| t - d <= 1.0)
    }

    /// Whether a sample is due or a measurement arrives at `t` (else [`GpsModel::step`] has
    /// nothing to do: most steps).
    pub fn wants(&self, t: f64) -> bool {
        t + 1e-9 >= self.next_sample || self.queue.first().is_some_and(|m| m.due <= t + 1e-9)
    }

    /// Takes a sample of the truth `now` when one is due, and returns the measurement that
    /// arrives now, if any.
    pub fn step(
        &mut self,
        p: &SimParams,
        home_lat_deg: f64,
        now: &Instant,
        rng: &mut SensorRng,
    ) -> Option<Pending> {
        let t = now.t;
        if t + 1e-9 >= self.next_sample {
            self.next_sample = t + 1.0 / f64::from(p.gps_hz.max(1));
            if p.gps_disable == 0 && p.gps_numsats >= 6 {
                self.sample(p, home_lat_deg, now, rng);
            }
        }
        let due = self.queue.first().is_some_and(|m| m.due <= t + 1e-9);
        let m = if due {
            Some(self.queue.remove(0))
        } else {
            None
        }?;
        self.last_delivered = Some(t);
        self.last = Some((m.pos, m.vel));
        Some(m)
    }

    fn sample(&mut self, p: &SimParams, home_lat_deg: f64, now: &Instant, rng: &mut SensorRng) {
        let Instant { t, pos, vel, est } = *now;
        let [gx, gy, gz] = p.gps_glitch;
        let glitch = Vector3::new(
            gx * M_PER_DEG,
            gy * M_PER_DEG * home_lat_deg.to_radians().cos(),
            -gz,
        );
        let mut mp = pos + glitch;
        if p.gps_noise_m > 0.0 {
            for i in 0..3 {
                mp[i] += p.gps_noise_m * standard_normal(rng);
            }
        }
        let kind = p.failure(p.fail_gps);
        let pos_r = Ranges {
            garbage: 10_000.0,
            wrong: [50.0, 50.0, 0.0],
        };
        let vel_r = Ranges {
            garbage: 30.0,
            wrong: [0.0; 3],
        };
        let (got_p, got_v) = if kind == FailureKind::Ok && self.channels.is_none() {
            (Some(mp.into()), Some(vel.into()))
        } else {
            let c = self.channels.get_or_insert_with(Default::default);
            (
                c[0].pass(kind, t, mp.into(), &pos_r, rng),
                c[1].pass(kind, t, vel.into(), &vel_r, rng),
            )
        };
        if let (Some(mp), Some(mv)) = (got_p, got_v) {
            if self.queue.capacity() == 0 {
                self.queue.reserve_exact(1); // not the four a first push would take
            }
            self.queue.push(Pending {
                due: t + f64::from(p.gps_lag_ms) * 1e-3,
                pos: Vector3::from(mp),
                vel: Vector3::from(mv),
                est_pos: est.0,
                est_vel: est.1,
            });
        }
    }
}
