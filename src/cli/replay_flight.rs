//! `coaxsim replay FLIGHT.tlog --out DIR`: a live session flown again from its record, checked
//! against it (`replay identical: N frames`, or the first divergence and exit code 4), and with
//! `--params`, `--set` or `--gains` flown again changed and compared. Writes
//! `DIR/telemetry.csv` (the first vehicle; the changed flight when there is one),
//! `DIR/recorded.csv` (the flight as recorded, when there is a changed one), `DIR/summary.json`
//! and, with `--plot`, `DIR/state_response.png` and `DIR/comparison.png`.

use super::out::outln;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use coaxsim::control::GainSpec;
use coaxsim::daemon::replay::{self, Change, Row, Run};
use coaxsim::model::Params;
use coaxsim::record::csv::CsvWriter;
use coaxsim::record::plot::state_response;
use coaxsim::record::plot_compare::comparison;
use serde_json::json;

/// What `coaxsim replay FLIGHT.tlog` was asked.
#[derive(Debug, Clone)]
pub struct FlightArgs {
    /// The tlog.
    pub file: std::path::PathBuf,
    /// The output directory.
    pub out: std::path::PathBuf,
    /// Print the summary as one line of JSON.
    pub json: bool,
    /// Draw the figures.
    pub plot: bool,
    /// Another controller's gains.
    pub gains: Option<String>,
    /// Parameters set, NAME=VALUE.
    pub set: Vec<String>,
}

/// The exit code of a replay that departs from its record.
pub const DIVERGED: u8 = 4;

fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut csv = CsvWriter::new(f).with_context(|| format!("writing {}", path.display()))?;
    for r in rows {
        csv.row(&r.snap, r.mode)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    csv.finish()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// What `args` change of the recorded flight.
fn change_of(args: &FlightArgs, base: Option<Params>) -> Result<Change> {
    let gains = match &args.gains {
        None => None,
        Some(g) => Some(GainSpec::preset(g).with_context(|| {
            format!("--gains {g}: not a preset (computed, thesis-printed, thesis-matlab)")
        })?),
    };
    let set = args
        .set
        .iter()
        .map(|kv| {
            let (k, v) = kv
                .split_once('=')
                .with_context(|| format!("--set {kv}: write NAME=VALUE"))?;
            let v: f64 = v
                .trim()
                .parse()
                .with_context(|| format!("--set {kv}: {v} is not a number"))?;
            Ok((k.trim().to_string(), v))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Change {
        params: base,
        set,
        gains,
    })
}

fn describe(args: &FlightArgs, params_given: bool) -> String {
    let mut parts = Vec::new();
    if params_given {
        parts.push("--params".to_string());
    }
    parts.extend(args.set.iter().map(|s| format!("--set {s}")));
    if let Some(g) = &args.gains {
        parts.push(format!("--gains {g}"));
    }
    parts.join(" ")
}

fn snaps(r: &Run) -> Vec<coaxsim::sim::Snapshot> {
    r.rows.iter().map(|r| r.snap).collect()
}

/// Runs the command; returns the process exit code.
pub fn run(args: &FlightArgs, base: Option<Params>) -> Result<u8> {
    let params_given = base.is_some();
    let change = change_of(args, base)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let start = Instant::now();
    let r = replay::replay(&args.file, &change)?;
    let wall = start.elapsed().as_secs_f64();
    if let Some(v) = r.version_note() {
        eprintln!("warning: {v}");
    }
    let shown = r.changed.as_ref().unwrap_or(&r.recorded);
    let csv_path = args.out.join("telemetry.csv");
    write_csv(&csv_path, &shown.rows)?;
    if r.changed.is_some() {
        write_csv(&args.out.join("recorded.csv"), &r.recorded.rows)?;
    }
    let mut plots = Vec::new();
    if args.plot {
        let name = args.file.display().to_string();
        let path = args.out.join("state_response.png");
        state_response(&path, &format!("{name}: replayed"), &snaps(shown), false)?;
        plots.push(path.display().to_string());
        if let Some(c) = &r.changed {
            let path = args.out.join("comparison.png");
            let title = format!(
                "{name}: as recorded and with {}",
                describe(args, params_given)
            );
            let names = ["as recorded", "changed"];
            comparison(&path, &title, &snaps(&r.recorded), &snaps(c), names)?;
            plots.push(path.display().to_string());
        }
    }
    let with = describe(args, params_given);
    let mut summary = r.summary(&with);
    summary["name"] = json!(args
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string()));
    summary["wall_time_s"] = json!(wall);
    summary["csv"] = json!(csv_path.display().to_string());
    summary["plots"] = json!(plots);
    std::fs::write(args.out.join("summary.json"), format!("{summary}\n"))?;
    if args.json {
        outln!("{summary}");
    }
    if let Some(c) = r.recording.journal.cut.as_ref() {
        eprintln!(
            "note: the journal ends early at byte {} after {} records ({}): replayed to there",
            c.offset, c.records, c.why
        );
    }
    let text = r.verdict();
    if !args.json {
        outln!("{text}");
        if r.changed.is_some() {
            outln!("with {with}, the figures of merit changed by:");
            outln!(
                "{}",
                serde_json::to_string_pretty(&summary["changed"]["difference"])?
            );
        }
        for p in &plots {
            outln!("wrote {p}");
        }
        outln!("wrote {}", args.out.join("summary.json").display());
    } else if !r.identical() {
        eprintln!("{text}");
    }
    if r.recorded.steps == 0 && r.comparison.recorded == 0 {
        bail!(
            "{}: the record holds nothing to replay",
            args.file.display()
        );
    }
    Ok(if r.identical() { 0 } else { DIVERGED })
}
