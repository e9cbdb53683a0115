//! ArduCopter parameters derived from the vehicle (`coaxsim ardupilot-params`): the hover
//! throttle from the thrust model, the yaw rate-loop gains by loop shaping, the roll/pitch
//! rate gains scheduled on the gimbal's authority.
//!
//! ArduCopter's CoaxCopter output (AP_MotorsCoax) is emulated as its source defines it: the
//! upper (CCW) motor gets thrust + yaw/2, the lower (CW) thrust − yaw/2, each through
//! `thrust_to_actuator` (`MOT_SPIN_MIN` + (`MOT_SPIN_MAX` − `MOT_SPIN_MIN`) × the inverse thrust
//! curve of `MOT_THST_EXPO`) and onto 1000–2000 µs; coaxsim maps 1000–2000 µs to 0–`LIM_RPM_MAX`.
//!
//! **Yaw** (the loop that matters: the rotor-speed difference is strong, ~700 rad/s² per unit of
//! yaw output): the open loop from rate error to yaw rate is
//! `L(s) = (P + I/s) · ωf/(s + ωf) · B/s · 1/(τ s + 1) · e^(−sT)` with `B` the yaw
//! acceleration per unit output at hover (finite difference of the model's torque through the
//! mixer, over `Izz`), `τ` the rotor-speed lag, `ωf` the rate-error filter `ATC_RAT_YAW_FLTE`
//! (20 Hz) and `T` 1.5 periods of ArduCopter's 400 Hz loop. `P` is the largest that keeps a
//! phase margin of [`YAW_PHASE_MARGIN_DEG`] and a gain margin of 2; `I = P / 10` (ArduPilot's
//! usual rate-loop ratio, a PI zero far below crossover).
//!
//! **Roll/pitch**: the gains flown on the default vehicle (P 0.10, I 0.10, D 0.003) scaled by
//! the ratio of that vehicle's gimbal authority to this one's (`m g d · gimbal range /
//! (I_xx · hover throttle)` per unit output), so that the loop keeps its crossover.

use std::f64::consts::PI;

use crate::model::thrust::ThrustModel;
use crate::model::Params;

/// ArduCopter's motor output settings (the parm file's `MOT_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motors {
    /// `MOT_SPIN_MIN`.
    pub spin_min: f64,
    /// `MOT_SPIN_MAX`.
    pub spin_max: f64,
    /// `MOT_THST_EXPO`.
    pub expo: f64,
}

impl Default for Motors {
    fn default() -> Motors {
        Motors {
            spin_min: 0.15,
            spin_max: 0.95,
            expo: 1.0,
        }
    }
}

impl Motors {
    /// AP_MotorsMulticopter's `thrust_to_actuator`: thrust fraction 0..1 → actuator 0..1.
    pub fn thrust_to_actuator(&self, thrust: f64) -> f64 {
        let t = thrust.clamp(0.0, 1.0);
        let e = self.expo;
        let curve = if e.abs() < 1e-9 {
            t
        } else {
            ((e - 1.0) + ((1.0 - e) * (1.0 - e) + 4.0 * e * t).sqrt()) / (2.0 * e)
        };
        self.spin_min + (self.spin_max - self.spin_min) * curve
    }

    /// The PWM, µs, of a thrust fraction (1000–2000 µs range).
    pub fn pwm(&self, thrust: f64) -> f64 {
        1000.0 + 1000.0 * self.thrust_to_actuator(thrust)
    }

    /// Rotor speed, rpm, that coaxsim gives a thrust fraction (PWM 1000–2000 → 0–`rpm_max`).
    pub fn rpm(&self, thrust: f64, rpm_max: f64) -> f64 {
        self.thrust_to_actuator(thrust) * rpm_max
    }
}

/// The phase margin the yaw rate loop is designed for, degrees.
pub const YAW_PHASE_MARGIN_DEG: f64 = 45.0;

/// ArduCopter's rate-error filter on yaw, Hz (`ATC_RAT_YAW_FLTE`).
pub const YAW_FLTE_HZ: f64 = 20.0;

/// ArduCopter's fast-loop rate, Hz.
pub const LOOP_HZ: f64 = 400.0;

/// One rate loop's PID gains (ArduPilot AC_PID units: output per rad/s of error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateGains {
    /// P.
    pub p: f64,
    /// I, per s.
    pub i: f64,
    /// D, s.
    pub d: f64,
}

