//! The sensors between the plant and everything that reads the vehicle: a GPS, a barometer, a
//! compass and an IMU with their noise, biases and failures ([`crate::model::sim_params`]),
//! and the estimate made from them ([`estimate`]) that the flight logic flies on and the
//! telemetry reports, as ArduCopter flies on and reports its EKF's estimate.
//!
//! Seeded and stepped with the physics, so the same seed gives the same bits. Off (`SIM_TRUTH`
//! 1) there is no `Sensors` at all: the flight logic and telemetry see the exact state.
//!
//! Imports: `model` only. Called by the craft (`sim/craft.rs`) every step, and by the
//! physics port's status (`sim/stepper.rs`) for what the telemetry shows.

pub mod channel;
pub mod estimate;
pub mod gps;
pub mod readout;

use nalgebra::Vector3;
use rand_core::SeedableRng;

use self::channel::{Channel, Ranges};
use self::estimate::Estimator;
use self::gps::GpsModel;
use self::readout::*;
use crate::model::noise::standard_normal;
use crate::model::quat::rotation;
use crate::model::sim_params::{FailureKind, SimParams};
use crate::model::Vehicle;

/// The sensors' random numbers: a small, fast, seeded generator (32 bytes a vehicle).
pub type SensorRng = rand_xoshiro::Xoshiro256PlusPlus;

/// Indices of [`Sensors`]' failure memories.
const BARO: usize = 0;
const MAG: usize = 1;
const ACCEL: usize = 2;
const GYRO: usize = 3;

/// Barometer and compass sample periods, s.
const BARO_PERIOD_S: f64 = 0.02;
const MAG_PERIOD_S: f64 = 0.01;
/// IMU sample period for its reported reading, s (50 Hz: faster than any default stream; the
/// estimate predicts every step).
const IMU_PERIOD_S: f64 = 0.02;

/// One vehicle's sensors and estimate.
#[derive(Debug, Clone)]
pub struct Sensors {
    rng: SensorRng,
    gps: GpsModel,
    /// The estimate.
    pub est: Estimator,
    next_baro: f64,
    next_mag: f64,
    next_imu: f64,
    /// The barometer's, compass's, accelerometer's and gyro's failure memories, made at the
    /// first failure (a healthy sensor needs none).
    channels: Option<Box<[Channel; 4]>>,
    out: Sensed,
    yaw_err: f64,
    /// The barometer's accumulated drift, m (`SIM_BARO_DRIFT` integrated, as ArduPilot SITL
    /// integrates it).
    baro_drift_m: f64,
}

impl Sensors {
    /// Sensors for vehicle `index` of a fleet (its noise seeded by `SIM_SEED` + `index`),
    /// starting from the vehicle's state.
    pub fn new(v: &Vehicle, index: u64) -> Sensors {
        let seed = u64::from(v.params.sim.seed).wrapping_add(index);
        let mut sensors = Sensors::blank(v, seed);
        sensors.report(v, v.time_s);
        sensors
    }

    fn blank(v: &Vehicle, seed: u64) -> Sensors {
        let mut out = Sensed::default();
        out.gps.hdop = f64::from(v.params.sim.gps_hdop) as f32 / 100.0;
        Sensors {
            rng: SensorRng::seed_from_u64(seed ^ 0x5e45_0125),
            gps: GpsModel::fixed_at(v.time_s),
            est: Estimator::new(v.time_s),
            next_baro: 0.0,
            next_mag: 0.0,
            next_imu: 0.0,
            channels: None,
            out,
            yaw_err: 0.0,
            baro_drift_m: 0.0,
        }
    }

    /// What the sensors and the estimate of vehicle `v` show now.
    pub fn sensed(&self, v: &Vehicle) -> Sensed {
        let mut s = self.out;
        let (pos, vel) = self.estimate(v);
        s.est_pos_n = pos.map(|x| x as f32).into();
        s.est_vel_n = vel.map(|x| x as f32).into();
        s
    }

    /// The estimated position, NED from home, m, and velocity, m/s, of vehicle `v`.
    pub fn estimate(&self, v: &Vehicle) -> (Vector3<f64>, Vector3<f64>) {
        self.est.of(v.state.p_n, v.state.v_n)
    }

    /// Whether the estimate has an absolute position (a position mode can fly).
    pub fn has_position(&self, t: f64) -> bool {
        self.est.has_position(t)
    }

