//! Vehicle-level safety, as ArduCopter has it: the crash check (disarm a vehicle that has
//! tipped over) and the battery failsafe (return or land as the charge runs out).

use crate::model::Vehicle;

use super::Mode;

/// Tilt beyond which, held for [`CRASH_TIME_S`], an armed vehicle counts as crashed, rad
/// (60°: far past anything the state feedback flies; ArduCopter's check uses 30° of angle error).
pub const CRASH_TILT_RAD: f64 = std::f64::consts::FRAC_PI_3;

/// How long the tilt must last, s (ArduCopter: 2 s).
pub const CRASH_TIME_S: f64 = 2.0;

/// What a battery failsafe does (ArduCopter's `BATT_FS_LOW_ACT` / `BATT_FS_CRT_ACT` values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BattAction {
    /// 0: only tell the ground station.
    Warn,
    /// 1: land where it is.
    Land,
    /// 2: return to launch.
    Rtl,
}

impl BattAction {
    /// From ArduCopter's number (0 warn, 1 land, 2 RTL; others are refused upstream).
    pub fn from_number(x: f64) -> BattAction {
        match x.round() as i64 {
            1 => BattAction::Land,
            2 => BattAction::Rtl,
            _ => BattAction::Warn,
        }
    }

    /// ArduCopter's number.
    pub fn number(self) -> f64 {
        match self {
            BattAction::Warn => 0.0,
            BattAction::Land => 1.0,
            BattAction::Rtl => 2.0,
        }
    }
}

/// The settings (`FS_CRASH_CHECK`, `BATT_LOW_MAH`, `BATT_CRT_MAH`, `BATT_FS_LOW_ACT`,
/// `BATT_FS_CRT_ACT`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// Disarm on a crash.
    pub crash_check: bool,
    /// Remaining charge at which the low failsafe acts, mAh (0 = off).
    pub low_mah: f64,
    /// Remaining charge at which the critical failsafe acts, mAh (0 = off).
    pub critical_mah: f64,
    /// What the low failsafe does.
    pub low_action: BattAction,
    /// What the critical failsafe does.
    pub critical_action: BattAction,
}

impl Safety {
    /// coaxsim's defaults for a battery of `capacity_mah`: crash check on, low at 20 % (RTL),
    /// critical at 10 % (land). ArduCopter ships the battery thresholds off.
    pub fn for_capacity(capacity_mah: f64) -> Safety {
        Safety {
            crash_check: true,
            low_mah: 0.2 * capacity_mah,
            critical_mah: 0.1 * capacity_mah,
            low_action: BattAction::Rtl,
            critical_action: BattAction::Land,
        }
    }
}

/// What the monitor found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alarm {
    /// Tipped over: disarm.
    Crash,
    /// The charge fell to the low threshold.
    BatteryLow(BattAction),
    /// The charge fell to the critical threshold.
    BatteryCritical(BattAction),
}

/// The monitor's memory: how long the vehicle has been tipped, which failsafes have acted.
#[derive(Debug, Clone, Default)]
pub struct Monitor {
    tipped_s: f64,
    low_done: bool,
    critical_done: bool,
}

/// What the ground station is told of an alarm (ArduCopter's wording for the crash).
pub fn alarm_text(a: Alarm) -> &'static str {
    match a {
        Alarm::Crash => "Crash: Disarming",
        Alarm::BatteryLow(BattAction::Warn) => "Battery failsafe: low",
        Alarm::BatteryLow(BattAction::Land) => "Battery failsafe: low, LAND",
        Alarm::BatteryLow(BattAction::Rtl) => "Battery failsafe: low, RTL",
        Alarm::BatteryCritical(BattAction::Warn) => "Battery failsafe: critical",
        Alarm::BatteryCritical(BattAction::Land) => "Battery failsafe: critical, LAND",
        Alarm::BatteryCritical(BattAction::Rtl) => "Battery failsafe: critical, RTL",
    }
}

