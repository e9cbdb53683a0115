//! A continuous-time transfer function `H(s) = B(s)/A(s)` from one signal to another (rotor
//! speed in rpm → thrust in N in the thesis's eq 4.4), its poles, zeros, DC gain and stability,
//! and its response to a sampled input from rest.
//!
//! The input is taken as linear between samples (a first-order hold), which suits the smooth
//! signals of a test stand: the state-space form below is discretised exactly for that input by
//! one matrix exponential.

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use crate::model::sysid::roots;

/// `H(s) = (b_m s^m + … + b_0) / (s^n + a_{n−1} s^{n−1} + … + a_0)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferFunction {
    /// Numerator coefficients, highest power first (`m + 1` of them).
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first, monic (`n + 1` of them, `den[0] = 1`).
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// Number of poles n.
    pub fn poles_count(&self) -> usize {
        self.den.len() - 1
    }

    /// Number of zeros m.
    pub fn zeros_count(&self) -> usize {
        self.num.len() - 1
    }

    /// The roots of the denominator, sorted by real then imaginary part.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        roots(&self.den)
    }

    /// The roots of the numerator (none when it is a constant or zero).
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        match self.num.iter().position(|c| *c != 0.0) {
            Some(k) if k + 1 < self.num.len() => {
                let lead = self.num[k];
                let monic: Vec<f64> = self.num[k..].iter().map(|c| c / lead).collect();
                roots(&monic)
            }
            _ => Vec::new(),
        }
    }

    /// H(0): the steady output per unit of steady input (infinite with a pole at the origin).
    pub fn dc_gain(&self) -> f64 {
        self.num[self.num.len() - 1] / self.den[self.den.len() - 1]
    }

    /// Whether every pole lies in the open left half plane.
    pub fn is_stable(&self) -> bool {
        self.poles().iter().all(|p| p.re < 0.0)
    }

    /// Whether every zero lies in the open left half plane.
    pub fn is_minimum_phase(&self) -> bool {
        self.zeros().iter().all(|z| z.re < 0.0)
    }

    /// The response to `u` sampled every `dt` s, starting from rest (zero state).
    pub fn simulate(&self, u: &[f64], dt: f64) -> Vec<f64> {
        let x = basis(&self.den, u, dt);
        output(&x, &self.den, &self.num, u)
    }
}

/// Largest size a state may reach before the response counts as diverged.
const DIVERGED: f64 = 1e150;

/// The signals `s^j·u/A(s)`, j = 0 … n − 1, for `u` sampled every `dt` s from rest: the states
/// of A's controllable canonical form, one row per sample (N × n, row-major). `den` is monic,
/// highest power first. `None` if the response diverges past 1e150.
pub fn basis(den: &[f64], u: &[f64], dt: f64) -> Option<Vec<f64>> {
    let n = den.len() - 1;
    let a: Vec<f64> = den[1..].iter().rev().copied().collect(); // a_0 … a_{n−1}
                                                                // exp of [[A·dt, B·dt, 0], [0, 0, 1], [0, 0, 0]] = [[Φ, Γ₁, Γ₂], …]: for u linear between
                                                                // samples, x_{k+1} = Φ·x_k + Γ₁·u_k + Γ₂·(u_{k+1} − u_k).
    let mut m = DMatrix::<f64>::zeros(n + 2, n + 2);
    for i in 0..n.saturating_sub(1) {
        m[(i, i + 1)] = dt;
    }
    for (j, aj) in a.iter().enumerate() {
        m[(n - 1, j)] = -aj * dt;
    }
    m[(n - 1, n)] = dt;
    m[(n, n + 1)] = 1.0;
    let e = m.exp();
    let phi: Vec<f64> = (0..n * n).map(|k| e[(k / n, k % n)]).collect();
    let g1: Vec<f64> = (0..n).map(|i| e[(i, n)]).collect();
    let g2: Vec<f64> = (0..n).map(|i| e[(i, n + 1)]).collect();
    if phi.iter().chain(&g1).chain(&g2).any(|v| !v.is_finite()) {
        return None;
    }
    let mut out = vec![0.0; u.len() * n];
    let mut x = vec![0.0; n];
    let mut next = vec![0.0; n];
    for k in 1..u.len() {
        let (uk, du) = (u[k - 1], u[k] - u[k - 1]);
        for i in 0..n {
            let row = &phi[i * n..(i + 1) * n];
            let mut v = g1[i] * uk + g2[i] * du;
            for j in 0..n {
                v += row[j] * x[j];
            }
            next[i] = v;
        }
        std::mem::swap(&mut x, &mut next);
        if x.iter().any(|v| v.is_nan() || v.abs() >= DIVERGED) {
            return None;
        }
        out[k * n..(k + 1) * n].copy_from_slice(&x);
    }
    Some(out)
}

/// The regressor `s^j·u/A` at sample k, j = 0 … n: the states for j < n and, for j = n,
/// `u − Σ a_i·x_i` (the highest derivative, needed when the numerator is as high as the
/// denominator).
pub fn regressor(x: &[f64], den: &[f64], u: &[f64], k: usize, j: usize) -> f64 {
    let n = den.len() - 1;
    if j < n {
        x[k * n + j]
    } else {
        let row = &x[k * n..(k + 1) * n];
        u[k] - (0..n).map(|i| den[n - i] * row[i]).sum::<f64>()
    }
}

/// `Σ_j b_j·s^j·u/A` at every sample, with `num` highest power first; NaN where the basis
/// diverged.
fn output(x: &Option<Vec<f64>>, den: &[f64], num: &[f64], u: &[f64]) -> Vec<f64> {
    let Some(x) = x else {
        return vec![f64::NAN; u.len()];
    };
    let m = num.len() - 1;
    (0..u.len())
        .map(|k| {
            (0..=m)
                .map(|j| num[m - j] * regressor(x, den, u, k, j))
                .sum()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_ramp_matches_the_closed_form() {
        // H = 2/(s + 0.5), u = t (a ramp, exact under the first-order hold):
        // y = 4·(t − 2·(1 − e^{−t/2})).
        let h = TransferFunction {
            num: vec![2.0],
            den: vec![1.0, 0.5],
        };
        let dt = 0.1;
        let u: Vec<f64> = (0..200).map(|k| k as f64 * dt).collect();
        let y = h.simulate(&u, dt);
        for (k, v) in y.iter().enumerate() {
            let t = k as f64 * dt;
            let want = 4.0 * (t - 2.0 * (1.0 - (-t / 2.0).exp()));
            assert!((v - want).abs() < 1e-10, "t {t}: {v} vs {want}");
        }
        assert_eq!(h.dc_gain(), 4.0);
        assert!(h.is_stable() && h.zeros().is_empty());
    }

    #[test]
    fn biproper_step_starts_at_the_feedthrough() {
        // H = (s + 3)/(s + 1): after a step the output starts at 1 and settles at 3.
        let h = TransferFunction {
            num: vec![1.0, 3.0],
            den: vec![1.0, 1.0],
        };
        let u = vec![1.0; 2000];
        let y = h.simulate(&u, 0.01);
        assert!((y[1999] - 3.0).abs() < 1e-6, "{}", y[1999]);
        assert!(h.is_minimum_phase());
        let z = h.zeros();
        assert!((z[0].re + 3.0).abs() < 1e-12);
    }
}
