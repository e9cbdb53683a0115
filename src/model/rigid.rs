//! The 6-DOF rigid body (docs/ARCHITECTURE.md, "Frames and signs"): NED world frame, FRD body frame, quaternion
//! attitude body→NED, thrust through a two-axis gimbal acting `d` above the centre of mass.
//!
//! Its restriction to the North–Down plane with only the pitch gimbal active is the planar model
//! (planar x = North, y = −Down, θ = −pitch, ψ = gimbal pitch); a test checks this to 1e-9.

use nalgebra::{Quaternion, Vector3};

use super::integrator::{rk4_step, OdeState};
use super::params::Params;

/// Time constant with which the ground stops roll/pitch rotation of a vehicle resting on it, s.
pub(crate) const GROUND_SETTLE_S: f64 = 0.01;

/// Effective radius at which the feet's friction resists yaw on the ground, m.
pub(crate) const FEET_RADIUS_M: f64 = 0.1;

/// Rigid-body state. Field names carry frame and unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidState {
    /// Position of the centre of mass, NED from home, m (down = 0 is the ground).
    pub p_n: Vector3<f64>,
    /// Velocity, NED, m/s.
    pub v_n: Vector3<f64>,
    /// Attitude quaternion rotating body (FRD) vectors into NED (w, x, y, z).
    pub q_nb: Quaternion<f64>,
    /// Angular velocity, body FRD, rad/s.
    pub w_b: Vector3<f64>,
}

impl Default for RigidState {
    fn default() -> Self {
        RigidState {
            p_n: Vector3::zeros(),
            v_n: Vector3::zeros(),
            q_nb: Quaternion::identity(),
            w_b: Vector3::zeros(),
        }
    }
}

impl OdeState for RigidState {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        RigidState {
            p_n: self.p_n + k.p_n * h,
            v_n: self.v_n + k.v_n * h,
            q_nb: Quaternion::from(self.q_nb.coords + k.q_nb.coords * h),
            w_b: self.w_b + k.w_b * h,
        }
    }
}

impl RigidState {
    /// Euler angles (roll, pitch, yaw), rad, ZYX convention (as MAVLink ATTITUDE).
    pub fn euler(&self) -> (f64, f64, f64) {
        let r = rotation(&self.q_nb);
        let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
        let roll = r[(2, 1)].atan2(r[(2, 2)]);
        let yaw = r[(1, 0)].atan2(r[(0, 0)]);
        (roll, pitch, yaw)
    }

    /// Quaternion for Euler angles (roll, pitch, yaw), rad, ZYX.
    pub fn quat_from_euler(roll: f64, pitch: f64, yaw: f64) -> Quaternion<f64> {
        let (sr, cr) = (0.5 * roll).sin_cos();
        let (sp, cp) = (0.5 * pitch).sin_cos();
        let (sy, cy) = (0.5 * yaw).sin_cos();
        Quaternion::new(
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        )
    }
}

pub use super::quat::{quat_rate, renormalise, rotate_unit, rotation};

/// What the actuators deliver to the airframe during one step (held constant over the step).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AirframeInput {
    /// Total thrust of the rotor pair, N (≥ 0).
    pub thrust_n: f64,
    /// Gimbal roll angle, rad: positive tilts the thrust toward +y body (rolls the vehicle right).
    pub gimbal_roll: f64,
    /// Gimbal pitch angle, rad: positive tilts the thrust toward −x body (pitches the nose up);
    /// this is the thesis's ψ.
    pub gimbal_pitch: f64,
    /// Rotor reaction torque about the rotor axis, N·m; positive yaws the body right.
    pub rotor_torque_nm: f64,
}

/// External disturbances.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Disturbance {
    /// Force at the centre of mass, NED, N.
    pub force_n: Vector3<f64>,
    /// Torque, body FRD, N·m.
    pub torque_b: Vector3<f64>,
    /// Wind (air velocity), NED, m/s; drag acts on the velocity relative to it.
    pub wind_n: Vector3<f64>,
}

/// Constants of the rigid-body model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidModel {
    /// Mass, kg.
    pub m: f64,
    /// Principal inertia (xx, yy, zz), kg·m².
    pub inertia: Vector3<f64>,
    /// Thrust arm d, m.
    pub d: f64,
    /// Gravity, m/s².
    pub g: f64,
    /// Quadratic drag per NED axis, N/(m/s)².
    pub cd: f64,
    /// Yaw rotational drag coefficient, N·m/(rad/s)².
    pub cr: f64,
    /// Ground friction coefficient.
    pub mu: f64,
    /// Whether the ground (down = 0) pushes back.
    pub ground: bool,
}