/// The derived parameters and the figures behind them.
#[derive(Debug, Clone, PartialEq)]
pub struct Tune {
    /// `MOT_THST_HOVER`.
    pub hover_throttle: f64,
    /// Yaw acceleration per unit yaw output at hover, rad/s².
    pub yaw_authority: f64,
    /// Roll acceleration per unit roll output at hover, rad/s².
    pub roll_authority: f64,
    /// Pitch acceleration per unit pitch output at hover, rad/s².
    pub pitch_authority: f64,
    /// Yaw rate gains.
    pub yaw: RateGains,
    /// The yaw loop's crossover, rad/s, phase margin, degrees, and gain margin.
    pub yaw_margins: (f64, f64, f64),
    /// Roll rate gains.
    pub roll: RateGains,
    /// Pitch rate gains.
    pub pitch: RateGains,
    /// Motor output settings.
    pub motors: Motors,
}

/// The hover thrust fraction: the one whose equal rotor speeds carry `m g` (bisection).
pub fn hover_throttle(p: &Params, m: &Motors) -> f64 {
    let tm = ThrustModel::new(p);
    let weight = p.vehicle.mass * p.vehicle.gravity;
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let w = m.rpm(mid, p.limits.rotor_rpm_max);
        if tm.thrust(w, w) < weight {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Yaw acceleration per unit yaw output at thrust fraction `t`, rad/s² (through the mixer).
pub fn yaw_authority(p: &Params, m: &Motors, t: f64) -> f64 {
    let tm = ThrustModel::new(p);
    let h = 1e-4;
    let rpm = |thrust: f64| m.rpm(thrust, p.limits.rotor_rpm_max);
    let tau = |y: f64| tm.yaw_torque(rpm(t + 0.5 * y), rpm(t - 0.5 * y));
    (tau(h) - tau(-h)) / (2.0 * h) / p.vehicle.inertia_zz
}

/// Roll (or pitch, with `inertia`) acceleration per unit output at hover, rad/s²: AP_MotorsCoax
/// divides the output by the thrust fraction, the gimbal turns it into an angle, the weight
/// acting `d` above the centre of mass into a torque.
pub fn gimbal_authority(p: &Params, hover: f64, inertia: f64) -> f64 {
    let v = &p.vehicle;
    v.mass * v.gravity * v.thrust_arm * p.gimbal_max_rad() / (hover * inertia)
}

/// The yaw open loop at `w` rad/s as (magnitude, phase in radians, unwrapped).
fn yaw_loop(w: f64, g: &RateGains, b: f64, tau: f64, wf: f64, delay: f64) -> (f64, f64) {
    let pi_mag = (g.p * g.p + (g.i / w) * (g.i / w)).sqrt();
    let pi_ph = (-(g.i / w) / g.p).atan();
    let mag = pi_mag * wf / (w * w + wf * wf).sqrt() * b / w / (1.0 + (w * tau) * (w * tau)).sqrt();
    let ph = pi_ph - (w / wf).atan() - PI / 2.0 - (w * tau).atan() - w * delay;
    (mag, ph)
}

/// Crossover (rad/s), phase margin (degrees) and gain margin of the yaw loop.
pub fn yaw_margins(g: &RateGains, b: f64, tau: f64) -> (f64, f64, f64) {
    let wf = 2.0 * PI * YAW_FLTE_HZ;
    let delay = 1.5 / LOOP_HZ;
    // Both magnitude and phase fall monotonically with frequency here: bisect in log ω.
    let find = |f: &dyn Fn(f64) -> bool| {
        let (mut lo, mut hi) = (1e-3f64.ln(), 1e5f64.ln());
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if f(mid.exp()) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).exp()
    };
    let wc = find(&|w| yaw_loop(w, g, b, tau, wf, delay).0 > 1.0);
    let w180 = find(&|w| yaw_loop(w, g, b, tau, wf, delay).1 > -PI);
    let pm = 180.0 + yaw_loop(wc, g, b, tau, wf, delay).1.to_degrees();
    let gm = 1.0 / yaw_loop(w180, g, b, tau, wf, delay).0;
    (wc, pm, gm)
}

/// The gains flown on the default vehicle, for roll and pitch.
const FLOWN_RP: RateGains = RateGains {
    p: 0.10,
    i: 0.10,
    d: 0.003,
};

/// Derives the parameters for the vehicle `p`.
pub fn derive(p: &Params) -> Tune {
    let motors = Motors::default();
    let hover = hover_throttle(p, &motors);
    let b = yaw_authority(p, &motors, hover);
    let tau = p.rotor.time_constant.max(1e-4);
    let ok = |kp: f64| {
        let g = RateGains {
            p: kp,
            i: kp / 10.0,
            d: 0.0,
        };
        let (_, pm, gm) = yaw_margins(&g, b, tau);
        pm >= YAW_PHASE_MARGIN_DEG && gm >= 2.0
    };
    let (mut lo, mut hi) = (1e-5f64, 10.0f64);
    for _ in 0..80 {
        let mid = (lo * hi).sqrt();
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // Three significant digits, rounded down (never past the margins).
    let kp = round_down(lo);
    let yaw = RateGains {
        p: kp,
        i: round_down(kp / 10.0),
        d: 0.0,
    };
    let reference = Params::default();
    let ref_hover = hover_throttle(&reference, &motors);
    let scaled = |own: f64, flown: f64| {
        let k = flown / own;
        RateGains {
            p: round3(FLOWN_RP.p * k),
            i: round3(FLOWN_RP.i * k),
            d: round3(FLOWN_RP.d * k),
        }
    };
    let roll_a = gimbal_authority(p, hover, p.vehicle.inertia_xx);
    let pitch_a = gimbal_authority(p, hover, p.vehicle.inertia_yy);
    let roll = scaled(
        roll_a,
        gimbal_authority(&reference, ref_hover, reference.vehicle.inertia_xx),
    );
    let pitch = scaled(
        pitch_a,
        gimbal_authority(&reference, ref_hover, reference.vehicle.inertia_yy),
    );
    Tune {
        hover_throttle: (hover * 1000.0).round() / 1000.0,
        yaw_authority: b,
        roll_authority: roll_a,
        pitch_authority: pitch_a,
        yaw_margins: yaw_margins(&yaw, b, tau),
        yaw,
        roll,
        pitch,
        motors,
    }
}

/// `x` to three significant digits with `f` (floor or round), as the nearest double of a
/// short decimal.
fn three_digits(x: f64, f: fn(f64) -> f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let k = 2 - x.abs().log10().floor() as i32;
    let scale = 10f64.powi(k.abs());
    if k >= 0 {
        f(x * scale) / scale
    } else {
        f(x / scale) * scale
    }
}

/// `x` to three significant digits, rounded toward zero.
fn round_down(x: f64) -> f64 {
    three_digits(x, f64::floor)
}

/// `x` to three significant digits.
fn round3(x: f64) -> f64 {
    three_digits(x, f64::round)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_vehicle_gets_a_yaw_loop_with_its_margins() {
        let p = Params::default();
        let t = derive(&p);
        assert!(
            (0.40..0.45).contains(&t.hover_throttle),
            "{}",
            t.hover_throttle
        );
        assert!(
            (300.0..1500.0).contains(&t.yaw_authority),
            "{}",
            t.yaw_authority
        );
        let (_, pm, gm) = t.yaw_margins;
        assert!(
            pm >= YAW_PHASE_MARGIN_DEG && gm >= 2.0,
            "{:?}",
            t.yaw_margins
        );
        // The earlier hand-written P 0.30 has no margin at all.
        let old = RateGains {
            p: 0.30,
            i: 0.03,
            d: 0.0,
        };
        let (_, pm_old, _) = yaw_margins(&old, t.yaw_authority, p.rotor.time_constant);
        assert!(pm_old < 0.0, "P 0.30: phase margin {pm_old}");
        // The roll/pitch gains of the default vehicle are the ones flown.
        assert!((t.roll.p - 0.10).abs() < 1e-12 && (t.pitch.i - 0.10).abs() < 1e-12);
    }

    #[test]
    fn a_heavier_yaw_inertia_raises_the_yaw_gain() {
        let mut p = Params::default();
        let base = derive(&p).yaw.p;
        p.vehicle.inertia_zz *= 4.0;
        let heavy = derive(&p).yaw.p;
        assert!(heavy > 3.0 * base, "{base} -> {heavy}");
        let mut q = Params::default();
        q.rotor.time_constant *= 2.0;
        assert!(derive(&q).yaw.p < base, "a slower rotor needs a lower gain");
    }
}
