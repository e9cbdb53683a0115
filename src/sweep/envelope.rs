//! Critical magnitudes by bisection, over a grid of controllers × kinds × signs × durations, in
//! parallel (rayon) and deterministic regardless of thread count: each cell is independent and
//! results are kept in grid order.

use rayon::prelude::*;
use serde::Serialize;

use super::classify::{classify, Kind, Outcome, Setup};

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
}

/// Bisection settings.
#[derive(Debug, Clone, Copy)]
pub struct Search {
    /// Stop when (upper − lower) ≤ `rel_tol` · upper.
    pub rel_tol: f64,
    /// Give up above this magnitude (then `criterion` is `none`).
    pub max_magnitude: f64,
}

impl Default for Search {
    /// 1 % relative bracket, magnitudes up to 1e5.
    fn default() -> Self {
        Search {
            rel_tol: 0.01,
            max_magnitude: 1e5,
        }
    }
}

/// Initial guess for the upper bracket.
fn first_guess(kind: Kind) -> f64 {
    if kind == Kind::Torque {
        0.01
    } else {
        5.0
    }
}

/// Solves one cell.
pub fn solve(series: &Series, c: &Cell, search: &Search) -> CellResult {
    let run = |m: f64| classify(&series.setup, c.kind, c.sign * m, c.duration);
    let mut runs = 1;
    let mut lo = 0.0;
    let mut hi = first_guess(c.kind);
    let mut at_hi = run(hi);
    while at_hi == Outcome::Recovered {
        lo = hi;
        hi *= 2.0;
        runs += 1;
        if hi > search.max_magnitude {
            return result(series, c, lo, f64::INFINITY, "none".into(), runs);
        }
        at_hi = run(hi);
    }
    while hi - lo > search.rel_tol * hi {
        let mid = 0.5 * (lo + hi);
        runs += 1;
        match run(mid) {
            Outcome::Recovered => lo = mid,
            o => {
                hi = mid;
                at_hi = o;
            }
        }
    }
    result(series, c, lo, hi, at_hi.name().into(), runs)
}

fn result(series: &Series, c: &Cell, lo: f64, hi: f64, criterion: String, runs: u32) -> CellResult {
    CellResult {
        controller: series.label.clone(),
        kind: c.kind,
        sign: if c.sign > 0.0 { 1 } else { -1 },
        duration_s: c.duration,
        critical_magnitude: lo,
        upper_magnitude: hi,
        criterion,
        runs,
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
