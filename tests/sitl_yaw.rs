//! ArduCopter's yaw control, emulated from its source (AC_AttitudeControl's sqrt controller on
//! the angle, AC_PID with its rate-error filter at 400 Hz, AP_MotorsCoax's mixer and thrust
//! curve), closed around coaxsim's SITL lock-step: the generated parameters hold yaw and take a
//! 90° step cleanly; the earlier hand-written ones oscillate.

use std::f64::consts::PI;

use coaxsim::model::{Params, Vehicle};
use coaxsim::sitl::lockstep::{Lockstep, StepSize};
use coaxsim::sitl::mapping::ChannelMap;
use coaxsim::sitl::packet::ServoPacket;
use coaxsim::sitl::tune::{self, Motors, RateGains};
use serde_json::Value;

mod support;

/// ArduCopter's fast loop.
const HZ: u16 = 400;

/// `ATC_ANG_YAW_P` (ArduCopter's default) and `ATC_ACCEL_Y_MAX` 18000 cdeg/s².
const ANG_P: f64 = 4.5;
const ACCEL_MAX: f64 = 180.0 * PI / 180.0;

/// AP_Math's `sqrt_controller`: linear near zero, then the speed that stops at the target
/// under the acceleration limit; never more than the error can close in one step.
fn sqrt_controller(err: f64, p: f64, accel: f64, dt: f64) -> f64 {
    let linear = accel / (p * p);
    let c = if err > linear {
        (2.0 * accel * (err - 0.5 * linear)).sqrt()
    } else if err < -linear {
        -(2.0 * accel * (-err - 0.5 * linear)).sqrt()
    } else {
        err * p
    };
    c.clamp(-err.abs() / dt, err.abs() / dt)
}

/// The yaw angle and rate controllers (AC_PID: P and I on the filtered rate error).
struct Yaw {
    g: RateGains,
    flte_hz: f64,
    err: f64,
    integ: f64,
}

impl Yaw {
    fn out(&mut self, target: f64, yaw: f64, rate: f64, dt: f64) -> f64 {
        let e = (target - yaw + PI).rem_euclid(2.0 * PI) - PI;
        let rate_target = sqrt_controller(e, ANG_P, ACCEL_MAX, dt);
        let a = dt / (dt + 1.0 / (2.0 * PI * self.flte_hz));
        self.err += a * ((rate_target - rate) - self.err);
        self.integ = (self.integ + self.g.i * self.err * dt).clamp(-0.5, 0.5);
        (self.g.p * self.err + self.integ).clamp(-1.0, 1.0)
    }
}

/// The state a reply reports: yaw, yaw rate, roll, pitch, body rates, altitude, climb rate.
struct Seen {
    att: [f64; 3],
    gyro: [f64; 3],
    alt: f64,
    climb: f64,
}

fn seen(reply: &str) -> Seen {
    let v: Value = serde_json::from_str(reply.trim()).unwrap();
    let a = |k: &str, i: usize| v[k][i].as_f64().unwrap();
    Seen {
        att: [a("attitude", 0), a("attitude", 1), a("attitude", 2)],
        gyro: [
            v["imu"]["gyro"][0].as_f64().unwrap(),
            v["imu"]["gyro"][1].as_f64().unwrap(),
            v["imu"]["gyro"][2].as_f64().unwrap(),
        ],
        alt: -a("position", 2),
        climb: -a("velocity", 2),
    }
}