impl Monitor {
    /// Checks one step of `dt` s of an armed vehicle; at most one alarm per step, each
    /// battery alarm once per flight (reset by [`Monitor::disarmed`]).
    pub fn check(&mut self, s: &Safety, v: &Vehicle, dt: f64) -> Option<Alarm> {
        // cos(tilt) from the attitude quaternion directly (no acos, no square root: it runs
        // every step of every vehicle).
        self.tipped_s = if cos_tilt(v) < CRASH_TILT_RAD.cos() {
            self.tipped_s + dt
        } else {
            0.0
        };
        // (a sum of steps: allow for its rounding)
        if s.crash_check && self.tipped_s >= CRASH_TIME_S - 1e-9 {
            self.tipped_s = 0.0;
            return Some(Alarm::Crash);
        }
        let left = v.params.battery.capacity_mah - v.battery.consumed_mah;
        if s.critical_mah > 0.0 && left <= s.critical_mah && !self.critical_done {
            self.critical_done = true;
            self.low_done = true;
            return Some(Alarm::BatteryCritical(s.critical_action));
        }
        if s.low_mah > 0.0 && left <= s.low_mah && !self.low_done {
            self.low_done = true;
            return Some(Alarm::BatteryLow(s.low_action));
        }
        None
    }

    /// The vehicle disarmed: the tilt clock stops (battery alarms stay given: the charge is
    /// still low).
    pub fn disarmed(&mut self) {
        self.tipped_s = 0.0;
    }
}

/// The cosine of the angle between the body's z axis and the vertical: the (3,3) element of
/// the body→NED rotation, `w² − x² − y² + z²` over the squared norm.
pub fn cos_tilt(v: &Vehicle) -> f64 {
    let q = &v.state.q_nb;
    let n2 = q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k;
    (q.w * q.w - q.i * q.i - q.j * q.j + q.k * q.k) / n2
}

/// The angle between the body's z axis and the vertical, rad.
pub fn tilt_rad(v: &Vehicle) -> f64 {
    cos_tilt(v).clamp(-1.0, 1.0).acos()
}

/// The mode a battery action switches to from `mode`, if any (never out of a landing).
pub fn mode_for(a: BattAction, mode: Mode, landing: bool) -> Option<Mode> {
    match a {
        BattAction::Warn => None,
        _ if landing || mode == Mode::Land => None,
        BattAction::Land => Some(Mode::Land),
        BattAction::Rtl if mode == Mode::Rtl => None,
        BattAction::Rtl => Some(Mode::Rtl),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    #[test]
    fn a_vehicle_on_its_side_for_two_seconds_is_a_crash() {
        let mut v = Vehicle::new(Params::default());
        let s = Safety::for_capacity(v.params.battery.capacity_mah);
        let mut m = Monitor::default();
        assert!(tilt_rad(&v).abs() < 1e-12);
        v.state.q_nb = nalgebra::UnitQuaternion::from_euler_angles(1.6, 0.0, 0.0).into_inner();
        let steps = (CRASH_TIME_S / 0.001).round() as usize;
        for _ in 0..steps - 1 {
            assert_eq!(m.check(&s, &v, 0.001), None);
        }
        assert_eq!(m.check(&s, &v, 0.001), Some(Alarm::Crash));
        let off = Safety {
            crash_check: false,
            ..s
        };
        for _ in 0..3 * steps {
            assert_eq!(m.check(&off, &v, 0.001), None);
        }
    }

    #[test]
    fn battery_alarms_fire_once_each_in_order() {
        let mut v = Vehicle::new(Params::default());
        let s = Safety::for_capacity(v.params.battery.capacity_mah);
        let cap = v.params.battery.capacity_mah;
        let mut m = Monitor::default();
        v.battery.consumed_mah = 0.79 * cap;
        assert_eq!(m.check(&s, &v, 0.001), None);
        v.battery.consumed_mah = 0.81 * cap;
        assert_eq!(
            m.check(&s, &v, 0.001),
            Some(Alarm::BatteryLow(BattAction::Rtl))
        );
        assert_eq!(m.check(&s, &v, 0.001), None);
        v.battery.consumed_mah = 0.95 * cap;
        assert_eq!(
            m.check(&s, &v, 0.001),
            Some(Alarm::BatteryCritical(BattAction::Land))
        );
        assert_eq!(m.check(&s, &v, 0.001), None);
        assert_eq!(
            mode_for(BattAction::Rtl, Mode::Guided, false),
            Some(Mode::Rtl)
        );
        assert_eq!(mode_for(BattAction::Rtl, Mode::Land, false), None);
        assert_eq!(mode_for(BattAction::Land, Mode::Rtl, true), None);
    }
}
