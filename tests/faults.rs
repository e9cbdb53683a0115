//! Injected vehicle faults in closed loop (6-DOF, realistic actuators, state feedback): what the
//! vehicle does and what the records show.

mod common;

use std::time::Duration;

use coaxsim::scenario::{run, Row, Scenario};
use common::Daemon;
use mavlink::dialects::ardupilotmega::*;

/// Hover at 3 m from t = 0; `events` (TOML `[[event]]` tables) follow.
fn hover_with(events: &str, end: f64) -> Vec<Row> {
    let text = format!(
        "name = \"fault\"\nmodel = \"6dof\"\nactuators = \"realistic\"\nend_time = {end}\nrate_hz = 50\n\
         [[event]]\nat = 0.0\nsetpoint = [0.0, 0.0, -3.0]\n{events}"
    );
    let sc = Scenario::parse(&text, "fault.toml", None).unwrap();
    let mut out = Vec::new();
    run(&sc, |r| out.push(*r));
    out
}

fn at(rows: &[Row], t: f64) -> &Row {
    rows.iter().find(|r| r.snap.t >= t - 1e-9).unwrap()
}

fn parse_err(text: &str) -> String {
    match Scenario::parse(text, "bad.toml", None) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

const LOWER_80: &str = "[[event]]\nat = 10.0\nset = { \"faults.rotor_lower_efficiency\" = 0.8 }\n";

#[test]
fn a_weakened_rotor_costs_altitude_and_heading_but_it_flies_on() {
    let r = hover_with(LOWER_80, 30.0);
    let before = &at(&r, 9.9).snap;
    assert!((before.pos_n[2] + 3.0).abs() < 0.01 && before.rates_b[2].abs() < 1e-6);
    let after = &at(&r, 29.9).snap;
    // Proportional feedback holds a lower altitude with less thrust per rpm...
    assert!(
        after.pos_n[2] > -2.9 && after.pos_n[2] < -2.2,
        "down {}",
        after.pos_n[2]
    );
    // ...pushes the weak rotor faster, but its 0.05 N·m yaw budget cannot cancel the
    // imbalance: the vehicle turns, at a rate the body's yaw drag limits.
    assert!(after.rpm[1] > after.rpm[0] + 100.0, "{:?}", after.rpm);
    assert!(after.rates_b[2].abs() > 1.0 && after.rates_b[2].abs() < 50.0);
    assert!(!after.landed);
}

#[test]
fn a_stopped_rotor_brings_it_down_spinning() {
    let r = hover_with(
        "[[event]]\nat = 10.0\nset = { \"faults.rotor_lower_efficiency\" = 0.0 }\n",
        20.0,
    );
    let s = &at(&r, 11.0).snap;
    assert!(s.rpm[1] < 1.0, "the stopped rotor reports {} rpm", s.rpm[1]);
    let end = &at(&r, 19.9).snap;
    assert!(
        end.landed && end.pos_n[2].abs() < 1e-3,
        "down {}",
        end.pos_n[2]
    );
    assert!(end.rates_b[2].abs() > 10.0 && end.rates_b[2].abs() < 200.0);
    assert!(
        r.iter().all(|row| row.snap.pos_n[2] <= 1e-9),
        "never below the ground"
    );
}

#[test]
fn a_stuck_pitch_servo_leaves_only_roll_to_steer() {
    let r = hover_with(
        "[[event]]\nat = 10.0\nset = { \"faults.servo_pitch_stuck\" = 1.0 }\n\
         [[event]]\nat = 11.0\nsetpoint = [4.0, 4.0, -3.0]\n",
        30.0,
    );
    let held = at(&r, 10.0).snap.gimbal[1];
    assert!(r
        .iter()
        .filter(|x| x.snap.t >= 10.02)
        .all(|x| x.snap.gimbal[1] == held));
    let end = &at(&r, 29.9).snap;
    assert!(
        (end.pos_n[1] - 4.0).abs() < 0.1,
        "east reached: {}",
        end.pos_n[1]
    );
    assert!(
        end.pos_n[0].abs() < 0.1,
        "north unreachable: {}",
        end.pos_n[0]
    );
}

#[test]
fn battery_sag_drops_the_voltage_and_too_much_grounds_it() {
    let healthy = hover_with("", 20.0);
    let mild = hover_with(
        "[[event]]\nat = 10.0\nset = { \"faults.battery_sag_ohm\" = 0.05 }\n",
        20.0,
    );
    let (h, m) = (&at(&healthy, 19.9).snap, &at(&mild, 19.9).snap);
    assert!(
        h.batt_voltage - m.batt_voltage > 0.5,
        "{} vs {}",
        h.batt_voltage,
        m.batt_voltage
    );
    assert!(
        (m.pos_n[2] + 3.0).abs() < 0.05,
        "still hovers: {}",
        m.pos_n[2]
    );
    let severe = hover_with(
        "[[event]]\nat = 10.0\nset = { \"faults.battery_sag_ohm\" = 0.2 }\n",
        20.0,
    );
    let s = &at(&severe, 19.9).snap;
    assert!(
        s.landed,
        "top speed below hover: it comes down ({})",
        s.pos_n[2]
    );
    assert!(s.batt_voltage < 9.0);
}

#[test]
fn fault_events_are_checked_when_the_scenario_loads() {
    let head = "name = \"x\"\nend_time = 5.0\n";
    let e = parse_err(&format!(
        "{head}model = \"planar\"\n[[event]]\nat = 1.0\nset = {{ \"faults.servo_roll_stuck\" = 1.0 }}\n"
    ));
    assert!(e.contains("bad.toml:4") && e.contains("6dof"), "{e}");
    let e = parse_err(&format!(
        "{head}model = \"6dof\"\n[[event]]\nat = 1.0\nset = {{ \"simulation.dt\" = 0.002 }}\n"
    ));
    assert!(
        e.contains("simulation.dt") && e.contains("may change"),
        "{e}"
    );
    let e = parse_err(&format!(
        "{head}model = \"6dof\"\n[[event]]\nat = 1.0\nset = {{ \"faults.rotor_upper_efficiency\" = 1.5 }}\n"
    ));
    assert!(
        e.contains("bad.toml:4") && e.contains("rotor_upper_efficiency"),
        "{e}"
    );
    let e = parse_err(&format!(
        "{head}model = \"6dof\"\n[[event]]\nat = 1.0\nset = {{ \"faults.nope\" = 1.0 }}\n"
    ));
    assert!(e.contains("faults.nope"), "{e}");
}

#[test]
fn fault_runs_are_deterministic() {
    let a = hover_with(LOWER_80, 15.0);
    let b = hover_with(LOWER_80, 15.0);
    assert!(a.iter().zip(&b).all(|(x, y)| x.snap == y.snap));
}

#[test]
fn a_fault_set_over_mavlink_is_announced_flown_and_shown_in_health() {
    let d = Daemon::start(5.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    c.take_off(1, 3.0);
    assert!(c
        .wait_position(Duration::from_secs(10), |p| (p.relative_alt - 3000).abs()
            < 150)
        .is_some());
    let motors = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    let healthy = |c: &common::Client| {
        c.wait(Duration::from_secs(3), |_, m| match m {
            MavMessage::SYS_STATUS(s) => Some(s.onboard_control_sensors_health.contains(motors)),
            _ => None,
        })
    };
    assert_eq!(healthy(&c), Some(true));
    assert_eq!(c.set_param("FLT_ROT_LO_EFF", 0.0), Some(0.0));
    let text = c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::STATUSTEXT(t) => {
            let s = t.text.to_str().unwrap_or("").to_string();
            s.starts_with("Fault injected").then_some(s)
        }
        _ => None,
    });
    assert_eq!(text.as_deref(), Some("Fault injected: lower rotor stopped"));
    // The physics has it: the lower rotor spins down.
    let stopped = c.wait(Duration::from_secs(5), |_, m| match m {
        MavMessage::RPM(r) if r.rpm2 < 1.0 && r.rpm1 > 1000.0 => Some(()),
        _ => None,
    });
    assert!(stopped.is_some(), "lower rotor at 0 rpm in RPM");
    assert_eq!(healthy(&c), Some(false), "motor outputs unhealthy");
    assert_eq!(c.set_param("FLT_ROT_LO_EFF", 1.0), Some(1.0));
    let cleared = c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::STATUSTEXT(t) => {
            (t.text.to_str().unwrap_or("") == "Faults cleared").then_some(())
        }
        _ => None,
    });
    assert!(cleared.is_some());
    assert_eq!(healthy(&c), Some(true));
}
