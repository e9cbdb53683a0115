//! Flight modes, numbered as ArduCopter's custom modes so that ground stations name them.

use serde::Serialize;

/// A flight mode. The discriminant is the ArduCopter custom-mode number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[repr(u32)]
pub enum Mode {
    /// Manual: the client's thrust/servo commands drive the actuators; state feedback off.
    Stabilize = 0,
    /// Runs the uploaded mission with state feedback.
    Auto = 3,
    /// State feedback tracks the client's targets (takeoff, position targets, reposition).
    Guided = 4,
    /// State feedback holds the position where the mode was entered.
    Loiter = 5,
    /// Returns above home and lands.
    Rtl = 6,
    /// Descends where it is, lands and disarms.
    Land = 9,
    /// Stops as fast as the trajectory allows and holds there (ArduCopter's BRAKE; here a
    /// LOITER entered at the current position: the jerk-limited reference brakes).
    Brake = 17,
    /// ArduCopter returns along its recorded path; here it returns as RTL does (straight, at
    /// `RTL_ALT` or higher), then lands: the path is not recorded.
    SmartRtl = 21,
}

impl Mode {
    /// Every mode, in AVAILABLE_MODES index order (1-based there).
    pub const ALL: [Mode; 8] = [
        Mode::Stabilize,
        Mode::Auto,
        Mode::Guided,
        Mode::Loiter,
        Mode::Rtl,
        Mode::Land,
        Mode::Brake,
        Mode::SmartRtl,
    ];

    /// The mode with ArduCopter number `n`.
    pub fn from_number(n: u32) -> Option<Mode> {
        Mode::ALL.iter().copied().find(|m| *m as u32 == n)
    }

    /// Upper-case name as ArduCopter and pymavlink print it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Stabilize => "STABILIZE",
            Mode::Auto => "AUTO",
            Mode::Guided => "GUIDED",
            Mode::Loiter => "LOITER",
            Mode::Rtl => "RTL",
            Mode::Land => "LAND",
            Mode::Brake => "BRAKE",
            Mode::SmartRtl => "SMART_RTL",
        }
    }

    /// Whether this mode flies home and lands (RTL, SMART_RTL).
    pub fn returns(self) -> bool {
        matches!(self, Mode::Rtl | Mode::SmartRtl)
    }

    /// Whether this mode needs a position estimate (ArduCopter's `requires_GPS`): all but
    /// STABILIZE and LAND.
    pub fn requires_position(self) -> bool {
        !matches!(self, Mode::Stabilize | Mode::Land)
    }

    /// Whether state feedback flies the vehicle in this mode.
    pub fn uses_feedback(self) -> bool {
        self != Mode::Stabilize
    }
}
