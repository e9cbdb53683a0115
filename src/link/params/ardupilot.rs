//! ArduPilot's parameter names where coaxsim has the same setting, for ground stations and
//! scripts written for ArduCopter. Listed after the vehicle's own parameters (indices
//! `SPECS.len()` onward, so every name appears once with a stable index), in ArduPilot's units
//! and ranges, each typed as ArduCopter declares it (the `ty` of each row):
//!
//! | name | unit | range | what it sets here |
//! |---|---|---|---|
//! | `MAV_SYSID` (also `SYSID_THISMAV`) | | read-only | our system id (`--sysid`) |
//! | `MAV_GCS_SYSID` (also `SYSID_MYGCS`) | | read-only 255 | ArduPilot's default; the failsafe watches the ground station in control, whatever its id |
//! | `FRAME_CLASS` | | read-only 9 | coax (ArduCopter's `FRAME_CLASS` 9) |
//! | `FRAME_TYPE` | | read-only 1 | ArduCopter's default (X); its coax frame ignores it, and so do we |
//! | `FS_GCS_ENABLE` | | 0–7 | 0: link-loss failsafe off; any other value: on (hold, then land) |
//! | `FS_GCS_TIMEOUT` | s | 2–120 | link-loss timeout (`--gcs-failsafe`) |
//! | `WPNAV_SPEED` | cm/s | 20–2000 | horizontal reference speed (default 300) |
//! | `WPNAV_SPEED_UP` | cm/s | 10–1000 | climb speed (default 150) |
//! | `WPNAV_SPEED_DN` | cm/s | 10–500 | descent speed (default 100) |
//! | `LAND_SPEED` | cm/s | 30–200 | final descent when landing, below 3 m (default 50) |
//! | `WPNAV_ACCEL` | cm/s² | 50–500 | horizontal acceleration of the reference (default 250) |
//! | `WPNAV_ACCEL_Z` | cm/s² | 50–500 | vertical acceleration of the reference (default 150) |
//! | `PSC_JERK_XY` | m/s³ | 1–20 | jerk of the reference (default 5) |
//! | `RTL_ALT` | cm | 200–300000 | lowest altitude of the return to launch (default 500) |
//! | `FENCE_RADIUS` | m | 30–10000 | farthest a target may be from home (default 1000) |
//! | `FENCE_ALT_MAX` | m | 10–1000 | highest a target may be above home (default 500) |
//! | `FS_EKF_ACTION` | | 1–3 | EKF failsafe: 1 land, 2 land (no ALT_HOLD here), 3 land even in STABILIZE (1) |
//! | `FS_EKF_THRESH` | | 0–1 | the estimate's test ratio at which it acts (0.8; 0 off) |
//! | `FS_CRASH_CHECK` | | 0–1 | 1: disarm a vehicle tilted past 60° for 2 s (default 1) |
//! | `BATT_MONITOR` | | read-only 4 | the simulated battery's monitor: ArduPilot's 4, analog voltage and current |
//! | `BATT_LOW_MAH` | mAh | 0–100000 | low-battery failsafe threshold, remaining charge (default 20 % of `BATT_CAPACITY`; 0 off) |
//! | `BATT_CRT_MAH` | mAh | 0–100000 | critical-battery threshold (default 10 %; 0 off) |
//! | `BATT_FS_LOW_ACT` | | 0–2 | low action: 0 warn, 1 land, 2 RTL (default 2) |
//! | `BATT_FS_CRT_ACT` | | 0–2 | critical action: 0 warn, 1 land, 2 RTL (default 1) |
//!
//! | `BATT_LOW_VOLT` / `BATT_CRT_VOLT` | V | 0–50 | voltage failsafe thresholds, held 10 s (10.5 / 0 = off) |
//! | `ARMING_CHECK` | | 0–1048575 | 0: no pre-arm checks; otherwise battery and fence checked before arming (default 1) |
//! | `FENCE_ENABLE` | | 0–1 | 1: leaving the fence acts (`FENCE_ACTION`) and arming needs the vehicle inside (0) |
//! | `FENCE_TYPE` | | 0–15 | bits: 1 ceiling `FENCE_ALT_MAX`, 2 circle `FENCE_RADIUS`, 4 uploaded zones (8 floor: accepted, not applied) (7) |
//! | `FENCE_ACTION` | | 0–5 | 0 report, 1 RTL (3, 5 too), 2 land, 4 brake (LOITER) (1) |
//! | `RCMAP_ROLL` / `_PITCH` / `_THROTTLE` / `_YAW` | | 1–8 | RC_CHANNELS_OVERRIDE channel of each control (1, 2, 3, 4) |
//! | `RC1_MIN` … `RC8_TRIM` | µs | 800–2200 | each channel's calibration: stick fraction from PWM (1000, 2000, 1500) |
//! | `FLTMODE_CH` | | 0–8 | channel whose position picks the mode as ArduCopter does (5; 0 none) |
//! | `FLTMODE1` … `FLTMODE6` | | modes we fly | mode of each switch position (0, 9, 6, 3, 5, 4) |
//! | `FS_THR_ENABLE` | | 0–6 | radio failsafe when the throttle PWM falls below `FS_THR_VALUE`: 0 off, 1/2/4/6 RTL, 3/5 land (1) |
//! | `FS_THR_VALUE` | µs | 910–1100 | throttle PWM of a failed radio (975) |
//! | `FS_OPTIONS` | | 0–255 | bit 0: a mission in AUTO carries on through a radio failsafe (0) |
//! | `SIMPLE`, `SUPER_SIMPLE` | | read-only 0 | simple modes: not simulated |
//! | `INS_ACCOFFS_X/Y/Z` | m/s² | read-only 0.001 | the simulated IMU is calibrated (changes nothing) |
//! | `COMPASS_DEV_ID`, `_USE`, `_OFS_X/Y/Z` | | read-only | one simulated compass, calibrated (97539; 1; 5, 13, −18 mGauss; changes nothing) |
//! | `COMPASS_DEV_ID2/3`, `_USE2/3`, `_OFS2/3_*`, `_PRIMARY`, `_DEC` | | read-only | no second or third compass (0), primary 0, declination 0 |
//! | `COMPASS_PRIO1_ID` … `_PRIO3_ID` | | read-only | the priority list: the simulated compass (97539), then none |
//! | `BARO1_DEVID` … `BARO3_DEVID`, `BARO_PRIMARY` | | read-only | one simulated barometer (65540, SITL's id), primary 0 |
//!
//! `BATT_CAPACITY` (mAh) is already one of ours under the same name. There is no `ANGLE_MAX`:
//! the state feedback has no tilt limit; the gimbal's is `LIM_GIMBAL_DEG`.