/// Flies coaxsim under the emulated controllers: take-off to 5 m, a hold with a 2° yaw target
/// (the small error a take-off leaves), then a 90° yaw step; returns (largest |yaw rate| in the
/// last 7 s of the hold, deg/s; the step's overshoot, deg; the step's time to within 5°, s).
fn fly(g: RateGains, flte_hz: f64) -> (f64, f64, f64) {
    let p = Params::default();
    let m = Motors::default();
    let hover = tune::hover_throttle(&p, &m);
    let mut ls = Lockstep::new(
        Vehicle::new(p.clone()),
        ChannelMap::coax(&p),
        StepSize::FrameRate,
        false,
    );
    let dt = 1.0 / f64::from(HZ);
    let mut yaw = Yaw {
        g,
        flte_hz,
        err: 0.0,
        integ: 0.0,
    };
    let mut pwm = [0u16; 32];
    let (mut hold_max, mut overshoot, mut settled) = (0.0f64, 0.0f64, None);
    let mut s = seen(ls.handle(&packet(1, &pwm)).unwrap());
    let (t_hold, t_step, t_end) = (10.0, 20.0, 30.0);
    let mut target = 0.0;
    for k in 2..(t_end / dt) as u32 {
        let t = f64::from(k) * dt;
        if t >= t_hold {
            target = 2f64.to_radians();
        }
        if t >= t_step {
            target = PI / 2.0;
        }
        // Altitude and attitude as the fake autopilot of tests/sitl.rs holds them.
        let thr = (hover + 0.08 * (5.0 - s.alt) - 0.08 * s.climb).clamp(0.0, 1.0);
        let roll = (2.0 * -s.att[0] - 0.3 * s.gyro[0]).clamp(-1.0, 1.0);
        let pitch = (2.0 * -s.att[1] - 0.3 * s.gyro[1]).clamp(-1.0, 1.0);
        // Yaw only once airborne (ArduCopter holds it from the ground too; the ground's
        // friction is not what is tested).
        let y = if s.alt > 0.5 {
            yaw.out(target, s.att[2], s.gyro[2], dt)
        } else {
            0.0
        };
        let servo = |a: f64| (1500.0 + 400.0 * a).round() as u16;
        pwm[..6].copy_from_slice(&[
            servo(roll),
            servo(pitch),
            servo(-roll),
            servo(-pitch),
            m.pwm(thr + 0.5 * y).round() as u16,
            m.pwm(thr - 0.5 * y).round() as u16,
        ]);
        s = seen(ls.handle(&packet(k, &pwm)).unwrap());
        if (t_hold + 3.0..t_step).contains(&t) {
            hold_max = hold_max.max(s.gyro[2].abs().to_degrees());
        }
        if t >= t_step {
            let e = (s.att[2] - PI / 2.0).to_degrees();
            overshoot = overshoot.max(e);
            if e.abs() < 5.0 && settled.is_none() {
                settled = Some(t - t_step);
            }
        }
    }
    (hold_max, overshoot, settled.unwrap_or(f64::INFINITY))
}

fn packet(frame: u32, pwm: &[u16; 32]) -> Vec<u8> {
    ServoPacket {
        frame_rate: HZ,
        frame_count: frame,
        pwm: *pwm,
        channels: 16,
    }
    .encode()
}

#[test]
fn the_generated_yaw_gains_hold_and_step_cleanly() {
    let t = tune::derive(&Params::default());
    let (hold, overshoot, to5) = fly(t.yaw, tune::YAW_FLTE_HZ);
    eprintln!(
        "generated ATC_RAT_YAW_P {} I {} FLTE {}: hold yaw rate max {hold:.2} deg/s; 90 deg step overshoot {overshoot:.2} deg, within 5 deg after {to5:.2} s",
        t.yaw.p, t.yaw.i, tune::YAW_FLTE_HZ
    );
    // The gains a real ArduCopter flew cleanly (P 0.03, I 0.003, FLTE 20), for comparison.
    let flown = RateGains {
        p: 0.03,
        i: 0.003,
        d: 0.0,
    };
    let (h, o, s) = fly(flown, 20.0);
    let (_, pm, gm) = tune::yaw_margins(&flown, t.yaw_authority, 0.05);
    eprintln!("flown P 0.03 I 0.003 FLTE 20: hold {h:.2} deg/s, overshoot {o:.2} deg, within 5 deg after {s:.2} s; phase margin {pm:.1} deg, gain margin {gm:.2}");
    assert!(hold < 5.0, "hold: yaw rate up to {hold} deg/s");
    assert!(overshoot < 10.0, "overshoot {overshoot} deg");
    assert!(to5 < 3.0, "within 5 deg after {to5} s");
}

