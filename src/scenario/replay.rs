//! One scenario replayed into a telemetry CSV with its figures of merit: what `coaxsim replay`
//! writes and the Python package returns, from the same code.

use std::io::{self, Write};

use crate::record::csv::CsvWriter;
use crate::sim::{Plant, Snapshot};

use super::metrics::{Metrics, MetricsRecorder};
use super::{run_observed, Scenario};

/// What a replay gives besides its CSV rows.
pub struct Replayed {
    /// The plant at the end.
    pub plant: Plant,
    /// The figures of merit of the step toward the last setpoint.
    pub metrics: Metrics,
    /// Rows written.
    pub rows: usize,
}

/// Replays `sc` (one vehicle), writing every row to `csv` and handing each row's snapshot to
/// `each`. The first write error ends the writing (the run finishes) and is returned.
pub fn replay_into<W: Write>(
    sc: &Scenario,
    csv: &mut CsvWriter<W>,
    mut each: impl FnMut(&Snapshot),
) -> io::Result<Replayed> {
    let (t0, target) = sc
        .events
        .iter()
        .filter_map(|e| e.setpoint.map(|s| (e.at, s)))
        .next_back()
        .unwrap_or((0.0, sc.initial.position));
    let mut recorder = MetricsRecorder::new(t0, target);
    let mut rows = 0usize;
    let mut io_err = None;
    let plant = run_observed(
        sc,
        |r| {
            if io_err.is_none() {
                if let Err(e) = csv.row(&r.snap, r.mode) {
                    io_err = Some(e);
                }
            }
            rows += 1;
            each(&r.snap);
        },
        Some(&mut |s| recorder.push(s)),
    );
    if let Some(e) = io_err {
        return Err(e);
    }
    Ok(Replayed {
        plant,
        metrics: recorder.finish(),
        rows,
    })
}
