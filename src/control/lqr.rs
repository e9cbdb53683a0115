//! Linear–quadratic regulator: `K = R⁻¹BᵀP` with P the stabilising solution of the continuous
//! algebraic Riccati equation `AᵀP + PA − PBR⁻¹BᵀP + Q = 0`.
//!
//! Solved by Newton–Kleinman iteration (D. L. Kleinman, "On an iterative technique for Riccati
//! equation computations", IEEE Trans. Automatic Control 13(1), 1968): from a stabilising gain
//! `K₀`, repeat `(A − BKᵢ)ᵀPᵢ + Pᵢ(A − BKᵢ) = −(Q + KᵢᵀRKᵢ)`, `Kᵢ₊₁ = R⁻¹BᵀPᵢ`. Each Lyapunov
//! equation is solved exactly through its Kronecker form. Convergence is quadratic.

use nalgebra::DMatrix;

use super::place::PlaceError;

/// LQR result.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// Gain, m × n.
    pub k: DMatrix<f64>,
    /// Riccati solution, n × n, symmetric positive definite.
    pub p: DMatrix<f64>,
    /// Frobenius norm of the Riccati residual at P.
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
}

/// Solves `AᵀX + XA = −W` for X (A n × n).
pub fn lyapunov(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>, PlaceError> {
    let n = a.nrows();
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let big = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -nalgebra::DVector::from_column_slice(w.as_slice());
    let v = big
        .lu()
        .solve(&rhs)
        .ok_or(PlaceError::Singular("Lyapunov equation"))?;
    let x = DMatrix::from_column_slice(n, n, v.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// The Riccati residual `AᵀP + PA − PBR⁻¹BᵀP + Q`.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> DMatrix<f64> {
    let ri = r
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::zeros(r.nrows(), r.ncols()));
    a.transpose() * p + p * a - p * b * ri * b.transpose() * p + q
}

/// LQR gain from a stabilising initial gain `k0` (for example a pole-placement gain).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    k0: &DMatrix<f64>,
) -> Result<Lqr, PlaceError> {
    let ri = r.clone().try_inverse().ok_or(PlaceError::Singular("R"))?;
    let mut k = k0.clone();
    let mut p_prev: Option<DMatrix<f64>> = None;
    for it in 1..=100 {
        let ak = a - b * &k;
        let w = q + k.transpose() * r * &k;
        let p = lyapunov(&ak, &w)?;
        k = &ri * b.transpose() * &p;
        if let Some(prev) = &p_prev {
            if (&p - prev).norm() <= 1e-14 * p.norm() {
                let residual = riccati_residual(a, b, q, r, &p).norm();
                return Ok(Lqr {
                    k,
                    p,
                    residual,
                    iterations: it,
                });
            }
        }
        p_prev = Some(p);
    }
    let p = p_prev.expect("at least one iteration");
    let residual = riccati_residual(a, b, q, r, &p).norm();
    Ok(Lqr {
        k,
        p,
        residual,
        iterations: 100,
    })
}