#[test]
fn the_earlier_hand_written_yaw_gains_oscillate() {
    // ATC_RAT_YAW_P 0.30, I 0.03 with the 5 Hz error filter: what a real ArduCopter flew
    // with yaw swinging +-50-100 deg.
    let old = RateGains {
        p: 0.30,
        i: 0.03,
        d: 0.0,
    };
    let (hold, overshoot, _) = fly(old, 5.0);
    eprintln!("earlier P 0.30 I 0.03 FLTE 5: hold yaw rate max {hold:.1} deg/s; step overshoot {overshoot:.1} deg");
    assert!(hold > 50.0, "it oscillates: yaw rate up to {hold} deg/s");
}

#[test]
fn the_shipped_parm_file_is_the_generated_one() {
    let p = Params::default();
    let t = tune::derive(&p);
    let text = coaxsim::sitl::parm::parm_file(
        &p,
        &t,
        "the embedded default vehicle (params/coaxuav_v2.toml)",
    );
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params/ardupilot_coax.parm"),
    )
    .unwrap();
    assert_eq!(
        shipped, text,
        "params/ardupilot_coax.parm is stale: run `coaxsim ardupilot-params --out params/ardupilot_coax.parm`"
    );
}

#[test]
fn the_command_derives_the_file_from_the_vehicle_given() {
    let dir = support::tmp("apparm");
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params/coaxuav_v2.toml"),
    )
    .unwrap();
    let heavy: String = base
        .lines()
        .map(|l| {
            if l.starts_with("inertia_zz") {
                "inertia_zz = 0.002".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let vehicle = dir.join("heavy.toml");
    std::fs::write(&vehicle, heavy).unwrap();
    let out = dir.join("heavy.parm");
    support::coaxsim_ok([
        "--params".as_ref(),
        vehicle.as_os_str(),
        "ardupilot-params".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let value = |name: &str| -> f64 {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .unwrap()
            .parse()
            .unwrap()
    };
    let default = tune::derive(&Params::default()).yaw.p;
    // Four times the yaw inertia: about four times the gain for the same crossover.
    assert!(
        (value("ATC_RAT_YAW_P") / default - 4.0).abs() < 0.1,
        "{}",
        value("ATC_RAT_YAW_P")
    );
    assert_eq!(value("FRAME_CLASS"), 9.0);
}

#[test]
fn bench_sitl_measures_both_ways_of_waiting() {
    let run = support::coaxsim_ok(["bench", "--sitl", "--seconds", "0.1", "--json"]);
    let v: Value = serde_json::from_slice(&run.stdout).unwrap();
    for way in ["busy_poll", "blocking"] {
        let speed = v[format!("sitl_speed_x_{way}")].as_f64().unwrap();
        assert!(speed > 0.5, "{way}: {speed}x");
        assert_eq!(
            v[format!("sitl_speed_x_{way}_rounds")]
                .as_array()
                .unwrap()
                .len(),
            5
        );
        assert!(v[format!("sitl_rtt_p99_us_{way}")].as_u64().unwrap() > 0);
        let ours = v[format!("sitl_exchanges_per_s_{way}")].as_f64().unwrap();
        let none = v[format!("sitl_exchanges_per_s_do_nothing_{way}")]
            .as_f64()
            .unwrap();
        let ratio = v[format!("sitl_exchanges_ratio_{way}")].as_f64().unwrap();
        assert!(
            ours > 100.0 && none > 100.0,
            "{way}: {ours} and {none} exchanges/s"
        );
        assert!(
            (ratio - ours / none).abs() < 1e-9,
            "{way}: the ratio is of the two rates"
        );
    }
    assert_eq!(
        v["sitl_exchanges_ratio"],
        v["sitl_exchanges_ratio_busy_poll"]
    );
}
