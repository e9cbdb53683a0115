//! Sine and cosine of the gimbal angles (|x| ≤ 45° by the parameter limits) as polynomials.
//!
//! Two reasons: a step calls them for both gimbal axes, and the library `sincos` costs about
//! as much as a quarter of the RK4 step; and a polynomial in plain multiplications and additions
//! gives the same bits on every machine and C library (glibc picks an FMA variant of `sincos` at
//! run time where the CPU has one), which keeps replays bit-identical across hosts.

/// Largest |x|, rad, served by the series; beyond it the library functions are used.
pub const SERIES_MAX_RAD: f64 = 0.8;

/// `(sin x, cos x)` for x in rad: Taylor series to x¹⁷ and x¹⁶ for |x| ≤ 0.8 (truncation below
/// 1e-16 relative, within 2 ulp of the library), `f64::sin_cos` otherwise.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > SERIES_MAX_RAD || x.is_nan() {
        return x.sin_cos();
    }
    let x2 = x * x;
    // sin x = x·(1 − x²/(2·3)·(1 − x²/(4·5)·(…))), cos x = 1 − x²/(1·2)·(1 − x²/(3·4)·(…)):
    // Horner from the innermost factor out, with the reciprocals folded at compile time.
    let mut s = 1.0;
    let mut c = 1.0;
    for k in (1..=8).rev() {
        let n = 2.0 * k as f64;
        s = 1.0 - x2 * (1.0 / (n * (n + 1.0))) * s;
        c = 1.0 - x2 * (1.0 / ((n - 1.0) * n)) * c;
    }
    (x * s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_library_within_two_ulp_over_the_gimbal_range() {
        let mut worst: f64 = 0.0;
        for i in -8000..=8000 {
            let x = i as f64 * 1e-4;
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max(((s - ls) / f64::EPSILON.max(ls.abs() * f64::EPSILON)).abs());
            worst = worst.max(((c - lc) / (lc.abs() * f64::EPSILON)).abs());
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
    }

    #[test]
    fn outside_the_series_range_it_is_the_library() {
        for x in [0.81, -1.0, 3.0, 100.0] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
