//! Swarms: a swarm scenario (16 vehicles, grid, turbulence with per-vehicle seeds) replayed in
//! parallel and deterministically, the CLI's per-vehicle outputs, bad `[swarm]` sections, and the
//! daemon's `[swarm]` layout.

mod support;

use std::path::Path;
use std::process::Command;

use coaxsim::daemon::fleet_params;
use coaxsim::model::swarm::{Layout, Swarm};
use coaxsim::model::Params;
use coaxsim::scenario::swarm::{member, min_separation, run_swarm};
use coaxsim::scenario::{Row, Scenario};

fn grid() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/scenarios/swarm_grid.toml"))
        .unwrap()
}

fn fly(sc: &Scenario) -> Vec<Vec<Row>> {
    let mut rows: Vec<Vec<Row>> = vec![Vec::new(); sc.swarm.vehicles];
    let mut sinks: Vec<_> = rows.iter_mut().map(|v| move |r: &Row| v.push(*r)).collect();
    run_swarm(sc, &mut sinks);
    rows
}

#[test]
fn a_grid_swarm_flies_in_formation_each_with_its_own_turbulence() {
    let sc = grid();
    assert_eq!(sc.swarm.vehicles, 16);
    let rows = fly(&sc);
    for (i, r) in rows.iter().enumerate() {
        let home = sc.swarm.offset(i);
        let first = r[0].snap.pos_n;
        assert_eq!(
            [first[0], first[1]],
            [home[0], home[1]],
            "vehicle {i} starts at its home"
        );
        let last = r.last().unwrap().snap.pos_n;
        let target = [home[0] + 10.0, home[1], -5.0];
        let err = (0..3)
            .map(|k| (last[k] - target[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            err < 0.2,
            "vehicle {i} ends {err} m from its formation slot"
        );
    }
    // Relative to their homes, the tracks differ: each vehicle has its own turbulence seed.
    let rel = |i: usize, k: usize| {
        let p = rows[i][k].snap.pos_n;
        let h = sc.swarm.offset(i);
        [p[0] - h[0], p[1] - h[1], p[2]]
    };
    assert_ne!(rel(0, 500), rel(1, 500));
    let times: Vec<f64> = rows[0].iter().map(|r| r.snap.t).collect();
    let tracks: Vec<Vec<[f64; 3]>> = rows
        .iter()
        .map(|r| r.iter().map(|x| x.snap.pos_n).collect())
        .collect();
    let (d, _, _, _) = min_separation(&times, &tracks).unwrap();
    assert!(d > 2.0 && d <= 3.0, "closest approach {d} m on a 3 m grid");
}

#[test]
fn swarm_results_do_not_depend_on_the_thread_count() {
    let sc = grid();
    let two = fly(&sc);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| fly(&sc));
    for (a, b) in one.iter().zip(&two) {
        assert!(a.iter().zip(b).all(|(x, y)| x.snap == y.snap));
    }
}

/// Every row of every vehicle, to the bit (`{:?}` of an f64 is its shortest exact form, with
/// the sign of zero).
fn bits(rows: &[Row]) -> Vec<String> {
    rows.iter()
        .map(|r| format!("{:?} {}", r.snap, r.mode))
        .collect()
}

/// The swarm's vehicle `i` against the same vehicle flown by itself; returns how many different
/// end times the vehicles have.
fn each_alone_matches(sc: &Scenario) -> usize {
    let together = fly(sc);
    let mut steps = Vec::new();
    for (i, rows) in together.iter().enumerate() {
        let mut alone = Vec::new();
        coaxsim::scenario::run(&member(sc, i), |r| alone.push(*r));
        assert!(!alone.is_empty());
        assert_eq!(bits(rows), bits(&alone), "vehicle {i}");
        steps.push(alone.last().map(|r| r.snap.t.to_bits()));
    }
    steps.sort_unstable();
    steps.dedup();
    steps.len()
}

#[test]
fn each_vehicle_of_a_swarm_gets_the_bits_it_gets_flown_alone() {
    // 7 vehicles: a group of four, a pair and a single; a torque pulse knocks them all down and
    // each stops at its own step (its own turbulence), dropping out of its group.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/scenarios/swarm_grid.toml"),
    )
    .unwrap()
    .replace("vehicles = 16", "vehicles = 7")
    .replace(
        "end_time = 40.0",
        "end_time = 12.0\nstop_at_ground_contact = true",
    ) + "\n[[event]]\nat = 6.0\nduration = 0.3\ntorque = [2.0, 0.0, 0.0]\n";
    let sc = Scenario::parse(&text, "knocked.toml", None).unwrap();
    let ends = each_alone_matches(&sc);
    assert!(ends > 1, "the vehicles stop at {ends} different times");
}

#[test]
fn the_cli_writes_one_csv_per_vehicle_and_a_summary() {
    let out = support::tmp("swarm-cli");
    let o = Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args([
            "replay",
            "scripts/scenarios/swarm_grid.toml",
            "--json",
            "--out",
        ])
        .arg(&*out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vehicles"], 16);
    assert_eq!(v["per_vehicle"].as_array().unwrap().len(), 16);
    assert!(v["worst_final_error_m"].as_f64().unwrap() < 0.2);
    assert!(v["min_separation_m"].as_f64().unwrap() > 2.0);
    for i in 0..16 {
        let text = std::fs::read_to_string(out.join(format!("vehicle_{i:03}.csv"))).unwrap();
        assert_eq!(text.lines().count(), 1 + 2001, "header + 40 s at 50 Hz");
    }
}

#[test]
fn bad_swarm_sections_are_refused_with_their_key() {
    let refused = |body: &str| {
        let text = format!("name = \"s\"\nend_time = 5.0\n{body}");
        Scenario::parse(&text, "s.toml", None)
            .unwrap_err()
            .to_string()
    };
    let e = refused("model = \"6dof\"\n[swarm]\nvehicles = 0\n");
    assert!(e.contains("swarm.vehicles"), "{e}");
    let e = refused("model = \"planar\"\n[swarm]\nvehicles = 3\n");
    assert!(e.contains("6dof"), "{e}");
    let e = refused("model = \"6dof\"\n[swarm]\nvehicles = 3\nshape = \"v\"\n");
    assert!(e.contains("shape"), "{e}");
    let mut p = Params::default();
    p.swarm.spacing_m = 0.0;
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("swarm.spacing_m"));
}

#[test]
fn the_daemon_lays_out_homes_as_the_swarm_section_says() {
    let p = Params {
        swarm: Swarm {
            vehicles: 9,
            spacing_m: 5.0,
            layout: Layout::Grid,
        },
        ..Params::default()
    };
    let h0 = &fleet_params(&p, 0).simulation;
    let h4 = &fleet_params(&p, 4).simulation;
    // Vehicle 4 of a 3 x 3 grid: one row North, one column East, 5 m each.
    let north = (h4.home_lat_deg - h0.home_lat_deg).to_radians() * 6_378_137.0;
    let east = (h4.home_lon_deg - h0.home_lon_deg).to_radians()
        * 6_378_137.0
        * h0.home_lat_deg.to_radians().cos();
    assert!(
        (north - 5.0).abs() < 0.05 && (east - 5.0).abs() < 0.05,
        "{north} {east}"
    );
}
