//! Vehicle-level safety, as ArduCopter has it: the crash check (disarm a vehicle that has
//! tipped over), the battery failsafe (return or land as the charge or the voltage runs out),
//! the geofence breach and the pre-arm checks.

use crate::model::Vehicle;

use super::Mode;

/// Tilt beyond which, held for [`CRASH_TIME_S`], an armed vehicle counts as crashed, rad
/// (60°: far past anything the state feedback flies; ArduCopter's check uses 30° of angle error).
pub const CRASH_TILT_RAD: f64 = std::f64::consts::FRAC_PI_3;

/// How long the tilt must last, s (ArduCopter: 2 s).
pub const CRASH_TIME_S: f64 = 2.0;

/// How long the voltage must stay below a threshold before its failsafe acts, s (ArduCopter's
/// `BATT_LOW_TIMER` default: sag under a burst of thrust is not a low battery).
pub const VOLT_TIME_S: f64 = 10.0;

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

/// The settings (`FS_CRASH_CHECK`, `BATT_LOW_MAH`, `BATT_CRT_MAH`, `BATT_LOW_VOLT`,
/// `BATT_CRT_VOLT`, `BATT_FS_LOW_ACT`, `BATT_FS_CRT_ACT`, `ARMING_CHECK`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// Disarm on a crash.
    pub crash_check: bool,
    /// Remaining charge at which the low failsafe acts, mAh (0 = off).
    pub low_mah: f64,
    /// Remaining charge at which the critical failsafe acts, mAh (0 = off).
    pub critical_mah: f64,
    /// Voltage below which (for [`VOLT_TIME_S`]) the low failsafe acts, V (0 = off).
    pub low_volt: f64,
    /// Voltage below which (for [`VOLT_TIME_S`]) the critical failsafe acts, V (0 = off).
    pub critical_volt: f64,
    /// What the low failsafe does.
    pub low_action: BattAction,
    /// What the critical failsafe does.
    pub critical_action: BattAction,
    /// Run the pre-arm checks ([`pre_arm`]) before arming (`ARMING_CHECK` ≠ 0).
    pub arming_check: bool,
    /// What the EKF failsafe does (`FS_EKF_ACTION`): 1 land, 2 (altitude hold, which this
    /// vehicle lacks) land, 3 land even in STABILIZE.
    pub ekf_action: u8,
    /// The estimate's test ratio at which the EKF failsafe acts (`FS_EKF_THRESH`; 0 off).
    pub ekf_thresh: f64,
}

impl Safety {
    /// coaxsim's defaults for a battery of `capacity_mah`: crash check on, low at 20 % (RTL),
    /// critical at 10 % (land), low voltage 10.5 V (ArduCopter's default), pre-arm checks on.
    /// ArduCopter ships the charge thresholds off.
    pub fn for_capacity(capacity_mah: f64) -> Safety {
        Safety {
            crash_check: true,
            low_mah: 0.2 * capacity_mah,
            critical_mah: 0.1 * capacity_mah,
            low_volt: 10.5,
            critical_volt: 0.0,
            low_action: BattAction::Rtl,
            critical_action: BattAction::Land,
            arming_check: true,
            ekf_action: 1,
            ekf_thresh: 0.8,
        }
    }
}

/// Why arming was refused by a pre-arm check, in ArduCopter's words (sent as "PreArm: …").
/// `outside`: the fence is enabled and the vehicle is not inside it.
pub fn pre_arm(s: &Safety, outside: bool, v: &Vehicle) -> Option<&'static str> {
    if !s.arming_check {
        return None;
    }
    let left = v.params.battery.capacity_mah - v.battery.consumed_mah;
    let low = (s.low_mah > 0.0 && left <= s.low_mah)
        || (s.critical_mah > 0.0 && left <= s.critical_mah)
        || (s.low_volt > 0.0 && v.battery.voltage < s.low_volt)
        || (s.critical_volt > 0.0 && v.battery.voltage < s.critical_volt);
    if low {
        return Some("Battery below failsafe");
    }
    if outside {
        return Some("Vehicle breaching fence");
    }
    None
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
    /// The vehicle left the geofence (its `FENCE_ACTION` follows).
    Fence(super::nav::FenceAction),
    /// The estimate's variances passed `FS_EKF_THRESH` for a second (ArduCopter's EKF
    /// failsafe).
    Ekf,
    /// The EKF failsafe's condition cleared.
    EkfCleared,
}

/// The monitor's memory: how long the vehicle has been tipped, which failsafes have acted.
#[derive(Debug, Clone, Default)]
pub struct Monitor {
    tipped_s: f64,
    low_done: bool,
    critical_done: bool,
    low_volt_s: f64,
    critical_volt_s: f64,
    breached: bool,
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
        Alarm::Fence(_) => "Fence breached",
        Alarm::Ekf => "EKF variance",
        Alarm::EkfCleared => "EKF failsafe cleared",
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
        let volt = v.battery.voltage;
        let below = |t: f64, held: f64| if t > 0.0 && volt < t { held + dt } else { 0.0 };
        self.low_volt_s = below(s.low_volt, self.low_volt_s);
        self.critical_volt_s = below(s.critical_volt, self.critical_volt_s);
        let critical = (s.critical_mah > 0.0 && left <= s.critical_mah)
            || self.critical_volt_s >= VOLT_TIME_S - 1e-9;
        let low = (s.low_mah > 0.0 && left <= s.low_mah) || self.low_volt_s >= VOLT_TIME_S - 1e-9;
        if critical && !self.critical_done {
            self.critical_done = true;
            self.low_done = true;
            return Some(Alarm::BatteryCritical(s.critical_action));
        }
        if low && !self.low_done {
            self.low_done = true;
            return Some(Alarm::BatteryLow(s.low_action));
        }
        None
    }

    /// The vehicle disarmed: the tilt clock stops (battery alarms stay given: the charge is
    /// still low).
    pub fn disarmed(&mut self) {
        self.tipped_s = 0.0;
        self.breached = false;
    }

    /// Checks an enabled fence: an alarm when the vehicle has just left it (`inside` false);
    /// none again until it is back inside.
    pub fn check_fence(&mut self, fence: &super::nav::Fence, inside: bool) -> Option<Alarm> {
        if !fence.enabled {
            self.breached = false;
            return None;
        }
        let outside = !inside;
        let fresh = outside && !self.breached;
        self.breached = outside;
        fresh.then_some(Alarm::Fence(fence.action))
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
        BattAction::Rtl if mode.returns() => None,
        BattAction::Rtl => Some(Mode::Rtl),
    }
}

/// The mode a fence breach switches to from `mode`, if any (never out of a landing; an RTL
/// that breaches lands).
pub fn mode_for_fence(a: super::nav::FenceAction, mode: Mode, landing: bool) -> Option<Mode> {
    use super::nav::FenceAction as F;
    match a {
        F::Report => None,
        _ if landing || mode == Mode::Land => None,
        F::Rtl if mode.returns() => Some(Mode::Land),
        F::Rtl => Some(Mode::Rtl),
        F::Land => Some(Mode::Land),
        F::Brake => Some(Mode::Loiter),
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
