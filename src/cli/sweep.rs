//! `coaxsim sweep`: disturbance-recovery envelopes (thesis Figs 4.5–4.10 and its future work),
//! and `coaxsim sweep merge` for sharded runs.

use super::out::outln;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use coaxsim::model::Params;
use coaxsim::sweep::output::{from_csv, plot, to_csv, THESIS_POINTS};
use coaxsim::sweep::request::{canonical_order, gain_spec, Plan, Request};
use coaxsim::sweep::sweep;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

/// Options of `coaxsim sweep`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge` joins shard CSVs.
    #[command(subcommand)]
    pub merge: Option<MergeCmd>,
    /// Hover altitude, m.
    #[arg(long, default_value_t = 7.0)]
    pub altitude: f64,
    /// Disturbance kinds: force-x, force-y (vertical), torque.
    #[arg(long, value_delimiter = ',', default_value = "force-x,torque")]
    pub kinds: Vec<String>,
    /// Durations, s (default: 12 log-spaced from 0.05 to 3).
    #[arg(long, value_delimiter = ',')]
    pub durations: Option<Vec<f64>>,
    /// Signs to sweep: both, plus, minus.
    #[arg(long, default_value = "both")]
    pub signs: String,
    /// Controller (repeatable): a preset (thesis-matlab, thesis-printed, computed),
    /// `knv:P1/P2/P3/P4/P5/P6` (robust placement), `lqr:Q1/../Q6/R1/R2`, or `@FILE` with one
    /// such definition per line.
    #[arg(long = "gains", default_value = "thesis-matlab")]
    pub gains: Vec<String>,
    /// Vary a parameter: KEY=V1,V2,… (dotted TOML key or MAVLink name), e.g. vehicle.mass=0.8,0.9,1.0.
    #[arg(long)]
    pub vary: Option<String>,
    /// Simulated time per run, s.
    #[arg(long, default_value_t = 30.0)]
    pub horizon: f64,
    /// Relative bisection tolerance.
    #[arg(long, default_value_t = 0.01)]
    pub tol: f64,
    /// Model: planar (the thesis's) or 6dof.
    #[arg(long, default_value = "planar")]
    pub model: String,
    /// Threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Compute only slice I of N of the grid (for job arrays), e.g. 0/4.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `coaxsim sweep merge`.
#[derive(clap::Subcommand, Debug)]
pub enum MergeCmd {
    /// Join shard CSVs into one envelope (and plot).
    Merge {
        /// Shard CSV files.
        files: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
}

/// The controller definitions of `--gains`, each `@FILE` replaced by its lines (one
/// definition per line, `#` comments allowed), each checked.
fn gain_names(gains: &[String]) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for g in gains {
        match g.strip_prefix('@') {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading --gains file {path}"))?;
                for (i, line) in text.lines().enumerate() {
                    let l = line.split('#').next().unwrap_or("").trim();
                    if !l.is_empty() {
                        gain_spec(l)
                            .map_err(anyhow::Error::msg)
                            .with_context(|| format!("{path}:{}", i + 1))?;
                        names.push(l.to_string());
                    }
                }
            }
            None => names.push(g.clone()),
        }
    }
    Ok(names)
}

/// Runs `coaxsim sweep`.
pub fn run_sweep(args: &SweepArgs, params: Params, params_given: bool) -> Result<()> {
    if let Some(MergeCmd::Merge { files, out }) = &args.merge {
        return merge(files, out);
    }
    let request = Request {
        altitude: args.altitude,
        kinds: args.kinds.clone(),
        durations: args.durations.clone(),
        signs: args.signs.clone(),
        gains: gain_names(&args.gains)?,
        vary: args.vary.clone(),
        horizon: args.horizon,
        tol: args.tol,
        model: args.model.clone(),
        shard: args.shard.clone(),
    };
    let Plan {
        series,
        cells,
        search,
        base,
    } = request
        .plan(params, params_given)
        .map_err(anyhow::Error::msg)?;
    let bar = ProgressBar::new(cells.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} cells {elapsed} (eta {eta})")
            .expect("template"),
    );
    let done = AtomicU64::new(0);
    let t0 = Instant::now();
    let rows = sweep(&series, &cells, &search, args.threads, &|| {
        done.fetch_add(1, Ordering::Relaxed);
        bar.inc(1);
    });
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv = args.out.join("envelope.csv");
    std::fs::write(&csv, to_csv(&rows))?;
    let png = args.out.join("envelope.png");
    plot(
        &png,
        &format!(
            "Recovery envelope: {} model hovering at {} m, {} s horizon",
            if args.model == "6dof" {
                "6-DOF"
            } else {
                "planar"
            },
            args.altitude,
            args.horizon
        ),
        &rows,
    )?;
    let runs: u32 = rows.iter().map(|r| r.runs).sum();
    let sim_time = rows.iter().map(|r| r.sim_steps).sum::<u64>() as f64 * base.simulation.dt;
    let summary = json!({
        "cells": rows.len(),
        "runs": runs,
        "wall_time_s": wall,
        "cells_per_s": rows.len() as f64 / wall,
        "sim_time_s": sim_time,
        "realtime_factor": sim_time / wall,
        "threads": if args.threads == 0 { rayon::current_num_threads() } else { args.threads },
        "altitude_m": args.altitude,
        "horizon_s": args.horizon,
        "csv": csv.display().to_string(),
        "plot": png.display().to_string(),
        "thesis_points": THESIS_POINTS.iter().map(|(k, d, a, b)| json!({"kind": k.name(), "duration_s": d, "recovers": a, "fails": b})).collect::<Vec<_>>(),
        "envelope": rows,
    });
    std::fs::write(args.out.join("summary.json"), format!("{summary}\n"))?;
    if args.json {
        outln!("{summary}");
    } else {
        outln!("{} cells, {runs} runs in {wall:.1} s", rows.len());
        for r in &rows {
            outln!(
                "{:24} {:8} {:+} T={:<7} critical {:.4} {} (then {})",
                r.controller,
                r.kind.name(),
                r.sign,
                r.duration_s,
                r.critical_magnitude,
                r.kind.unit(),
                r.criterion
            );
            for (a, b) in &r.recovery_windows {
                outln!(
                    "{:24} {:8} {:+} T={:<7}   recovers again from {a:.4} to {b:.4}",
                    "",
                    "",
                    r.sign,
                    r.duration_s
                );
            }
        }
    }
    if !args.json {
        for f in [&csv, &png, &args.out.join("summary.json")] {
            outln!("wrote {}", f.display());
        }
    }
    Ok(())
}

fn merge(files: &[PathBuf], out: &PathBuf) -> Result<()> {
    if files.is_empty() {
        bail!("sweep merge: give the shard CSV files");
    }
    let mut rows = Vec::new();
    for f in files {
        let text =
            std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        rows.extend(from_csv(&text, &f.display().to_string()).map_err(anyhow::Error::msg)?);
    }
    // Canonical order: as the unsharded grid.
    canonical_order(&mut rows);
    std::fs::create_dir_all(out)?;
    let csv = out.join("envelope.csv");
    std::fs::write(&csv, to_csv(&rows))?;
    plot(
        &out.join("envelope.png"),
        "Recovery envelope (merged)",
        &rows,
    )?;
    outln!("{} rows from {} files", rows.len(), files.len());
    for f in [csv, out.join("envelope.png")] {
        outln!("wrote {}", f.display());
    }
    Ok(())
}
