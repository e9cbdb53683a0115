//! Scenario replay: the thesis's flights reproduced, determinism, and bad files.

use coaxsim::scenario::metrics::metrics;
use coaxsim::scenario::{Row, Scenario};

use std::path::Path;
use std::process::Command;

mod support;
use support::{coaxsim_ok, rows, scenario, shipped, tmp};

fn check_fig4_1(sc: &Scenario) -> Vec<Row> {
    let r = rows(sc);
    let m = metrics(&r, 0.0, [8.0, 0.0, -7.0]);
    for (axis, s) in [("north", m.north.unwrap()), ("up", m.up.unwrap())] {
        assert!(
            (s.final_value - s.to).abs() <= 0.02 * s.to.abs(),
            "{axis} ends at {}",
            s.final_value
        );
        assert!(
            s.overshoot_pct <= 2.0,
            "{axis} overshoot {}",
            s.overshoot_pct
        );
        let settle = s.settling_time_s.unwrap();
        assert!(settle < 6.0, "{axis} settles in {settle} s");
    }
    assert!(!m.touched_ground_after_liftoff);
    assert!(m.thrust_range_n[0] >= 0.0 && m.thrust_range_n[1] <= 18.0 + 1e-12);
    assert!(m.max_gimbal_deg <= 14.0 + 1e-9);
    // It stays there: every sample after 6 s within 2 %.
    for row in r.iter().filter(|x| x.snap.t > 6.0) {
        assert!((row.snap.pos_n[0] - 8.0).abs() < 0.16 && (row.snap.pos_n[2] + 7.0).abs() < 0.14);
    }
    r
}

