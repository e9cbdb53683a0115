//! Records: telemetry CSV and PNG plots.

pub mod csv;
pub mod plot;
