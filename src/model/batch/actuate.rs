//! The actuators' step ([`Actuators::step`]) in lanes, on its plain path — realistic actuators,
//! no fault, a finite thrust command (what a fleet in flight takes): the servos' rate-limited
//! lag, the thrust and yaw torque clamped and split into rotor speeds by the thrust model, the
//! rotors' lag under the battery's supply, and the thrust and torque of those speeds, operation
//! for operation as the scalar code. The maxima with 0 that can meet a zero of either sign are
//! taken lane by lane in scalar code (`f64::max` leaves the sign of an equal zero to the
//! target); a group with a lane off the plain path steps its actuators in scalar code.

use super::lanes::{columns, Real};
use crate::model::actuators::{ActuatorState, Actuators};
use crate::model::rigid::AirframeInput;
use crate::model::{Command, Throttle};

/// `x.clamp(lo, hi)` lane by lane, as [`f64::clamp`] (a NaN stays NaN).
#[inline(always)]
fn clamp<R: Real>(x: R, lo: R, hi: R) -> R {
    let x = R::select(x.lt(lo), lo, x);
    R::select(x.gt(hi), hi, x)
}

/// A servo from `cur` toward `tgt` at the lag's factor `a`, at most `lim` a step.
#[inline(always)]
fn slew<R: Real>(cur: R, tgt: R, a: R, lim: R) -> R {
    cur + clamp((tgt - cur) * a, -lim, lim)
}

/// A rotor from `s` toward `t` at the lag's factor `b`.
#[inline(always)]
fn lag<R: Real>(s: R, t: R, b: R) -> R {
    s + (t - s) * b
}

/// Lane `i` holds `f(&xs[i])`.
#[inline(always)]
fn gather<R: Real, T>(xs: &[T], f: impl Fn(&T) -> f64) -> R {
    R::from_fn(|i| f(&xs[i]))
}

/// One lane's inputs: its actuators, their state, its command and the lags' step factors
/// (servo, rotor) from [`Actuators::plain_lags`].
pub type Plain<'a> = (&'a Actuators, &'a ActuatorState, &'a Command, (f64, f64));