#[test]
fn fig4_1_planar_and_6dof_reach_8_m_north_7_m_up_and_agree() {
    let planar = check_fig4_1(&scenario("thesis_fig4_1.toml"));
    let six = check_fig4_1(&scenario("thesis_fig4_1_6dof.toml"));
    assert_eq!(planar.len(), six.len());
    let worst = planar
        .iter()
        .zip(&six)
        .map(|(a, b)| {
            (0..3)
                .map(|i| (a.snap.pos_n[i] - b.snap.pos_n[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "tracks differ by {worst:e} m");
}

#[test]
fn appendix_c_flies_to_minus_8() {
    let r = rows(&scenario("thesis_appendix_c.toml"));
    let last = r.last().unwrap().snap;
    assert!((last.pos_n[0] + 8.0).abs() < 0.01 && (last.pos_n[2] + 7.0).abs() < 0.01);
}

#[test]
fn fig4_3_rejects_the_gusts_and_returns() {
    let sc = scenario("thesis_fig4_3.toml");
    let r = rows(&sc);
    let m = metrics(&r, 0.0, [8.0, 0.0, -7.0]);
    assert!(
        !m.touched_ground_after_liftoff,
        "min altitude {:?}",
        m.min_altitude_after_liftoff_m
    );
    let at = |t: f64| r.iter().find(|x| x.snap.t >= t - 1e-9).unwrap().snap;
    for (gust, back) in [(10.0, 19.9), (20.0, 29.9)] {
        let before = at(gust - 0.01);
        let during = at(gust + 1.0);
        let after = at(back);
        let dist = |a: &coaxsim::sim::Snapshot, b: &coaxsim::sim::Snapshot| {
            ((a.pos_n[0] - b.pos_n[0]).powi(2) + (a.pos_n[2] - b.pos_n[2]).powi(2)).sqrt()
        };
        assert!(
            dist(&during, &before) > 0.5,
            "gust at {gust} s did push the vehicle"
        );
        assert!(
            dist(&after, &before) < 0.1,
            "back within 0.1 m of the pre-gust hold"
        );
    }
}

#[test]
fn replay_is_bit_for_bit_deterministic() {
    let file = shipped("thesis_fig4_3.toml");
    let mut csvs = Vec::new();
    for k in 0..2 {
        let out = tmp(&format!("det{k}"));
        let st = coaxsim_ok([
            "replay".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--json".as_ref(),
        ]);
        let summary: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
        assert!(summary["realtime_factor"].as_f64().unwrap() > 1.0);
        csvs.push(std::fs::read(out.join("telemetry.csv")).unwrap());
    }
    assert!(csvs[0].len() > 100_000);
    assert!(csvs[0] == csvs[1], "two runs of the same scenario differ");
    let head = String::from_utf8_lossy(&csvs[0][..200]).to_string();
    assert!(head.starts_with("t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,thrust,gimbal_roll,gimbal_pitch,rpm_upper,rpm_lower,mode"));
}

#[test]
fn seeded_turbulence_is_reproducible_and_seed_dependent() {
    let text = |seed: u64| {
        format!(
            "name = \"t\"\nmodel = \"6dof\"\nend_time = 5.0\nseed = {seed}\nturbulence = 1.0\n\
             [initial]\nposition = [0.0, 0.0, -5.0]\n"
        )
    };
    let fin = |seed| {
        let sc = Scenario::parse(&text(seed), "t.toml", None).unwrap();
        rows(&sc).last().unwrap().snap.pos_n
    };
    assert_eq!(fin(1), fin(1));
    assert_ne!(fin(1), fin(2));
}

#[test]
fn bad_scenarios_name_line_and_key() {
    let base = "name = \"x\"\nmodel = \"planar\"\nend_time = 5.0\n";
    let cases = [
        (
            format!("{base}[[event]]\nat = 1.0\nduration = -2.0\nforce = [1.0, 0.0, 0.0]\n"),
            ":4:",
            "duration",
        ),
        (
            format!("{base}[[event]]\nat = 1.0\nwind = [1.0, 0.0, 0.0]\n"),
            ":4:",
            "wind",
        ),
        (format!("{base}gains = \"nope\"\n"), ":4:", "gains"),
        (
            format!("{base}[[event]]\nat = 1.0\nsetpont = [1.0, 0.0, -2.0]\n"),
            "line 6",
            "setpont",
        ),
        (
            format!("{base}[set]\n\"vehicle.mass\" = -3.0\n"),
            ":5:",
            "vehicle.mass",
        ),
        (
            "name = \"x\"\nmodel = \"planar\"\nend_time = \"soon\"\n".to_string(),
            "line 3",
            "end_time",
        ),
        (format!("{base}[[event]]\nat = nan\n"), ":4:", "at"),
    ];
    for (text, loc, key) in cases {
        let msg = Scenario::parse(&text, "s.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(loc) && msg.contains(key),
            "expected {loc} and {key} in: {msg}"
        );
    }
    // Through the binary: a clear message and a failing exit code, no panic.
    let dir = tmp("bad");
    let f = dir.join("bad.toml");
    std::fs::write(&f, format!("{base}[[event]]\nat = -1.0\n")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args([
            "replay",
            f.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:4:") && err.contains("`at`") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn a_scenario_flies_a_mission_file_in_auto_and_lands_home() {
    let sc = scenario("mission_square.toml");
    let r = rows(&sc);
    assert!(r.iter().any(|x| x.mode == "AUTO"));
    let last = r.last().unwrap();
    assert_eq!(
        last.mode, "DISARMED",
        "landed and disarmed at the end of the mission"
    );
    assert!(last.snap.landed);
    assert!(
        last.snap.pos_n[0].hypot(last.snap.pos_n[1]) < 1.0,
        "back home: {:?}",
        last.snap.pos_n
    );
    // It did fly the square: 8 m North and 8 m East were both reached (within 1 m).
    assert!(r
        .iter()
        .any(|x| (x.snap.pos_n[0] - 8.0).abs() < 1.0 && (x.snap.pos_n[1] - 8.0).abs() < 1.0));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/scenarios");
    let bad =
        "name = \"m\"\nmodel = \"planar\"\nend_time = 5.0\nmission = \"../missions/square.plan\"\n";
    let e = Scenario::parse(bad, "m.toml", Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.toml:4") && e.contains("6dof"), "{e}");
    let bad =
        "name = \"m\"\nmodel = \"6dof\"\nend_time = 5.0\nmission = \"../missions/nope.plan\"\n";
    let e = Scenario::parse(bad, "m.toml", Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.plan"), "{e}");
}

#[test]
fn rows_log_the_input_applied_from_their_time_and_metrics_use_every_step() {
    let sc = scenario("thesis_fig4_1.toml");
    let r = rows(&sc);
    // The controller's output at the initial state, saturated as the plant applies it.
    let mut plant = coaxsim::sim::Plant::new(sc.model, sc.params.clone());
    plant.set_state(sc.initial.position, [0.0; 3], [0.0; 3], [0.0; 3]);
    let fb = plant.feedback(sc.gain, &sc.params);
    let sp = coaxsim::control::Setpoint::hold(nalgebra::Vector3::new(8.0, 0.0, -7.0), 0.0);
    let cmd = plant.feedback_command(&fb, &sp);
    plant.step(&cmd, &Default::default());
    let first = r[0].snap;
    assert_eq!(first.t, 0.0);
    assert!(first.thrust > 5.0, "thrust at t = 0: {}", first.thrust);
    assert_eq!(first.thrust, plant.inputs().thrust);
    assert_eq!(first.gimbal, plant.inputs().gimbal);
    // The gimbal command peaks at t = 0 (3.13°); the metrics see it.
    let peak = r
        .iter()
        .map(|x| x.snap.gimbal[1].abs().to_degrees())
        .fold(0.0, f64::max);
    assert!((peak - 3.134).abs() < 0.01, "peak gimbal {peak}");
    let mut every = Vec::new();
    let mut rec = coaxsim::scenario::metrics::MetricsRecorder::new(0.0, [8.0, 0.0, -7.0]);
    coaxsim::scenario::run_observed(
        &sc,
        |_| {},
        Some(&mut |s: &coaxsim::sim::Sample| {
            every.push(*s);
            rec.push(s)
        }),
    );
    assert_eq!(
        every.len(),
        20_001,
        "one sample per 1-ms step, t = 0 to 20 s"
    );
    // The per-step samples are the rows' snapshots where both exist (every 10th step).
    for (k, row) in r.iter().enumerate() {
        assert_eq!(
            every[10 * k],
            coaxsim::sim::Sample::from(&row.snap),
            "row {k}"
        );
    }
    let m = rec.finish();
    assert!((m.max_gimbal_deg - peak).abs() < 1e-9);
    // Settling resolved to the step, not the 10-ms row: 4.805 s (rows say 4.81).
    let settle = m.north.unwrap().settling_time_s.unwrap();
    assert!((settle - 4.805).abs() < 1e-9, "north settles at {settle}");
}

#[test]
fn fig4_1_plot_is_small_and_planar_runs_draw_only_their_plane() {
    use coaxsim::record::plot::state_panels;
    let r: Vec<_> = rows(&scenario("thesis_fig4_1.toml"))
        .iter()
        .map(|x| x.snap)
        .collect();
    let names = |planar| -> Vec<&'static str> {
        state_panels(&r, planar)
            .iter()
            .flat_map(|p| p.series.iter().map(|s| s.name))
            .collect()
    };
    let planar = names(true);
    for out_of_plane in ["east", "v east", "roll", "p", "gimbal roll"] {
        assert!(!planar.contains(&out_of_plane), "{planar:?}");
        assert!(names(false).contains(&out_of_plane));
    }
    assert!(planar.contains(&"psi = gimbal pitch") && planar.contains(&"north (x)"));
    for panel in state_panels(&r, true) {
        let mut colours: Vec<_> = panel.series.iter().map(|s| s.colour).collect();
        colours.dedup();
        assert_eq!(colours.len(), panel.series.len(), "{}", panel.title);
    }
    // Through the binary, for both models; every file written is printed.
    for name in [
        "thesis_fig4_1.toml",
        "thesis_appendix_c.toml",
        "thesis_fig4_1_6dof.toml",
    ] {
        let out = tmp(&format!("plot-{name}"));
        let st = coaxsim_ok([
            "replay".as_ref(),
            shipped(name).as_os_str(),
            "--plot".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_small_png_reported(&st.stdout, &out.join("state_response.png"));
    }
}

/// Asserts that `png` is a PNG under 300 KB whose path `stdout` reports as written.
fn assert_small_png_reported(stdout: &[u8], png: &std::path::Path) {
    let png = png.to_path_buf();
    let stdout = String::from_utf8_lossy(stdout);
    assert!(
        stdout.contains(&format!("wrote {}", png.display())),
        "{stdout}"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(bytes.len() < 300_000, "{} bytes", bytes.len());
}
