//! ArduPilot's parameter names where coaxsim has the same setting, for ground stations and
//! scripts written for ArduCopter. Listed after the vehicle's own parameters (indices
//! `SPECS.len()` onward, so every name appears once with a stable index), in ArduPilot's units
//! and ranges:
//!
//! | name | unit | range | what it sets here |
//! |---|---|---|---|
//! | `SYSID_THISMAV` | | read-only | our system id (`--sysid`) |
//! | `FRAME_CLASS` | | read-only 9 | coax (ArduCopter's `FRAME_CLASS` 9) |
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
//!
//! `BATT_CAPACITY` (mAh) is already one of ours under the same name. There is no `ANGLE_MAX`:
//! the state feedback has no tilt limit; the gimbal's is `LIM_GIMBAL_DEG`.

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
}

impl ApValues {
    /// The defaults, with the failsafe timeout `failsafe_s` (0 = off: enable 0, timeout 5).
    pub fn new(sysid: u8, failsafe_s: f64) -> Self {
        let on = failsafe_s > 0.0;
        ApValues {
            sysid,
            fs_gcs_enable: if on { 1.0 } else { 0.0 },
            fs_gcs_timeout: if on { failsafe_s } else { 5.0 },
            limits: Limits::default(),
            rtl_alt_m: crate::sim::flight::RTL_ALT_M,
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
}

/// One ArduPilot-named parameter.
pub struct ApSpec {
    /// ArduPilot's name.
    pub name: &'static str,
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

/// The table, in index order (after the vehicle's own parameters).
pub static AP_SPECS: &[ApSpec] = &[
    ApSpec {
        name: "SYSID_THISMAV",
        min: 1.0,
        max: 254.0,
        read_only: true,
        get: |v| f64::from(v.sysid),
        set: no_set,
    },
    ApSpec {
        name: "FRAME_CLASS",
        min: 9.0,
        max: 9.0,
        read_only: true,
        get: |_| 9.0,
        set: no_set,
    },
    ApSpec {
        name: "FS_GCS_ENABLE",
        min: 0.0,
        max: 7.0,
        read_only: false,
        get: |v| v.fs_gcs_enable,
        set: |v, x| v.fs_gcs_enable = x.round(),
    },
    ApSpec {
        name: "FS_GCS_TIMEOUT",
        min: 2.0,
        max: 120.0,
        read_only: false,
        get: |v| v.fs_gcs_timeout,
        set: |v, x| v.fs_gcs_timeout = x,
    },
    ApSpec {
        name: "WPNAV_SPEED",
        min: 20.0,
        max: 2000.0,
        read_only: false,
        get: |v| v.limits.horizontal * 100.0,
        set: |v, x| v.limits.horizontal = x / 100.0,
    },
    ApSpec {
        name: "WPNAV_SPEED_UP",
        min: 10.0,
        max: 1000.0,
        read_only: false,
        get: |v| v.limits.up * 100.0,
        set: |v, x| v.limits.up = x / 100.0,
    },
    ApSpec {
        name: "WPNAV_SPEED_DN",
        min: 10.0,
        max: 500.0,
        read_only: false,
        get: |v| v.limits.down * 100.0,
        set: |v, x| v.limits.down = x / 100.0,
    },
    ApSpec {
        name: "LAND_SPEED",
        min: 30.0,
        max: 200.0,
        read_only: false,
        get: |v| v.limits.land * 100.0,
        set: |v, x| v.limits.land = x / 100.0,
    },
    ApSpec {
        name: "WPNAV_ACCEL",
        min: 50.0,
        max: 500.0,
        read_only: false,
        get: |v| v.limits.accel_h * 100.0,
        set: |v, x| v.limits.accel_h = x / 100.0,
    },
    ApSpec {
        name: "WPNAV_ACCEL_Z",
        min: 50.0,
        max: 500.0,
        read_only: false,
        get: |v| v.limits.accel_v * 100.0,
        set: |v, x| v.limits.accel_v = x / 100.0,
    },
    ApSpec {
        name: "PSC_JERK_XY",
        min: 1.0,
        max: 20.0,
        read_only: false,
        get: |v| v.limits.jerk,
        set: |v, x| v.limits.jerk = x,
    },
    ApSpec {
        name: "RTL_ALT",
        min: 200.0,
        max: 300000.0,
        read_only: false,
        get: |v| v.rtl_alt_m * 100.0,
        set: |v, x| v.rtl_alt_m = x / 100.0,
    },
];

/// Index of `name` in [`AP_SPECS`].
pub fn find(name: &str) -> Option<usize> {
    AP_SPECS.iter().position(|s| s.name == name)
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
        let v = ApValues::new(3, 5.0);
        assert_eq!((AP_SPECS[0].get)(&v), 3.0);
        assert_eq!((AP_SPECS[find("WPNAV_SPEED").unwrap()].get)(&v), 300.0);
        assert!(check(&AP_SPECS[find("FRAME_CLASS").unwrap()], 9.0).is_err());
        assert!(check(&AP_SPECS[find("FS_GCS_TIMEOUT").unwrap()], 1.0).is_err());
        assert_eq!(ApValues::new(1, 0.0).failsafe_s(), 0.0);
    }
}
