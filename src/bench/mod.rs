//! `coaxsim bench`: measured figures in one place (release build): ns per RK4 step, replay
//! real-time factor, MAVLink encode/decode throughput, physics-only fleet throughput, and the live
//! daemon figures of [`live`].
//!
//! A room of its own beside `cli/`: the figures' live clients ([`live`], the jitter
//! measurements [`jitter`], the SITL round trip [`sitl`]), their read timeouts
//! ([`read_timeout`]), the batched plant against the scalar one ([`batch`]) and small statistics
//! ([`stats`]). Imports the library and `cli::out`;
//! called by `main.rs` for `coaxsim bench`.

pub mod batch;
pub mod jitter;
pub mod live;
pub mod read_timeout;
pub mod sitl;
pub mod stats;

use std::hint::black_box;
use std::time::Instant;

use anyhow::Result;
use coaxsim::link::wire::codec::{encode, Decoder};
use coaxsim::model::{
    AirframeInput, Disturbance, Params, PlanarDisturbance, PlanarModel, RigidModel, RigidState,
};
use coaxsim::scenario::bench::SCENARIO_60S;
use coaxsim::scenario::{run, Scenario};
use mavlink::dialects::ardupilotmega::*;
use serde_json::json;

use crate::cli::out::outln;
use live::{holds, live, live_fleet, max_realtime_vehicles, rss_mb};
use stats::median;

/// Options of `coaxsim bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Seconds to run the live daemon part.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Print one JSON line only.
    #[arg(long)]
    pub json: bool,
    /// Skip the fleet search (max real-time vehicles) and the memory figures.
    #[arg(long)]
    pub skip_fleet: bool,
    /// Only run a live daemon of N vehicles (ATTITUDE at 50 Hz each, a client per endpoint
    /// group) for `--seconds` and print its figures and whether it holds real time.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=5000))]
    pub fleet: Option<u16>,
    /// Only measure the ArduPilot SITL lock-step against a fake JSON backend (one packet in
    /// flight at 1,200 Hz), five rounds of `--seconds` with the busy-poll on and off.
    #[arg(long, conflicts_with = "fleet")]
    pub sitl: bool,
    /// Only measure the ATTITUDE stream's jitter from a client in this process against a
    /// `coaxsim run` in its own: TCP and UDP, 1 and 250 vehicles and a plain timer loop (the
    /// floor), the host idle and one core busy; `--runs` runs of `--seconds` each.
    #[arg(long, conflicts_with_all = ["fleet", "sitl"])]
    pub jitter: bool,
    /// Only these cases of `--jitter` (repeatable), e.g. `tcp_1_idle`, `udp_floor_busy`.
    #[arg(long = "case", value_name = "NAME", requires = "jitter")]
    pub cases: Vec<String>,
    /// Runs per case of `--jitter`.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=100))]
    pub runs: u16,
    /// The plain timer loop of `--jitter` (internal): serve tcp:ADDR or udp:ADDR.
    #[arg(long, hide = true, value_name = "SPEC")]
    pub ticker: Option<String>,
    /// Only measure the batched plant against the scalar one on one thread: ns per
    /// vehicle-step of bare airframes and of the daemon's crafts at 1, 100, 1,000 and 5,000
    /// vehicles, `--runs` rounds (median and range).
    #[arg(long, conflicts_with_all = ["fleet", "sitl", "jitter"])]
    pub batch: bool,
    /// Keep one core busy until killed (internal, the load of `--jitter`).
    #[arg(long, hide = true)]
    pub burn: bool,
}

/// Median and best ns per call of `f` over 7 rounds of `n` calls (a round disturbed by the host
/// does not set the median; the best is what the machine does undisturbed).
fn median_ns(n: u32, mut f: impl FnMut()) -> (f64, f64) {
    let mut rounds: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_nanos() as f64 / f64::from(n)
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    (rounds[3], rounds[0])
}

/// Median and best ns per RK4 step of the planar and the 6-DOF model (inputs opaque to the
/// optimiser). Each restarts every simulated second, so that every step is an ordinary flight
/// step (left alone, the vehicles tumble).
fn step_ns() -> ((f64, f64), (f64, f64)) {
    let p = Params::default();
    let planar = PlanarModel::new(&p);
    let n = 400_000;
    let x0 = [0.1, 0.2, 5.0, 0.1, 0.02, 0.01];
    let mut x = x0;
    let mut k = 0u32;
    let planar_ns = median_ns(n, || {
        k += 1;
        if k.is_multiple_of(1000) {
            x = x0;
        }
        x = planar.step(
            black_box(&x),
            black_box([8.829, 0.0]),
            &PlanarDisturbance::default(),
            1e-3,
        );
    });
    black_box(x);
    let rigid = RigidModel {
        ground: false,
        ..RigidModel::new(&p)
    };
    let s0 = RigidState {
        p_n: nalgebra::Vector3::new(0.0, 0.0, -5.0),
        ..Default::default()
    };
    let mut s = s0;
    let u = AirframeInput {
        thrust_n: 8.829,
        gimbal_roll: 1e-3,
        gimbal_pitch: -1e-3,
        rotor_torque_nm: 1e-4,
    };
    let six_ns = median_ns(n, || {
        k += 1;
        if k.is_multiple_of(1000) {
            s = s0;
        }
        s = rigid.step(black_box(&s), black_box(&u), &Disturbance::default(), 1e-3);
    });
    black_box(s);
    (planar_ns, six_ns)
}

