//! The sensors and the estimate, without sockets: a barometer drift moves the true height at
//! the drift's rate in a replayed scenario, the sensors are seeded (the same seed gives the same
//! bits, another seed other bits), and replays stay on the exact state unless they ask.

mod support;

use coaxsim::model::Params;
use coaxsim::sim::craft::Craft;
use coaxsim::sim::Mode;

#[test]
fn a_barometer_drift_sinks_the_true_height_at_its_rate() {
    let sc = support::scenario("sensors_baro_drift.toml");
    assert!(
        !sc.params.sim.is_truth(),
        "the scenario asks for the sensors"
    );
    let rows = support::rows(&sc);
    let at = |t: f64| {
        let r = rows
            .iter()
            .min_by(|a, b| (a.snap.t - t).abs().total_cmp(&(b.snap.t - t).abs()))
            .unwrap();
        -r.snap.pos_n[2]
    };
    for t in [12.0, 16.0, 19.5] {
        assert!(
            (at(t) - 5.0).abs() < 0.15,
            "holds 5 m before the drift: {} at {t} s",
            at(t)
        );
    }
    // Least squares over 30–50 s, well after the estimate has caught the drift.
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.snap.t >= 30.0 && r.snap.t <= 50.0)
        .map(|r| (r.snap.t, -r.snap.pos_n[2]))
        .collect();
    let n = pts.len() as f64;
    let (mt, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    eprintln!("true height's rate under a 0.1 m/s barometer drift: {slope:.4} m/s");
    assert!(
        (slope + 0.1).abs() < 0.01,
        "sinks at {slope} m/s, the drift is 0.1 m/s"
    );
}

fn hover_bits(seed: u32, noise: f64) -> Vec<u64> {
    let mut p = Params::default();
    p.sim.seed = seed;
    p.sim.gps_noise_m = noise;
    let mut c = Craft::hovering(p, 5.0).unwrap();
    for _ in 0..5000 {
        c.step();
    }
    let s = &c.vehicle.state;
    [s.p_n.x, s.p_n.y, s.p_n.z, s.v_n.x, s.q_nb.w, s.w_b.z]
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn the_sensors_are_seeded() {
    assert_eq!(
        hover_bits(4, 0.5),
        hover_bits(4, 0.5),
        "same seed, same bits"
    );
    assert_ne!(
        hover_bits(4, 0.5),
        hover_bits(5, 0.5),
        "another seed, other noise"
    );
}

#[test]
fn the_exact_state_switch_removes_the_sensors() {
    let mut p = Params::default();
    p.sim.truth = 1;
    let mut c = Craft::hovering(p.clone(), 5.0).unwrap();
    assert!(c.sensors.is_none());
    // Replays default to it (every thesis figure reproduces to its bits).
    let sc = support::scenario("mission_square.toml");
    assert!(sc.params.sim.is_truth());
    // And a vehicle switched to the sensors mid-flight gets them, and flies on.
    p.sim.truth = 0;
    c.handle(coaxsim::sim::port::Request::Params(Box::new(p)));
    assert!(c.sensors.is_some());
    for _ in 0..3000 {
        c.step();
    }
    assert_eq!(c.flight.mode, Mode::Loiter);
    assert!((c.vehicle.state.p_n.z + 5.0).abs() < 0.2);
}
