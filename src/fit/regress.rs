//! Ordinary least squares `y ≈ X·β` without an intercept (the thesis's regressions pass through
//! the origin), with each coefficient's standard error and 95 % interval from Student's t with
//! n − p degrees of freedom, and the residuals' mean and largest size and R².

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use super::FitError;

/// A fitted coefficient in the unit of its regressor's coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coefficient {
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub se: f64,
    /// The 95 % confidence interval (low, high).
    pub ci95: (f64, f64),
}

impl Coefficient {
    /// Whether `x` lies in the 95 % interval.
    pub fn covers(&self, x: f64) -> bool {
        self.ci95.0 <= x && x <= self.ci95.1
    }

    /// The coefficient multiplied by `k` (a change of unit or of basis).
    pub fn scaled(&self, k: f64) -> Coefficient {
        let (a, b) = (self.ci95.0 * k, self.ci95.1 * k);
        Coefficient {
            value: self.value * k,
            se: self.se * k.abs(),
            ci95: (a.min(b), a.max(b)),
        }
    }
}

/// What the fit leaves over, in the unit of y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Residuals {
    /// Mean of |y − ŷ|.
    pub mean_abs: f64,
    /// Largest |y − ŷ|.
    pub max_abs: f64,
    /// Root mean square of y − ŷ.
    pub rms: f64,
    /// 1 − Σ(y − ŷ)² / Σ(y − ȳ)² (the centred R², comparable across models with and without
    /// a linear term).
    pub r2: f64,
}

impl Residuals {
    /// The residuals of `fitted` against `y`.
    pub fn of(y: &[f64], fitted: &[f64]) -> Residuals {
        let n = y.len().max(1) as f64;
        let mean = y.iter().sum::<f64>() / n;
        let (mut sum_abs, mut max_abs, mut rss, mut tss) = (0.0, 0.0f64, 0.0, 0.0);
        for (a, b) in y.iter().zip(fitted) {
            let r = a - b;
            sum_abs += r.abs();
            max_abs = max_abs.max(r.abs());
            rss += r * r;
            tss += (a - mean) * (a - mean);
        }
        Residuals {
            mean_abs: sum_abs / n,
            max_abs,
            rms: (rss / n).sqrt(),
            r2: if tss > 0.0 { 1.0 - rss / tss } else { f64::NAN },
        }
    }
}

/// Largest ratio of the scaled regressors' singular values accepted.
const MAX_CONDITION: f64 = 1e10;

/// Fits `y ≈ Σ_j β_j·columns[j]`. Refuses fewer than p + 2 points, a constant y, and
/// regressors that are (nearly) proportional to each other. `names` name the regressors in the
/// refusals.
pub fn least_squares(
    columns: &[Vec<f64>],
    y: &[f64],
    names: &[&str],
) -> Result<(Vec<Coefficient>, Vec<f64>), FitError> {
    let (n, p) = (y.len(), columns.len());
    if n < p + 2 {
        return Err(FitError::IllPosed(format!(
            "too few points: {n} rows for {p} coefficient{} (need at least {})",
            if p == 1 { "" } else { "s" },
            p + 2
        )));
    }
    // Scale each column to unit norm so the condition number measures only their angle.
    let norms: Vec<f64> = columns
        .iter()
        .map(|c| c.iter().map(|v| v * v).sum::<f64>().sqrt())
        .collect();
    if let Some(j) = norms.iter().position(|s| *s == 0.0) {
        return Err(FitError::IllPosed(format!(
            "the regressor {} is zero at every point",
            names[j]
        )));
    }
    let x = DMatrix::from_fn(n, p, |i, j| columns[j][i] / norms[j]);
    let svd = x.clone().svd(true, true);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    if smin <= 0.0 || smax / smin > MAX_CONDITION {
        return Err(FitError::IllPosed(format!(
            "ill-conditioned: the regressors {} are nearly proportional over these speeds (condition {:.1e})",
            names.join(" and "),
            smax / smin.max(f64::MIN_POSITIVE)
        )));
    }
    let yv = DVector::from_column_slice(y);
    let beta = svd
        .solve(&yv, 0.0)
        .map_err(|e| FitError::IllPosed(format!("least squares failed: {e}")))?;
    let fitted = &x * &beta;
    let rss: f64 = (&yv - &fitted).iter().map(|r| r * r).sum();
    let dof = (n - p) as f64;
    let s2 = rss / dof;
    // cov(β) = s²·V·Σ⁻²·Vᵀ for the scaled columns.
    let v_t = svd.v_t.as_ref().expect("V computed");
    let t = StudentsT::new(0.0, 1.0, dof)
        .map_err(|e| FitError::IllPosed(format!("t distribution: {e}")))?
        .inverse_cdf(0.975);
    let coefs = (0..p)
        .map(|j| {
            let var: f64 = (0..p)
                .map(|k| (v_t[(k, j)] / svd.singular_values[k]).powi(2))
                .sum::<f64>()
                * s2;
            let (value, se) = (beta[j] / norms[j], var.sqrt() / norms[j]);
            Coefficient {
                value,
                se,
                ci95: (value - t * se, value + t * se),
            }
        })
        .collect();
    Ok((coefs, fitted.iter().copied().collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_and_textbook_interval() {
        // y = 2x exactly: zero error, zero width.
        let x: Vec<f64> = (1..=5).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        let (c, f) = least_squares(std::slice::from_ref(&x), &y, &["x"]).unwrap();
        assert!((c[0].value - 2.0).abs() < 1e-14 && c[0].se < 1e-14);
        assert!((f[4] - 10.0).abs() < 1e-12);
        // y = (1, 2, 2, 5, 5) on x = 1..5: β = Σxy/Σx² = 56/55, s² = rss/4,
        // se = sqrt(s²/55), t(0.975, 4) = 2.776445.
        let y = [1.0, 2.0, 2.0, 5.0, 5.0];
        let (c, _) = least_squares(std::slice::from_ref(&x), &y, &["x"]).unwrap();
        let b = 56.0 / 55.0;
        let rss: f64 = x.iter().zip(&y).map(|(a, v)| (v - b * a).powi(2)).sum();
        let se = (rss / 4.0 / 55.0).sqrt();
        assert!((c[0].value - b).abs() < 1e-14);
        assert!((c[0].se - se).abs() < 1e-14);
        assert!((c[0].ci95.1 - (b + 2.776445 * se)).abs() < 1e-5);
    }

    #[test]
    fn refusals() {
        let x = vec![1.0, 2.0];
        assert!(least_squares(std::slice::from_ref(&x), &[1.0, 2.0], &["x"]).is_err());
        let a: Vec<f64> = (1..10).map(f64::from).collect();
        let b: Vec<f64> = a.iter().map(|v| 3.0 * v).collect();
        let y = a.clone();
        let e = least_squares(&[a, b], &y, &["a", "b"]).unwrap_err();
        assert!(e.to_string().starts_with("ill-conditioned"), "{e}");
    }
}
