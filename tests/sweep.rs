//! Recovery envelopes: the reciprocal shape, honest bisection brackets, determinism across
//! thread counts, and the CLI's outputs.

use std::process::Command;

use coaxsim::control::gains::thesis_matlab;
use coaxsim::model::{ActuatorKind, Params};
use coaxsim::sim::ModelKind;
use coaxsim::sweep::{classify, grid, solve, sweep, Kind, Outcome, Search, Series, Setup};

mod support;

fn thesis_series() -> Series {
    let mut p = Params::default();
    p.simulation.actuators = ActuatorKind::Ideal;
    Series {
        label: "thesis-matlab".into(),
        setup: Setup {
            params: p,
            model: ModelKind::Planar,
            gain: thesis_matlab(),
            altitude: 7.0,
            horizon: 30.0,
        },
    }
}

#[test]
fn critical_magnitude_falls_with_duration_like_a_reciprocal() {
    let s = thesis_series();
    let search = Search::default();
    let durations = [0.05, 0.1, 0.2, 0.4];
    let cells = grid(1, &[Kind::ForceX], &[1.0], &durations);
    let rows: Vec<_> = cells.iter().map(|c| solve(&s, c, &search)).collect();
    for w in rows.windows(2) {
        assert!(w[1].critical_magnitude < w[0].critical_magnitude, "{w:?}");
    }
    // Short pulses: the impulse F·T is roughly constant (within 35 % over 0.05–0.2 s).
    let impulses: Vec<f64> = rows
        .iter()
        .take(3)
        .map(|r| r.critical_magnitude * r.duration_s)
        .collect();
    let (lo, hi) = impulses
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    assert!(hi / lo < 1.35, "impulses {impulses:?}");
}

#[test]
fn bisection_brackets_are_honest() {
    let s = thesis_series();
    for (kind, sign, dur) in [
        (Kind::ForceX, 1.0, 0.5),
        (Kind::Torque, -1.0, 0.3),
        (Kind::ForceY, -1.0, 0.2),
    ] {
        let c = grid(1, &[kind], &[sign], &[dur])[0];
        let r = solve(&s, &c, &Search::default());
        assert!(r.upper_magnitude.is_finite() && r.upper_magnitude > r.critical_magnitude);
        assert!((r.upper_magnitude - r.critical_magnitude) <= 0.01 * r.upper_magnitude + 1e-12);
        assert_eq!(
            classify(&s.setup, kind, sign * r.critical_magnitude, dur),
            Outcome::Recovered,
            "{r:?}"
        );
        let above = classify(&s.setup, kind, sign * r.upper_magnitude, dur);
        assert_ne!(above, Outcome::Recovered, "{r:?}");
        assert_eq!(above.name(), r.criterion);
    }
}

#[test]
fn same_sweep_on_one_and_two_threads_is_identical() {
    let s = vec![thesis_series()];
    let cells = grid(
        1,
        &[Kind::ForceX, Kind::Torque],
        &[1.0, -1.0],
        &[0.05, 0.3, 1.0],
    );
    let a = sweep(&s, &cells, &Search::default(), 1, &|| {});
    let b = sweep(&s, &cells, &Search::default(), 2, &|| {});
    assert_eq!(
        coaxsim::sweep::output::to_csv(&a),
        coaxsim::sweep::output::to_csv(&b)
    );
}

