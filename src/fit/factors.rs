//! Real polynomials as products of real factors: the denominator's parameters in the
//! transfer-function fit (quadratics `s² + α·s + β` and at most one `s + γ`), which stay well
//! scaled where the expanded coefficients span many decades.

use nalgebra::Complex;

/// The real monic polynomial with roots `r` (complex roots in conjugate pairs), highest power
/// first.
pub fn poly_from_roots(r: &[Complex<f64>]) -> Vec<f64> {
    let mut p = vec![Complex::new(1.0, 0.0)];
    for z in r {
        let mut next = vec![Complex::new(0.0, 0.0); p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= c * z;
        }
        p = next;
    }
    p.iter().map(|c| c.re).collect()
}

/// The denominator's real factors: (α, β) of `s² + α·s + β` for each complex pair and each
/// pair of real roots, then γ of `s + γ` for a real root left over.
pub fn factors(den: &[f64]) -> Vec<f64> {
    let r = crate::model::sysid::roots(den);
    let scale = r.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let tiny = 1e-9 * scale.max(f64::MIN_POSITIVE);
    let mut theta = Vec::with_capacity(den.len() - 1);
    let mut real: Vec<f64> = Vec::new();
    for z in &r {
        if z.im > tiny {
            theta.extend([-2.0 * z.re, z.norm_sqr()]);
        } else if z.im.abs() <= tiny {
            real.push(z.re);
        }
    }
    for pair in real.chunks(2) {
        match pair {
            [a, b] => theta.extend([-(a + b), a * b]),
            [a] => theta.push(-a),
            _ => {}
        }
    }
    theta
}

/// The monic denominator, highest power first, from its real factors.
pub fn from_factors(theta: &[f64], n: usize) -> Vec<f64> {
    let mut p = vec![1.0];
    let mul = |p: &[f64], f: &[f64]| {
        let mut out = vec![0.0; p.len() + f.len() - 1];
        for (i, a) in p.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        out
    };
    for k in 0..n / 2 {
        p = mul(&p, &[1.0, theta[2 * k], theta[2 * k + 1]]);
    }
    if n % 2 == 1 {
        p = mul(&p, &[1.0, theta[n - 1]]);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_round_trip() {
        let den = poly_from_roots(&[
            Complex::new(-1.0, 2.0),
            Complex::new(-1.0, -2.0),
            Complex::new(-0.5, 0.0),
            Complex::new(-3.0, 0.0),
            Complex::new(-7.0, 0.0),
        ]);
        let back = from_factors(&factors(&den), 5);
        for (a, b) in den.iter().zip(&back) {
            assert!((a - b).abs() < 1e-9 * a.abs().max(1.0), "{den:?} {back:?}");
        }
    }
}