/// Forces and torques that are constant over one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct BodyLoads {
    /// Thrust force, body FRD, N.
    pub f_b: Vector3<f64>,
    /// Actuator plus disturbance torque, body FRD, N·m.
    pub tau_b: Vector3<f64>,
    /// Disturbance force, NED, N.
    pub force_n: Vector3<f64>,
    /// Wind, NED, m/s.
    pub wind_n: Vector3<f64>,
    /// Reciprocal principal inertia, 1/(kg·m²).
    pub inv_inertia: Vector3<f64>,
    /// Reciprocal mass, 1/kg.
    pub inv_m: f64,
}

/// Derivative plus the contact force it implied (for the landed flag and the IMU).
#[derive(Debug, Clone, Copy)]
pub struct Evaluated {
    /// State derivative.
    pub deriv: RigidState,
    /// Ground normal force, N (≥ 0).
    pub normal_n: f64,
}

impl RigidModel {
    /// The model of a parameter set.
    pub fn new(p: &Params) -> Self {
        let v = &p.vehicle;
        RigidModel {
            m: v.mass,
            inertia: Vector3::new(v.inertia_xx, v.inertia_yy, v.inertia_zz),
            d: v.thrust_arm,
            g: v.gravity,
            cd: v.drag_coeff,
            cr: v.yaw_drag_coeff,
            mu: p.ground.friction,
            ground: true,
        }
    }

    /// Unit thrust direction in the body frame for gimbal angles (roll α, pitch β):
    /// `[−sin β, cos β·sin α, −cos β·cos α]`.
    #[inline]
    pub fn thrust_dir_b(gimbal_roll: f64, gimbal_pitch: f64) -> Vector3<f64> {
        let (sa, ca) = super::trig::sin_cos(gimbal_roll);
        let (sb, cb) = super::trig::sin_cos(gimbal_pitch);
        Vector3::new(-sb, cb * sa, -cb * ca)
    }

    /// Thrust force and the body torques of the actuators, body FRD (constant over a step).
    #[inline]
    pub fn body_loads(&self, u: &AirframeInput, w: &Disturbance) -> BodyLoads {
        let t_b = Self::thrust_dir_b(u.gimbal_roll, u.gimbal_pitch);
        let f_b = t_b * u.thrust_n;
        // Torque: r × F with r = (0, 0, −d) gives (d·Fy, −d·Fx, 0); rotor reaction along −t.
        let tau_b = Vector3::new(self.d * f_b.y, -self.d * f_b.x, 0.0) - t_b * u.rotor_torque_nm
            + w.torque_b;
        BodyLoads {
            f_b,
            tau_b,
            force_n: w.force_n,
            wind_n: w.wind_n,
            inv_inertia: Vector3::new(
                1.0 / self.inertia.x,
                1.0 / self.inertia.y,
                1.0 / self.inertia.z,
            ),
            inv_m: 1.0 / self.m,
        }
    }

    /// State derivative and ground normal force.
    #[inline]
    pub fn evaluate(&self, s: &RigidState, u: &AirframeInput, w: &Disturbance) -> Evaluated {
        self.evaluate_loads(s, &self.body_loads(u, w))
    }

    /// State derivative and ground normal force for precomputed loads.
    #[inline(always)]
    pub fn evaluate_loads(&self, s: &RigidState, l: &BodyLoads) -> Evaluated {
        let vr = s.v_n - l.wind_n;
        let drag = Vector3::new(vr.x * vr.x.abs(), vr.y * vr.y.abs(), vr.z * vr.z.abs()) * -self.cd;
        let mut f_n = rotate_unit(&s.q_nb, &l.f_b) + drag + l.force_n;
        f_n.z += self.m * self.g;
        let mut normal = 0.0;
        if self.ground && s.p_n.z >= 0.0 && s.v_n.z >= 0.0 && f_n.z > 0.0 {
            normal = f_n.z;
            f_n.z = 0.0;
            self.friction(&mut f_n, s, normal);
        }
        let iw = self.inertia.component_mul(&s.w_b);
        let mut w_dot = (l.tau_b - s.w_b.cross(&iw)).component_mul(&l.inv_inertia);
        w_dot.z -= self.cr * s.w_b.z * s.w_b.z.abs() * l.inv_inertia.z;
        if normal > 0.0 {
            // Resting on its feet, the ground takes the roll/pitch torques and stops tipping.
            w_dot.x = -s.w_b.x / GROUND_SETTLE_S;
            w_dot.y = -s.w_b.y / GROUND_SETTLE_S;
            // Coulomb friction of the feet against yaw, with stiction.
            let limit = self.mu * normal * FEET_RADIUS_M * l.inv_inertia.z;
            if s.w_b.z.abs() > 1e-3 {
                w_dot.z -= limit * s.w_b.z.signum();
            } else if w_dot.z.abs() <= limit {
                w_dot.z = -s.w_b.z / GROUND_SETTLE_S;
            } else {
                w_dot.z -= limit * w_dot.z.signum();
            }
        }
        Evaluated {
            deriv: RigidState {
                p_n: s.v_n,
                v_n: f_n * l.inv_m,
                q_nb: quat_rate(&s.q_nb, &s.w_b),
                w_b: w_dot,
            },
            normal_n: normal,
        }
    }

