//! Thrust, rotor drag torque and electrical power from rotor speed (thesis sections 3.3, 4.2, 4.3).
//!
//! Reading of the thesis's corrected model (eq 3.25) used here, documented in the README: the
//! correction C multiplies the ideal *coaxial pair* (eq 3.21, 2 × eq 3.19) and the linear term D is
//! applied once to the total, so with both rotors at ω rpm
//! `F_total = C·2·(2/3600)·ρ·A·s²·ω² + D·ω ≈ 9.85e−7·ω² − 2e−4·ω` (N).
//! With the two rotors at different speeds each contributes its half:
//! `F = C·k₁·(ω_u² + ω_l²) + D·(ω_u + ω_l)/2`, `k₁ = (2/3600)·ρ·A·s²`.

use super::params::Params;

/// Thrust model coefficients derived from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustModel {
    /// Quadratic coefficient of the coaxial total at equal speeds, N/rpm².
    pub k2: f64,
    /// Linear coefficient of the coaxial total, N/rpm.
    pub k1: f64,
    /// Drag torque per rotor, N·m/rpm².
    pub kq: f64,
}

impl ThrustModel {
    /// Builds the model from `params.rotor`.
    pub fn new(p: &Params) -> Self {
        let r = &p.rotor;
        let single = 2.0 / 3600.0 * r.air_density * r.disc_area * r.blade_pitch * r.blade_pitch;
        ThrustModel {
            k2: r.thrust_correction * 2.0 * single,
            k1: r.thrust_linear,
            kq: r.drag_torque_coeff,
        }
    }

    /// Total thrust of the pair, N, at rotor speeds (upper, lower) in rpm. Never negative.
    #[inline]
    pub fn thrust(&self, rpm_upper: f64, rpm_lower: f64) -> f64 {
        let f = 0.5 * self.k2 * (rpm_upper * rpm_upper + rpm_lower * rpm_lower)
            + 0.5 * self.k1 * (rpm_upper + rpm_lower);
        f.max(0.0)
    }

    /// The common rotor speed, rpm, that gives total thrust `f` N (inverse at equal speeds).
    /// Thrust of one rotor at `rpm`, N (half the pair's at equal speeds), never negative.
    #[inline]
    pub fn rotor_thrust(&self, rpm: f64) -> f64 {
        (0.5 * self.k2 * rpm * rpm + 0.5 * self.k1 * rpm).max(0.0)
    }

    #[inline]
    pub fn rpm_for_thrust(&self, f: f64) -> f64 {
        if f <= 0.0 {
            return 0.0;
        }
        // k2 ω² + k1 ω − f = 0, positive root.
        (-self.k1 + (self.k1 * self.k1 + 4.0 * self.k2 * f).sqrt()) / (2.0 * self.k2)
    }

    /// Yaw torque on the body about body z (down), N·m: the upper (CCW from above) rotor's drag
    /// reaction minus the lower (CW) one's. Upper faster → positive (yaw right, nose clockwise).
    #[inline]
    pub fn yaw_torque(&self, rpm_upper: f64, rpm_lower: f64) -> f64 {
        self.kq * (rpm_upper * rpm_upper - rpm_lower * rpm_lower)
    }

    /// Speed split (upper, lower), rpm, that yields thrust `f` N and yaw torque `tau` N·m to first
    /// order: ω_u,l = ω₀ ± τ / (4 k_q ω₀).
    pub fn split(&self, f: f64, tau: f64) -> (f64, f64) {
        let w0 = self.rpm_for_thrust(f);
        if w0 <= 1.0 || self.kq == 0.0 {
            return (w0, w0);
        }
        let dw = (tau / (4.0 * self.kq * w0)).clamp(-w0, w0);
        (w0 + dw, w0 - dw)
    }
}

/// The thrust curves the thesis compares (its Figs 4.12 and 4.13), total N with both rotors
/// at ω rpm: `ideal_single` (eq 3.19, one ideal disc), `ideal_coax` (eq 3.21, two), the test
/// stand's `regression` (eq 3.22), and the corrected model of eq 3.25 in two readings:
/// `corrected_pair` (ours: C on the ideal pair, D once; what the simulator flies) and
/// `corrected_single` (eq 3.25's F₁ taken as the whole vehicle's thrust: C on one ideal disc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustCurves {
    /// One ideal disc's coefficient (2/3600)·ρ·A·s², N/rpm².
    pub single: f64,
    /// The correction C of eq 3.24.
    pub c: f64,
    /// The linear term D of eq 3.25, N/rpm.
    pub d: f64,
}

/// Eq 3.22's regression of the test-stand thrust data, N/rpm².
pub const REGRESSION: f64 = 1e-6;