    /// Measures the vehicle after a step of `dt` s and updates the estimate.
    pub fn step(&mut self, v: &Vehicle, dt: f64) {
        let p = &v.params.sim;
        let t = v.time_s;
        let s = &v.state;
        // The accelerometer's error (noise and bias) moves the prediction; without any, no
        // rotation is needed (the common case, every step of every vehicle).
        let bias = Vector3::from(p.accel_bias);
        let imu_err_b = if p.accel_noise > 0.0 {
            bias + Vector3::from([0, 1, 2].map(|_| p.accel_noise * standard_normal(&mut self.rng)))
        } else {
            bias
        };
        let err_n = (imu_err_b != Vector3::zeros()).then(|| rotation(&s.q_nb) * imu_err_b);
        self.est.predict(err_n, dt);
        if self.gps.wants(t) {
            let now = gps::Instant {
                t,
                pos: s.p_n,
                vel: s.v_n,
                est: self.est.of(s.p_n, s.v_n),
            };
            let lat = v.params.simulation.home_lat_deg;
            if let Some(m) = self.gps.step(p, lat, &now, &mut self.rng) {
                let sigma = p.gps_noise_m * f64::from(p.gps_hdop) / 100.0;
                self.est.fuse_gps(&m, sigma, t, (s.p_n, s.v_n));
                self.out.gps.pos_n = m.pos.map(|x| x as f32).into();
                self.out.gps.vel_n = m.vel.map(|x| x as f32).into();
            }
        }
        self.baro_drift_m += p.baro_drift_m_s * dt;
        if t + 1e-9 >= self.next_baro {
            self.next_baro = t + BARO_PERIOD_S;
            self.sample_baro(p, t, s.p_n.z);
        }
        if t + 1e-9 >= self.next_imu {
            self.next_imu = t + IMU_PERIOD_S;
            self.sample_imu(p, t, v, imu_err_b);
        }
        if t + 1e-9 >= self.next_mag {
            self.next_mag = t + MAG_PERIOD_S;
            let r = rotation(&s.q_nb);
            self.sample_mag(p, t, &r);
            self.report(v, t);
        }
    }

    /// Refreshes what the sensors show that is not a sample of its own (at the compass's rate:
    /// the telemetry reads it at 50 Hz at most, the EKF check at 10 Hz): the fix, the heading,
    /// the battery monitor, the estimate's health.
    fn report(&mut self, v: &Vehicle, t: f64) {
        let p = &v.params.sim;
        let fix = self.gps.has_fix(p, t);
        let g = &mut self.out.gps;
        g.fix = if fix { 3 } else { 0 };
        g.sats = if p.gps_disable != 0 {
            0
        } else {
            p.gps_numsats.min(255) as u8
        };
        g.hdop = if fix {
            p.gps_hdop as f32 / 100.0
        } else {
            99.99
        };
        g.vdop = g.hdop * 1.5;
        set(&mut self.out.healthy, GPS_OK, fix);
        let (_, _, yaw) = v.state.euler();
        self.out.est_yaw = (yaw - self.yaw_err) as f32;
        self.out.batt_voltage = battery_reading(v);
        set(&mut self.out.healthy, BATT_OK, p.fail_batt == 0);
        self.out.ekf = self.est.report(t);
    }

    /// The battery monitor's reading, V, as last reported (NaN: none).
    pub fn battery_voltage(&self) -> f32 {
        self.out.batt_voltage
    }

    /// The estimate's health, as last reported.
    pub fn ekf(&self) -> Ekf {
        self.out.ekf
    }

    /// Sensor `which`'s sample `x` through its failure `kind`.
    fn pass(
        &mut self,
        which: usize,
        kind: FailureKind,
        t: f64,
        x: [f64; 3],
        r: &Ranges,
    ) -> Option<[f64; 3]> {
        if kind == FailureKind::Ok && self.channels.is_none() {
            return Some(x);
        }
        let c = self.channels.get_or_insert_with(Default::default);
        c[which].pass(kind, t, x, r, &mut self.rng)
    }

    fn sample_baro(&mut self, p: &SimParams, t: f64, truth_z: f64) {
        let mut x = -truth_z + self.baro_drift_m;
        if p.baro_noise_m > 0.0 {
            x += p.baro_noise_m * standard_normal(&mut self.rng);
        }
        let kind = p.failure(p.fail_baro);
        let r = Ranges {
            garbage: 1000.0,
            wrong: [20.0, 0.0, 0.0],
        };
        let got = self.pass(BARO, kind, t, [x, 0.0, 0.0], &r);
        set(
            &mut self.out.healthy,
            BARO_OK,
            got.is_some() || kind == FailureKind::Slow,
        );
        if let Some([alt, _, _]) = got {
            self.out.baro_alt_m = alt as f32;
            self.est.fuse_baro(alt, p.baro_noise_m, t, truth_z);
        }
    }

