//! The simulated sensors, failures and wind, under ArduPilot SITL's `SIM_*` names (the
//! parameter file's `[sim]` section; absent means these defaults). ArduPilot's units and
//! meanings, and its defaults, so its sensors here are as clean as ArduPilot SITL's own: a 5 Hz
//! GPS with 10 satellites, HDOP 1 and 100 ms of lag, a barometer with 0.2 m of noise, a perfect
//! compass and IMU. One difference: each `*_RND` is a standard deviation of Gaussian noise here
//! (ArduPilot SITL draws uniformly within ± the value).
//!
//! `truth` 1 bypasses them all: the flight logic and the telemetry see the exact state (scenario
//! replays default to it; sweeps and the Python package's vehicles have no sensors at all).

use serde::{Deserialize, Serialize};

/// A failure of one sensor, numbered as MAVLink's `FAILURE_TYPE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// Working.
    Ok,
    /// No data.
    Off,
    /// The last value, frozen.
    Stuck,
    /// Random values.
    Garbage,
    /// Plausible but wrong values (an offset).
    Wrong,
    /// Data at a fifth of the rate.
    Slow,
    /// Data a second late.
    Delayed,
    /// Half the samples lost, at random.
    Intermittent,
}

impl FailureKind {
    /// The kind numbered `n` (MAVLink's `FAILURE_TYPE`), if there is one.
    pub fn from_number(n: u32) -> Option<FailureKind> {
        use FailureKind::*;
        [Ok, Off, Stuck, Garbage, Wrong, Slow, Delayed, Intermittent]
            .get(n as usize)
            .copied()
    }

    /// A word for reports ("off", "stuck", …).
    pub fn word(self) -> &'static str {
        use FailureKind::*;
        match self {
            Ok => "ok",
            Off => "off",
            Stuck => "stuck",
            Garbage => "garbage",
            Wrong => "wrong",
            Slow => "slow",
            Delayed => "delayed",
            Intermittent => "intermittent",
        }
    }
}

/// The `[sim]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// 1: exact truth, no sensor model (`SIM_TRUTH`, ours); 0: sensors and an estimate.
    pub truth: u32,
    /// Seed of the sensors' noise (`SIM_SEED`, ours); vehicle i of a fleet adds i.
    pub seed: u32,
    /// 1: `MAV_CMD_INJECT_FAILURE` acts (`SYS_FAILURE_EN`, as PX4 names it); 0: DENIED.
    pub failure_enable: u32,
    /// 1: the GPS has no fix (`SIM_GPS_DISABLE`).
    pub gps_disable: u32,
    /// GPS glitch: offsets of latitude and longitude, degrees, and of altitude, m
    /// (`SIM_GPS_GLITCH_X/Y/Z`).
    pub gps_glitch: [f64; 3],
    /// Satellites in view (`SIM_GPS_NUMSATS`); fewer than 6 is no 3D fix.
    pub gps_numsats: u32,
    /// Horizontal dilution of precision × 100 (`SIM_GPS_HDOP`).
    pub gps_hdop: u32,
    /// Position noise, m, standard deviation (`SIM_GPS_NOISE`).
    pub gps_noise_m: f64,
    /// Latency, ms (`SIM_GPS_LAG_MS`).
    pub gps_lag_ms: u32,
    /// Update rate, Hz (`SIM_GPS_HZ`).
    pub gps_hz: u32,
    /// Barometer noise, m, standard deviation (`SIM_BARO_RND`).
    pub baro_noise_m: f64,
    /// Barometer drift, m/s (`SIM_BARO_DRIFT`).
    pub baro_drift_m_s: f64,
    /// Compass noise, mGauss, standard deviation (`SIM_MAG_RND`).
    pub mag_noise_mgauss: f64,
    /// Accelerometer noise, m/s², standard deviation (`SIM_ACC_RND`).
    pub accel_noise: f64,
    /// Accelerometer bias, body FRD, m/s² (`SIM_ACC1_BIAS_X/Y/Z`).
    pub accel_bias: [f64; 3],
    /// Gyro noise, deg/s, standard deviation (`SIM_GYR_RND`).
    pub gyro_noise_deg_s: f64,
    /// Failures by `MAV_CMD_INJECT_FAILURE` or `FAIL_*` (ours), MAVLink `FAILURE_TYPE`
    /// numbers: GPS, barometer, compass, gyro, accelerometer.
    pub fail_gps: u32,
    /// See `fail_gps`.
    pub fail_baro: u32,
    /// See `fail_gps`.
    pub fail_mag: u32,
    /// See `fail_gps`.
    pub fail_gyro: u32,
    /// See `fail_gps`.
    pub fail_accel: u32,
    /// The battery monitor: 0 ok, 1 off (no reading), 4 wrong (a cell short) (`FAIL_BATT`).
    pub fail_batt: u32,
    /// Thrust multiplier of the failed rotors (`SIM_ENGINE_MUL`).
    pub engine_mul: f64,
    /// Which rotors fail, a bit mask: 1 upper, 2 lower (`SIM_ENGINE_FAIL`).
    pub engine_fail: u32,
    /// RC signal: 0 normal, 1 lost (`SIM_RC_FAIL`).
    pub rc_fail: u32,
    /// The voltage the battery monitor reads at full charge, V; 0: the pack's own
    /// (`SIM_BATT_VOLTAGE`; ArduPilot's default 12.6 is its own pack's).
    pub batt_voltage: f64,
    /// Wind speed, m/s (`SIM_WIND_SPD`).
    pub wind_speed: f64,
    /// Direction the wind comes from, degrees from north (`SIM_WIND_DIR`).
    pub wind_dir_deg: f64,
    /// Wind variation, m/s, standard deviation of a gust with a 2 s correlation time
    /// (`SIM_WIND_TURB`).
    pub wind_turb: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            truth: 0,
            seed: 0,
            failure_enable: 0,
            gps_disable: 0,
            gps_glitch: [0.0; 3],
            gps_numsats: 10,
            gps_hdop: 100,
            gps_noise_m: 0.0,
            gps_lag_ms: 100,
            gps_hz: 5,
            baro_noise_m: 0.2,
            baro_drift_m_s: 0.0,
            mag_noise_mgauss: 0.0,
            accel_noise: 0.0,
            accel_bias: [0.0; 3],
            gyro_noise_deg_s: 0.0,
            fail_gps: 0,
            fail_baro: 0,
            fail_mag: 0,
            fail_gyro: 0,
            fail_accel: 0,
            fail_batt: 0,
            engine_mul: 1.0,
            engine_fail: 0,
            rc_fail: 0,
            batt_voltage: 0.0,
            wind_speed: 0.0,
            wind_dir_deg: 0.0,
            wind_turb: 0.0,
        }
    }
}

