//! Lanes in x86-64 vector registers: [`X2`], two doubles in an SSE2 register (every x86-64 CPU
//! has them), and [`X4`], four in an AVX register.
//!
//! Each operation is the instruction IEEE 754 defines to round as the scalar one does (`addpd`
//! as `addsd`, `sqrtpd` as `sqrtsd`); comparisons are the ordered, quiet ones (false with a
//! NaN, as Rust's `<`); `abs`, negation and the sign work on the sign bit as Rust's do, and
//! `signum` of a NaN is Rust's NaN.
//!
//! Safety: the AVX instructions may run only on a CPU that has them. [`X4`] is not visible
//! outside [`super`] and is made only inside the kernel compiled with AVX2 enabled, which
//! [`super::dispatch`] calls only after `is_x86_feature_detected!("avx2")`; every `unsafe`
//! block below relies on that.
#![allow(unsafe_code)]

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

use super::lanes::{Mask, Real};

/// Two doubles in an SSE2 register.
#[derive(Debug, Clone, Copy)]
pub struct X2(__m128d);

/// Two truth values: all ones or all zeros per lane.
#[derive(Debug, Clone, Copy)]
pub struct K2(__m128d);

/// Four doubles in an AVX register.
#[derive(Debug, Clone, Copy)]
pub struct X4(__m256d);

/// Four truth values: all ones or all zeros per lane.
#[derive(Debug, Clone, Copy)]
pub struct K4(__m256d);

macro_rules! ops {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $div:ident, $xor:ident, $set1:ident) => {
        impl Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                // SAFETY: see the module's documentation.
                $t(unsafe { $add(self.0, o.0) })
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                // SAFETY: see the module's documentation.
                $t(unsafe { $sub(self.0, o.0) })
            }
        }
        impl Mul for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                // SAFETY: see the module's documentation.
                $t(unsafe { $mul(self.0, o.0) })
            }
        }
        impl Div for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: Self) -> Self {
                // SAFETY: see the module's documentation.
                $t(unsafe { $div(self.0, o.0) })
            }
        }
        impl Neg for $t {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                // SAFETY: see the module's documentation.
                $t(unsafe { $xor(self.0, $set1(-0.0)) })
            }
        }
    };
}

ops!(
    X2,
    _mm_add_pd,
    _mm_sub_pd,
    _mm_mul_pd,
    _mm_div_pd,
    _mm_xor_pd,
    _mm_set1_pd
);
ops!(
    X4,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_xor_pd,
    _mm256_set1_pd
);

impl Real for X2 {
    type Mask = K2;
    const LANES: usize = 2;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { X2(_mm_set1_pd(x)) }
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe {
            let (a, b) = (f(0), f(1));
            X2(_mm_set_pd(b, a))
        }
    }

    #[inline(always)]
    fn write(self, out: &mut [f64]) {
        let mut a = [0.0; 2];
        // SAFETY: `a` holds two doubles; unaligned stores are allowed.
        unsafe { _mm_storeu_pd(a.as_mut_ptr(), self.0) };
        out[..2].copy_from_slice(&a);
    }

    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { X2(_mm_andnot_pd(_mm_set1_pd(-0.0), self.0)) }
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { X2(_mm_sqrt_pd(self.0)) }
    }

    #[inline(always)]
    fn signum(self) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe {
            let sign = _mm_and_pd(self.0, _mm_set1_pd(-0.0));
            let one = _mm_or_pd(sign, _mm_set1_pd(1.0));
            let nan = _mm_cmpunord_pd(self.0, self.0);
            X2(_mm_or_pd(
                _mm_and_pd(nan, _mm_set1_pd(f64::NAN)),
                _mm_andnot_pd(nan, one),
            ))
        }
    }

    #[inline(always)]
    fn gt(self, o: Self) -> K2 {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { K2(_mm_cmpgt_pd(self.0, o.0)) }
    }

    #[inline(always)]
    fn ge(self, o: Self) -> K2 {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { K2(_mm_cmpge_pd(self.0, o.0)) }
    }

    #[inline(always)]
    fn le(self, o: Self) -> K2 {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { K2(_mm_cmple_pd(self.0, o.0)) }
    }

    #[inline(always)]
    fn select(m: K2, a: Self, b: Self) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { X2(_mm_or_pd(_mm_and_pd(m.0, a.0), _mm_andnot_pd(m.0, b.0))) }
    }
}

impl Mask for K2 {
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { K2(_mm_and_pd(self.0, o.0)) }
    }

    #[inline(always)]
    fn any(self) -> bool {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { _mm_movemask_pd(self.0) != 0 }
    }

    #[inline(always)]
    fn all(self) -> bool {
        // SAFETY: SSE2 is part of x86-64: every CPU of the target has it.
        unsafe { _mm_movemask_pd(self.0) == 0b11 }
    }
}

impl Real for X4 {
    type Mask = K4;
    const LANES: usize = 4;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_set1_pd(x) })
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let (a, b, c, d) = (f(0), f(1), f(2), f(3));
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_set_pd(d, c, b, a) })
    }

    #[inline(always)]
    fn write(self, out: &mut [f64]) {
        let mut a = [0.0; 4];
        // SAFETY: `a` holds four doubles; unaligned stores are allowed; see the module's
        // documentation for AVX.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        out[..4].copy_from_slice(&a);
    }

    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_sqrt_pd(self.0) })
    }

    #[inline(always)]
    fn signum(self) -> Self {
        // SAFETY: see the module's documentation.
        unsafe {
            let sign = _mm256_and_pd(self.0, _mm256_set1_pd(-0.0));
            let one = _mm256_or_pd(sign, _mm256_set1_pd(1.0));
            let nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0);
            X4(_mm256_blendv_pd(one, _mm256_set1_pd(f64::NAN), nan))
        }
    }

    #[inline(always)]
    fn gt(self, o: Self) -> K4 {
        // SAFETY: see the module's documentation.
        K4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
    }

    #[inline(always)]
    fn ge(self, o: Self) -> K4 {
        // SAFETY: see the module's documentation.
        K4(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0) })
    }

    #[inline(always)]
    fn le(self, o: Self) -> K4 {
        // SAFETY: see the module's documentation.
        K4(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) })
    }

    #[inline(always)]
    fn select(m: K4, a: Self, b: Self) -> Self {
        // SAFETY: see the module's documentation.
        X4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
}

impl Mask for K4 {
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        // SAFETY: see the module's documentation.
        K4(unsafe { _mm256_and_pd(self.0, o.0) })
    }

    #[inline(always)]
    fn any(self) -> bool {
        // SAFETY: see the module's documentation.
        unsafe { _mm256_movemask_pd(self.0) != 0 }
    }

    #[inline(always)]
    fn all(self) -> bool {
        // SAFETY: see the module's documentation.
        unsafe { _mm256_movemask_pd(self.0) == 0b1111 }
    }
}
