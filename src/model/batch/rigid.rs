//! The rigid body's RK4 step in lanes: [`RigidModel::evaluate_loads`] and
//! [`crate::model::integrator::rk4_step`] written over [`F`] lanes, operation for operation in
//! the scalar code's order, so that lane `i` gets the bits `RigidModel::step_loads` (before its
//! projection) gives vehicle `i`. The ground-contact branch becomes masks: it is computed only
//! when some lane touches the ground, for all lanes, and each lane takes its own side.

use nalgebra::{Quaternion, Vector3};

use super::lanes::{columns, Mask, Real, Q, V3};
use crate::model::rigid::{BodyLoads, RigidModel, RigidState, FEET_RADIUS_M, GROUND_SETTLE_S};

/// [`Real::LANES`] rigid-body states (or their derivatives): NED position and velocity, attitude
/// body→NED, FRD body rates.
#[derive(Debug, Clone, Copy)]
pub struct Body<R: Real> {
    /// Position, NED, m.
    pub p: V3<R>,
    /// Velocity, NED, m/s.
    pub v: V3<R>,
    /// Attitude body→NED.
    pub q: Q<R>,
    /// Body rates, FRD, rad/s.
    pub w: V3<R>,
}

/// [`Real::LANES`] models' constants and the loads of their step.
#[derive(Clone, Copy)]
pub struct Setup<R: Real> {
    m: R,
    g: R,
    cd: R,
    cr: R,
    mu: R,
    ground: R::Mask,
    inertia: V3<R>,
    f_b: V3<R>,
    tau_b: V3<R>,
    force_n: V3<R>,
    wind_n: V3<R>,
    inv_inertia: V3<R>,
    inv_m: R,
}

#[inline(always)]
fn lanes<T, R: Real>(xs: &[T], f: impl Fn(&T) -> f64) -> R {
    R::from_fn(|i| f(&xs[i]))
}

#[inline(always)]
fn v3<T, R: Real>(xs: &[T], f: impl Fn(&T) -> Vector3<f64>) -> V3<R> {
    V3 {
        x: lanes(xs, |t| f(t).x),
        y: lanes(xs, |t| f(t).y),
        z: lanes(xs, |t| f(t).z),
    }
}

/// Lane `i`'s model and state.
pub type Bodies<'a> = [(&'a RigidModel, &'a RigidState)];

impl<R: Real> Setup<R> {
    /// The lanes of [`Real::LANES`] models under their loads.
    #[inline(always)]
    pub fn gather(body: &Bodies<'_>, loads: &[BodyLoads]) -> Self {
        let model = |f: fn(&RigidModel) -> f64| R::from_fn(|i| f(body[i].0));
        let ground: R = model(|m| f64::from(u8::from(m.ground)));
        let inertia = V3 {
            x: model(|m| m.inertia.x),
            y: model(|m| m.inertia.y),
            z: model(|m| m.inertia.z),
        };
        Setup {
            m: model(|m| m.m),
            g: model(|m| m.g),
            cd: model(|m| m.cd),
            cr: model(|m| m.cr),
            mu: model(|m| m.mu),
            ground: ground.gt(R::splat(0.0)),
            inertia,
            f_b: v3(loads, |l| l.f_b),
            tau_b: v3(loads, |l| l.tau_b),
            force_n: v3(loads, |l| l.force_n),
            wind_n: v3(loads, |l| l.wind_n),
            inv_inertia: v3(loads, |l| l.inv_inertia),
            inv_m: lanes(loads, |l| l.inv_m),
        }
    }
}

impl<R: Real> Body<R> {
    /// The lanes of [`Real::LANES`] states.
    #[inline(always)]
    pub fn gather(body: &Bodies<'_>) -> Self {
        let s = |f: fn(&RigidState) -> f64| R::from_fn(|i| f(body[i].1));
        Body {
            p: V3 {
                x: s(|s| s.p_n.x),
                y: s(|s| s.p_n.y),
                z: s(|s| s.p_n.z),
            },
            v: V3 {
                x: s(|s| s.v_n.x),
                y: s(|s| s.v_n.y),
                z: s(|s| s.v_n.z),
            },
            q: Q {
                w: s(|s| s.q_nb.w),
                i: s(|s| s.q_nb.i),
                j: s(|s| s.q_nb.j),
                k: s(|s| s.q_nb.k),
            },
            w: V3 {
                x: s(|s| s.w_b.x),
                y: s(|s| s.w_b.y),
                z: s(|s| s.w_b.z),
            },
        }
    }

    /// Every lane as a state, into `out` (at least [`Real::LANES`] places).
    #[inline(always)]
    pub fn write(&self, out: &mut [RigidState]) {
        let a = columns([
            self.p.x, self.p.y, self.p.z, self.v.x, self.v.y, self.v.z, self.q.w, self.q.i,
            self.q.j, self.q.k, self.w.x, self.w.y, self.w.z,
        ]);
        for (i, s) in out.iter_mut().enumerate().take(R::LANES) {
            let c = |k: usize| a[k][i];
            *s = RigidState {
                p_n: Vector3::new(c(0), c(1), c(2)),
                v_n: Vector3::new(c(3), c(4), c(5)),
                q_nb: Quaternion::new(c(6), c(7), c(8), c(9)),
                w_b: Vector3::new(c(10), c(11), c(12)),
            };
        }
    }

