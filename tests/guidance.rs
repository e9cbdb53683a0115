//! The internal flight modes' guidance: jerk-limited trajectories with acceleration
//! feed-forward around the thesis's state feedback (default vehicle: realistic actuators,
//! computed gains). Deterministic replays of the daemon's own flight logic.

use coaxsim::model::{Disturbance, Params};
use coaxsim::scenario::{run, Scenario};
use coaxsim::sim::craft::Craft;
use coaxsim::sim::Mode;

/// Steps `craft` for `secs` s, calling `f` with (t s, position NED, speed m/s) after each step.
fn fly(craft: &mut Craft, secs: f64, mut f: impl FnMut(f64, [f64; 3], f64)) {
    let dt = craft.vehicle.dt();
    for _ in 0..(secs / dt).round() as usize {
        craft.step_with(&Disturbance::default());
        craft.flight.events.clear();
        let s = &craft.vehicle.state;
        f(craft.vehicle.time_s, s.p_n.into(), s.v_n.norm());
    }
}

/// A default vehicle, armed in GUIDED and taken off to 5 m; returns the take-off's overshoot.
fn take_off() -> (Craft, f64) {
    let mut c = Craft::new(Params::default());
    // The daemon's vehicle: it flies on its sensors' estimate (a 5 Hz GPS, a noisy barometer).
    assert!(c.sensors.is_some(), "flies on the estimate");
    c.flight.set_mode(Mode::Guided, &c.vehicle).unwrap();
    c.flight.arm(true, false, &c.vehicle).unwrap();
    c.flight.takeoff(5.0, &c.vehicle).unwrap();
    let mut top: f64 = 0.0;
    fly(&mut c, 12.0, |_, p, _| top = top.max(-p[2]));
    let alt = -c.vehicle.state.p_n.z;
    assert!((alt - 5.0).abs() < 0.05, "holds 5 m: {alt}");
    (c, top - 5.0)
}

#[test]
fn take_off_to_5_m_overshoots_at_most_10_cm() {
    let (_, over) = take_off();
    eprintln!("take-off to 5 m: overshoot {over:.4} m");
    assert!(over <= 0.10, "take-off overshoot {over} m");
}

#[test]
fn a_10_m_guided_move_arrives_in_5_s_and_overshoots_at_most_30_cm() {
    let (mut c, _) = take_off();
    let t0 = c.vehicle.time_s;
    c.flight.goto([10.0, 0.0, -5.0], None, &c.vehicle).unwrap();
    let (mut within_1m, mut over, mut top) = (None, 0.0f64, 0.0f64);
    let mut last_out = t0;
    fly(&mut c, 15.0, |t, p, v| {
        if within_1m.is_none() && (p[0] - 10.0).abs() < 1.0 {
            within_1m = Some(t - t0);
        }
        over = over.max(p[0] - 10.0);
        top = top.max(v);
        if (p[0] - 10.0).abs() > 0.3 {
            last_out = t;
        }
    });
    let within = within_1m.expect("reaches within 1 m");
    eprintln!(
        "10 m move: within 1 m after {within:.2} s, overshoot {over:.3} m, within 0.3 m from {:.2} s, top speed {top:.2} m/s",
        last_out - t0
    );
    assert!(within <= 5.0, "within 1 m after {within} s");
    assert!(over <= 0.30, "overshoot {over} m");
    assert!(
        last_out - t0 < 10.0,
        "settled within 0.3 m after {} s",
        last_out - t0
    );
    assert!(top <= 3.3, "top speed {top} m/s (reference limit 3 m/s)");
}

#[test]
fn the_square_mission_follows_its_legs_and_lands_home() {
    // mission_square.toml without its wind, turbulence and gust.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/scenarios/mission_square.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let calm: String = text
        .split("[[event]]")
        .next()
        .unwrap()
        .replace("turbulence = 0.3", "turbulence = 0.0");
    let sc = Scenario::parse(&calm, path, std::path::Path::new(path).parent()).unwrap();
    let mut track = Vec::new();
    run(&sc, |r| track.push((r.snap.pos_n, r.mode, r.snap.landed)));
    // The plan: take off to 5 m, then (8, 0), (8, 8), (0, 8) North/East, then RTL.
    let corners = [[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0], [0.0, 0.0]];
    let near = |c: &[f64; 2], p: &[f64; 3]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
    for c in &corners[1..4] {
        let closest = track
            .iter()
            .map(|(p, _, _)| near(c, p))
            .fold(f64::INFINITY, f64::min);
        eprintln!("waypoint {c:?}: closest {closest:.3} m");
        assert!(
            closest <= 1.0,
            "passes {c:?} within its 1 m acceptance radius: {closest}"
        );
    }
    // Cross-track error on each leg, away from the corners (1.5 m at each end).
    for leg in corners[1..].windows(2) {
        let (a, b) = (leg[0], leg[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let (ux, uy) = ((b[0] - a[0]) / len, (b[1] - a[1]) / len);
        let worst = track
            .iter()
            .filter(|(p, _, _)| -p[2] > 4.0)
            .filter_map(|(p, _, _)| {
                let (dx, dy) = (p[0] - a[0], p[1] - a[1]);
                let along = dx * ux + dy * uy;
                let across = (-dx * uy + dy * ux).abs();
                (along > 1.5 && along < len - 1.5 && across < 3.0).then_some(across)
            })
            .fold(0.0f64, f64::max);
        eprintln!("leg {a:?} -> {b:?}: cross-track error at most {worst:.3} m");
        assert!(
            worst <= 0.5,
            "cross-track error {worst} m on the leg {a:?} -> {b:?}"
        );
    }
    let (end, mode, landed) = track.last().unwrap();
    assert!(
        *landed && *mode == "DISARMED",
        "landed and disarmed: {mode}"
    );
    eprintln!("lands {:.3} m from home", near(&[0.0, 0.0], end));
    assert!(
        near(&[0.0, 0.0], end) <= 0.3,
        "lands {} m from home",
        near(&[0.0, 0.0], end)
    );
}
