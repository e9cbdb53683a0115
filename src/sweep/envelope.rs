//! Critical magnitudes over a grid of controllers × kinds × signs × durations, in parallel
//! (rayon) and deterministic regardless of thread count: each cell is independent and results
//! are kept in grid order.
//!
//! Recovery need not be one interval of magnitudes (a vehicle can crash at 0.4 N·m and recover
//! at 0.6 N·m), so each cell is first scanned on a log-spaced grid of magnitudes
//! ([`Search::per_decade`] points per decade, from [`Search::start`] up to a full decade past
//! the last recovery), then every change between recovering and not recovering is bisected to
//! [`Search::rel_tol`]. The critical magnitude is the *first* failure's lower bracket; later
//! magnitudes that recover again are reported as recovery windows. A window narrower than one
//! grid step (a ratio of 10^(1/per_decade)) can be missed.

use rayon::prelude::*;
use serde::Serialize;

use super::classify::{classify_counted, classify_many, Kind, Outcome, Setup};

/// Magnitudes of a cell's scan flown side by side (the batched plant's four lanes).
const SCAN_LANES: usize = 4;

/// One series of the sweep: a label and its setup.
#[derive(Debug, Clone)]
pub struct Series {
    /// Label (controller and vehicle variant).
    pub label: String,
    /// Setup.
    pub setup: Setup,
}

/// One grid cell to solve.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// Index into the series list.
    pub series: usize,
    /// Disturbance kind.
    pub kind: Kind,
    /// +1 or −1.
    pub sign: f64,
    /// Duration, s.
    pub duration: f64,
}

/// A solved cell.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CellResult {
    /// Series label.
    pub controller: String,
    /// Kind.
    pub kind: Kind,
    /// +1 or −1.
    pub sign: i8,
    /// Duration, s.
    pub duration_s: f64,
    /// Largest magnitude found to recover (the lower bracket), N or N·m.
    pub critical_magnitude: f64,
    /// Smallest magnitude found not to recover (the upper bracket).
    pub upper_magnitude: f64,
    /// What happened at the upper bracket: `crashed` or `survived` (`none` if none failed).
    pub criterion: String,
    /// Simulation runs used.
    pub runs: u32,
    /// Steps simulated in those runs (0 when read back from a CSV).
    #[serde(skip)]
    pub sim_steps: u64,
    /// Magnitude intervals above the first failure that recover again, (from, to), bisected
    /// like the critical magnitude; `to` is infinite if still recovering at the search limit.
    pub recovery_windows: Vec<(f64, f64)>,
}

/// Search settings.
#[derive(Debug, Clone, Copy)]
pub struct Search {
    /// Bisect each transition until (upper − lower) ≤ `rel_tol` · upper.
    pub rel_tol: f64,
    /// Give up above this magnitude (then `criterion` is `none`).
    pub max_magnitude: f64,
    /// Scan points per decade of magnitude.
    pub per_decade: u32,
}

impl Default for Search {
    /// 1 % relative bracket, magnitudes up to 1e5, 24 scan points per decade (steps of 10 %).
    fn default() -> Self {
        Search {
            rel_tol: 0.01,
            max_magnitude: 1e5,
            per_decade: 24,
        }
    }
}

impl Search {
    /// The smallest magnitude scanned: 1 N for forces, 0.002 N·m for torque.
    pub fn start(kind: Kind) -> f64 {
        if kind == Kind::Torque {
            0.002
        } else {
            1.0
        }
    }
}

