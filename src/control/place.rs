//! Pole placement.
//!
//! - [`place`]: robust multi-input pole placement by the Kautsky–Nichols–Van Dooren method 0, as
//!   MATLAB's `place` does it (J. Kautsky, N. K. Nichols, P. Van Dooren, "Robust pole assignment in
//!   linear state feedback", Int. J. Control 41(5), 1985). It chooses closed-loop eigenvectors
//!   that are as orthogonal as possible, and reports the condition number of their matrix.
//! - [`ackermann`]: single-input placement by Ackermann's formula `K = e_nᵀ·C⁻¹·φ(A)`.
//!
//! Both return `K` such that `eig(A − B K)` are the requested poles.

use nalgebra::DMatrix;

use super::analysis::{cond, rank};

/// Why a pole placement failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlaceError {
    /// Matrix dimensions do not agree.
    #[error("dimension mismatch: {0}")]
    Dimensions(String),
    /// The pair (A, B) is not controllable.
    #[error("(A, B) is not controllable (controllability rank {0})")]
    Uncontrollable(usize),
    /// A pole is repeated more often than B has inputs, or not finite.
    #[error("poles must be finite, real and each repeated at most rank(B) times")]
    BadPoles,
    /// A linear system was singular.
    #[error("singular matrix in {0}")]
    Singular(&'static str),
}

/// Result of a robust placement.
#[derive(Debug, Clone)]
pub struct Placement {
    /// The gain, m × n.
    pub k: DMatrix<f64>,
    /// Condition number of the closed-loop eigenvector matrix X (smaller is more robust).
    pub eigvec_cond: f64,
    /// KNV sweeps performed.
    pub sweeps: usize,
}

/// Orthonormal basis completion: Q (n × n) whose first columns span `m`'s columns.
fn full_q(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let mut aug = DMatrix::zeros(n, m.ncols() + n);
    aug.view_mut((0, 0), (n, m.ncols())).copy_from(m);
    aug.view_mut((0, m.ncols()), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    aug.qr().q()
}

/// Orthonormal basis (n × k) of the null space of `m` (r × n), k = n − rank.
fn null_space(m: &DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let n = m.ncols();
    let mut sq = DMatrix::zeros(n.max(m.nrows()), n);
    sq.view_mut((0, 0), (m.nrows(), n)).copy_from(m);
    let svd = sq.svd(false, true);
    let vt = svd.v_t.expect("requested V");
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    let mut out = DMatrix::zeros(n, k);
    for (c, &i) in idx.iter().take(k).enumerate() {
        out.set_column(c, &vt.row(i).transpose());
    }
    out
}

/// Robust pole placement (KNV method 0) for real poles; `max_sweeps` bounds the iteration
/// (MATLAB stops after 5; 0 keeps the initial eigenvectors).
pub fn place(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[f64],
    max_sweeps: usize,
) -> Result<Placement, PlaceError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || poles.len() != n {
        return Err(PlaceError::Dimensions(format!(
            "A {}x{}, B {}x{}, {} poles",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols(),
            poles.len()
        )));
    }
    let r = rank(&super::analysis::ctrb(a, b));
    if r < n {
        return Err(PlaceError::Uncontrollable(r));
    }
    let rb = rank(b);
    for p in poles {
        if !p.is_finite() || poles.iter().filter(|q| (*q - p).abs() < 1e-12).count() > rb {
            return Err(PlaceError::BadPoles);
        }
    }
    // B = [U0 U1] [Z; 0].
    let q = full_q(b);
    let u0 = q.columns(0, m).into_owned();
    let u1 = q.columns(m, n - m).into_owned();
    let z = u0.transpose() * b;
    // S_j: basis of N(U1ᵀ (A − λ_j I)), n × m.
    let s: Vec<DMatrix<f64>> = poles
        .iter()
        .map(|&l| {
            let shifted = a - DMatrix::identity(n, n) * l;
            null_space(&(u1.transpose() * shifted), m)
        })
        .collect();
    let mut x = DMatrix::zeros(n, n);
    for (j, sj) in s.iter().enumerate() {
        // Deterministic start that mixes every direction of S_j (a start inside one invariant
        // subspace can be a fixed point of the sweep).
        let v = sj.column_sum();
        let v = if v.norm() > 1e-12 {
            v.normalize()
        } else {
            sj.column(0).into_owned()
        };
        x.set_column(j, &v);
    }
    let mut sweeps = 0;
    let mut last = cond(&x);
    for _ in 0..max_sweeps {
        for (j, sj) in s.iter().enumerate() {
            let others = x.clone().remove_column(j);
            let y = full_q(&others).column(n - 1).into_owned();
            let proj = sj * (sj.transpose() * &y);
            let norm = proj.norm();
            if norm > 1e-14 {
                x.set_column(j, &(proj / norm));
            }
        }
        sweeps += 1;
        let c = cond(&x);
        if (last - c).abs() <= 1e-12 * c {
            break;
        }
        last = c;
    }
    let xi = x
        .clone()
        .try_inverse()
        .ok_or(PlaceError::Singular("eigenvector matrix"))?;
    let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(poles));
    let acl = &x * lam * xi;
    let zi = z.try_inverse().ok_or(PlaceError::Singular("Z"))?;
    let k = zi * u0.transpose() * (a - acl);
    Ok(Placement {
        k,
        eigvec_cond: cond(&x),
        sweeps,
    })
}

/// Single-input pole placement by Ackermann's formula (any real or conjugate-paired poles given
/// by their real characteristic polynomial; here real poles).
pub fn ackermann(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[f64],
) -> Result<DMatrix<f64>, PlaceError> {
    let n = a.nrows();
    if b.ncols() != 1 || b.nrows() != n || poles.len() != n {
        return Err(PlaceError::Dimensions(
            "ackermann needs n×n A, n×1 B, n poles".into(),
        ));
    }
    let c = super::analysis::ctrb(a, b);
    let ci = c
        .clone()
        .try_inverse()
        .ok_or(PlaceError::Uncontrollable(rank(&c)))?;
    // φ(A) = Π (A − p_i I)
    let mut phi = DMatrix::identity(n, n);
    for p in poles {
        phi *= a - DMatrix::identity(n, n) * *p;
    }
    let mut en = DMatrix::zeros(1, n);
    en[(0, n - 1)] = 1.0;
    Ok(en * ci * phi)
}
