//! Controllability, observability, ranks and eigenvalues of linear systems.

use nalgebra::{Complex, DMatrix};

/// Controllability matrix `[B, AB, …, A^(n−1)B]` (n × n·m).
pub fn ctrb(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let m = b.ncols();
    let mut out = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for k in 0..n {
        out.view_mut((0, k * m), (n, m)).copy_from(&blk);
        blk = a * &blk;
    }
    out
}

/// Observability matrix `[C; CA; …; CA^(n−1)]` (n·p × n).
pub fn obsv(a: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    ctrb(&a.transpose(), &c.transpose()).transpose()
}

/// Numerical rank: singular values above `max(rows, cols)·ε·σ_max` (MATLAB's default tolerance).
pub fn rank(m: &DMatrix<f64>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    let tol = m.nrows().max(m.ncols()) as f64 * f64::EPSILON * smax;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Eigenvalues of a real square matrix, sorted by real part then imaginary part.
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = m.clone().complex_eigenvalues().iter().cloned().collect();
    ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    ev
}

/// Largest distance from each requested (real) pole to the nearest eigenvalue.
pub fn pole_error(eigs: &[Complex<f64>], poles: &[f64]) -> f64 {
    poles
        .iter()
        .map(|p| {
            eigs.iter()
                .map(|e| (e - Complex::new(*p, 0.0)).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// 2-norm condition number σ_max/σ_min.
pub fn cond(m: &DMatrix<f64>) -> f64 {
    let sv = m.clone().svd(false, false).singular_values;
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    let smin = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    smax / smin
}
