//! State feedback `u = u_eq − K (x − x_ref)` with saturation.
//!
//! - [`PlanarController`]: exactly the thesis's controller on the planar model.
//! - [`Controller6`]: the same planar design applied in both vertical planes of the 6-DOF vehicle
//!   (the heading-aligned forward–up and right–up planes), plus a yaw hold from the rotor-speed
//!   difference. In the forward plane planar x = forward, θ = −pitch, ψ = gimbal pitch; in the
//!   right plane planar x = right, θ = +roll, ψ = −gimbal roll. The thrust is `m g` minus the
//!   Ft row applied to the shared vertical error and to each plane's horizontal/tilt error, so a
//!   flight confined to the heading plane is commanded exactly as the planar controller would.
//!   The Ft row's x/θ entries and the ψ row's y entries (zero in the block design, non-zero in
//!   the thesis's MATLAB K) have no rotation-invariant 3-D form: the first act per heading plane,
//!   the second in the forward plane only. With the block design the controller is symmetric.

use nalgebra::Vector3;

use super::gains::Gain;
use crate::model::planar::clamp_finite;
use crate::model::{Command, Params, PlanarState, RigidState, Throttle};

/// The thesis's planar state feedback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarController {
    /// Gain, rows (Ft, ψ).
    pub k: Gain,
    /// Equilibrium thrust m g, N.
    pub hover: f64,
    /// Thrust limit, N.
    pub thrust_max: f64,
    /// Gimbal limit, rad.
    pub gimbal_max: f64,
}

impl PlanarController {
    /// The controller for `k` on the vehicle `p`.
    pub fn new(k: Gain, p: &Params) -> Self {
        PlanarController {
            k,
            hover: p.hover_thrust(),
            thrust_max: p.limits.thrust_max,
            gimbal_max: p.gimbal_max_rad(),
        }
    }

    /// Saturated `[Ft, ψ]` for state `x` and reference `x_ref`.
    #[inline(always)]
    pub fn control(&self, x: &PlanarState, x_ref: &PlanarState) -> [f64; 2] {
        let mut u = [self.hover, 0.0];
        for (row, ur) in u.iter_mut().enumerate() {
            for j in 0..6 {
                *ur -= self.k[(row, j)] * (x[j] - x_ref[j]);
            }
        }
        [
            clamp_finite(u[0], 0.0, self.thrust_max),
            clamp_finite(u[1], -self.gimbal_max, self.gimbal_max),
        ]
    }
}

/// What the 6-DOF controller tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Position, NED from home, m.
    pub pos_n: Vector3<f64>,
    /// Velocity feed-forward, NED, m/s.
    pub vel_n: Vector3<f64>,
    /// Acceleration feed-forward, NED, m/s² (sets the thrust and the reference tilt).
    pub acc_n: Vector3<f64>,
    /// Jerk feed-forward, NED, m/s³ (sets the reference tilt rate).
    pub jerk_n: Vector3<f64>,
    /// Heading, rad (0 = North, positive clockwise seen from above).
    pub yaw: f64,
}

impl Setpoint {
    /// Hold a position with zero velocity.
    pub fn hold(pos_n: Vector3<f64>, yaw: f64) -> Self {
        Setpoint {
            pos_n,
            vel_n: Vector3::zeros(),
            acc_n: Vector3::zeros(),
            jerk_n: Vector3::zeros(),
            yaw,
        }
    }
}

/// The thesis design in both vertical planes, plus yaw hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller6 {
    /// The planar controller applied per plane.
    pub planar: PlanarController,
    /// Yaw P gain, N·m/rad.
    pub yaw_kp: f64,
    /// Yaw D gain, N·m/(rad/s).
    pub yaw_kd: f64,
    /// Yaw torque limit, N·m.
    pub yaw_torque_max: f64,
    /// Gravity, m/s².
    pub gravity: f64,
}