use crate::link::pilot::rc::Radio;
use crate::model::param_type::ParamType;
use crate::sim::flight::Fence;
use crate::sim::nav::FenceAction;
use crate::sim::safety::{BattAction, Safety};
use crate::sim::trajectory::Limits;

/// The settings these names stand for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApValues {
    /// Our system id.
    pub sysid: u8,
    /// `FS_GCS_ENABLE`.
    pub fs_gcs_enable: f64,
    /// `FS_GCS_TIMEOUT`, s.
    pub fs_gcs_timeout: f64,
    /// Reference speed limits, m/s.
    pub limits: Limits,
    /// Lowest return-to-launch altitude, m.
    pub rtl_alt_m: f64,
    /// Bounds on position targets.
    pub fence: Fence,
    /// Crash check, battery failsafe, pre-arm checks.
    pub safety: Safety,
    /// The radio: channel mapping, calibration, mode switch, throttle failsafe.
    pub radio: Radio,
}

impl ApValues {
    /// The defaults, with the failsafe timeout `failsafe_s` (0 = off: enable 0, timeout 5) and
    /// battery thresholds for a battery of `capacity_mah`.
    pub fn new(sysid: u8, failsafe_s: f64, capacity_mah: f64) -> Self {
        let on = failsafe_s > 0.0;
        ApValues {
            sysid,
            fs_gcs_enable: if on { 1.0 } else { 0.0 },
            fs_gcs_timeout: if on { failsafe_s } else { 5.0 },
            limits: Limits::default(),
            rtl_alt_m: crate::sim::flight::RTL_ALT_M,
            fence: Fence::default(),
            safety: Safety::for_capacity(capacity_mah),
            radio: Radio::default(),
        }
    }