    fn sample_mag(&mut self, p: &SimParams, t: f64, r: &nalgebra::Matrix3<f64>) {
        let field = Vector3::from(EARTH_FIELD_N);
        let mut m = r.transpose() * field;
        if p.mag_noise_mgauss > 0.0 {
            for i in 0..3 {
                m[i] += p.mag_noise_mgauss * 1e-3 * standard_normal(&mut self.rng);
            }
        }
        let kind = p.failure(p.fail_mag);
        let ranges = Ranges {
            garbage: 1.0,
            wrong: [-2.0 * m.x, -2.0 * m.y, 0.0],
        };
        let got = self.pass(MAG, kind, t, m.into(), &ranges);
        set(&mut self.out.healthy, MAG_OK, got.is_some());
        let Some(mb) = got else {
            self.est.compass_ratio = 0.0;
            return;
        };
        self.out.mag_b = mb.map(|x| x as f32);
        // The heading the reading gives, against the truth's: accepted within the gate, the
        // estimate's yaw follows it (low-passed), otherwise it is rejected.
        let mn = r * Vector3::from(mb);
        let err = wrap(mn.y.atan2(mn.x) - field.y.atan2(field.x));
        self.est.compass_ratio = err.abs() / 0.3;
        if self.est.compass_ratio <= 1.0 {
            self.yaw_err += 0.05 * (err - self.yaw_err);
        }
    }

    fn sample_imu(&mut self, p: &SimParams, t: f64, v: &Vehicle, accel_err_b: Vector3<f64>) {
        let a = v.accel_b() + accel_err_b;
        let mut w = v.state.w_b;
        if p.gyro_noise_deg_s > 0.0 {
            let g = p.gyro_noise_deg_s.to_radians();
            for i in 0..3 {
                w[i] += g * standard_normal(&mut self.rng);
            }
        }
        let ka = p.failure(p.fail_accel);
        let ra = Ranges {
            garbage: 160.0,
            wrong: [3.0, 3.0, 3.0],
        };
        let got = self.pass(ACCEL, ka, t, a.into(), &ra);
        set(&mut self.out.healthy, ACCEL_OK, ka == FailureKind::Ok);
        self.out.accel_b = got.unwrap_or([0.0; 3]).map(|x| x as f32);
        let kg = p.failure(p.fail_gyro);
        let rg = Ranges {
            garbage: 35.0,
            wrong: [0.5, 0.5, 0.5],
        };
        let got = self.pass(GYRO, kg, t, w.into(), &rg);
        set(&mut self.out.healthy, GYRO_OK, kg == FailureKind::Ok);
        self.out.gyro_b = got.unwrap_or([0.0; 3]).map(|x| x as f32);
    }
}

/// What the battery monitor reads, V: the pack's voltage, as `SIM_BATT_VOLTAGE` scales it, a
/// cell short when wrong, NaN when off.
pub fn battery_reading(v: &Vehicle) -> f32 {
    let p = &v.params;
    let mut volts = v.battery.voltage;
    if p.sim.batt_voltage > 0.0 {
        volts *= p.sim.batt_voltage / (4.2 * f64::from(p.battery.cells.max(1)));
    }
    match p.sim.fail_batt {
        1 => f32::NAN,
        4 => {
            (volts * f64::from(p.battery.cells.saturating_sub(1))
                / f64::from(p.battery.cells.max(1))) as f32
        }
        _ => volts as f32,
    }
}

/// What the sensors show of a vehicle flown on the exact state (`SIM_TRUTH` 1).
pub fn truth(v: &Vehicle) -> Sensed {
    let s = &v.state;
    let r = rotation(&s.q_nb);
    let f32s = |x: Vector3<f64>| -> [f32; 3] { x.map(|x| x as f32).into() };
    let (_, _, yaw) = s.euler();
    Sensed {
        est_pos_n: f32s(s.p_n),
        est_vel_n: f32s(s.v_n),
        est_yaw: yaw as f32,
        gps: Gps {
            fix: 3,
            sats: 12,
            hdop: 0.8,
            vdop: 1.2,
            pos_n: f32s(s.p_n),
            vel_n: f32s(s.v_n),
        },
        baro_alt_m: -s.p_n.z as f32,
        mag_b: f32s(r.transpose() * Vector3::from(EARTH_FIELD_N)),
        accel_b: f32s(v.accel_b()),
        gyro_b: f32s(s.w_b),
        batt_voltage: v.battery.voltage as f32,
        healthy: ALL_OK,
        ekf: Ekf::good(),
    }
}

fn set(bits: &mut u8, bit: u8, on: bool) {
    if on {
        *bits |= bit;
    } else {
        *bits &= !bit;
    }
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}
