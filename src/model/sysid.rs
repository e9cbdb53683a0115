//! The thesis's system-identification transfer function (its eq 4.4, 5 poles and 4 zeros, rotor
//! speed in rpm → thrust in N), as printed:
//!
//! ```text
//!         3.668e-4 s⁴ + 6.495e-6 s³ + 4.147e-8 s² + 4.3e-10 s + 1.7e-12
//! H(s) = ----------------------------------------------------------------
//!         s⁵ + 0.2031 s⁴ + 0.0034 s³ + 2.753e-5 s² + 1.176e-7 s + 7.15e-10
//! ```
//!
//! Its poles (the roots of the denominator) and its step response, from the controllable
//! canonical state-space form integrated by RK4. With the printed coefficients some poles lie
//! in the right half plane (the thesis states they are all negative), so the response grows
//! without bound: we keep the first-order rotor lag as the rotor model and this as data.

use nalgebra::{Complex, DMatrix};

/// Numerator coefficients, highest power first (s⁴ … s⁰).
pub const NUM: [f64; 5] = [3.668e-4, 6.495e-6, 4.147e-8, 4.3e-10, 1.7e-12];
/// Denominator coefficients, highest power first (s⁵ … s⁰).
pub const DEN: [f64; 6] = [1.0, 0.2031, 0.0034, 2.753e-5, 1.176e-7, 7.15e-10];

/// Roots of a monic polynomial `c` (highest power first, `c[0] = 1`): the eigenvalues of its
/// companion matrix, sorted by real part then imaginary part.
pub fn roots(c: &[f64]) -> Vec<Complex<f64>> {
    let n = c.len() - 1;
    if n == 0 {
        return Vec::new();
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        m[(0, j)] = -c[j + 1] / c[0];
    }
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    let mut r: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    r
}

/// Poles of eq 4.4 as printed.
pub fn poles() -> Vec<Complex<f64>> {
    roots(&DEN)
}

/// Zeros of eq 4.4 as printed.
pub fn zeros() -> Vec<Complex<f64>> {
    let monic: Vec<f64> = NUM.iter().map(|c| c / NUM[0]).collect();
    roots(&monic)
}

/// DC gain H(0), N/rpm.
pub fn dc_gain() -> f64 {
    NUM[4] / DEN[5]
}

/// Response of H to a step of `amplitude` rpm at t = 0, sampled every `every` s up to
/// `t_end` s (integrated with RK4 at `dt` s): (t, thrust N) pairs. Values beyond ±1e12 N end
/// the series (the unstable poles have made it meaningless).
pub fn step_response(amplitude: f64, t_end: f64, dt: f64, every: f64) -> Vec<(f64, f64)> {
    response(&NUM, &DEN, |_| amplitude, t_end, dt, every)
}

/// Response of `num/den` (highest power first, `den` monic, fewer zeros than poles) to the
/// input `u(t)` from rest, integrated by RK4 at `dt` s in the controllable canonical form and
/// sampled every `every` s up to `t_end` s: (t, y) pairs. Values beyond ±1e12 end the series.
pub fn response(
    num: &[f64],
    den: &[f64],
    u: impl Fn(f64) -> f64,
    t_end: f64,
    dt: f64,
    every: f64,
) -> Vec<(f64, f64)> {
    // ẋ_0 … ẋ_{n−2} shift, ẋ_{n−1} = u − Σ a_i x_i; y = Σ b_i x_i. Buffers reused: no
    // allocation per step.
    let n = den.len() - 1;
    let a: Vec<f64> = den[1..].iter().rev().copied().collect(); // a0 (s⁰) … a_{n−1}
    let b: Vec<f64> = num.iter().rev().copied().collect(); // b0 …
    let f = |x: &[f64], t: f64, d: &mut [f64]| {
        let last = u(t) - (0..n).map(|i| a[i] * x[i]).sum::<f64>();
        for i in 0..n {
            d[i] = if i + 1 < n { x[i + 1] } else { last };
        }
    };
    let y = |x: &[f64]| (0..b.len()).map(|i| b[i] * x[i]).sum::<f64>();
    let add = |x: &[f64], d: &[f64], h: f64, out: &mut [f64]| {
        for i in 0..n {
            out[i] = x[i] + h * d[i];
        }
    };
    let mut x = vec![0.0; n];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut out = vec![(0.0, 0.0)];
    let steps = (t_end / dt).round() as u64;
    let sample = ((every / dt).round() as u64).max(1);
    for k in 1..=steps {
        let t = (k - 1) as f64 * dt;
        f(&x, t, &mut k1);
        add(&x, &k1, dt / 2.0, &mut tmp);
        f(&tmp, t + dt / 2.0, &mut k2);
        add(&x, &k2, dt / 2.0, &mut tmp);
        f(&tmp, t + dt / 2.0, &mut k3);
        add(&x, &k3, dt, &mut tmp);
        f(&tmp, t + dt, &mut k4);
        for i in 0..n {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if k % sample == 0 {
            let v = y(&x);
            if !v.is_finite() || v.abs() > 1e12 {
                break;
            }
            out.push((k as f64 * dt, v));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_of_a_known_polynomial() {
        // (s + 1)(s + 2)(s − 3) = s³ − 7 s − 6
        let r = roots(&[1.0, 0.0, -7.0, -6.0]);
        let re: Vec<f64> = r.iter().map(|z| z.re).collect();
        for (got, want) in re.iter().zip([-2.0, -1.0, 3.0]) {
            assert!((got - want).abs() < 1e-9, "{re:?}");
        }
    }

    #[test]
    fn printed_transfer_function_is_unstable() {
        assert!(poles().iter().any(|p| p.re > 0.0), "{:?}", poles());
    }
}