/// Wraps an angle to [−π, π): `(a + π) mod 2π − π`.
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let s = a + PI;
    // The remainder of a value already in [0, 2π) is that value, bit for bit (`-0.0`
    // included): only an angle outside pays for the division.
    let t = if (0.0..TAU).contains(&s) {
        s
    } else {
        s.rem_euclid(TAU)
    };
    t - PI
}

impl Controller6 {
    /// The controller for gain `k` on vehicle `p`.
    pub fn new(k: Gain, p: &Params) -> Self {
        let c = &p.controller;
        Controller6 {
            planar: PlanarController::new(k, p),
            yaw_kp: c.yaw_kp,
            yaw_kd: c.yaw_kd,
            yaw_torque_max: c.yaw_torque_max,
            gravity: p.vehicle.gravity,
        }
    }

    /// The actuator command for state `s` and setpoint `sp`: `u = u_ff − K (x − x_ref)` per
    /// heading plane. With no acceleration or jerk in `sp` (the thesis's step responses),
    /// `u_ff` is hover thrust and `x_ref` has no tilt: the thesis's state feedback exactly.
    /// Otherwise the reference acceleration `a` (NED) sets the thrust `m·|a − g|` and the
    /// reference tilt of each plane (`atan(a_plane / (g − a_down))`, the planar model being
    /// differentially flat in position), and the jerk its rate.
    #[inline]
    pub fn control(&self, s: &RigidState, sp: &Setpoint) -> Command {
        let (roll, pitch, yaw) = s.euler();
        let (sy, cy) = yaw.sin_cos();
        let dp = s.p_n - sp.pos_n;
        let dv = s.v_n - sp.vel_n;
        let fwd = |v: &Vector3<f64>| cy * v.x + sy * v.y;
        let right = |v: &Vector3<f64>| -sy * v.x + cy * v.y;
        let ey = [-dp.z, -dv.z];
        let (hover, tilt_f, rate_f, tilt_r, rate_r) =
            if sp.acc_n == Vector3::zeros() && sp.jerk_n == Vector3::zeros() {
                (self.planar.hover, 0.0, 0.0, 0.0, 0.0)
            } else {
                let g = self.gravity;
                let lift = (g - sp.acc_n.z).max(0.1 * g);
                let (af, ar) = (fwd(&sp.acc_n), right(&sp.acc_n));
                let scale = (af * af + ar * ar + lift * lift).sqrt() / g;
                (
                    self.planar.hover * scale,
                    (af / lift).atan(),
                    fwd(&sp.jerk_n) / lift,
                    (ar / lift).atan(),
                    right(&sp.jerk_n) / lift,
                )
            };
        let e_f = [fwd(&dp), fwd(&dv), -pitch - tilt_f, -s.w_b.y - rate_f];
        let e_r = [right(&dp), right(&dv), roll - tilt_r, s.w_b.x - rate_r];
        let k = &self.planar.k;
        let row_y = |r: usize| k[(r, 2)] * ey[0] + k[(r, 3)] * ey[1];
        let row_xt = |r: usize, e: &[f64; 4]| {
            k[(r, 0)] * e[0] + k[(r, 1)] * e[1] + k[(r, 4)] * e[2] + k[(r, 5)] * e[3]
        };
        let thrust = hover - row_y(0) - row_xt(0, &e_f) - row_xt(0, &e_r);
        let psi_f = -row_y(1) - row_xt(1, &e_f);
        // The ψ row's y entries (zero in the block design, ~3e-7 in MATLAB's K) have no natural
        // 3-D direction; they act in the heading plane only, like the planar controller.
        let psi_r = -row_xt(1, &e_r);
        let g = self.planar.gimbal_max;
        let yaw_tq = self.yaw_kp * wrap_pi(sp.yaw - yaw) - self.yaw_kd * s.w_b.z;
        Command {
            throttle: Throttle::Thrust {
                thrust_n: clamp_finite(thrust, 0.0, self.planar.thrust_max),
                yaw_torque_nm: clamp_finite(yaw_tq, -self.yaw_torque_max, self.yaw_torque_max),
            },
            gimbal_rad: [clamp_finite(-psi_r, -g, g), clamp_finite(psi_f, -g, g)],
        }
    }
}