    /// The failsafe timeout in force, s (0 = off).
    pub fn failsafe_s(&self) -> f64 {
        if self.fs_gcs_enable > 0.0 {
            self.fs_gcs_timeout
        } else {
            0.0
        }
    }

    /// Sets the ground-station failsafe (`--failsafe`): `secs` > 0 enables it with that
    /// timeout (`FS_GCS_ENABLE` 1, `FS_GCS_TIMEOUT`); 0 (or non-finite) turns it off.
    pub fn set_failsafe(&mut self, secs: f64) {
        let on = secs > 0.0 && secs.is_finite();
        self.fs_gcs_enable = f64::from(u8::from(on));
        if on {
            self.fs_gcs_timeout = secs;
        }
    }

    /// The failsafe timeout in force (`None` = off): the one place it is derived.
    pub fn gcs_timeout(&self) -> Option<std::time::Duration> {
        let fs = self.failsafe_s();
        (fs > 0.0).then(|| std::time::Duration::from_secs_f64(fs))
    }
}

/// One ArduPilot-named parameter.
pub struct ApSpec {
    /// ArduPilot's name.
    pub name: &'static str,
    /// ArduCopter's storage type (its `AP_Float` / `AP_Int8` / `AP_Int16` / `AP_Int32`
    /// declaration), which PARAM_VALUE carries.
    pub ty: ParamType,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Read-only.
    pub read_only: bool,
    /// Reads it.
    pub get: fn(&ApValues) -> f64,
    /// Writes it (range already checked).
    pub set: fn(&mut ApValues, f64),
}

fn no_set(_: &mut ApValues, _: f64) {}

/// One row: name, ArduCopter's storage type, range, then `ro` with a getter, or `rw` with a getter and a setter.
macro_rules! ap {
    ($name:literal, $ty:ident, [$min:expr, $max:expr], ro, |$v:ident| $get:expr) => {
        ApSpec {
            name: $name,
            ty: ParamType::$ty,
            min: $min,
            max: $max,
            read_only: true,
            get: |$v| $get,
            set: no_set,
        }
    };
    ($name:literal, $ty:ident, [$min:expr, $max:expr], rw, |$g:ident| $get:expr, |$s:ident, $x:ident| $set:expr) => {
        ApSpec {
            name: $name,
            ty: ParamType::$ty,
            min: $min,
            max: $max,
            read_only: false,
            get: |$g| $get,
            set: |$s, $x| $set,
        }
    };
}

