//! `coaxsim replay FILE --out DIR`: runs a scenario as fast as possible and writes
//! `DIR/telemetry.csv`, `DIR/summary.json` and, with `--plot`, `DIR/state_response.png`.

use super::out::outln;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use coaxsim::model::Params;
use coaxsim::record::csv::CsvWriter;
use coaxsim::record::plot::state_response;
use coaxsim::scenario::replay::{replay_into, Replayed};
use coaxsim::scenario::Scenario;
use coaxsim::sim::ModelKind;
use serde_json::json;

/// Options of `coaxsim replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// Scenario file (TOML; format in the README), or a flight recorded with `coaxsim run
    /// --record FLIGHT.tlog` (its replay journal beside it).
    pub file: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print the one-line JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also draw PNG figures like the thesis's Fig 4.1.
    #[arg(long)]
    pub plot: bool,
    /// A recorded flight only: fly its inputs with another controller's gains (computed,
    /// thesis-printed, thesis-matlab) and compare.
    #[arg(long, value_name = "PRESET")]
    pub gains: Option<String>,
    /// A recorded flight only: fly its inputs with a parameter changed (dotted key or MAVLink
    /// name, e.g. VEH_MASS=1.6; repeatable) and compare.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

/// Runs the command; returns the process exit code.
pub fn run_replay(args: &ReplayArgs, base: Option<Params>) -> Result<u8> {
    if args.file.extension().is_some_and(|e| e == "tlog") {
        let f = super::replay_flight::FlightArgs {
            file: args.file.clone(),
            out: args.out.clone(),
            json: args.json,
            plot: args.plot,
            gains: args.gains.clone(),
            set: args.set.clone(),
        };
        return super::replay_flight::run(&f, base);
    }
    if args.gains.is_some() || !args.set.is_empty() {
        bail!("--gains and --set change a recorded flight (FILE.tlog); a scenario sets `gains` and its parameters in its file");
    }
    let sc = Scenario::load_with(&args.file, base.as_ref())?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    if sc.swarm.vehicles > 1 {
        return super::replay_swarm::run_swarm_replay(&sc, &args.out, args.plot, args.json);
    }
    let csv_path = args.out.join("telemetry.csv");
    let file = std::fs::File::create(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    let mut csv =
        CsvWriter::new(file).with_context(|| format!("writing {}", csv_path.display()))?;
    let mut rows = Vec::new();
    let start = Instant::now();
    let replayed = replay_into(&sc, &mut csv, |snap| {
        if args.plot {
            rows.push(*snap);
        }
    });
    let written = replayed.and_then(|r| csv.finish().map(|_| r));
    let wall = start.elapsed().as_secs_f64();
    let Replayed {
        plant,
        metrics: m,
        rows: csv_rows,
    } = match written {
        Ok(r) => r,
        Err(e) => bail!("writing {}: {e}", csv_path.display()),
    };
    let finite = plant.is_finite();
    let sim_time = plant.time();
    let mut plots = Vec::new();
    if args.plot {
        let path = args.out.join("state_response.png");
        let planar = sc.model == ModelKind::Planar;
        let model = if planar {
            "planar model"
        } else {
            "6-DOF model"
        };
        state_response(
            &path,
            &format!("{}: {model}, gains {}", sc.name, sc.gain_label),
            &rows,
            planar,
        )?;
        plots.push(path.display().to_string());
    }
    let summary = json!({
        "name": sc.name,
        "model": sc.model,
        "gains": sc.gain_label,
        "dt_s": sc.params.simulation.dt,
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "realtime_factor": if wall > 0.0 { sim_time / wall } else { f64::INFINITY },
        "rows": csv_rows,
        "finite": finite,
        "csv": csv_path.display().to_string(),
        "plots": plots,
        "metrics": m,
    });
    std::fs::write(args.out.join("summary.json"), format!("{summary}\n"))?;
    if args.json {
        outln!("{summary}");
    } else {
        outln!(
            "{}: {:.1} s simulated in {:.3} s ({:.0}x real time), {} rows -> {}",
            sc.name,
            sim_time,
            wall,
            sim_time / wall.max(1e-9),
            csv_rows,
            csv_path.display()
        );
        outln!("{}", serde_json::to_string_pretty(&summary["metrics"])?);
        for p in &plots {
            outln!("wrote {p}");
        }
        outln!("wrote {}", args.out.join("summary.json").display());
    }
    if !finite {
        eprintln!(
            "error: the state became non-finite at t = {sim_time} s; the run was stopped there"
        );
        return Ok(3);
    }
    Ok(0)
}
