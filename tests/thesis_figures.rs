//! The thesis's remaining figures: the force and torque pulses of Figs 4.5–4.11 as scenarios,
//! the continuously evaluated controller of its Simulink model, and the thrust figures.

use coaxsim::scenario::Scenario;

mod support;
use support::{coaxsim_ok, rows, scenario, tmp};

/// The metrics of a shipped scenario, computed from every step as `coaxsim replay` does.
fn step_metrics(name: &str) -> coaxsim::scenario::metrics::Metrics {
    let sc = scenario(name);
    let target = sc
        .events
        .iter()
        .filter_map(|e| e.setpoint)
        .next_back()
        .unwrap();
    let mut rec = coaxsim::scenario::metrics::MetricsRecorder::new(0.0, target);
    coaxsim::scenario::run_observed(&sc, |_| {}, Some(&mut |s| rec.push(s)));
    rec.finish()
}

#[test]
fn the_thesis_pulse_figures_do_what_the_readme_says() {
    // Figs 4.5 / 4.6: 74 N and 75 N for 0.5 s both crash in our model, touching the ground at
    // 2.38 s (the runs stop there).
    for name in ["thesis_fig4_5.toml", "thesis_fig4_6.toml"] {
        let m = step_metrics(name);
        let t = m.ground_contact_s.expect(name);
        assert!((t - 2.38).abs() < 0.01, "{name}: ground at {t}");
        assert!(
            m.max_tilt_deg > 170.0,
            "{name}: it turns over ({})",
            m.max_tilt_deg
        );
        assert!(m.thrust_range_n[1] == 18.0, "{name}: thrust saturates");
    }
    // Figs 4.8 / 4.9 / 4.11: 0.015 and 0.016 N·m for 0.3 s both recover: pushed 0.23 / 0.25 m
    // off, tilted 2.6 / 2.7°, back to within 1 mm.
    for (name, dist, tilt) in [
        ("thesis_fig4_8.toml", 0.233, 2.55),
        ("thesis_fig4_9.toml", 0.248, 2.70),
        ("thesis_fig4_11.toml", 0.233, 2.55),
    ] {
        let m = step_metrics(name);
        assert_eq!(m.ground_contact_s, None, "{name}");
        assert!(
            (m.max_distance_from_target_m - dist).abs() < 0.005,
            "{name}: {m:?}"
        );
        assert!((m.max_tilt_deg - tilt).abs() < 0.05, "{name}: {m:?}");
        assert!(m.final_error_m < 1e-3, "{name}: {m:?}");
    }
    let m = step_metrics("thesis_fig4_11.toml");
    assert!((m.thrust_range_n[0] - 8.45).abs() < 0.01 && (m.thrust_range_n[1] - 9.65).abs() < 0.01);
    assert!((m.max_gimbal_deg - 0.72).abs() < 0.01, "{m:?}");
}

#[test]
fn continuous_control_differs_from_the_held_input_by_millimetres() {
    let held = rows(&scenario("thesis_fig4_1.toml"));
    let cont = rows(&scenario("thesis_fig4_1_continuous.toml"));
    assert_eq!(held.len(), cont.len());
    let worst = held
        .iter()
        .zip(&cont)
        .map(|(a, b)| {
            (0..3)
                .map(|i| (a.snap.pos_n[i] - b.snap.pos_n[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(
        worst > 1.5e-3 && worst < 2.5e-3,
        "largest difference {worst} m"
    );
    // Continuous control is for the planar model (the thesis's Simulink set-up).
    let text = "name = \"c\"\nmodel = \"6dof\"\nend_time = 1.0\ncontrol = \"continuous\"\n";
    let e = Scenario::parse(text, "c.toml", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("c.toml:4") && e.contains("control"), "{e}");
}

#[test]
fn thrust_command_gives_the_thesis_operating_points() {
    let out = tmp("thrust");
    let st = coaxsim_ok([
        "thrust".as_ref(),
        "--plot".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let points = std::fs::read_to_string(out.join("thrust_points.csv")).unwrap();
    assert!(points.contains("\nhover,8.829,3097,4442\n"), "{points}");
    assert!(points.contains("\n18 N,18,4377,6252\n"), "{points}");
    let curves = std::fs::read_to_string(out.join("thrust_curves.csv")).unwrap();
    assert!(curves.starts_with(
        "rpm,ideal_single_n,ideal_coax_n,regression_n,corrected_pair_n,corrected_single_n\n"
    ));
    // Eq 4.4 as printed is unstable: the step response ends far from its DC gain × step.
    let tf = std::fs::read_to_string(out.join("tf_step.csv")).unwrap();
    let ys: Vec<f64> = tf
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1)?.parse::<f64>().ok())
        .collect();
    let amplitude = ys[ys.len() - 200..]
        .iter()
        .fold(0.0, |a: f64, y| a.max((y - 7.36).abs()));
    assert!(
        amplitude > 30.0,
        "oscillation still {amplitude} N at the end"
    );
    let png = std::fs::read(out.join("thrust.png")).unwrap();
    assert!(png.len() < 300_000 && &png[1..4] == b"PNG");
    let stdout = String::from_utf8_lossy(&st.stdout);
    assert!(stdout.contains("2 in the right half plane"), "{stdout}");
}

#[test]
fn the_thesis_step_responses_do_not_use_the_guidance_feed_forward() {
    // Fig 4.1 on the 6-DOF vehicle goes through the same controller as the daemon's flight
    // modes; with a step setpoint (no reference acceleration) it is the thesis's state feedback
    // exactly: the metrics are those of the planar replay to the step.
    let m = step_metrics("thesis_fig4_1_6dof.toml");
    let n = m.north.unwrap();
    let u = m.up.unwrap();
    assert_eq!(n.settling_time_s, Some(4.805));
    assert!((u.settling_time_s.unwrap() - 4.184).abs() < 1e-9);
    let p = step_metrics("thesis_fig4_1.toml");
    assert!((m.max_tilt_deg - p.max_tilt_deg).abs() < 1e-6);
    assert!(
        (m.max_tilt_deg - 16.6157).abs() < 1e-3,
        "{}",
        m.max_tilt_deg
    );
}