impl Controller6 {
    /// The inner loop alone: thrust `thrust_n` N as given, the gimbal from the tilt and rate
    /// rows of K toward roll `roll` and pitch `pitch` (rad), and yaw toward `yaw` (rad) by the
    /// yaw PD. With the vehicle at the targets and at rest this is the hover command of
    /// [`Controller6::control`].
    pub fn attitude(
        &self,
        s: &RigidState,
        thrust_n: f64,
        roll: f64,
        pitch: f64,
        yaw: f64,
    ) -> Command {
        let (r, p, y) = s.euler();
        let k = &self.planar.k;
        let row = |e_tilt: f64, e_rate: f64| k[(1, 4)] * e_tilt + k[(1, 5)] * e_rate;
        let psi_f = -row(-p + pitch, -s.w_b.y);
        let psi_r = -row(r - roll, s.w_b.x);
        let g = self.planar.gimbal_max;
        let yaw_tq = self.yaw_kp * wrap_pi(yaw - y) - self.yaw_kd * s.w_b.z;
        Command {
            throttle: Throttle::Thrust {
                thrust_n: clamp_finite(thrust_n, 0.0, self.planar.thrust_max),
                yaw_torque_nm: clamp_finite(yaw_tq, -self.yaw_torque_max, self.yaw_torque_max),
            },
            gimbal_rad: [clamp_finite(-psi_r, -g, g), clamp_finite(psi_f, -g, g)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_pi;

    #[test]
    fn the_inner_loop_at_its_targets_is_the_full_loop_at_hover() {
        use super::{Controller6, Setpoint};
        use crate::model::{Params, RigidState};
        let p = Params::default();
        let c = Controller6::new(crate::control::gains::thesis_matlab(), &p);
        let s = RigidState {
            p_n: nalgebra::Vector3::new(1.0, 2.0, -5.0),
            v_n: nalgebra::Vector3::zeros(),
            q_nb: RigidState::quat_from_euler(0.02, -0.03, 0.3),
            w_b: nalgebra::Vector3::new(0.1, -0.05, 0.02),
        };
        let full = c.control(&s, &Setpoint::hold(s.p_n, 0.3));
        let (r, pch, _) = s.euler();
        let inner = c.attitude(&s, c.planar.hover, 0.0, 0.0, 0.3);
        // Position and velocity errors are zero except the body rates and tilt: same gimbal.
        assert!((full.gimbal_rad[0] - inner.gimbal_rad[0]).abs() < 1e-12);
        assert!((full.gimbal_rad[1] - inner.gimbal_rad[1]).abs() < 1e-12);
        // At its targets only the rate terms act.
        let level = c.attitude(&s, c.planar.hover, r, pch, 0.3);
        let k = c.planar.k;
        assert!((level.gimbal_rad[1] - k[(1, 5)] * s.w_b.y).abs() < 1e-12);
        assert!((level.gimbal_rad[0] - k[(1, 5)] * s.w_b.x).abs() < 1e-12);
    }
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    /// The wrap as the remainder alone computes it.
    fn by_remainder(a: f64) -> f64 {
        (a + PI).rem_euclid(TAU) - PI
    }

    proptest! {
        #[test]
        fn the_wrap_is_the_remainder_bit_for_bit(a in -20.0f64..20.0, bits in any::<u64>()) {
            for x in [a, f64::from_bits(bits)] {
                prop_assert_eq!(wrap_pi(x).to_bits(), by_remainder(x).to_bits(), "{}", x);
            }
        }
    }

    #[test]
    fn the_edges_of_the_fast_path_wrap_as_the_remainder() {
        for x in [
            -PI,
            PI,
            TAU - PI,
            -0.0,
            0.0,
            -PI - 1e-300,
            PI - f64::EPSILON,
            3.0 * PI,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert_eq!(wrap_pi(x).to_bits(), by_remainder(x).to_bits(), "{x}");
        }
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }
}