    #[inline(always)]
    fn add_scaled(&self, k: &Self, h: R) -> Self {
        Body {
            p: self.p.add_scaled(k.p, h),
            v: self.v.add_scaled(k.v, h),
            q: self.q.add_scaled(k.q, h),
            w: self.w.add_scaled(k.w, h),
        }
    }
}

/// The state derivative ([`RigidModel::evaluate_loads`]'s `deriv`) in lanes.
#[inline(always)]
pub fn evaluate<R: Real>(c: &Setup<R>, s: &Body<R>) -> Body<R> {
    let zero = R::splat(0.0);
    let vr = s.v.minus(c.wind_n);
    let drag = V3 {
        x: vr.x * vr.x.abs(),
        y: vr.y * vr.y.abs(),
        z: vr.z * vr.z.abs(),
    }
    .scale(-c.cd);
    let mut f_n = s.q.rotate_unit(c.f_b).plus(drag).plus(c.force_n);
    f_n.z = f_n.z + c.m * c.g;
    let contact = c
        .ground
        .and(s.p.z.ge(zero))
        .and(s.v.z.ge(zero))
        .and(f_n.z.gt(zero));
    let iw = c.inertia.times(s.w);
    let mut w_dot = c.tau_b.minus(s.w.cross(iw)).times(c.inv_inertia);
    w_dot.z = w_dot.z - c.cr * s.w.z * s.w.z.abs() * c.inv_inertia.z;
    if contact.any() {
        let normal = R::select(contact, f_n.z, zero);
        let pressed = friction(c, s, V3 { z: zero, ..f_n }, normal);
        f_n = V3 {
            x: R::select(contact, pressed.x, f_n.x),
            y: R::select(contact, pressed.y, f_n.y),
            z: R::select(contact, pressed.z, f_n.z),
        };
        let held = held_rates(c, s, w_dot, normal);
        w_dot = V3 {
            x: R::select(contact, held.x, w_dot.x),
            y: R::select(contact, held.y, w_dot.y),
            z: R::select(contact, held.z, w_dot.z),
        };
    }
    Body {
        p: s.v,
        v: f_n.scale(c.inv_m),
        q: s.q.rate(s.w),
        w: w_dot,
    }
}

/// The scalar model's Coulomb friction with stiction on a pressed body, every lane.
#[inline(always)]
fn friction<R: Real>(c: &Setup<R>, s: &Body<R>, f_n: V3<R>, normal: R) -> V3<R> {
    let zero = R::splat(0.0);
    let limit = c.mu * normal;
    let vh = V3 { z: zero, ..s.v };
    let speed = vh.norm();
    let sliding = f_n.minus(vh.scale(limit / speed));
    let fh = V3 { z: zero, ..f_n };
    let mag = fh.norm();
    let stuck = f_n.minus(fh.plus(vh.scale(c.m / R::splat(GROUND_SETTLE_S))));
    let slipping = f_n.minus(fh.scale(limit / mag));
    let moving = speed.gt(R::splat(1e-3));
    let sticks = mag.le(limit);
    let pick = |a: R, b: R, d: R| R::select(moving, a, R::select(sticks, b, d));
    V3 {
        x: pick(sliding.x, stuck.x, slipping.x),
        y: pick(sliding.y, stuck.y, slipping.y),
        z: pick(sliding.z, stuck.z, slipping.z),
    }
}

/// The scalar model's body rates held by the feet on the ground, every lane.
#[inline(always)]
fn held_rates<R: Real>(c: &Setup<R>, s: &Body<R>, w_dot: V3<R>, normal: R) -> V3<R> {
    let settle = R::splat(GROUND_SETTLE_S);
    let limit = c.mu * normal * R::splat(FEET_RADIUS_M) * c.inv_inertia.z;
    let turning = s.w.z.abs().gt(R::splat(1e-3));
    let sticks = w_dot.z.abs().le(limit);
    let z = R::select(
        turning,
        w_dot.z - limit * s.w.z.signum(),
        R::select(sticks, -s.w.z / settle, w_dot.z - limit * w_dot.z.signum()),
    );
    V3 {
        x: -s.w.x / settle,
        y: -s.w.y / settle,
        z,
    }
}

/// One RK4 step of `dt` s per lane under the loads of `c` ([`rk4_step`]'s combination).
///
/// [`rk4_step`]: crate::model::integrator::rk4_step
#[inline(always)]
pub fn rk4<R: Real>(c: &Setup<R>, x: &Body<R>, dt: R) -> Body<R> {
    let half = R::splat(0.5) * dt;
    let k1 = evaluate(c, x);
    let k2 = evaluate(c, &x.add_scaled(&k1, half));
    let k3 = evaluate(c, &x.add_scaled(&k2, half));
    let k4 = evaluate(c, &x.add_scaled(&k3, dt));
    let (two, one) = (R::splat(2.0), R::splat(1.0));
    let sum = k1
        .add_scaled(&k2, two)
        .add_scaled(&k3, two)
        .add_scaled(&k4, one);
    x.add_scaled(&sum, dt / R::splat(6.0))
}

/// [`Real::LANES`] rigid bodies' RK4 steps, not yet renormalised nor projected out of the
/// ground, into `out`; every slice holds at least [`Real::LANES`] items.
#[inline(always)]
pub fn step<R: Real>(body: &Bodies<'_>, loads: &[BodyLoads], dt: &[f64], out: &mut [RigidState]) {
    let c = Setup::<R>::gather(body, loads);
    let next = rk4(&c, &Body::gather(body), R::from_fn(|i| dt[i]));
    next.write(out);
}
