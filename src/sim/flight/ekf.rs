//! ArduCopter's EKF failsafe (`ekf_check.cpp`): ten checks at 10 Hz in a row with the
//! estimate's variances over `FS_EKF_THRESH` say "EKF variance" and, in a mode that needs a
//! position, land (`FS_EKF_ACTION`); the failsafe clears when the variances come back.

use super::{Flight, FlightEvent, Mode};
use crate::model::Vehicle;
use crate::sim::safety::Alarm;
use crate::sim::sensors::readout::Ekf;

/// Checks in a row before the failsafe acts.
const ITERATIONS: u8 = 10;
/// Seconds between checks.
const PERIOD_S: f64 = 0.1;

/// What the estimate offers the flight logic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nav {
    /// An absolute position (a GPS fix fused recently).
    pub position: bool,
    /// Its variances.
    pub ekf: Ekf,
}

impl Default for Nav {
    fn default() -> Nav {
        Nav {
            position: true,
            ekf: Ekf::good(),
        }
    }
}

/// The failsafe's memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct EkfCheck {
    since: f64,
    count: u8,
    /// The failsafe is in force.
    pub bad: bool,
}

/// ArduCopter's `ekf_over_threshold`: two of compass, velocity and position over the
/// threshold, or the velocity over twice it.
pub fn over_threshold(e: &Ekf, thresh: f64) -> bool {
    if thresh <= 0.0 {
        return false;
    }
    let (vel, pos, mag) = (
        f64::from(e.vel_var),
        f64::from(e.pos_horiz_var),
        f64::from(e.compass_var),
    );
    let mut over = u8::from(mag >= thresh);
    if vel >= 2.0 * thresh {
        over += 2;
    } else if vel >= thresh {
        over += 1;
    }
    (pos >= thresh && over >= 1) || over >= 2
}

impl Flight {
    /// Runs the EKF check for a step of `dt` s of an armed vehicle.
    pub(super) fn check_ekf(&mut self, v: &Vehicle, dt: f64) {
        let c = &mut self.ekf_check;
        c.since += dt;
        if c.since + 1e-9 < PERIOD_S {
            return;
        }
        c.since = 0.0;
        if over_threshold(&self.nav.ekf, self.safety.ekf_thresh) {
            c.count = (c.count + 1).min(ITERATIONS);
        } else {
            c.count = c.count.saturating_sub(1);
        }
        if c.count == ITERATIONS && !c.bad {
            c.bad = true;
            self.events.push(FlightEvent::Alarm(Alarm::Ekf));
            let act = self.mode.requires_position() || self.safety.ekf_action == 3;
            if act && !(self.mode == Mode::Land) {
                let _ = self.set_mode(Mode::Land, v);
            }
        } else if c.count == 0 && c.bad {
            c.bad = false;
            self.events.push(FlightEvent::Alarm(Alarm::EkfCleared));
        }
    }

    /// Forgets the EKF check (when disarmed, as ArduCopter resets it).
    pub(super) fn reset_ekf_check(&mut self) {
        self.ekf_check = EkfCheck::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_is_arducopters() {
        let e = |vel: f32, pos: f32, mag: f32| Ekf {
            vel_var: vel,
            pos_horiz_var: pos,
            compass_var: mag,
            ..Ekf::good()
        };
        assert!(!over_threshold(&e(0.1, 0.9, 0.1), 0.8), "position alone");
        assert!(
            over_threshold(&e(0.85, 0.9, 0.1), 0.8),
            "position and velocity"
        );
        assert!(
            over_threshold(&e(1.7, 0.1, 0.1), 0.8),
            "velocity twice the threshold"
        );
        assert!(
            over_threshold(&e(0.9, 0.1, 0.9), 0.8),
            "velocity and compass"
        );
        assert!(!over_threshold(&e(2.0, 2.0, 2.0), 0.0), "0 is off");
    }
}
