//! Quaternion helpers of the rigid body, written out in scalars for the step's hot path:
//! the rotation body→NED, rotating a vector, renormalising, and the attitude rate. `q` is
//! (w, x, y, z), Hamilton convention, body→NED.

use nalgebra::{Matrix3, Quaternion, Vector3};

/// Rotation matrix body→NED of any non-zero quaternion (normalised implicitly).
#[inline]
pub fn rotation(q: &Quaternion<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let s = 2.0 / (w * w + x * x + y * y + z * z);
    Matrix3::new(
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )
}

/// `R(q)·v` for a unit quaternion `q` without forming `R`: `v + w·t + u × t` with `u = (x, y, z)`
/// and `t = 2u × v`, in scalars (about 30 operations against 45 for the matrix, and no division).
///
/// Off the unit sphere this is a smooth extension, not a normalised rotation. That is what the
/// RK4 stages want: their quaternions leave the sphere only by O(h²|ω|²) and the exact solution
/// never does, so any smooth extension keeps the method fourth order.
#[inline(always)]
pub fn rotate_unit(q: &Quaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let tx = 2.0 * (y * v.z - z * v.y);
    let ty = 2.0 * (z * v.x - x * v.z);
    let tz = 2.0 * (x * v.y - y * v.x);
    Vector3::new(
        v.x + w * tx + (y * tz - z * ty),
        v.y + w * ty + (z * tx - x * tz),
        v.z + w * tz + (x * ty - y * tx),
    )
}

/// `q / |q|`. For a quaternion that RK4 left within 1e-6 of unit length (`|q|² = 1 + ε`) by the
/// series `1/√(1 + ε) ≈ 1 − ε/2 + 3ε²/8` (error at most 3.2e-19, under rounding), without the square
/// root and division; exact otherwise.
#[inline]
pub fn renormalise(q: Quaternion<f64>) -> Quaternion<f64> {
    let e = q.norm_squared() - 1.0;
    if e.abs() < 1e-6 {
        q * (1.0 - e * (0.5 - 0.375 * e))
    } else {
        q / q.norm()
    }
}

/// Attitude rate `q̇ = ½ q ⊗ (0, ω)` for a body rate `ω`, rad/s, written out for the pure
/// quaternion (12 products instead of the general product's 16; the same bits).
#[inline]
pub fn quat_rate(q: &Quaternion<f64>, w_b: &Vector3<f64>) -> Quaternion<f64> {
    let (a, b, c) = (0.5 * w_b.x, 0.5 * w_b.y, 0.5 * w_b.z);
    Quaternion::new(
        -q.i * a - q.j * b - q.k * c,
        q.w * a + q.j * c - q.k * b,
        q.w * b - q.i * c + q.k * a,
        q.w * c + q.i * b - q.j * a,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rigid::RigidState;

    #[test]
    fn pure_quaternion_rate_is_the_general_product() {
        let s = RigidState::tumbling();
        let omega = Quaternion::new(0.0, s.w_b.x, s.w_b.y, s.w_b.z);
        assert_eq!(quat_rate(&s.q_nb, &s.w_b), (s.q_nb * omega) * 0.5);
    }

    #[test]
    fn rotate_unit_is_the_rotation_matrix_on_unit_quaternions() {
        let s = RigidState::tumbling();
        let v = Vector3::new(0.3, -1.2, 8.8);
        let e = rotate_unit(&s.q_nb, &v) - rotation(&s.q_nb) * v;
        assert!(e.norm() < 1e-14, "{e}");
    }

    #[test]
    fn renormalise_matches_the_exact_norm_near_and_far_from_unit() {
        for scale in [1.0 + 3e-7, 1.0 - 5e-7, 1.0 + 1e-12, 1.3, 0.2] {
            let q = RigidState::tumbling().q_nb * scale;
            let fast = renormalise(q);
            let exact = q / q.norm();
            assert!((fast.coords - exact.coords).norm() < 1e-15, "scale {scale}");
        }
    }
}
