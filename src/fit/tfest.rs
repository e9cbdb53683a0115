//! Transfer-function estimation from a sampled input and output, as MATLAB's `tfest` does it:
//! an output-error model `y = B(s)/A(s)·u + e` with n poles and m zeros, started from rest.
//!
//! 1. **Initialisation** by iterated prefiltered least squares: with a guess A₀, both signals
//!    are filtered by `s^j/A₀(s)`, the linear equation `A·y = B·u` is solved for A and B by
//!    least squares, and A₀ ← A (the continuous-time Steiglitz–McBride iteration, which is
//!    SRIVC without its instruments). Unstable roots of the filter are reflected into the left
//!    half plane. Several starting bandwidths are tried.
//! 2. **Refinement** of the output error by Levenberg–Marquardt (the `levenberg-marquardt`
//!    crate, MINPACK's method) over the denominator's real factors `s² + α·s + β` (and one
//!    `s + γ` when n is odd), with the numerator solved by linear least squares at every step
//!    (variable projection: for a given A the output is linear in B).
//!
//! The model that fits the estimation data best is kept. Its poles are what the data says:
//! an unstable or non-minimum-phase result is reported as such, never forced.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{Complex, DMatrix, DVector, Dyn, Owned};
use serde::Serialize;

use super::factors::{factors, from_factors, poly_from_roots};
use super::order::{fit_percent, Order};
use super::tf::{basis, regressor, TransferFunction};
use super::FitError;

/// One estimated model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TfEstimate {
    /// The order asked for.
    pub order: Order,
    /// The model.
    pub tf: TransferFunction,
    /// Fit on the estimation data, % (MATLAB's measure).
    pub estimation_fit: f64,
}

/// Fewest samples per free coefficient accepted.
const SAMPLES_PER_PARAMETER: usize = 10;

/// Refuses signals no model can be estimated from.
pub fn check_signals(u: &[f64], y: &[f64], dt: f64, order: Order) -> Result<(), FitError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(FitError::Argument(format!(
            "sample time {dt} s: expected > 0"
        )));
    }
    let need = SAMPLES_PER_PARAMETER * order.parameters();
    if u.len() < need {
        return Err(FitError::IllPosed(format!(
            "orders above what the data supports: {order} has {} coefficients, which needs at least {need} samples ({} given)",
            order.parameters(),
            u.len()
        )));
    }
    for (name, s) in [("input", u), ("output", y)] {
        let lo = s.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(FitError::IllPosed(format!(
                "the {name} has non-finite values"
            )));
        }
        if lo == hi {
            return Err(FitError::IllPosed(format!(
                "the {name} is constant ({lo}): nothing excites the dynamics"
            )));
        }
    }
    Ok(())
}

/// Estimates a model of `order` from input `u` and output `y` sampled every `dt` s.
pub fn estimate(u: &[f64], y: &[f64], dt: f64, order: Order) -> Result<TfEstimate, FitError> {
    check_signals(u, y, dt, order)?;
    let n = order.poles;
    let span = u.len() as f64 * dt;
    let mut best: Option<(f64, TransferFunction)> = None;
    for i in 0..STARTS {
        // Starting bandwidths log-spaced from 20 cycles over the record to a quarter of the
        // sample rate, rad/s.
        let (lo, hi) = (20.0 / span, 0.5 / dt);
        let lambda = lo * (hi / lo).powf(i as f64 / (STARTS - 1) as f64);
        let mut den = poly_from_roots(&vec![Complex::new(-lambda, 0.0); n]);
        for _ in 0..PREFILTER_ITERATIONS {
            match prefiltered_ls(&den, u, y, dt, order.zeros) {
                Some(next) => den = next,
                None => break,
            }
        }
        let problem = Projection::new(u, y, dt, order.zeros, factors(&den));
        let (solved, _) = LevenbergMarquardt::new()
            .with_patience(200)
            .minimize(problem);
        let den = solved.den();
        if let Some((num, yhat)) = project(&den, u, y, dt, order.zeros) {
            let fit = fit_percent(y, &yhat);
            if fit.is_finite() && best.as_ref().is_none_or(|(f, _)| fit > *f) {
                best = Some((fit, TransferFunction { num, den }));
            }
        }
    }
    let Some((estimation_fit, tf)) = best else {
        return Err(FitError::IllPosed(format!(
            "no {order} model could be fitted: every start diverged"
        )));
    };
    Ok(TfEstimate {
        order,
        tf,
        estimation_fit,
    })
}

/// Starting bandwidths tried.
const STARTS: usize = 5;
/// Prefiltered least-squares iterations per start.
const PREFILTER_ITERATIONS: usize = 20;

/// Least squares with each column scaled to unit norm, through the SVD with a rank tolerance;
/// `None` when a column is zero or not finite.
fn solve_ls(mut x: DMatrix<f64>, y: &DVector<f64>) -> Option<DVector<f64>> {
    let mut norms = Vec::with_capacity(x.ncols());
    for mut c in x.column_iter_mut() {
        let s = c.norm();
        if !(s.is_finite() && s > 0.0) {
            return None;
        }
        c /= s;
        norms.push(s);
    }
    let svd = x.svd(true, true);
    let tol = 1e-12 * svd.singular_values.max();
    let mut b = svd.solve(y, tol).ok()?;
    for (v, s) in b.iter_mut().zip(&norms) {
        *v /= s;
    }
    b.iter().all(|v| v.is_finite()).then_some(b)
}

