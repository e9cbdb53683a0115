//! Sine and cosine of model angles (gimbal angles, the planar thrust angle θ − ψ): the FreeBSD
//! / musl `sincos`, as the `libm` crate carries it, with its |x| ≤ π/4 kernels inlined here.
//!
//! Two reasons: a planar step calls it five times, and the C library's `sincos` is a call that
//! costs about as much as a quarter of the RK4 step; and plain multiplications and additions give
//! the same bits on every machine and C library (glibc picks an FMA variant of `sincos` at run
//! time where the CPU has one), which keeps replays bit-identical across hosts. The result is
//! `libm::sincos(x)` to the bit for every `x` (the tests check it), within 1 ulp of the exact
//! value.

/// The inlined kernels serve every |x| whose high word is at most this (|x| ≲ 0.7853982, just
/// under π/4, as in `libm::sincos`); beyond it `libm::sincos` reduces the argument.
const KERNEL_MAX_HIGH_WORD: u32 = 0x3fe9_21fb;

/// High word of 2⁻²⁷·√2, below which sin x = x and cos x = 1 in double precision.
const TINY_HIGH_WORD: u32 = 0x3e46_a09e;

/// The kernels' polynomial coefficients, as bit patterns (FreeBSD `k_sin.c` and `k_cos.c`).
const S1: f64 = f64::from_bits(0xbfc55555_55555549);
const S2: f64 = f64::from_bits(0x3f811111_1110f8a6);
const S3: f64 = f64::from_bits(0xbf2a01a0_19c161d5);
const S4: f64 = f64::from_bits(0x3ec71de3_57b1fe7d);
const S5: f64 = f64::from_bits(0xbe5ae5e6_8a2b9ceb);
const S6: f64 = f64::from_bits(0x3de5d93a_5acfd57c);
const C1: f64 = f64::from_bits(0x3fa55555_5555554c);
const C2: f64 = f64::from_bits(0xbf56c16c_16c15177);
const C3: f64 = f64::from_bits(0x3efa01a0_19cb1590);
const C4: f64 = f64::from_bits(0xbe927e4f_809c52ad);
const C5: f64 = f64::from_bits(0x3e21ee9e_bdb4b1c4);
const C6: f64 = f64::from_bits(0xbda8fae9_be8838d4);

/// The sine kernel's coefficients S1…S6, for the kernels in lanes
/// ([`crate::model::batch`]).
pub(crate) const S: [f64; 6] = [S1, S2, S3, S4, S5, S6];
/// The cosine kernel's coefficients C1…C6.
pub(crate) const C: [f64; 6] = [C1, C2, C3, C4, C5, C6];

/// The smallest |x| beyond the kernels: `|x| < kernel_limit()` exactly when the high word of
/// |x| is at most `KERNEL_MAX_HIGH_WORD` (false for NaN), as a comparison of doubles.
pub(crate) const fn kernel_limit() -> f64 {
    f64::from_bits(((KERNEL_MAX_HIGH_WORD as u64) + 1) << 32)
}

/// `|x| < tiny_limit()` exactly when the high word of |x| is below `TINY_HIGH_WORD`.
pub(crate) const fn tiny_limit() -> f64 {
    f64::from_bits((TINY_HIGH_WORD as u64) << 32)
}

/// `(sin x, cos x)` for x in rad, equal to `libm::sincos(x)` bit for bit.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if ((x.to_bits() >> 32) as u32 & 0x7fff_ffff) > KERNEL_MAX_HIGH_WORD {
        return libm::sincos(x); // |x| > π/4, or not finite
    }
    if ((x.to_bits() >> 32) as u32 & 0x7fff_ffff) < TINY_HIGH_WORD {
        return (x, 1.0); // |x| < 2⁻²⁷·√2, as `libm` (which keeps the sign of −0)
    }
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = x + z * x * (S1 + z * r);
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + z * r);
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn same(x: f64) {
        let (s, c) = sin_cos(x);
        let (ls, lc) = libm::sincos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ls.to_bits(), lc.to_bits()),
            "x = {x:e}"
        );
    }

    #[test]
    fn equals_libm_over_the_kernel_range_and_its_edges() {
        for i in -800_000..=800_000 {
            same(i as f64 * 1e-6);
        }
        let edge = f64::from_bits(((KERNEL_MAX_HIGH_WORD as u64) << 32) | 0xffff_ffff);
        for x in [edge, -edge, edge.next_up(), -edge.next_up()] {
            same(x);
        }
        for x in [0.0, -0.0, 1e-300, -5e-324, 1e-9, 1.05e-8, 1.06e-8, 2e-8] {
            same(x);
        }
    }

    #[test]
    fn beyond_the_kernels_it_is_libm_and_nan_stays_nan() {
        for x in [0.79, -1.0, 3.0, 100.0, 1e300, f64::INFINITY] {
            same(x);
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn within_one_ulp_of_the_c_library_over_the_gimbal_range() {
        let ulp = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        for i in -8000..=8000 {
            let x = i as f64 * 1e-4;
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert!(ulp(s, ls) <= 1 && ulp(c, lc) <= 1, "x = {x}");
        }
    }

    /// The comparisons of doubles that the kernels in lanes make, against the high words.
    fn limits_agree(x: f64) {
        let hw = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
        assert_eq!(
            x.abs() < kernel_limit(),
            hw <= KERNEL_MAX_HIGH_WORD,
            "x = {x:e}"
        );
        assert_eq!(x.abs() < tiny_limit(), hw < TINY_HIGH_WORD, "x = {x:e}");
    }

    #[test]
    fn the_limits_as_doubles_split_where_the_high_words_do() {
        let edge = f64::from_bits(((KERNEL_MAX_HIGH_WORD as u64) << 32) | 0xffff_ffff);
        let tiny = tiny_limit();
        for x in [
            edge,
            edge.next_up(),
            tiny,
            tiny.next_down(),
            0.0,
            -0.0,
            f64::NAN,
            1e300,
        ] {
            limits_agree(x);
            limits_agree(-x);
        }
    }

    proptest! {
        #[test]
        fn the_limits_agree_for_any_double(bits in any::<u64>()) {
            limits_agree(f64::from_bits(bits));
        }

        #[test]
        fn equals_libm_for_any_double(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            let (s, c) = sin_cos(x);
            let (ls, lc) = libm::sincos(x);
            prop_assert!(s.to_bits() == ls.to_bits() || (s.is_nan() && ls.is_nan()));
            prop_assert!(c.to_bits() == lc.to_bits() || (c.is_nan() && lc.is_nan()));
        }
    }
}