/// Solves one cell.
pub fn solve(series: &Series, c: &Cell, search: &Search) -> CellResult {
    let mut runs = (0u32, 0u64);
    let ratio = 10f64.powf(1.0 / f64::from(search.per_decade.max(1)));
    // Scan: (magnitude, outcome), up to a decade of failures past the last recovery. The next
    // `SCAN_LANES` magnitudes fly side by side; those past the scan's end are dropped
    // uncounted, so the result is the one-at-a-time scan's.
    let mut scan: Vec<(f64, Outcome)> = Vec::new();
    let mut m = Search::start(c.kind);
    let mut last_ok = 0.0;
    let mut failures_in_a_row = 0;
    'scan: loop {
        let mut ms = [0.0; SCAN_LANES];
        for slot in &mut ms {
            *slot = m;
            m *= ratio;
        }
        let outcomes = classify_many(&series.setup, c.kind, ms.map(|m| c.sign * m), c.duration);
        for (m, (o, steps)) in ms.into_iter().zip(outcomes) {
            runs = (runs.0 + 1, runs.1 + steps);
            if o == Outcome::Recovered {
                last_ok = m;
                failures_in_a_row = 0;
            } else {
                failures_in_a_row += 1;
            }
            scan.push((m, o));
            if m >= search.max_magnitude || failures_in_a_row > search.per_decade {
                break 'scan;
            }
        }
    }
    let mut run = |m: f64| {
        let (outcome, steps) = classify_counted(&series.setup, c.kind, c.sign * m, c.duration);
        runs = (runs.0 + 1, runs.1 + steps);
        outcome
    };
    let bisect = |run: &mut dyn FnMut(f64) -> Outcome, mut lo: f64, mut hi: f64, lo_ok: bool| {
        // `lo` recovers iff `lo_ok`; `hi` is the other way. Returns (lo, hi, outcome at the
        // failing end).
        let mut failing = Outcome::Crashed;
        while hi - lo > search.rel_tol * hi {
            let mid = 0.5 * (lo + hi);
            let o = run(mid);
            if (o == Outcome::Recovered) == lo_ok {
                lo = mid;
            } else {
                hi = mid;
                if o != Outcome::Recovered {
                    failing = o;
                }
            }
        }
        (lo, hi, failing)
    };
    let Some(first_fail) = scan.iter().position(|s| s.1 != Outcome::Recovered) else {
        return result(
            series,
            c,
            last_ok,
            f64::INFINITY,
            "none".into(),
            runs,
            Vec::new(),
        );
    };
    let (lo0, hi0) = if first_fail == 0 {
        (0.0, scan[0].0)
    } else {
        (scan[first_fail - 1].0, scan[first_fail].0)
    };
    let (critical, upper, mut at_upper) = if lo0 == 0.0 {
        (0.0, hi0, scan[0].1)
    } else {
        bisect(&mut run, lo0, hi0, true)
    };
    if at_upper == Outcome::Recovered {
        at_upper = scan[first_fail].1;
    }
    // Later windows: each fail → recover change opens one, the next recover → fail closes it.
    let mut windows = Vec::new();
    let mut k = first_fail;
    while k + 1 < scan.len() {
        if scan[k].1 != Outcome::Recovered && scan[k + 1].1 == Outcome::Recovered {
            let (_, from, _) = bisect(&mut run, scan[k].0, scan[k + 1].0, false);
            let close = (k + 1..scan.len()).find(|&j| scan[j].1 != Outcome::Recovered);
            let to = match close {
                Some(j) => bisect(&mut run, scan[j - 1].0, scan[j].0, true).0,
                None => f64::INFINITY,
            };
            windows.push((from, to));
            k = close.unwrap_or(scan.len());
        } else {
            k += 1;
        }
    }
    result(
        series,
        c,
        critical,
        upper,
        at_upper.name().into(),
        runs,
        windows,
    )
}

fn result(
    series: &Series,
    c: &Cell,
    lo: f64,
    hi: f64,
    criterion: String,
    (runs, sim_steps): (u32, u64),
    recovery_windows: Vec<(f64, f64)>,
) -> CellResult {
    CellResult {
        controller: series.label.clone(),
        kind: c.kind,
        sign: if c.sign > 0.0 { 1 } else { -1 },
        duration_s: c.duration,
        critical_magnitude: lo,
        upper_magnitude: hi,
        criterion,
        runs,
        sim_steps,
        recovery_windows,
    }
}

/// The grid in its canonical order: series, kind, sign (+ then −), duration.
pub fn grid(n_series: usize, kinds: &[Kind], signs: &[f64], durations: &[f64]) -> Vec<Cell> {
    let mut out = Vec::new();
    for series in 0..n_series {
        for &kind in kinds {
            for &sign in signs {
                for &duration in durations {
                    out.push(Cell {
                        series,
                        kind,
                        sign,
                        duration,
                    });
                }
            }
        }
    }
    out
}

/// Solves `cells` on `threads` threads (0 = all cores), calling `tick` after each cell.
pub fn sweep(
    series: &[Series],
    cells: &[Cell],
    search: &Search,
    threads: usize,
    tick: &(dyn Fn() + Sync),
) -> Vec<CellResult> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        cells
            .par_iter()
            .map(|c| {
                let r = solve(&series[c.series], c, search);
                tick();
                r
            })
            .collect()
    })
}

/// `n` durations spaced evenly in log from `a` to `b` s.
pub fn log_durations(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| a * (b / a).powf(i as f64 / (n - 1) as f64))
        .map(|d| (d * 1e4).round() / 1e4)
        .collect()
}