    /// Coulomb friction with stiction on the horizontal force while in contact.
    #[inline]
    fn friction(&self, f_n: &mut Vector3<f64>, s: &RigidState, normal: f64) {
        let limit = self.mu * normal;
        let vh = Vector3::new(s.v_n.x, s.v_n.y, 0.0);
        let speed = vh.norm();
        if speed > 1e-3 {
            *f_n -= vh * (limit / speed);
        } else {
            let fh = Vector3::new(f_n.x, f_n.y, 0.0);
            let mag = fh.norm();
            if mag <= limit {
                // Sticks: cancel the applied force and bleed off the residual creep.
                *f_n -= fh + vh * (self.m / GROUND_SETTLE_S);
            } else {
                *f_n -= fh * (limit / mag);
            }
        }
    }

    /// One RK4 step with inputs held; renormalises the quaternion and projects out of the ground.
    #[inline]
    pub fn step(&self, s: &RigidState, u: &AirframeInput, w: &Disturbance, dt: f64) -> RigidState {
        self.step_loads(s, &self.body_loads(u, w), dt)
    }

    /// [`RigidModel::step`] under loads already computed with [`RigidModel::body_loads`] (a
    /// caller that evaluates the end state under the same loads computes them once).
    #[inline]
    pub fn step_loads(&self, s: &RigidState, loads: &BodyLoads, dt: f64) -> RigidState {
        // Inlined into each stage, so the stage states stay in registers (through a called
        // closure they went through memory: 15 % of the step).
        let mut n = rk4_step(
            s,
            dt,
            #[inline(always)]
            |x| self.evaluate_loads(x, loads).deriv,
        );
        self.project(&mut n);
        n
    }

    /// What follows each RK4 step: the quaternion renormalised, and a body that sank into the
    /// ground put back on it, its downward speed stopped.
    #[inline]
    pub fn project(&self, n: &mut RigidState) {
        n.q_nb = renormalise(n.q_nb);
        if self.ground && n.p_n.z > 0.0 {
            n.p_n.z = 0.0;
            n.v_n.z = n.v_n.z.min(0.0);
        }
    }

    /// Specific force (what an accelerometer reads), body FRD, m/s²: `Rᵀ(a − g)`; at rest level
    /// this is `[0, 0, −g]`.
    pub fn specific_force_b(
        &self,
        s: &RigidState,
        u: &AirframeInput,
        w: &Disturbance,
    ) -> Vector3<f64> {
        let a = self.evaluate(s, u, w).deriv.v_n;
        rotation(&s.q_nb).transpose() * (a - Vector3::new(0.0, 0.0, self.g))
    }
}

#[cfg(test)]
impl RigidState {
    /// A fast-tumbling state 10 m up, for tests.
    pub(crate) fn tumbling() -> RigidState {
        RigidState {
            p_n: Vector3::new(0.0, 0.0, -10.0),
            v_n: Vector3::new(1.0, -0.5, 0.2),
            q_nb: RigidState::quat_from_euler(0.3, -0.2, 1.0),
            w_b: Vector3::new(2.0, -1.5, 3.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unnormalised_stage_rotation_keeps_rk4_fourth_order() {
        // Fast tumbling with tilted thrust: the error against a fine reference shrinks ~16× per
        // halving of the step, so skipping the per-stage normalisation costs no order.
        let m = RigidModel {
            ground: false,
            ..RigidModel::new(&Params::default())
        };
        let u = AirframeInput {
            thrust_n: 9.0,
            gimbal_roll: 0.2,
            gimbal_pitch: -0.3,
            rotor_torque_nm: 0.01,
        };
        let run = |dt: f64| {
            let mut s = RigidState::tumbling();
            for _ in 0..(0.5 / dt).round() as usize {
                s = m.step(&s, &u, &Disturbance::default(), dt);
            }
            s
        };
        let reference = run(1e-4);
        let err = |dt: f64| {
            let s = run(dt);
            (s.p_n - reference.p_n).norm() + (s.q_nb.coords - reference.q_nb.coords).norm()
        };
        let ratio = err(0.01) / err(0.005);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }
}
