//! The estimate the flight logic flies on: a complementary filter that predicts position and
//! velocity with the accelerometer every step and corrects them with the GPS (horizontal, its
//! lag compensated) and the barometer (vertical), as ArduCopter's EKF uses them by default.
//! It is kept as its error from the truth (the estimate is the truth plus `err_*`): the
//! accelerometer measures the true acceleration plus its error, so a prediction only moves the
//! error — three multiply-adds a step when the accelerometer is perfect.
//! Measurements outside a 5-sigma gate are rejected (a GPS glitch); after 10 s of rejections
//! the estimate resets to the GPS, as ArduPilot's EKF does. The test ratios rise while the
//! estimate has no aiding, so a lost GPS shows in EKF_STATUS_REPORT and trips the EKF
//! failsafe.

use nalgebra::Vector3;

use super::gps::Pending;
use super::readout::{flags, Ekf};

/// GPS corrections per delivered measurement: of the position, and of the velocity.
const K_GPS_POS: f64 = 0.3;
const K_GPS_VEL: f64 = 0.3;
/// Barometer correction of the height per sample (50 Hz: a time constant of about 4 s, so the
/// 0.2 m of noise leaves about 1 cm in the estimate).
const K_BARO: f64 = 0.005;
/// Seconds of rejected GPS before the estimate resets to it.
const GPS_RESET_S: f64 = 10.0;
/// How fast the test ratios grow without aiding, per s.
const GROWTH_PER_S: f64 = 0.2;

/// The estimator's state.
#[derive(Debug, Clone)]
pub struct Estimator {
    /// The estimate's position less the truth's, NED, m.
    pub err_pos: Vector3<f64>,
    /// The estimate's velocity less the truth's, NED, m/s.
    pub err_vel: Vector3<f64>,
    /// When the GPS was last fused, s.
    gps_fused: Option<f64>,
    /// Since when GPS measurements have been rejected, s.
    rejecting: Option<f64>,
    /// When the barometer was last fused, s.
    baro_fused: Option<f64>,
    last_ratio: [f64; 3],
    /// The compass's test ratio.
    pub compass_ratio: f64,
}

impl Estimator {
    /// An estimate that starts at the truth, aligned with a GPS fix at `t` s (the vehicle
    /// starts as if powered up long ago).
    pub fn new(t: f64) -> Estimator {
        Estimator {
            err_pos: Vector3::zeros(),
            err_vel: Vector3::zeros(),
            gps_fused: Some(t),
            rejecting: None,
            baro_fused: Some(t),
            last_ratio: [0.02; 3],
            compass_ratio: 0.02,
        }
    }

    /// Predicts over one step of `dt` s with the acceleration the IMU measured: the true
    /// acceleration plus `imu_error_n` (NED, m/s²; `None`: none).
    pub fn predict(&mut self, imu_error_n: Option<Vector3<f64>>, dt: f64) {
        match imu_error_n {
            None => self.err_pos += self.err_vel * dt,
            Some(a) => {
                self.err_pos += self.err_vel * dt + a * (0.5 * dt * dt);
                self.err_vel += a * dt;
            }
        }
    }

    /// The estimate of a vehicle whose true position and velocity are `pos`, `vel`.
    pub fn of(&self, pos: Vector3<f64>, vel: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (pos + self.err_pos, vel + self.err_vel)
    }

    /// Fuses a GPS measurement arriving at `t` (its standard deviation `sigma_m`, m), or
    /// rejects it outside the gate; `truth` is the true position and velocity now.
    pub fn fuse_gps(
        &mut self,
        m: &Pending,
        sigma_m: f64,
        t: f64,
        truth: (Vector3<f64>, Vector3<f64>),
    ) {
        let mut ep = m.pos - m.est_pos;
        ep.z = 0.0;
        let ev = m.vel - m.est_vel;
        let gate = 5.0 * sigma_m.max(0.5);
        let ratio = ep.norm() / gate;
        let vratio = ev.norm() / (5.0 * 0.5);
        if ratio <= 1.0 && vratio <= 1.0 {
            self.err_pos += ep * K_GPS_POS;
            self.err_vel += ev * K_GPS_VEL;
            self.gps_fused = Some(t);
            self.rejecting = None;
            self.last_ratio[0] = vratio;
            self.last_ratio[1] = ratio;
            return;
        }
        let since = *self.rejecting.get_or_insert(t);
        if t - since >= GPS_RESET_S {
            // ArduPilot's EKF gives up on the IMU and resets to the GPS.
            let (pos, vel) = self.of(truth.0, truth.1);
            self.err_pos.x = m.pos.x + (pos.x - m.est_pos.x) - truth.0.x;
            self.err_pos.y = m.pos.y + (pos.y - m.est_pos.y) - truth.0.y;
            self.err_vel = m.vel + (vel - m.est_vel) - truth.1;
            self.gps_fused = Some(t);
            self.rejecting = None;
        }
    }

