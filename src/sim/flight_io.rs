//! What the flight logic says and hears: the events it reports, why it refuses a request, and
//! manual input.

use super::mode::Mode;
use crate::model::{Command, Params, Throttle};

/// Something worth telling the ground station.
#[derive(Debug, Clone, PartialEq)]
pub enum FlightEvent {
    /// Armed.
    Armed,
    /// Disarmed, with the reason.
    Disarmed(&'static str),
    /// Mode changed.
    ModeChanged(Mode),
    /// Reached mission item `seq`.
    ItemReached(u16),
    /// Current mission item changed.
    CurrentItem(u16),
    /// Mission finished.
    MissionComplete,
    /// Touched down.
    Landed,
    /// A mission item was skipped.
    Skipped(u16, u16),
    /// A safety check acted (see [`super::safety`]).
    Alarm(super::safety::Alarm),
    /// Arming was refused by a pre-arm check (its reason, as ArduCopter words it).
    PreArm(&'static str),
}

/// Why a request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// Not allowed in the present state.
    #[error("denied in the present state")]
    Denied,
    /// Not possible now, may be later.
    #[error("temporarily rejected")]
    Temporary,
    /// A pre-arm check failed (`ARMING_CHECK`).
    #[error("PreArm: {0}")]
    PreArm(&'static str),
}

/// Manual input in STABILIZE: thrust fraction 0..1, gimbal roll/pitch and yaw as fractions −1..1
/// of their limits. `None` keeps the previous value of that axis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ManualInput {
    /// Thrust, fraction of `limits.thrust_max`.
    pub thrust: Option<f64>,
    /// Gimbal roll, fraction of the gimbal limit (+ rolls right).
    pub roll: Option<f64>,
    /// Gimbal pitch, fraction of the gimbal limit (+ pitches nose up).
    pub pitch: Option<f64>,
    /// Yaw torque, fraction of `controller.yaw_torque_max` (+ yaws right).
    pub yaw: Option<f64>,
}

impl ManualInput {
    /// Sets the fields present in `manual` (thrust, roll, pitch, yaw fractions), clamped to
    /// their ranges; non-finite values are ignored.
    pub fn merge_into(&self, manual: &mut [f64; 4]) {
        let fields = [
            (self.thrust, 0.0),
            (self.roll, -1.0),
            (self.pitch, -1.0),
            (self.yaw, -1.0),
        ];
        for (i, (v, lo)) in fields.iter().enumerate() {
            if let Some(x) = v.filter(|x| x.is_finite()) {
                manual[i] = x.clamp(*lo, 1.0);
            }
        }
    }
}

/// The actuator command of manual fractions (thrust, roll, pitch, yaw): thrust in N of
/// `limits.thrust_max`, yaw torque in N·m of `controller.yaw_torque_max`, gimbal angles in rad
/// of the gimbal limit.
pub fn manual_command(manual: &[f64; 4], p: &Params) -> Command {
    let g = p.gimbal_max_rad();
    Command {
        throttle: Throttle::Thrust {
            thrust_n: manual[0] * p.limits.thrust_max,
            yaw_torque_nm: manual[3] * p.controller.yaw_torque_max,
        },
        gimbal_rad: [manual[1] * g, manual[2] * g],
    }
}