/// Median of `f` over `n` runs.
fn median_of(n: usize, mut f: impl FnMut() -> Result<f64>) -> Result<f64> {
    let v = (0..n).map(|_| f()).collect::<Result<Vec<f64>>>()?;
    median(v).ok_or_else(|| anyhow::anyhow!("no runs"))
}

/// Runs this executable with `args` and reads its one-line JSON summary.
fn run_json(args: &[&std::ffi::OsStr]) -> Result<serde_json::Value> {
    let out = std::process::Command::new(std::env::current_exe()?)
        .args(args)
        .stderr(std::process::Stdio::null())
        .output()?;
    anyhow::ensure!(
        out.status.success(),
        "coaxsim {args:?} failed: {}",
        out.status
    );
    Ok(serde_json::from_slice(&out.stdout)?)
}

/// The Fig 4.1 replay as users run it, `coaxsim replay thesis_fig4_1.toml` (CSV file, metrics,
/// summary) in a process of its own: the real-time factor it reports, median of 5 runs.
fn fig4_1_replay_rtf(dir: &std::path::Path) -> Result<f64> {
    let file = dir.join("thesis_fig4_1.toml");
    std::fs::write(&file, coaxsim::scenario::bench::THESIS_FIG4_1)?;
    let out = dir.join("fig4_1");
    median_of(5, || {
        let s = run_json(&[
            "replay".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--json".as_ref(),
        ])?;
        s["realtime_factor"]
            .as_f64()
            .ok_or_else(|| anyhow::anyhow!("no realtime_factor in the replay summary"))
    })
}

/// The default `coaxsim sweep` (the thesis's envelope, 48 cells) in a process of its own,
/// median of 3 runs: (cells per second, simulated seconds per wall second).
fn sweep_rates(dir: &std::path::Path) -> Result<(f64, f64)> {
    let out = dir.join("sweep");
    let runs = (0..3)
        .map(|_| {
            run_json(&[
                "sweep".as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
                "--json".as_ref(),
            ])
        })
        .collect::<Result<Vec<_>>>()?;
    let of = |key: &str| median(runs.iter().filter_map(|r| r[key].as_f64())).unwrap_or(f64::NAN);
    Ok((of("cells_per_s"), of("realtime_factor")))
}

/// The replay and sweep figures, measured in a scratch directory removed afterwards.
fn replay_figures() -> Result<serde_json::Value> {
    let dir = std::env::temp_dir().join(format!("coaxsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let figures = fig4_1_replay_rtf(&dir).and_then(|fig41| {
        let (cells, sweep_rtf) = sweep_rates(&dir)?;
        Ok(json!({
            "replay_realtime_factor": fig41,
            "replay_6dof_realtime_factor": replay_rtf(),
            "sweep_cells_per_s": cells,
            "sweep_realtime_factor": sweep_rtf,
        }))
    });
    let _ = std::fs::remove_dir_all(&dir);
    figures
}

/// The 60 s 6-DOF reference scenario (realistic actuators, turbulence) in this process, rows
/// counted and dropped: simulated seconds per wall second.
fn replay_rtf() -> f64 {
    let sc = Scenario::parse(SCENARIO_60S, "bench60.toml", None).expect("built-in scenario");
    let t = Instant::now();
    let mut rows = 0usize;
    run(&sc, |_| rows += 1);
    black_box(rows);
    sc.end_time / t.elapsed().as_secs_f64()
}

fn codec_msgs_per_s() -> f64 {
    let msg = MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: 1,
        roll: 0.1,
        pitch: 0.2,
        yaw: 0.3,
        rollspeed: 0.0,
        pitchspeed: 0.0,
        yawspeed: 0.0,
    });
    let n = 500_000;
    let t = Instant::now();
    let mut dec = Decoder::new();
    let mut got = 0;
    for i in 0..n {
        let f = encode(1, 1, i as u8, &msg);
        dec.push(&f);
        while dec.next_frame().is_some() {
            got += 1;
        }
    }
    assert_eq!(got, n);
    n as f64 / t.elapsed().as_secs_f64()
}