    /// Fuses a barometric altitude above home, m, sampled at `t` (its noise `sigma_m`) of a
    /// vehicle whose true height is `truth_z` (NED down, m).
    pub fn fuse_baro(&mut self, alt_m: f64, sigma_m: f64, t: f64, truth_z: f64) {
        let e = -alt_m - (truth_z + self.err_pos.z);
        self.last_ratio[2] = e.abs() / (5.0 * sigma_m.max(0.1));
        self.err_pos.z += K_BARO * e;
        self.baro_fused = Some(t);
    }

    /// Whether the estimate has an absolute horizontal position (GPS fused within 1 s).
    pub fn has_position(&self, t: f64) -> bool {
        self.gps_fused.is_some_and(|f| t - f <= 1.0)
    }

    /// The test ratios and flags as EKF_STATUS_REPORT carries them at `t`.
    pub fn report(&self, t: f64) -> Ekf {
        let grow =
            |since: Option<f64>| since.map_or(1.0, |f| ((t - f - 0.5).max(0.0)) * GROWTH_PER_S);
        let horiz = grow(self.gps_fused);
        let vert = grow(self.baro_fused);
        let mut e = Ekf::good();
        e.vel_var = self.last_ratio[0].max(horiz * 1.25) as f32;
        e.pos_horiz_var = self.last_ratio[1].max(horiz) as f32;
        e.pos_vert_var = self.last_ratio[2].max(vert) as f32;
        e.compass_var = self.compass_ratio as f32;
        if !self.has_position(t) {
            e.flags &= !(flags::VELOCITY_HORIZ
                | flags::POS_HORIZ_REL
                | flags::POS_HORIZ_ABS
                | flags::PRED_POS_HORIZ_REL
                | flags::PRED_POS_HORIZ_ABS);
            e.flags |= flags::CONST_POS_MODE;
        }
        if vert > 1.0 {
            e.flags &= !flags::POS_VERT_ABS;
        }
        if self.rejecting.is_some() {
            e.flags |= flags::GPS_GLITCH;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_errors_the_prediction_is_the_truth_and_with_a_bias_it_drifts() {
        let mut e = Estimator::new(0.0);
        for _ in 0..5000 {
            e.predict(None, 1e-3);
        }
        assert_eq!((e.err_pos, e.err_vel), (Vector3::zeros(), Vector3::zeros()));
        // 0.1 m/s² for 5 s: 1.25 m and 0.5 m/s off.
        for _ in 0..5000 {
            e.predict(Some(Vector3::new(0.1, 0.0, 0.0)), 1e-3);
        }
        assert!((e.err_pos.x - 1.25).abs() < 1e-9 && (e.err_vel.x - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_lost_gps_raises_the_ratios_and_a_glitch_is_gated_then_reset() {
        let mut e = Estimator::new(-10.0);
        let still = (Vector3::zeros(), Vector3::zeros());
        let m = |pos: Vector3<f64>| Pending {
            due: 0.0,
            pos,
            vel: Vector3::zeros(),
            est_pos: Vector3::zeros(),
            est_vel: Vector3::zeros(),
        };
        e.fuse_gps(&m(Vector3::new(0.1, 0.0, 0.0)), 0.0, 0.0, still);
        assert!(e.has_position(0.5) && e.report(0.5).pos_horiz_var < 0.1);
        assert!(e.report(6.0).pos_horiz_var > 0.8, "{:?}", e.report(6.0));
        assert!(!e.has_position(6.0));
        // 50 m off: rejected, flagged, then taken after 10 s.
        e.fuse_gps(&m(Vector3::new(50.0, 0.0, 0.0)), 0.0, 7.0, still);
        assert!(e.report(7.0).flags & flags::GPS_GLITCH != 0);
        assert!(e.err_pos.x < 1.0);
        e.fuse_gps(&m(Vector3::new(50.0, 0.0, 0.0)), 0.0, 17.0, still);
        let x = e.err_pos.x;
        assert!((x - 50.03).abs() < 1e-9 && e.has_position(17.0), "{x}");
    }
}
