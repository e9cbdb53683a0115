//! Guidance: a reference point ("carrot") that moves toward the goal at limited speed, so the
//! linear state feedback is only ever asked to correct small errors (the thesis notes its authority
//! fails far from the linearisation point). The carrot's own velocity is fed forward.

use nalgebra::Vector3;

use crate::control::Setpoint;

/// Speed limits of the reference, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Horizontal speed.
    pub horizontal: f64,
    /// Climb speed.
    pub up: f64,
    /// Descent speed.
    pub down: f64,
    /// Descent speed when landing.
    pub land: f64,
}

impl Default for Limits {
    /// 3 m/s horizontal, 1.5 m/s up, 1 m/s down and when landing.
    fn default() -> Self {
        Limits {
            horizontal: 3.0,
            up: 1.5,
            down: 1.0,
            land: 1.0,
        }
    }
}

/// Moves `reference` one step of `dt` s toward `goal` within `lim`; sets its velocity feed-forward.
pub fn advance(reference: &mut Setpoint, goal: &Setpoint, lim: &Limits, dt: f64) {
    let d = goal.pos_n - reference.pos_n;
    let dh = Vector3::new(d.x, d.y, 0.0);
    let h = dh.norm();
    let max_h = lim.horizontal * dt;
    let step_h = if h > max_h { dh * (max_h / h) } else { dh };
    let max_v = if d.z < 0.0 {
        lim.up * dt
    } else {
        lim.down * dt
    };
    let step_v = d.z.clamp(-max_v, max_v);
    let step = Vector3::new(step_h.x, step_h.y, step_v);
    reference.pos_n += step;
    reference.vel_n = step / dt;
    reference.yaw = goal.yaw;
}
