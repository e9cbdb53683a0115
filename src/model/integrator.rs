//! Fixed-step classical Runge–Kutta (RK4) integration.
//!
//! Deterministic by construction: the same state, step and derivative function always give the
//! same bits (no adaptive stepping, no clock, no randomness).

/// A state that RK4 can combine linearly. The derivative has the same type as the state.
pub trait OdeState: Copy {
    /// Returns `self + h·k`.
    fn add_scaled(&self, k: &Self, h: f64) -> Self;
}

/// One RK4 step of `ẋ = f(x)` over `dt` seconds.
///
/// ```
/// use coaxsim::model::integrator::{rk4_step, OdeState};
/// #[derive(Clone, Copy)] struct S(f64);
/// impl OdeState for S { fn add_scaled(&self, k: &S, h: f64) -> S { S(self.0 + h * k.0) } }
/// // ẋ = x from x = 1: one step of 0.1 s approximates e^0.1 to 1e-7.
/// let x = rk4_step(&S(1.0), 0.1, |s| *s);
/// assert!((x.0 - 0.1f64.exp()).abs() < 1e-7);
/// ```
#[inline]
pub fn rk4_step<S: OdeState>(x: &S, dt: f64, mut f: impl FnMut(&S) -> S) -> S {
    let k1 = f(x);
    let k2 = f(&x.add_scaled(&k1, 0.5 * dt));
    let k3 = f(&x.add_scaled(&k2, 0.5 * dt));
    let k4 = f(&x.add_scaled(&k3, dt));
    let sum = k1
        .add_scaled(&k2, 2.0)
        .add_scaled(&k3, 2.0)
        .add_scaled(&k4, 1.0);
    x.add_scaled(&sum, dt / 6.0)
}

impl<const N: usize> OdeState for [f64; N] {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        let mut out = *self;
        for (o, d) in out.iter_mut().zip(k.iter()) {
            *o += h * d;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_is_fourth_order() {
        // ẍ = −x, x(0) = 1: the global error after 1 s shrinks ~16× when dt halves.
        let err = |dt: f64| {
            let n = (1.0 / dt).round() as usize;
            let mut s = [1.0, 0.0];
            for _ in 0..n {
                s = rk4_step(&s, dt, |s| [s[1], -s[0]]);
            }
            (s[0] - 1.0f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