/// [`Actuators::step`] of every lane of `lanes` (each on the plain path) by `dt[i]`, into
/// `out[i]`.
#[inline(always)]
pub fn step<R: Real>(lanes: &[Plain<'_>], dt: &[f64], out: &mut [ActuatorState]) {
    let lane = |f: fn(&Plain<'_>) -> f64| -> R { gather(lanes, f) };
    let (thrust_cmd, yaw_cmd) = {
        let of = |c: &Command| match c.throttle {
            Throttle::Thrust {
                thrust_n,
                yaw_torque_nm,
            } => (thrust_n, yaw_torque_nm),
            Throttle::Rotors { .. } => (f64::NAN, f64::NAN), // not on the plain path
        };
        (
            gather::<R, _>(lanes, |l| of(l.2).0),
            gather::<R, _>(lanes, |l| of(l.2).1),
        )
    };
    let dt = R::from_fn(|i| dt[i]);
    let zero = R::splat(0.0);
    // The servos: toward the clamped command at the lag's factor, at most `rate · dt` a step.
    let g = lane(|l| l.0.gimbal_max);
    let a = lane(|l| l.3 .0);
    let lim = lane(|l| l.0.servo_rate) * dt;
    let gimbal = [
        slew(
            lane(|l| l.1.gimbal[0]),
            clamp(lane(|l| l.2.gimbal_rad[0]), -g, g),
            a,
            lim,
        ),
        slew(
            lane(|l| l.1.gimbal[1]),
            clamp(lane(|l| l.2.gimbal_rad[1]), -g, g),
            a,
            lim,
        ),
    ];
    // The thrust and yaw torque commanded, clamped, as rotor speeds (`ThrustModel::split`).
    let f = clamp(thrust_cmd, zero, lane(|l| l.0.thrust_max));
    let tq_max = lane(|l| l.0.yaw_torque_max);
    let tq = clamp(yaw_cmd, -tq_max, tq_max);
    let (k1, k2, kq) = (
        lane(|l| l.0.thrust.k1),
        lane(|l| l.0.thrust.k2),
        lane(|l| l.0.thrust.kq),
    );
    let root = (-k1 + (k1 * k1 + R::splat(4.0) * k2 * f).sqrt()) / (R::splat(2.0) * k2);
    let w0 = R::select(f.le(zero), zero, root);
    let dw = clamp(tq / (R::splat(4.0) * kq * w0), -w0, w0);
    // (`kq` is not 0 on the plain path.)
    let even = w0.le(R::splat(1.0));
    let target = [R::select(even, w0, w0 + dw), R::select(even, w0, w0 - dw)];
    // Under the supply's cap (`clamp_finite` of a finite speed is its clamp), then the lag.
    let supply = clamp(lane(|l| l.0.supply), zero, R::splat(1.0));
    let cap = lane(|l| l.0.rpm_max) * supply;
    let b = lane(|l| l.3 .1);
    let rpm = [
        lag(lane(|l| l.1.rpm[0]), clamp(target[0], zero, cap), b),
        lag(lane(|l| l.1.rpm[1]), clamp(target[1], zero, cap), b),
    ];
    // The thrust (before its maximum with 0) and the yaw torque of those speeds.
    let half = R::splat(0.5);
    let raw = half * k2 * (rpm[0] * rpm[0] + rpm[1] * rpm[1]) + half * k1 * (rpm[0] + rpm[1]);
    let torque = kq * (rpm[0] * rpm[0] - rpm[1] * rpm[1]);
    let a = columns([gimbal[0], gimbal[1], rpm[0], rpm[1], raw, torque]);
    for (i, o) in out.iter_mut().enumerate().take(R::LANES) {
        let c = |k: usize| a[k][i];
        *o = ActuatorState {
            rpm: [c(2), c(3)],
            gimbal: [c(0), c(1)],
            out: AirframeInput {
                thrust_n: c(4).max(0.0),
                gimbal_roll: c(0),
                gimbal_pitch: c(1),
                rotor_torque_nm: c(5),
            },
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;
    use rand_core::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The lanes' step against [`Actuators::step`] for each lane, bit for bit.
    fn same<R: Real>(cases: &[(Actuators, ActuatorState, Command)], dt: f64) {
        for group in cases.chunks_exact(R::LANES) {
            let lanes: Vec<Plain<'_>> = group
                .iter()
                .map(|(a, s, c)| (a, s, c, a.plain_lags(c, dt).expect("plain")))
                .collect();
            let mut out = [ActuatorState::default(); 8];
            step::<R>(&lanes, &[dt; 8], &mut out);
            for ((a, s, c), o) in group.iter().zip(out) {
                let want = a.step(s, c, dt);
                let bits = |x: &ActuatorState| {
                    let o = x.out;
                    [
                        x.rpm[0],
                        x.rpm[1],
                        x.gimbal[0],
                        x.gimbal[1],
                        o.thrust_n,
                        o.rotor_torque_nm,
                    ]
                    .map(f64::to_bits)
                };
                assert_eq!(bits(&o), bits(&want), "{s:?} {c:?}");
            }
        }
    }

    #[test]
    fn the_plain_path_in_lanes_is_the_scalar_step_to_the_bit() {
        let p = Params::default();
        let dt = p.simulation.dt;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(45);
        let mut u =
            |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / 2f64.powi(53);
        let mut cases = Vec::new();
        for k in 0..4000 {
            let mut a = Actuators::new(&p);
            a.supply = if k % 7 == 0 { u(0.2, 1.0) } else { 1.0 };
            let s = ActuatorState {
                rpm: [u(0.0, 5000.0), u(0.0, 5000.0)],
                gimbal: [u(-0.3, 0.3), u(-0.3, 0.3)],
                ..Default::default()
            };
            // Thrust below 0, near 0 (a rotor speed under 1 rpm), in range and past the limit;
            // yaw torques past theirs; gimbal commands past theirs, and zeros of both signs.
            let thrust = match k % 5 {
                0 => u(-5.0, 0.0),
                1 => u(0.0, 1e-5),
                2 => -0.0,
                _ => u(0.0, 40.0),
            };
            let c = Command {
                throttle: Throttle::Thrust {
                    thrust_n: thrust,
                    yaw_torque_nm: u(-2.0, 2.0),
                },
                gimbal_rad: [u(-0.6, 0.6), if k % 3 == 0 { -0.0 } else { u(-0.6, 0.6) }],
            };
            cases.push((a, s, c));
        }
        same::<f64>(&cases, dt);
        #[cfg(target_arch = "x86_64")]
        same::<super::super::x86::X2>(&cases, dt);
    }
}
