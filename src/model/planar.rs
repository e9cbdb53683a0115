//! The thesis's planar model (its eqs 3.9–3.11 and Appendix C), in the sign convention whose Jacobian at
//! hover equals Appendix C's A and B.
//!
//! State `x = [x, ẋ, y, ẏ, θ, θ̇]`: x horizontal (m), y up (m), θ body tilt (rad, positive tilts the
//! top toward +x). Inputs `u = [Ft, ψ]`: total thrust (N) and gimbal angle (rad, positive tilts the
//! thrust toward −x relative to the body).
//!
//! ```text
//! ẍ = ( Ft·sin(θ − ψ) − c_d·ẋ|ẋ| + Fx ) / m
//! ÿ = ( Ft·cos(θ − ψ) − c_d·ẏ|ẏ| − m g + Fy + N ) / m
//! θ̈ = ( −Ft·d·sin(ψ) + τ ) / I
//! ```
//! `N ≥ 0` is the ground's normal force: at y = 0 it cancels any net downward force, and the step
//! projects the state so that the vehicle never sinks below y = 0.

use super::integrator::rk4_step;
use super::params::Params;

/// Planar state `[x, ẋ, y, ẏ, θ, θ̇]` in m, m/s, m, m/s, rad, rad/s.
pub type PlanarState = [f64; 6];

/// Disturbances on the planar vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanarDisturbance {
    /// Horizontal force, N (+x).
    pub fx: f64,
    /// Vertical force, N (+y, up).
    pub fy: f64,
    /// Torque, N·m (+θ).
    pub tau: f64,
}

/// The planar model's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarModel {
    /// Mass, kg.
    pub m: f64,
    /// Gravity, m/s².
    pub g: f64,
    /// Thrust arm d, m.
    pub d: f64,
    /// Pitch inertia I, kg·m².
    pub inertia: f64,
    /// Quadratic drag c_d, N/(m/s)².
    pub cd: f64,
    /// Whether the ground at y = 0 pushes back.
    pub ground: bool,
    /// Thrust limits [0, max], N.
    pub thrust_max: f64,
    /// Gimbal limit, rad.
    pub gimbal_max: f64,
}

impl PlanarModel {
    /// The planar model of a parameter set (pitch-plane inertia `inertia_yy`).
    pub fn new(p: &Params) -> Self {
        PlanarModel {
            m: p.vehicle.mass,
            g: p.vehicle.gravity,
            d: p.vehicle.thrust_arm,
            inertia: p.vehicle.inertia_yy,
            cd: p.vehicle.drag_coeff,
            ground: true,
            thrust_max: p.limits.thrust_max,
            gimbal_max: p.gimbal_max_rad(),
        }
    }

    /// Clamps `[Ft, ψ]` to the input limits (0 ≤ Ft ≤ max, |ψ| ≤ max).
    #[inline]
    pub fn saturate(&self, u: [f64; 2]) -> [f64; 2] {
        [
            clamp_finite(u[0], 0.0, self.thrust_max),
            clamp_finite(u[1], -self.gimbal_max, self.gimbal_max),
        ]
    }

    /// State derivative for inputs `u = [Ft, ψ]` (used as given: saturate first if wanted).
    #[inline]
    pub fn derivative(&self, x: &PlanarState, u: [f64; 2], w: &PlanarDisturbance) -> PlanarState {
        let pitch_torque = -u[0] * self.d * super::trig::sin_cos(u[1]).0 + w.tau;
        self.derivative_with(x, u, pitch_torque, w)
    }

    /// The derivative with the (step-constant) pitch torque `−Ft·d·sin ψ + τ` precomputed.
    #[inline(always)]
    fn derivative_with(
        &self,
        x: &PlanarState,
        u: [f64; 2],
        torque: f64,
        w: &PlanarDisturbance,
    ) -> PlanarState {
        let [_, vx, y, vy, th, om] = *x;
        let [ft, psi] = u;
        let (sa, ca) = super::trig::sin_cos(th - psi);
        let fx = ft * sa - self.cd * vx * vx.abs() + w.fx;
        let mut fy = ft * ca - self.cd * vy * vy.abs() - self.m * self.g + w.fy;
        if self.ground && y <= 0.0 && vy <= 0.0 && fy < 0.0 {
            fy = 0.0; // normal force cancels the net downward force
        }
        // One division for the step: the four inlined stages share 1/m.
        let inv_m = 1.0 / self.m;
        [vx, fx * inv_m, vy, fy * inv_m, om, torque / self.inertia]
    }