#[test]
fn cli_writes_csv_plot_and_summary_and_shards_merge_back() {
    let bin = env!("CARGO_BIN_EXE_coaxsim");
    let dir = support::tmp("sweep");
    let run = |extra: &[&str], out: &std::path::Path| {
        let mut args: Vec<std::ffi::OsString> = [
            "sweep",
            "--durations",
            "0.1,0.5",
            "--gains",
            "thesis-matlab",
            "--gains",
            "computed",
        ]
        .iter()
        .chain(extra)
        .map(|a| a.into())
        .collect();
        args.extend(["--out".into(), out.as_os_str().to_owned()]);
        support::coaxsim_ok(args);
        std::fs::read_to_string(out.join("envelope.csv")).unwrap()
    };
    let full = run(&[], &dir.join("full"));
    assert!(full.starts_with("controller,kind,sign,duration_s,critical_magnitude,criterion"));
    assert_eq!(full.lines().count(), 1 + 2 * 2 * 2 * 2);
    assert!(full.contains("computed,torque,-1,0.5,"));
    let png = std::fs::read(dir.join("full/envelope.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(png.len() < 300_000, "{} bytes", png.len());
    let s0 = dir.join("s0");
    let s1 = dir.join("s1");
    run(&["--shard", "0/2"], &s0);
    run(&["--shard", "1/2"], &s1);
    let st = Command::new(bin)
        .args(["sweep", "merge"])
        .arg(s0.join("envelope.csv"))
        .arg(s1.join("envelope.csv"))
        .arg("--out")
        .arg(dir.join("merged"))
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("merged/envelope.csv")).unwrap(),
        full
    );
    // A bad shard file: line and reason.
    std::fs::write(
        dir.join("bad.csv"),
        format!(
            "{}\nx,force-x,1,zz,1,crashed,2,3\n",
            coaxsim::sweep::output::HEADER
        ),
    )
    .unwrap();
    let st = Command::new(bin)
        .args(["sweep", "merge"])
        .arg(dir.join("bad.csv"))
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("bad.csv:2"));
}

#[test]
fn controllers_can_come_from_a_file() {
    let dir = support::tmp("sweep-gains");
    let f = dir.join("gains.txt");
    std::fs::write(
        &f,
        "# two designs\nthesis-printed\nknv:-1.5/-1.6/-1.7/-1.8/-1.9/-2.0  # robust placement\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args([
            "sweep",
            "--durations",
            "0.3",
            "--kinds",
            "torque",
            "--signs",
            "plus",
        ])
        .arg(format!("--gains=@{}", f.display()))
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("o/envelope.csv")).unwrap();
    assert!(
        csv.contains("\nthesis-printed,torque,1,0.3,")
            && csv.contains("\nknv:-1.5/-1.6/-1.7/-1.8/-1.9/-2.0,torque,1,0.3,"),
        "{csv}"
    );
    std::fs::write(&f, "thesis-printed\nknv:1/2\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .arg("sweep")
        .arg(format!("--gains=@{}", f.display()))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gains.txt:2"));
}

#[test]
fn recovery_that_is_not_one_interval_reports_the_first_failure_and_the_windows() {
    // Positive torque for 0.4665 s at 7 m: crashes at 0.40 and 0.50 N·m, recovers at 0.60.
    let s = thesis_series();
    let (kind, dur) = (Kind::Torque, 0.4665);
    for (m, want) in [(0.3, true), (0.4, false), (0.5, false), (0.6, true)] {
        let o = classify(&s.setup, kind, m, dur);
        assert_eq!(o == Outcome::Recovered, want, "{m} N·m: {o:?}");
    }
    let cell = grid(1, &[kind], &[1.0], &[dur])[0];
    let r = solve(&s, &cell, &Search::default());
    assert!(
        (r.critical_magnitude - 0.337).abs() < 0.05 * 0.337,
        "critical {}",
        r.critical_magnitude
    );
    assert!(
        r.recovery_windows.iter().any(|(a, b)| *a < 0.6 && 0.6 < *b),
        "{:?}",
        r.recovery_windows
    );
    for (a, b) in &r.recovery_windows {
        assert!(*a > r.upper_magnitude && a < b);
        let mid = 0.5 * (a + b);
        assert_eq!(
            classify(&s.setup, kind, mid, dur),
            Outcome::Recovered,
            "{mid}"
        );
    }
    // The CSV keeps the windows and reads them back.
    let csv = coaxsim::sweep::output::to_csv(std::slice::from_ref(&r));
    let back = coaxsim::sweep::output::from_csv(&csv, "t.csv").unwrap();
    assert_eq!(back[0].recovery_windows, r.recovery_windows);
}

