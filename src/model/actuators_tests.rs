//! Tests of the actuators: limits, lags, faults and the thrust split.

use super::*;

fn thrust_cmd(f: f64, g: f64) -> Command {
    Command {
        throttle: Throttle::Thrust {
            thrust_n: f,
            yaw_torque_nm: 0.0,
        },
        gimbal_rad: [0.0, g],
    }
}

#[test]
fn ideal_is_instant_and_clamped() {
    let mut p = Params::default();
    p.simulation.actuators = ActuatorKind::Ideal;
    let a = Actuators::new(&p);
    let s = a.step(&ActuatorState::default(), &thrust_cmd(25.0, 1.0), 1e-3);
    assert_eq!(s.out.thrust_n, 18.0);
    assert_eq!(s.out.gimbal_pitch, 14f64.to_radians());
    assert!((s.rpm[0] - 4378.0).abs() < 10.0);
}

#[test]
fn realistic_lags_and_rate_limits() {
    let a = Actuators::new(&Params::default());
    let mut s = ActuatorState::default();
    s = a.step(&s, &thrust_cmd(8.829, 0.2), 1e-3);
    assert!(s.out.thrust_n < 1.0, "rotor must lag");
    assert!(
        s.gimbal[1] <= 400f64.to_radians() * 1e-3 + 1e-12,
        "servo must be rate-limited"
    );
    for _ in 0..2000 {
        s = a.step(&s, &thrust_cmd(8.829, 0.2), 1e-3);
    }
    assert!(
        (s.out.thrust_n - 8.829).abs() < 1e-3,
        "settles to {}",
        s.out.thrust_n
    );
    assert!((s.gimbal[1] - 0.2).abs() < 1e-6);
}

#[test]
fn nan_commands_are_harmless() {
    let a = Actuators::new(&Params::default());
    let cmd = Command {
        throttle: Throttle::Rotors {
            rpm: [f64::NAN, f64::INFINITY],
        },
        gimbal_rad: [f64::NAN, f64::NEG_INFINITY],
    };
    let s = a.step(&ActuatorState::default(), &cmd, 1e-3);
    assert!(s.rpm.iter().chain(s.gimbal.iter()).all(|v| v.is_finite()));
    assert!(s.out.thrust_n.is_finite());
}

fn hover_cmd() -> Command {
    thrust_cmd(8.829, 0.0)
}

fn settle(a: &Actuators, cmd: &Command) -> ActuatorState {
    let mut s = ActuatorState::default();
    for _ in 0..3000 {
        s = a.step(&s, cmd, 1e-3);
    }
    s
}

#[test]
fn a_stopped_rotor_spins_down_and_unbalances_yaw() {
    let mut p = Params::default();
    p.faults.rotor_lower_efficiency = 0.0;
    let a = Actuators::new(&p);
    assert!(a.faulty);
    let s = settle(&a, &hover_cmd());
    assert_eq!(s.rpm[1], 0.0, "lower rotor reports 0 rpm");
    let healthy = settle(&Actuators::new(&Params::default()), &hover_cmd());
    assert!((s.out.thrust_n - 0.5 * healthy.out.thrust_n).abs() < 1e-6);
    // Only the upper rotor's drag torque is left: it is no longer balanced.
    assert!(healthy.out.rotor_torque_nm.abs() < 1e-9);
    assert!((s.out.rotor_torque_nm - a.thrust.kq * s.rpm[0].powi(2)).abs() < 1e-12);
    // Ideal actuators take the same path when faulty.
    p.simulation.actuators = ActuatorKind::Ideal;
    let i = Actuators::new(&p).step(&ActuatorState::default(), &hover_cmd(), 1e-3);
    assert_eq!(i.rpm[1], 0.0);
    assert!(i.out.thrust_n < 5.0);
}

#[test]
fn lost_efficiency_scales_thrust_at_the_same_speed() {
    let mut p = Params::default();
    p.faults.rotor_upper_efficiency = 0.6;
    let s = settle(&Actuators::new(&p), &hover_cmd());
    let h = settle(&Actuators::new(&Params::default()), &hover_cmd());
    assert!((s.rpm[0] - h.rpm[0]).abs() < 1e-9, "same speed");
    assert!((s.out.thrust_n - 0.8 * h.out.thrust_n).abs() < 1e-6);
}

#[test]
fn a_stuck_servo_holds_its_angle() {
    let mut p = Params::default();
    let a = Actuators::new(&p);
    let mut s = ActuatorState::default();
    for _ in 0..500 {
        s = a.step(&s, &thrust_cmd(8.0, 0.1), 1e-3);
    }
    let held = s.gimbal[1];
    assert!(held > 0.09);
    p.faults.servo_pitch_stuck = 1;
    let stuck = Actuators::new(&p);
    let mut roll_cmd = thrust_cmd(8.0, -0.2);
    roll_cmd.gimbal_rad[0] = 0.1;
    for _ in 0..500 {
        s = stuck.step(&s, &roll_cmd, 1e-3);
    }
    assert_eq!(s.gimbal[1], held, "pitch stays where it stuck");
    assert!(s.gimbal[0] > 0.09, "roll still moves");
}

#[test]
fn a_sagging_supply_caps_rotor_speed() {
    let mut p = Params::default();
    p.faults.battery_sag_ohm = 0.1; // only marks the actuators faulty here
    let mut a = Actuators::new(&p);
    a.supply = 0.5;
    let s = settle(&a, &thrust_cmd(18.0, 0.0));
    assert!(s.rpm[0] <= 0.5 * a.rpm_max + 1e-9 && s.rpm[0] > 0.49 * a.rpm_max);
}
