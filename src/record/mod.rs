//! Records: telemetry CSV, MAVLink tlogs and PNG plots.

pub mod csv;
pub mod figure;
pub mod journal;
#[cfg(test)]
mod journal_tests;
pub mod journal_writer;
pub mod number;
pub mod plot;
pub mod plot_compare;
pub mod plot_fit;
pub mod plot_thrust;
pub mod recorder;
pub mod tlog;