/// The numerator that best fits `y` for denominator `den`, and the model's output.
fn project(den: &[f64], u: &[f64], y: &[f64], dt: f64, m: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let x = basis(den, u, dt)?;
    let reg = DMatrix::from_fn(u.len(), m + 1, |k, j| regressor(&x, den, u, k, j));
    let b = solve_ls(reg.clone(), &DVector::from_column_slice(y))?;
    let yhat = (&reg * &b).iter().copied().collect();
    Some((b.iter().rev().copied().collect(), yhat))
}

/// One prefiltered least-squares step: the stabilised new denominator, highest power first.
fn prefiltered_ls(den: &[f64], u: &[f64], y: &[f64], dt: f64, m: usize) -> Option<Vec<f64>> {
    let n = den.len() - 1;
    let xu = basis(den, u, dt)?;
    let xy = basis(den, y, dt)?;
    // s^n·y/A = −Σ a_i·s^i·y/A + Σ b_j·s^j·u/A.
    let rows = u.len();
    let reg = DMatrix::from_fn(rows, n + m + 1, |k, j| {
        if j < n {
            -xy[k * n + j]
        } else {
            regressor(&xu, den, u, k, j - n)
        }
    });
    let target = DVector::from_fn(rows, |k, _| regressor(&xy, den, y, k, n));
    let theta = solve_ls(reg, &target)?;
    let mut next = vec![1.0];
    next.extend((0..n).rev().map(|i| theta[i]));
    let r: Vec<Complex<f64>> = crate::model::sysid::roots(&next)
        .into_iter()
        .map(|z| {
            if z.re > 0.0 {
                Complex::new(-z.re, z.im)
            } else {
                z
            }
        })
        .collect();
    let stable = poly_from_roots(&r);
    stable.iter().all(|v| v.is_finite()).then_some(stable)
}

/// The output-error problem over the denominator's factors, the numerator projected out.
struct Projection<'a> {
    u: &'a [f64],
    y: &'a [f64],
    dt: f64,
    m: usize,
    theta: DVector<f64>,
    scale: Vec<f64>,
    /// Residuals given when the model diverges: the output itself, tenfold.
    penalty: DVector<f64>,
}

impl<'a> Projection<'a> {
    fn new(u: &'a [f64], y: &'a [f64], dt: f64, m: usize, theta: Vec<f64>) -> Self {
        let scale = theta.iter().map(|v| v.abs().max(1e-300)).collect();
        Projection {
            u,
            y,
            dt,
            m,
            theta: DVector::from_vec(theta),
            scale,
            penalty: DVector::from_iterator(y.len(), y.iter().map(|v| 10.0 * v.abs() + 1.0)),
        }
    }

    fn den(&self) -> Vec<f64> {
        from_factors(self.theta.as_slice(), self.theta.len())
    }

    fn residuals_at(&self, theta: &[f64]) -> DVector<f64> {
        let den = from_factors(theta, theta.len());
        match project(&den, self.u, self.y, self.dt, self.m) {
            Some((_, yhat)) => {
                DVector::from_iterator(self.y.len(), self.y.iter().zip(&yhat).map(|(a, b)| a - b))
            }
            None => self.penalty.clone(),
        }
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Projection<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.theta.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.residuals_at(self.theta.as_slice()))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        // Forward differences, each step relative to the parameter's size.
        let r0 = self.residuals_at(self.theta.as_slice());
        let mut j = DMatrix::zeros(self.y.len(), self.theta.len());
        let mut t = self.theta.as_slice().to_vec();
        for i in 0..t.len() {
            let h = 1e-7 * t[i].abs().max(1e-3 * self.scale[i]);
            let keep = t[i];
            t[i] = keep + h;
            let r = self.residuals_at(&t);
            t[i] = keep;
            j.set_column(i, &((r - &r0) / h));
        }
        Some(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_from_a_noiseless_step_train() {
        // H = 3/(s² + 0.8 s + 4), excited by a square wave.
        let truth = TransferFunction {
            num: vec![3.0],
            den: vec![1.0, 0.8, 4.0],
        };
        let dt = 0.05;
        let u: Vec<f64> = (0..2000)
            .map(|k| if (k / 150) % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let y = truth.simulate(&u, dt);
        let e = estimate(&u, &y, dt, Order { poles: 2, zeros: 0 }).unwrap();
        assert!(e.estimation_fit > 99.9, "{}", e.estimation_fit);
        for (a, b) in e.tf.den.iter().zip(&truth.den) {
            assert!((a - b).abs() < 1e-4, "{:?}", e.tf);
        }
    }

    #[test]
    fn constant_input_and_short_records_are_refused() {
        let u = vec![1.0; 100];
        let y: Vec<f64> = (0..100).map(f64::from).collect();
        let e = estimate(&u, &y, 0.1, Order { poles: 1, zeros: 0 }).unwrap_err();
        assert!(e.to_string().contains("input is constant"), "{e}");
        let e = estimate(&y[..30], &y[..30], 0.1, Order { poles: 2, zeros: 1 }).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("orders above what the data supports"),
            "{e}"
        );
    }
}