impl SimParams {
    /// Whether the sensor model is bypassed.
    pub fn is_truth(&self) -> bool {
        self.truth != 0
    }

    /// The failure of each sensor: GPS, barometer, compass, gyro, accelerometer.
    pub fn failure(&self, n: u32) -> FailureKind {
        FailureKind::from_number(n).unwrap_or(FailureKind::Ok)
    }

    /// The efficiency multiplier of the upper (`i` 0) or lower (1) rotor.
    pub fn engine_multiplier(&self, i: usize) -> f64 {
        if self.engine_fail & (1 << i) != 0 {
            self.engine_mul
        } else {
            1.0
        }
    }

    /// The mean wind, NED, m/s (air moving toward, from the direction it comes from).
    pub fn wind_n(&self) -> [f64; 3] {
        let d = self.wind_dir_deg.to_radians();
        [-self.wind_speed * d.cos(), -self.wind_speed * d.sin(), 0.0]
    }

    /// A short description of each failure in force, for STATUSTEXT.
    pub fn describe(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.gps_disable != 0 {
            v.push("GPS disabled".to_string());
        }
        if self.gps_glitch != [0.0; 3] {
            v.push("GPS glitch".to_string());
        }
        for (name, n) in [
            ("GPS", self.fail_gps),
            ("baro", self.fail_baro),
            ("compass", self.fail_mag),
            ("gyro", self.fail_gyro),
            ("accel", self.fail_accel),
        ] {
            let k = self.failure(n);
            if k != FailureKind::Ok {
                v.push(format!("{name} {}", k.word()));
            }
        }
        match self.fail_batt {
            1 => v.push("battery monitor off".into()),
            4 => v.push("battery monitor wrong".into()),
            _ => {}
        }
        if self.engine_fail != 0 && self.engine_mul < 1.0 {
            v.push(format!(
                "rotor mask {} at {:.0} %",
                self.engine_fail,
                100.0 * self.engine_mul
            ));
        }
        if self.rc_fail != 0 {
            v.push("RC signal lost".into());
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wind_comes_from_its_direction_and_engines_fail_by_mask() {
        let p = SimParams {
            wind_speed: 4.0,
            wind_dir_deg: 90.0, // from the East: the air moves West
            engine_fail: 2,
            engine_mul: 0.25,
            ..SimParams::default()
        };
        let w = p.wind_n();
        assert!(w[0].abs() < 1e-12 && (w[1] + 4.0).abs() < 1e-12, "{w:?}");
        assert_eq!(
            (p.engine_multiplier(0), p.engine_multiplier(1)),
            (1.0, 0.25)
        );
        assert_eq!(SimParams::default().engine_multiplier(0), 1.0);
        assert!(SimParams::default().describe().is_empty());
        assert_eq!(FailureKind::from_number(7), Some(FailureKind::Intermittent));
        assert_eq!(FailureKind::from_number(8), None);
    }
}