#[test]
fn every_controller_of_the_envelope_plot_has_its_own_colour() {
    use coaxsim::sweep::output::curve_styles;
    let mut rows = Vec::new();
    for c in 0..7 {
        for sign in [1i8, -1] {
            rows.push(coaxsim::sweep::CellResult {
                sim_steps: 0,
                controller: format!("c{c}"),
                kind: Kind::ForceX,
                sign,
                duration_s: 0.5,
                critical_magnitude: 10.0,
                upper_magnitude: 11.0,
                criterion: "crashed".into(),
                runs: 1,
                recovery_windows: Vec::new(),
            });
        }
    }
    let styles = curve_styles(&rows);
    assert_eq!(styles.len(), 14);
    for a in &styles {
        for b in &styles {
            if a.controller != b.controller {
                assert_ne!(a.colour, b.colour, "{} and {}", a.controller, b.controller);
            } else {
                assert_eq!(a.colour, b.colour);
                assert_eq!(a.dashed, a.sign < 0);
            }
        }
    }
}

/// One run flown the plain way, a step at a time (the reference for the batched runs).
fn alone(s: &Setup, kind: Kind, f: f64, duration: f64) -> (Outcome, u64) {
    use coaxsim::control::Setpoint;
    use coaxsim::model::Disturbance;
    use coaxsim::sim::Plant;
    use nalgebra::Vector3;
    let p = &s.params;
    let dt = p.simulation.dt;
    let mut plant = Plant::new(s.model, p.clone());
    let sp = Setpoint::hold(Vector3::new(0.0, 0.0, -s.altitude), 0.0);
    plant.set_state([0.0, 0.0, -s.altitude], [0.0; 3], [0.0; 3], [0.0; 3]);
    let fb = plant.feedback(s.gain, p);
    let steps = (s.horizon / dt).round() as u64;
    let (start, end) = (
        (1.0 / dt).round() as u64,
        ((1.0 + duration) / dt).round() as u64,
    );
    for k in 0..steps {
        let on = k >= start && k < end;
        let d = if on {
            kind.disturbance(f)
        } else {
            Disturbance::default()
        };
        let cmd = plant.feedback_command(&fb, &sp);
        plant.step(&cmd, &d);
        let alt = plant.altitude();
        if alt.is_nan() || alt <= 0.0 {
            return (Outcome::Crashed, k + 1);
        }
        let snap = plant.snapshot();
        let settled = (Vector3::from(snap.pos_n) - sp.pos_n).norm() < 0.05
            && Vector3::from(snap.vel_n).norm() < 0.05
            && snap.euler[0].abs().max(snap.euler[1].abs()) < 0.01
            && Vector3::from(snap.rates_b).norm() < 0.05;
        if k > end && k.is_multiple_of(100) && settled {
            return (Outcome::Recovered, k + 1);
        }
    }
    let snap = plant.snapshot();
    let back = (Vector3::from(snap.pos_n) - sp.pos_n).norm() < 0.1;
    let o = if back {
        Outcome::Recovered
    } else {
        Outcome::Survived
    };
    (o, steps)
}

#[test]
fn magnitudes_flown_side_by_side_get_the_verdicts_they_get_alone() {
    use coaxsim::sweep::classify::classify_many;
    let mut s = thesis_series().setup;
    s.model = ModelKind::SixDof;
    s.horizon = 8.0;
    // Seven pushes (a group of four, a pair and a single), from settling early to crashing.
    let fs = [2.0, 60.0, -9.0, 30.0, 120.0, -45.0, 15.0];
    let many = classify_many(&s, Kind::ForceX, fs, 0.5);
    let each: Vec<_> = fs
        .iter()
        .map(|&f| alone(&s, Kind::ForceX, f, 0.5))
        .collect();
    assert_eq!(many.to_vec(), each);
    let outcomes: std::collections::BTreeSet<_> = each.iter().map(|e| e.0.name()).collect();
    let ends: std::collections::BTreeSet<_> = each.iter().map(|e| e.1).collect();
    assert!(outcomes.len() >= 2 && ends.len() >= 4, "{each:?}");
}