/// The table, in index order (after the vehicle's own parameters).
#[rustfmt::skip]
pub static AP_SPECS: &[ApSpec] = &[
    // ArduCopter 4.7's names; 4.6 and older called them SYSID_THISMAV and SYSID_MYGCS (ALIASES).
    ap!("MAV_SYSID", Int16, [1.0, 254.0], ro, |v| f64::from(v.sysid)),
    ap!("MAV_GCS_SYSID", Int16, [255.0, 255.0], ro, |_v| 255.0),
    ap!("FRAME_CLASS", Int8, [9.0, 9.0], ro, |_v| 9.0),
    // QGroundControl dereferences FRAME_TYPE whenever FRAME_CLASS exists (its airframe page).
    ap!("FRAME_TYPE", Int8, [1.0, 1.0], ro, |_v| 1.0),
    ap!("FS_GCS_ENABLE", Int8, [0.0, 7.0], rw, |v| v.fs_gcs_enable, |v, x| v.fs_gcs_enable = x.round()),
    ap!("FS_GCS_TIMEOUT", Real32, [2.0, 120.0], rw, |v| v.fs_gcs_timeout, |v, x| v.fs_gcs_timeout = x),
    ap!("WPNAV_SPEED", Real32, [20.0, 2000.0], rw, |v| v.limits.horizontal * 100.0, |v, x| v.limits.horizontal = x / 100.0),
    ap!("WPNAV_SPEED_UP", Real32, [10.0, 1000.0], rw, |v| v.limits.up * 100.0, |v, x| v.limits.up = x / 100.0),
    ap!("WPNAV_SPEED_DN", Real32, [10.0, 500.0], rw, |v| v.limits.down * 100.0, |v, x| v.limits.down = x / 100.0),
    ap!("LAND_SPEED", Int16, [30.0, 200.0], rw, |v| v.limits.land * 100.0, |v, x| v.limits.land = x / 100.0),
    ap!("WPNAV_ACCEL", Real32, [50.0, 500.0], rw, |v| v.limits.accel_h * 100.0, |v, x| v.limits.accel_h = x / 100.0),
    ap!("WPNAV_ACCEL_Z", Real32, [50.0, 500.0], rw, |v| v.limits.accel_v * 100.0, |v, x| v.limits.accel_v = x / 100.0),
    ap!("PSC_JERK_XY", Real32, [1.0, 20.0], rw, |v| v.limits.jerk, |v, x| v.limits.jerk = x),
    ap!("RTL_ALT", Int32, [200.0, 300000.0], rw, |v| v.rtl_alt_m * 100.0, |v, x| v.rtl_alt_m = x / 100.0),
    ap!("FENCE_RADIUS", Real32, [30.0, 10000.0], rw, |v| v.fence.radius_m, |v, x| v.fence.radius_m = x),
    ap!("FENCE_ALT_MAX", Real32, [10.0, 1000.0], rw, |v| v.fence.alt_max_m, |v, x| v.fence.alt_max_m = x),
    // ArduCopter's EKF failsafe (sim/flight/ekf.rs).
    ap!("FS_EKF_ACTION", Int8, [1.0, 3.0], rw, |v| f64::from(v.safety.ekf_action), |v, x| v.safety.ekf_action = x as u8),
    ap!("FS_EKF_THRESH", Real32, [0.0, 1.0], rw, |v| v.safety.ekf_thresh, |v, x| v.safety.ekf_thresh = x),
    ap!("FS_CRASH_CHECK", Int8, [0.0, 1.0], rw, |v| f64::from(u8::from(v.safety.crash_check)), |v, x| v.safety.crash_check = x >= 0.5),
    // QGroundControl's power and safety pages read it with BATT_CAPACITY and the failsafe actions.
    ap!("BATT_MONITOR", Int8, [4.0, 4.0], ro, |_v| 4.0),
    ap!("BATT_LOW_MAH", Real32, [0.0, 100000.0], rw, |v| v.safety.low_mah, |v, x| v.safety.low_mah = x),
    ap!("BATT_CRT_MAH", Real32, [0.0, 100000.0], rw, |v| v.safety.critical_mah, |v, x| v.safety.critical_mah = x),
    ap!("BATT_FS_LOW_ACT", Int8, [0.0, 2.0], rw, |v| v.safety.low_action.number(), |v, x| v.safety.low_action = BattAction::from_number(x)),
    ap!("BATT_FS_CRT_ACT", Int8, [0.0, 2.0], rw, |v| v.safety.critical_action.number(), |v, x| v.safety.critical_action = BattAction::from_number(x)),
    // Read by QGroundControl's setup pages: calibrated simulated sensors (they change nothing).
    ap!("INS_ACCOFFS_X", Real32, [0.001, 0.001], ro, |_v| 0.001),
    ap!("INS_ACCOFFS_Y", Real32, [0.001, 0.001], ro, |_v| 0.001),
    ap!("INS_ACCOFFS_Z", Real32, [0.001, 0.001], ro, |_v| 0.001),
    ap!("COMPASS_DEV_ID", Int32, [97539.0, 97539.0], ro, |_v| 97539.0),
    ap!("COMPASS_DEV_ID2", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_DEV_ID3", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_USE", Int8, [1.0, 1.0], ro, |_v| 1.0),
    ap!("COMPASS_USE2", Int8, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_USE3", Int8, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_PRIMARY", Int8, [0.0, 0.0], ro, |_v| 0.0),
    // The compass priority list (ArduCopter 4.1 on), read by QGC's Sensors summary: the one
    // simulated compass first.
    ap!("COMPASS_PRIO1_ID", Int32, [97539.0, 97539.0], ro, |_v| 97539.0),
    ap!("COMPASS_PRIO2_ID", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_PRIO3_ID", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS_X", Real32, [5.0, 5.0], ro, |_v| 5.0),
    ap!("COMPASS_OFS_Y", Real32, [13.0, 13.0], ro, |_v| 13.0),
    ap!("COMPASS_OFS_Z", Real32, [-18.0, -18.0], ro, |_v| -18.0),
    ap!("COMPASS_OFS2_X", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS2_Y", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS2_Z", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS3_X", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS3_Y", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_OFS3_Z", Real32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("COMPASS_DEC", Real32, [0.0, 0.0], ro, |_v| 0.0),
    // One simulated barometer, with ArduPilot SITL's device id.
    ap!("BARO1_DEVID", Int32, [65540.0, 65540.0], ro, |_v| 65540.0),
    ap!("BARO2_DEVID", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("BARO3_DEVID", Int32, [0.0, 0.0], ro, |_v| 0.0),
    ap!("BARO_PRIMARY", Int8, [0.0, 0.0], ro, |_v| 0.0),
    ap!("SIMPLE", Int8, [0.0, 0.0], ro, |_v| 0.0),
    ap!("SUPER_SIMPLE", Int8, [0.0, 0.0], ro, |_v| 0.0),
    // Settings that act.
    ap!("ARMING_CHECK", Int32, [0.0, 1048575.0], rw, |v| f64::from(u8::from(v.safety.arming_check)), |v, x| v.safety.arming_check = x != 0.0),
    ap!("BATT_LOW_VOLT", Real32, [0.0, 50.0], rw, |v| v.safety.low_volt, |v, x| v.safety.low_volt = x),
    ap!("BATT_CRT_VOLT", Real32, [0.0, 50.0], rw, |v| v.safety.critical_volt, |v, x| v.safety.critical_volt = x),
    ap!("FENCE_ENABLE", Int8, [0.0, 1.0], rw, |v| f64::from(u8::from(v.fence.enabled)), |v, x| v.fence.enabled = x >= 0.5),
    ap!("FENCE_TYPE", Int8, [0.0, 15.0], rw, |v| f64::from(v.fence.types), |v, x| v.fence.types = x.round() as u8),
    ap!("FENCE_ACTION", Int8, [0.0, 5.0], rw, |v| v.fence.action.number(), |v, x| v.fence.action = FenceAction::from_number(x)),
    ap!("FS_THR_ENABLE", Int8, [0.0, 6.0], rw, |v| f64::from(v.radio.fs_thr_enable), |v, x| v.radio.fs_thr_enable = x.round() as u8),
    ap!("FS_THR_VALUE", Int16, [910.0, 1100.0], rw, |v| v.radio.fs_thr_value, |v, x| v.radio.fs_thr_value = x),
    ap!("FS_OPTIONS", Int32, [0.0, 255.0], rw, |v| f64::from(v.radio.fs_options), |v, x| v.radio.fs_options = x.round() as u32),
    ap!("RCMAP_ROLL", Int8, [1.0, 8.0], rw, |v| f64::from(v.radio.map[0]), |v, x| v.radio.map[0] = x.round() as u8),
    ap!("RCMAP_PITCH", Int8, [1.0, 8.0], rw, |v| f64::from(v.radio.map[1]), |v, x| v.radio.map[1] = x.round() as u8),
    ap!("RCMAP_THROTTLE", Int8, [1.0, 8.0], rw, |v| f64::from(v.radio.map[2]), |v, x| v.radio.map[2] = x.round() as u8),
    ap!("RCMAP_YAW", Int8, [1.0, 8.0], rw, |v| f64::from(v.radio.map[3]), |v, x| v.radio.map[3] = x.round() as u8),
    ap!("FLTMODE_CH", Int8, [0.0, 8.0], rw, |v| f64::from(v.radio.mode_channel), |v, x| v.radio.mode_channel = x.round() as u8),
    ap!("FLTMODE1", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[0]), |v, x| v.radio.modes[0] = x.round() as u32),
    ap!("FLTMODE2", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[1]), |v, x| v.radio.modes[1] = x.round() as u32),
    ap!("FLTMODE3", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[2]), |v, x| v.radio.modes[2] = x.round() as u32),
    ap!("FLTMODE4", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[3]), |v, x| v.radio.modes[3] = x.round() as u32),
    ap!("FLTMODE5", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[4]), |v, x| v.radio.modes[4] = x.round() as u32),
    ap!("FLTMODE6", Int8, [0.0, 21.0], rw, |v| f64::from(v.radio.modes[5]), |v, x| v.radio.modes[5] = x.round() as u32),
    ap!("RC1_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[0].min, |v, x| v.radio.range[0].min = x),
    ap!("RC1_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[0].max, |v, x| v.radio.range[0].max = x),
    ap!("RC1_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[0].trim, |v, x| v.radio.range[0].trim = x),
    ap!("RC2_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[1].min, |v, x| v.radio.range[1].min = x),
    ap!("RC2_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[1].max, |v, x| v.radio.range[1].max = x),
    ap!("RC2_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[1].trim, |v, x| v.radio.range[1].trim = x),
    ap!("RC3_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[2].min, |v, x| v.radio.range[2].min = x),
    ap!("RC3_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[2].max, |v, x| v.radio.range[2].max = x),
    ap!("RC3_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[2].trim, |v, x| v.radio.range[2].trim = x),
    ap!("RC4_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[3].min, |v, x| v.radio.range[3].min = x),
    ap!("RC4_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[3].max, |v, x| v.radio.range[3].max = x),
    ap!("RC4_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[3].trim, |v, x| v.radio.range[3].trim = x),
    ap!("RC5_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[4].min, |v, x| v.radio.range[4].min = x),
    ap!("RC5_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[4].max, |v, x| v.radio.range[4].max = x),
    ap!("RC5_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[4].trim, |v, x| v.radio.range[4].trim = x),
    ap!("RC6_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[5].min, |v, x| v.radio.range[5].min = x),
    ap!("RC6_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[5].max, |v, x| v.radio.range[5].max = x),
    ap!("RC6_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[5].trim, |v, x| v.radio.range[5].trim = x),
    ap!("RC7_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[6].min, |v, x| v.radio.range[6].min = x),
    ap!("RC7_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[6].max, |v, x| v.radio.range[6].max = x),
    ap!("RC7_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[6].trim, |v, x| v.radio.range[6].trim = x),
    ap!("RC8_MIN", Int16, [800.0, 2200.0], rw, |v| v.radio.range[7].min, |v, x| v.radio.range[7].min = x),
    ap!("RC8_MAX", Int16, [800.0, 2200.0], rw, |v| v.radio.range[7].max, |v, x| v.radio.range[7].max = x),
    ap!("RC8_TRIM", Int16, [800.0, 2200.0], rw, |v| v.radio.range[7].trim, |v, x| v.radio.range[7].trim = x),
];

/// Older names of parameters that ArduCopter renamed, with the name served now: a ground
/// station of either age reads and sets them by either name (the list shows the new one).
pub static ALIASES: &[(&str, &str)] = &[
    ("SYSID_THISMAV", "MAV_SYSID"),
    ("SYSID_MYGCS", "MAV_GCS_SYSID"),
];

/// Index of `name` in [`AP_SPECS`], by the name served or an older one of [`ALIASES`].
pub fn find(name: &str) -> Option<usize> {
    let name = ALIASES
        .iter()
        .find(|(old, _)| *old == name)
        .map_or(name, |(_, new)| new);
    AP_SPECS.iter().position(|s| s.name == name)
}

/// Why the settings as a whole cannot be (a radio mapped twice, a calibration the wrong way
/// round, a flight mode we do not fly).
pub fn check_all(v: &ApValues) -> Result<(), String> {
    v.radio.check()
}

/// Why a set was refused.
pub fn check(spec: &ApSpec, x: f64) -> Result<(), String> {
    if spec.read_only {
        return Err("read-only".into());
    }
    if !(x.is_finite() && x >= spec.min && x <= spec.max) {
        return Err(format!("{x} is out of range [{}, {}]", spec.min, spec.max));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::SPECS;

    #[test]
    fn names_are_unique_short_and_distinct_from_ours() {
        for (i, a) in AP_SPECS.iter().enumerate() {
            assert!(a.name.len() <= 16, "{}", a.name);
            assert!(AP_SPECS[i + 1..].iter().all(|b| b.name != a.name));
            assert!(
                SPECS.iter().all(|s| s.mav != a.name),
                "{} is ours too",
                a.name
            );
        }
        let v = ApValues::new(3, 5.0, 2200.0);
        assert_eq!((AP_SPECS[0].get)(&v), 3.0);
        assert_eq!((AP_SPECS[find("WPNAV_SPEED").unwrap()].get)(&v), 300.0);
        assert!(check(&AP_SPECS[find("FRAME_CLASS").unwrap()], 9.0).is_err());
        assert!(check(&AP_SPECS[find("FS_GCS_TIMEOUT").unwrap()], 1.0).is_err());
        assert_eq!(ApValues::new(1, 0.0, 2200.0).failsafe_s(), 0.0);
    }

    #[test]
    fn older_names_find_the_parameter_served_now() {
        assert_eq!(AP_SPECS[0].name, "MAV_SYSID");
        assert_eq!(find("SYSID_THISMAV"), find("MAV_SYSID"));
        assert_eq!(find("SYSID_MYGCS"), find("MAV_GCS_SYSID"));
        for (old, new) in ALIASES {
            assert!(find(new).is_some(), "{new} is served");
            assert!(
                AP_SPECS.iter().all(|s| s.name != *old),
                "{old} is not listed"
            );
        }
    }

    #[test]
    fn an_integer_parameter_has_integer_bounds_within_its_type() {
        let v = ApValues::new(1, 5.0, 2200.0);
        for a in AP_SPECS {
            let (lo, hi) = a.ty.bounds();
            assert!(
                lo <= a.min && a.max <= hi,
                "{} [{}, {}]",
                a.name,
                a.min,
                a.max
            );
            if a.ty.is_integer() {
                let x = (a.get)(&v);
                assert_eq!(x.fract(), 0.0, "{} = {x}", a.name);
                assert_eq!((a.min.fract(), a.max.fract()), (0.0, 0.0), "{}", a.name);
            }
        }
    }
}
