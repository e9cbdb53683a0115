//! What the sensors and the estimate show at one instant: what the telemetry reports and the
//! flight logic flies on. NED from home, body FRD, SI units.

/// ArduPilot's `EKF_STATUS_FLAGS` bits.
pub mod flags {
    /// Attitude estimate good.
    pub const ATTITUDE: u16 = 1;
    /// Horizontal velocity estimate good.
    pub const VELOCITY_HORIZ: u16 = 2;
    /// Vertical velocity estimate good.
    pub const VELOCITY_VERT: u16 = 4;
    /// Horizontal position (relative) good.
    pub const POS_HORIZ_REL: u16 = 8;
    /// Horizontal position (absolute) good.
    pub const POS_HORIZ_ABS: u16 = 16;
    /// Vertical position (absolute) good.
    pub const POS_VERT_ABS: u16 = 32;
    /// In constant-position mode (no position aiding).
    pub const CONST_POS_MODE: u16 = 128;
    /// Predicted horizontal position (relative) good.
    pub const PRED_POS_HORIZ_REL: u16 = 256;
    /// Predicted horizontal position (absolute) good.
    pub const PRED_POS_HORIZ_ABS: u16 = 512;
    /// A GPS glitch: its measurements are being rejected.
    pub const GPS_GLITCH: u16 = 32768;
}

/// The GPS receiver's output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Gps {
    /// Fix: 0 none, 3 3D (MAVLink's `GPS_FIX_TYPE`).
    pub fix: u8,
    /// Satellites in view.
    pub sats: u8,
    /// Horizontal and vertical dilution of precision.
    pub hdop: f32,
    /// See `hdop`.
    pub vdop: f32,
    /// Position, NED from home, m (as measured: lag, noise, glitch and failure included).
    pub pos_n: [f32; 3],
    /// Velocity, NED, m/s.
    pub vel_n: [f32; 3],
}

/// The estimator's health as EKF_STATUS_REPORT carries it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ekf {
    /// `EKF_STATUS_FLAGS`.
    pub flags: u16,
    /// Test ratios (0 good, 1 at the gate): velocity, horizontal and vertical position, compass.
    pub vel_var: f32,
    /// See `vel_var`.
    pub pos_horiz_var: f32,
    /// See `vel_var`.
    pub pos_vert_var: f32,
    /// See `vel_var`.
    pub compass_var: f32,
}

/// Every sensor's reading and the estimate (single precision: what MAVLink carries). The
/// default: every sensor healthy with a 3D fix, at home, at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// Estimated position, NED from home, m.
    pub est_pos_n: [f32; 3],
    /// Estimated velocity, NED, m/s.
    pub est_vel_n: [f32; 3],
    /// Estimated yaw, rad.
    pub est_yaw: f32,
    /// The GPS.
    pub gps: Gps,
    /// Barometric altitude above home, m.
    pub baro_alt_m: f32,
    /// Magnetic field, body FRD, gauss.
    pub mag_b: [f32; 3],
    /// Specific force, body FRD, m/s².
    pub accel_b: [f32; 3],
    /// Angular rate, body FRD, rad/s.
    pub gyro_b: [f32; 3],
    /// The battery monitor's voltage, V (NaN: no reading).
    pub batt_voltage: f32,
    /// Health bits: [`GPS_OK`], [`BARO_OK`], [`MAG_OK`], [`GYRO_OK`], [`ACCEL_OK`], [`BATT_OK`].
    pub healthy: u8,
    /// The estimator's health.
    pub ekf: Ekf,
}

/// Health bit of the GPS in [`Sensed::healthy`].
pub const GPS_OK: u8 = 1;
/// Health bit of the barometer.
pub const BARO_OK: u8 = 2;
/// Health bit of the compass.
pub const MAG_OK: u8 = 4;
/// Health bit of the gyro.
pub const GYRO_OK: u8 = 8;
/// Health bit of the accelerometer.
pub const ACCEL_OK: u8 = 16;
/// Health bit of the battery monitor.
pub const BATT_OK: u8 = 32;
/// Every sensor healthy.
pub const ALL_OK: u8 = 63;

/// The earth's field at home, NED, gauss (roughly that at ArduPilot SITL's default home).
pub const EARTH_FIELD_N: [f64; 3] = [0.23, 0.05, -0.52];

impl Ekf {
    /// A healthy estimate with a 3D fix.
    pub fn good() -> Ekf {
        use flags::*;
        Ekf {
            flags: ATTITUDE
                | VELOCITY_HORIZ
                | VELOCITY_VERT
                | POS_HORIZ_REL
                | POS_HORIZ_ABS
                | POS_VERT_ABS
                | PRED_POS_HORIZ_REL
                | PRED_POS_HORIZ_ABS,
            vel_var: 0.02,
            pos_horiz_var: 0.02,
            pos_vert_var: 0.02,
            compass_var: 0.02,
        }
    }
}

impl Default for Sensed {
    fn default() -> Sensed {
        Sensed {
            est_pos_n: [0.0; 3],
            est_vel_n: [0.0; 3],
            est_yaw: 0.0,
            gps: Gps {
                fix: 3,
                sats: 10,
                hdop: 1.0,
                vdop: 1.5,
                ..Gps::default()
            },
            baro_alt_m: 0.0,
            mag_b: EARTH_FIELD_N.map(|x| x as f32),
            accel_b: [0.0, 0.0, -9.80665],
            gyro_b: [0.0; 3],
            batt_voltage: f32::NAN,
            healthy: ALL_OK,
            ekf: Ekf::good(),
        }
    }
}
