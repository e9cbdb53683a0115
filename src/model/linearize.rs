//! Numerical linearisation: Jacobians `A = ∂f/∂x`, `B = ∂f/∂u` of `ẋ = f(x, u)` about a trim
//! point, by central differences.

use nalgebra::SMatrix;

/// Central-difference Jacobians of `f` at `(x0, u0)`. The step for each coordinate is
/// `1e-6·max(1, |value|)`; the result is accurate to about 1e-9 for smooth `f`.
pub fn jacobian<const N: usize, const M: usize>(
    f: impl Fn(&[f64; N], &[f64; M]) -> [f64; N],
    x0: &[f64; N],
    u0: &[f64; M],
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, M>) {
    let mut a = SMatrix::<f64, N, N>::zeros();
    let mut b = SMatrix::<f64, N, M>::zeros();
    for j in 0..N {
        let h = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x0, *x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp, u0), f(&xm, u0));
        for i in 0..N {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    for j in 0..M {
        let h = 1e-6 * u0[j].abs().max(1.0);
        let (mut up, mut um) = (*u0, *u0);
        up[j] += h;
        um[j] -= h;
        let (fp, fm) = (f(x0, &up), f(x0, &um));
        for i in 0..N {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (a, b)
}
