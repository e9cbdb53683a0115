//! The actuators' loads on the body ([`RigidModel::body_loads`]) in lanes: the thrust
//! direction from the gimbal angles by the sine and cosine kernels of [`crate::model::trig`],
//! operation for operation, the force, the torques and the reciprocals of mass and inertia.
//! A lane whose gimbal angle lies beyond the kernels' range (|x| ≳ π/4, or not finite: the
//! actuators clamp the gimbal well inside it) sends the whole group to the scalar code.

use nalgebra::Vector3;

use super::lanes::{columns, Mask, Real, V3};
use crate::model::rigid::{AirframeInput, BodyLoads, Disturbance, RigidModel};
use crate::model::trig::{kernel_limit, tiny_limit, C, S};

/// `(sin x, cos x)` in every lane, as [`crate::model::trig::sin_cos`] gives each; `None` when
/// some lane is beyond the kernels' range.
#[inline(always)]
pub fn sin_cos<R: Real>(x: R) -> Option<(R, R)> {
    let ax = x.abs();
    if !ax.lt(R::splat(kernel_limit())).all() {
        return None;
    }
    let k = R::splat;
    let z = x * x;
    let w = z * z;
    let r = k(S[1]) + z * (k(S[2]) + z * k(S[3])) + z * w * (k(S[4]) + z * k(S[5]));
    let sin = x + z * x * (k(S[0]) + z * r);
    let r = z * (k(C[0]) + z * (k(C[1]) + z * k(C[2])))
        + w * w * (k(C[3]) + z * (k(C[4]) + z * k(C[5])));
    let hz = k(0.5) * z;
    let one_minus = k(1.0) - hz;
    let cos = one_minus + (((k(1.0) - one_minus) - hz) + z * r);
    // |x| < 2⁻²⁷·√2: sin x = x (keeping the sign of −0), cos x = 1.
    let tiny = ax.lt(k(tiny_limit()));
    Some((R::select(tiny, x, sin), R::select(tiny, k(1.0), cos)))
}

/// [`RigidModel::body_loads`] of lane `i`'s model under its actuators' output `u[i]` and its
/// disturbance `w[i]`, into `out[i]`; false (and nothing written) when a gimbal angle is
/// beyond the sine kernels' range.
#[inline(always)]
pub fn body_loads<R: Real>(
    model: &[&RigidModel],
    u: &[AirframeInput],
    w: &[Disturbance],
    out: &mut [BodyLoads],
) -> bool {
    let Some((sa, ca)) = sin_cos(R::from_fn(|i| u[i].gimbal_roll)) else {
        return false;
    };
    let Some((sb, cb)) = sin_cos(R::from_fn(|i| u[i].gimbal_pitch)) else {
        return false;
    };
    let t_b = V3 {
        x: -sb,
        y: cb * sa,
        z: -cb * ca,
    };
    let f_b = t_b.scale(R::from_fn(|i| u[i].thrust_n));
    let d = R::from_fn(|i| model[i].d);
    let rt = R::from_fn(|i| u[i].rotor_torque_nm);
    let tq = |f: fn(&Vector3<f64>) -> f64| R::from_fn(|i| f(&w[i].torque_b));
    // (d·Fy, −d·Fx, 0) − t·τ_rotor + τ_disturbance, in the scalar code's order.
    let tau_b = V3 {
        x: (d * f_b.y - t_b.x * rt) + tq(|v| v.x),
        y: (-d * f_b.x - t_b.y * rt) + tq(|v| v.y),
        z: (R::splat(0.0) - t_b.z * rt) + tq(|v| v.z),
    };
    let one = R::splat(1.0);
    let inv = |f: fn(&RigidModel) -> f64| one / R::from_fn(|i| f(model[i]));
    let inv_inertia = V3 {
        x: inv(|m| m.inertia.x),
        y: inv(|m| m.inertia.y),
        z: inv(|m| m.inertia.z),
    };
    let inv_m = inv(|m| m.m);
    let a = columns([
        f_b.x,
        f_b.y,
        f_b.z,
        tau_b.x,
        tau_b.y,
        tau_b.z,
        inv_inertia.x,
        inv_inertia.y,
        inv_inertia.z,
        inv_m,
    ]);
    for (i, l) in out.iter_mut().enumerate().take(R::LANES) {
        let c = |k: usize| a[k][i];
        *l = BodyLoads {
            f_b: Vector3::new(c(0), c(1), c(2)),
            tau_b: Vector3::new(c(3), c(4), c(5)),
            force_n: w[i].force_n,
            wind_n: w[i].wind_n,
            inv_inertia: Vector3::new(c(6), c(7), c(8)),
            inv_m: c(9),
        };
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::trig;

    /// The lanes' sine and cosine of `xs` against the scalar ones, bit for bit.
    fn same<R: Real>(xs: &[f64]) {
        for pair in xs.chunks(R::LANES) {
            let x = R::from_fn(|i| pair[i % pair.len()]);
            let Some((s, c)) = sin_cos(x) else {
                let inside = |x: &f64| x.abs() < trig::kernel_limit();
                assert!(!pair.iter().all(inside));
                continue;
            };
            let (mut so, mut co) = ([0.0; 8], [0.0; 8]);
            s.write(&mut so);
            c.write(&mut co);
            for (i, x) in pair.iter().enumerate() {
                let (ts, tc) = trig::sin_cos(*x);
                assert_eq!(so[i].to_bits(), ts.to_bits(), "sin {x:e}");
                assert_eq!(co[i].to_bits(), tc.to_bits(), "cos {x:e}");
            }
        }
    }

    #[test]
    fn the_lanes_sines_are_the_scalar_ones_to_the_bit() {
        let mut xs = vec![0.0, -0.0, 1e-300, -5e-324, 1e-9, -1.05e-8, 1.06e-8, 2e-8];
        xs.extend((-7_850..=7_850).map(|i| f64::from(i) * 1e-4));
        let limit = trig::kernel_limit();
        xs.extend([limit.next_down(), -limit.next_down(), 0.3]);
        same::<f64>(&xs);
        #[cfg(target_arch = "x86_64")]
        same::<super::super::x86::X2>(&xs);
        // A lane at or beyond the limit, or NaN, sends the group to the scalar code.
        for bad in [limit, -limit, 1.0, f64::NAN, f64::INFINITY] {
            assert!(sin_cos::<f64>(bad).is_none(), "{bad}");
        }
    }
}
