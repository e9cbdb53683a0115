//! Numbers in lanes: `N` doubles that every operation treats alike, one per vehicle, so that
//! the compiler can retire them with one vector instruction (4 lanes in an AVX2 register, 2 in
//! SSE2's, 8 in AVX-512's).
//!
//! Every lane operation is the scalar Rust operation on each lane (`+ − × ÷ √` are correctly
//! rounded by IEEE 754 in scalar and vector registers alike, and Rust never fuses a multiply
//! and an add on its own), so lane `i` holds the bits the scalar code computes from lane `i`'s
//! inputs, whatever instructions the target picks. Branches become masks: both sides are
//! computed and each lane takes its own side, which is the scalar branch's value for it.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number in each of [`Real::LANES`] lanes, with the scalar operations lane by lane.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A truth value per lane.
    type Mask: Mask;
    /// How many lanes.
    const LANES: usize;
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// Lane `i` holds `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i` into `out[i]` (`out` has at least [`Real::LANES`] places).
    fn write(self, out: &mut [f64]);
    /// `|x|` ([`f64::abs`]).
    fn abs(self) -> Self;
    /// `√x` ([`f64::sqrt`]).
    fn sqrt(self) -> Self;
    /// The sign, ±1 ([`f64::signum`]: −0 gives −1, NaN gives NaN).
    fn signum(self) -> Self;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self >= o`.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self <= o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `self < o`.
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        o.gt(self)
    }
    /// `a` in the lanes where `m` holds, `b` elsewhere.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

/// Each of `parts` lane by lane: `out[k][i]` is lane `i` of `parts[k]` (for writing lanes
/// back into each vehicle's structures).
#[inline(always)]
pub fn columns<R: Real, const K: usize>(parts: [R; K]) -> [[f64; 8]; K] {
    let mut a = [[0.0; 8]; K];
    for (row, x) in a.iter_mut().zip(parts) {
        x.write(row);
    }
    a
}

/// A truth value per lane.
pub trait Mask: Copy {
    /// Both.
    fn and(self, o: Self) -> Self;
    /// Whether any lane holds.
    fn any(self) -> bool;
    /// Whether every lane holds.
    fn all(self) -> bool;
}

/// One lane: the scalar code itself.
impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }

    #[inline(always)]
    fn write(self, out: &mut [f64]) {
        out[0] = self;
    }

    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn signum(self) -> Self {
        f64::signum(self)
    }

    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }

    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }

    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }

    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

impl Mask for bool {
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        self && o
    }

    #[inline(always)]
    fn any(self) -> bool {
        self
    }

    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

/// A 3-vector in lanes (the components of `N` vehicles' vectors, each in its frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<R: Real> {
    /// First component.
    pub x: R,
    /// Second component.
    pub y: R,
    /// Third component.
    pub z: R,
}

impl<R: Real> V3<R> {
    /// Each component `+ k·h`, as [`crate::model::integrator::OdeState::add_scaled`].
    #[inline(always)]
    pub fn add_scaled(self, k: Self, h: R) -> Self {
        V3 {
            x: self.x + k.x * h,
            y: self.y + k.y * h,
            z: self.z + k.z * h,
        }
    }

    /// Component by component, `self − o`.
    #[inline(always)]
    pub fn minus(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    /// Component by component, `self + o`.
    #[inline(always)]
    pub fn plus(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    /// Every component times `k`.
    #[inline(always)]
    pub fn scale(self, k: R) -> Self {
        V3 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }

    /// Component by component, `self · o` (nalgebra's `component_mul`).
    #[inline(always)]
    pub fn times(self, o: Self) -> Self {
        V3 {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }

    /// `self × o`, as nalgebra forms it.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }

    /// `|v|` as nalgebra forms it: `√((x² + y²) + z²)`.
    #[inline(always)]
    pub fn norm(self) -> R {
        (self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }
}

/// A quaternion in lanes, (w, x, y, z) as nalgebra's `Quaternion::new`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Q<R: Real> {
    /// Scalar part.
    pub w: R,
    /// First vector component.
    pub i: R,
    /// Second vector component.
    pub j: R,
    /// Third vector component.
    pub k: R,
}

impl<R: Real> Q<R> {
    /// Each coordinate `+ d·h`.
    #[inline(always)]
    pub fn add_scaled(self, d: Self, h: R) -> Self {
        Q {
            w: self.w + d.w * h,
            i: self.i + d.i * h,
            j: self.j + d.j * h,
            k: self.k + d.k * h,
        }
    }

    /// [`crate::model::quat::rotate_unit`] in lanes.
    #[inline(always)]
    pub fn rotate_unit(self, v: V3<R>) -> V3<R> {
        let (w, x, y, z) = (self.w, self.i, self.j, self.k);
        let two = R::splat(2.0);
        let tx = two * (y * v.z - z * v.y);
        let ty = two * (z * v.x - x * v.z);
        let tz = two * (x * v.y - y * v.x);
        V3 {
            x: v.x + w * tx + (y * tz - z * ty),
            y: v.y + w * ty + (z * tx - x * tz),
            z: v.z + w * tz + (x * ty - y * tx),
        }
    }

    /// [`crate::model::quat::quat_rate`] in lanes: `½ q ⊗ (0, ω)`.
    #[inline(always)]
    pub fn rate(self, w_b: V3<R>) -> Self {
        let half = R::splat(0.5);
        let (a, b, c) = (half * w_b.x, half * w_b.y, half * w_b.z);
        Q {
            w: -self.i * a - self.j * b - self.k * c,
            i: self.w * a + self.j * c - self.k * b,
            j: self.w * b - self.i * c + self.k * a,
            k: self.w * c + self.i * b - self.j * a,
        }
    }
}
