//! The sensors' messages: RAW_IMU and HIGHRES_IMU (the IMU, compass and barometer as read,
//! noise, bias and failures included), SCALED_PRESSURE, and EKF_STATUS_REPORT (the estimate's
//! flags and test ratios, which QGroundControl's EKF indicator shows).

use mavlink::dialects::ardupilotmega::*;

use super::time::{ms, us};
use crate::sim::port::Status;

/// Pressure at `alt_m` above home, hPa (the standard atmosphere from sea level at home).
fn pressure_hpa(alt_m: f32) -> f32 {
    (1013.25 * (1.0 - 2.25577e-5 * f64::from(alt_m)).powf(5.25588)) as f32
}

/// HIGHRES_IMU: SI units as read.
pub fn highres_imu(s: &Status) -> HIGHRES_IMU_DATA {
    let se = &s.sensed;
    let [xacc, yacc, zacc] = se.accel_b;
    let [xgyro, ygyro, zgyro] = se.gyro_b;
    let [xmag, ymag, zmag] = se.mag_b;
    HIGHRES_IMU_DATA {
        time_usec: us(s),
        xacc,
        yacc,
        zacc,
        xgyro,
        ygyro,
        zgyro,
        xmag,
        ymag,
        zmag,
        abs_pressure: pressure_hpa(se.baro_alt_m),
        diff_pressure: 0.0,
        pressure_alt: se.baro_alt_m,
        temperature: 25.0,
        fields_updated: HighresImuUpdatedFlags::all(),
        id: 0,
    }
}

/// RAW_IMU in ArduPilot's scaling: milli-g, milli-rad/s, milli-gauss.
pub fn raw_imu(s: &Status) -> RAW_IMU_DATA {
    let se = &s.sensed;
    let sat = |x: f32| x.round().clamp(f32::from(i16::MIN), f32::from(i16::MAX)) as i16;
    let mg = |a: f32| sat(a / 9.80665 * 1000.0);
    let mrad = |w: f32| sat(w * 1000.0);
    let mgauss = |m: f32| sat(m * 1000.0);
    RAW_IMU_DATA {
        time_usec: us(s),
        xacc: mg(se.accel_b[0]),
        yacc: mg(se.accel_b[1]),
        zacc: mg(se.accel_b[2]),
        xgyro: mrad(se.gyro_b[0]),
        ygyro: mrad(se.gyro_b[1]),
        zgyro: mrad(se.gyro_b[2]),
        xmag: mgauss(se.mag_b[0]),
        ymag: mgauss(se.mag_b[1]),
        zmag: mgauss(se.mag_b[2]),
        id: 0,
        temperature: 2500,
    }
}

/// SCALED_PRESSURE: the barometer's pressure, hPa.
pub fn scaled_pressure(s: &Status) -> SCALED_PRESSURE_DATA {
    SCALED_PRESSURE_DATA {
        time_boot_ms: ms(s),
        press_abs: pressure_hpa(s.sensed.baro_alt_m),
        press_diff: 0.0,
        temperature: 2500,
        temperature_press_diff: 0,
    }
}

/// EKF_STATUS_REPORT with ArduPilot's flags and test ratios.
pub fn ekf_status_report(s: &Status) -> EKF_STATUS_REPORT_DATA {
    let e = &s.sensed.ekf;
    EKF_STATUS_REPORT_DATA {
        velocity_variance: e.vel_var,
        pos_horiz_variance: e.pos_horiz_var,
        pos_vert_variance: e.pos_vert_var,
        compass_variance: e.compass_var,
        terrain_alt_variance: 0.0,
        flags: EkfStatusFlags::from_bits_truncate(e.flags),
        airspeed_variance: 0.0,
    }
}
