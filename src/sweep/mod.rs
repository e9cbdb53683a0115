//! Disturbance-recovery envelopes: classify one run (`classify`), find critical magnitudes by
//! bisection over a parallel grid (`envelope`), and write CSV and plots (`output`).

pub mod classify;
pub mod envelope;
pub mod output;
pub mod request;

pub use classify::{classify, Kind, Outcome, Setup};
pub use envelope::{grid, log_durations, solve, sweep, Cell, CellResult, Search, Series};
