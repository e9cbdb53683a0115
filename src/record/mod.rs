//! Records: telemetry CSV, MAVLink tlogs and PNG plots.

pub mod csv;
pub mod plot;
pub mod tlog;