/// Physics-only fleet throughput: ns per vehicle-step for 1000 vehicles stepped as the daemon
/// does (in parallel on all cores, the loop on a pool thread), hovering in LOITER (`flying`) or
/// standing disarmed on the ground (where the bodies take the exact rest, `model::rest`).
fn fleet_ns_per_vehicle_step(flying: bool) -> Result<f64> {
    use coaxsim::sim::craft::Craft;
    let craft = || {
        if flying {
            Craft::hovering(Params::default(), 5.0)
                .map_err(|e| anyhow::anyhow!("the benchmark's fleet does not take off: {e}"))
        } else {
            Ok(Craft::new(Params::default()))
        }
    };
    let mut fleet = (0..1000).map(|_| craft()).collect::<Result<Vec<Craft>>>()?;
    let steps = 500;
    let elapsed = coaxsim::sim::stepper::time_parallel_steps(&mut fleet, steps);
    black_box(&fleet);
    Ok(elapsed.as_nanos() as f64 / (steps as usize * fleet.len()) as f64)
}

/// Runs every measurement and prints the figures.
pub fn run_bench(args: &BenchArgs) -> Result<()> {
    if let Some(spec) = &args.ticker {
        return jitter::ticker(spec);
    }
    if args.burn {
        return jitter::burn();
    }
    if args.jitter {
        let mut cases = jitter::all_cases();
        if !args.cases.is_empty() {
            let names: Vec<String> = cases.iter().map(jitter::Case::name).collect();
            if let Some(bad) = args.cases.iter().find(|c| !names.contains(c)) {
                anyhow::bail!("--case {bad}: one of {}", names.join(", "));
            }
            cases.retain(|c| args.cases.contains(&c.name()));
        }
        let fig = jitter::jitter_figures(&cases, args.runs.into(), args.seconds)?;
        return print(&json!({ "client_jitter": fig }), args.json);
    }
    if args.sitl {
        return print(&sitl::sitl_figures(args.seconds, 5)?, args.json);
    }
    if args.batch {
        let fig = batch::batch_figures(args.runs.into())?;
        return print(&json!({ "batched_plant": fig }), args.json);
    }
    if let Some(n) = args.fleet {
        let (mut fig, r) = live_fleet(args.seconds, n.into())?;
        fig["vehicles"] = json!(n);
        fig["holds_real_time"] = json!(holds(&fig, &r));
        // Twice the work would still fit each tick (the headroom goal).
        fig["holds_with_2x_headroom"] = json!(holds(&fig, &r) && r.physics_busy_share <= 0.5);
        return print(&fig, args.json);
    }
    let (planar, six) = step_ns();
    let codec = codec_msgs_per_s();
    let mut out = json!({
        "step_ns_planar": planar.0,
        "step_ns_6dof": six.0,
        "step_ns_planar_best": planar.1,
        "step_ns_6dof_best": six.1,
        "mavlink_msgs_per_s": codec,
    });
    extend(&mut out, replay_figures()?);
    extend(&mut out, live(args.seconds)?);
    // The stream as a client in another process sees it, idle, one run each.
    let quick: Vec<jitter::Case> = jitter::all_cases()
        .into_iter()
        .filter(|c| !c.busy && c.vehicles != Some(250))
        .collect();
    out["client_jitter"] = jitter::jitter_figures(&quick, 1, args.seconds)?;
    // The SITL lock-step, one round (`--sitl` runs five).
    extend(&mut out, sitl::sitl_figures(args.seconds, 1)?);
    let per = fleet_ns_per_vehicle_step(true)?;
    out["fleet_ns_per_vehicle_step"] = json!(per);
    out["fleet_ns_per_vehicle_step_resting"] = json!(fleet_ns_per_vehicle_step(false)?);
    out["physics_vehicles_at_1khz"] = json!((1e6 / per).floor());
    if !args.skip_fleet {
        let (n, fig) = max_realtime_vehicles()?;
        out["max_realtime_vehicles"] = json!(n);
        out["max_fleet_client_msgs_per_s"] = fig["client_msgs_per_s"].clone();
        out["max_fleet_telemetry_lateness_p99_ms"] = fig["telemetry_lateness_p99_ms"].clone();
        out["rss_mb_one_vehicle"] = json!(rss_mb(1)?);
        out["rss_mb_n_vehicles"] = json!(rss_mb(n)?);
        out["rss_n_vehicles"] = json!(n);
    }
    print(&out, args.json)
}

/// Adds the fields of the object `more` to the object `out`.
fn extend(out: &mut serde_json::Value, more: serde_json::Value) {
    if let (Some(o), serde_json::Value::Object(m)) = (out.as_object_mut(), more) {
        o.extend(m);
    }
}

fn print(out: &serde_json::Value, one_line: bool) -> Result<()> {
    if one_line {
        outln!("{out}");
    } else {
        outln!("{}", serde_json::to_string_pretty(out)?);
    }
    Ok(())
}