    /// One RK4 step of `dt` s with inputs held, then the ground projection.
    #[inline(always)]
    pub fn step(
        &self,
        x: &PlanarState,
        u: [f64; 2],
        w: &PlanarDisturbance,
        dt: f64,
    ) -> PlanarState {
        let torque = -u[0] * self.d * super::trig::sin_cos(u[1]).0 + w.tau;
        let mut n = rk4_step(
            x,
            dt,
            #[inline(always)]
            |s| self.derivative_with(s, u, torque, w),
        );
        if self.ground && n[2] < 0.0 {
            n[2] = 0.0;
            n[3] = n[3].max(0.0);
        }
        n
    }
}

impl PlanarModel {
    /// One RK4 step of `dt` s with the input re-evaluated at every stage, `u = law(stage
    /// state)` saturated (a continuous-time controller), then the ground projection. Returns
    /// the new state and the input at the start of the step.
    pub fn step_continuous(
        &self,
        x: &PlanarState,
        law: impl Fn(&PlanarState) -> [f64; 2],
        w: &PlanarDisturbance,
        dt: f64,
    ) -> (PlanarState, [f64; 2]) {
        let u0 = self.saturate(law(x));
        let mut n = rk4_step(x, dt, |s| {
            let u = self.saturate(law(s));
            self.derivative(s, u, w)
        });
        if self.ground && n[2] < 0.0 {
            n[2] = 0.0;
            n[3] = n[3].max(0.0);
        }
        (n, u0)
    }
}

/// Clamps to `[lo, hi]`, mapping NaN to `lo` so that no non-finite input reaches the model.
#[inline]
pub fn clamp_finite(v: f64, lo: f64, hi: f64) -> f64 {
    if v.is_nan() {
        lo.max(0.0f64.min(hi))
    } else {
        v.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::linearize::jacobian;

    fn model() -> PlanarModel {
        PlanarModel::new(&Params::default())
    }

    #[test]
    fn jacobian_at_hover_equals_appendix_c() {
        let m = model();
        let free = PlanarModel { ground: false, ..m };
        let u0 = [m.m * m.g, 0.0];
        let (a, b) = jacobian::<6, 2>(
            |x, u| free.derivative(x, *u, &PlanarDisturbance::default()),
            &[0.0; 6],
            &u0,
        );
        let g = 9.81;
        let mut a_ref = [[0.0; 6]; 6];
        a_ref[0][1] = 1.0;
        a_ref[1][4] = g;
        a_ref[2][3] = 1.0;
        a_ref[4][5] = 1.0;
        let b_ref = [
            [0.0, 0.0],
            [0.0, -g],
            [0.0, 0.0],
            [1.0 / 0.9, 0.0],
            [0.0, 0.0],
            [0.0, -0.9 * g * 0.14 / 0.00856],
        ];
        for i in 0..6 {
            for j in 0..6 {
                assert!(
                    (a[(i, j)] - a_ref[i][j]).abs() < 1e-6,
                    "A[{i}][{j}] = {}",
                    a[(i, j)]
                );
            }
            for j in 0..2 {
                assert!(
                    (b[(i, j)] - b_ref[i][j]).abs() < 1e-6,
                    "B[{i}][{j}] = {}",
                    b[(i, j)]
                );
            }
        }
    }

    #[test]
    fn hover_trim_stays_put() {
        let m = model();
        let mut x = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0];
        for _ in 0..10_000 {
            x = m.step(&x, [m.m * m.g, 0.0], &PlanarDisturbance::default(), 1e-3);
        }
        assert!(x
            .iter()
            .zip([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
            .all(|(a, b)| (a - b).abs() < 1e-9));
    }

    #[test]
    fn ground_holds_and_tilt_moves_toward_plus_x() {
        let m = model();
        let mut x = [0.0; 6];
        for _ in 0..1000 {
            x = m.step(&x, [0.0, 0.0], &PlanarDisturbance::default(), 1e-3);
        }
        assert_eq!(x[2], 0.0);
        // θ > 0 with hover thrust accelerates toward +x; ψ > 0 drives θ negative.
        let d = m.derivative(
            &[0.0, 0.0, 5.0, 0.0, 0.1, 0.0],
            [8.829, 0.0],
            &Default::default(),
        );
        assert!(d[1] > 0.0);
        let d = m.derivative(
            &[0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
            [8.829, 0.1],
            &Default::default(),
        );
        assert!(d[5] < 0.0 && d[1] < 0.0);
    }

    #[test]
    fn saturation_clamps_and_kills_nan() {
        let m = model();
        assert_eq!(m.saturate([30.0, 1.0]), [18.0, 14f64.to_radians()]);
        assert_eq!(m.saturate([f64::NAN, f64::NAN]), [0.0, 0.0]);
    }
}