impl ThrustCurves {
    /// The curves for `params.rotor`.
    pub fn new(p: &Params) -> Self {
        let r = &p.rotor;
        ThrustCurves {
            single: 2.0 / 3600.0 * r.air_density * r.disc_area * r.blade_pitch * r.blade_pitch,
            c: r.thrust_correction,
            d: r.thrust_linear,
        }
    }

    /// Eq 3.19: one ideal disc, N.
    pub fn ideal_single(&self, w: f64) -> f64 {
        self.single * w * w
    }

    /// Eq 3.21: the ideal coaxial pair, N.
    pub fn ideal_coax(&self, w: f64) -> f64 {
        2.0 * self.single * w * w
    }

    /// Eq 3.22: the regression of the measured thrust, N.
    pub fn regression(&self, w: f64) -> f64 {
        REGRESSION * w * w
    }

    /// Eq 3.25, our reading (the simulator's model), N.
    pub fn corrected_pair(&self, w: f64) -> f64 {
        (2.0 * self.c * self.single * w * w + self.d * w).max(0.0)
    }

    /// Eq 3.25, the other reading (F₁ as the total), N.
    pub fn corrected_single(&self, w: f64) -> f64 {
        (self.c * self.single * w * w + self.d * w).max(0.0)
    }

    /// Speed, rpm, at which `corrected_pair` (`pair`) or `corrected_single` gives `f` N.
    pub fn rpm_for(&self, f: f64, pair: bool) -> f64 {
        let a = if pair { 2.0 } else { 1.0 } * self.c * self.single;
        (-self.d + (self.d * self.d + 4.0 * a * f.max(0.0)).sqrt()) / (2.0 * a)
    }
}

/// Momentum-theory electrical power, W, for total thrust `f` N: the ideal induced power
/// `f^1.5 / sqrt(2ρA)` scaled so that `peak_thrust_n` draws `peak_power_w` (thesis: 471 W at
/// 18 N), plus the idle draw.
///
/// The power 1.5 is taken as `x·√x`: a square root is correctly rounded on every machine, while
/// the C library's `pow` is several times slower and picks a CPU-dependent variant at run time.
pub fn electrical_power(p: &Params, f: f64) -> f64 {
    let b = &p.battery;
    let f = f.max(0.0);
    let scale = b.peak_power_w - b.idle_power_w;
    let x = f / b.peak_thrust_n;
    b.idle_power_w + scale * (x * x.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_operating_points() {
        let p = Params::default();
        let t = ThrustModel::new(&p);
        assert!((t.k2 - 9.85e-7).abs() < 1e-9, "k2 {}", t.k2);
        let hover = t.rpm_for_thrust(p.hover_thrust());
        assert!((hover - 3100.0).abs() < 30.0, "hover {hover} rpm");
        let full = t.rpm_for_thrust(18.0);
        assert!((full - 4380.0).abs() < 30.0, "18 N at {full} rpm");
        assert!((t.thrust(full, full) - 18.0).abs() < 1e-9);
    }

    #[test]
    fn curves_agree_with_the_flown_model() {
        let p = Params::default();
        let (t, c) = (ThrustModel::new(&p), ThrustCurves::new(&p));
        for w in [1000.0, 3097.0, 4400.0] {
            assert!((c.corrected_pair(w) - t.thrust(w, w)).abs() < 1e-12);
            assert!((c.ideal_coax(w) - 2.0 * c.ideal_single(w)).abs() < 1e-12);
        }
        let hover = c.rpm_for(p.hover_thrust(), true);
        assert!((hover - t.rpm_for_thrust(p.hover_thrust())).abs() < 1e-9);
        assert!((c.corrected_single(c.rpm_for(18.0, false)) - 18.0).abs() < 1e-9);
        // Eq 3.19's printed coefficient, 1.407e-6 N/rpm².
        assert!((c.single - 1.407e-6).abs() < 1e-9, "{}", c.single);
    }

    #[test]
    fn split_keeps_thrust_and_gives_torque() {
        let t = ThrustModel::new(&Params::default());
        let (u, l) = t.split(8.829, 0.01);
        assert!(u > l);
        assert!((t.yaw_torque(u, l) - 0.01).abs() < 1e-9);
        assert!((t.thrust(u, l) - 8.829).abs() < 0.01);
    }

    #[test]
    fn power_matches_thesis_peak() {
        let p = Params::default();
        assert!((electrical_power(&p, 18.0) - 471.0).abs() < 1e-9);
        let hover = electrical_power(&p, p.hover_thrust());
        assert!(hover > 100.0 && hover < 200.0, "hover power {hover}");
    }
}
