//! Telemetry CSV: one row per output sample. Columns (units): t (s), north, east, down (m, NED
//! from home), vn, ve, vd (m/s), roll, pitch, yaw (rad, ZYX), p, q, r (rad/s, body FRD),
//! thrust (N), gimbal_roll, gimbal_pitch (rad), rpm_upper, rpm_lower (rpm), mode, landed (0/1),
//! batt_voltage (V), batt_current (A), batt_remaining (%).
//!
//! Numbers are written with Rust's shortest round-trip formatting, so equal runs give equal files.

use std::io::{self, Write};

use crate::sim::Snapshot;

/// The header line (without newline).
pub const HEADER: &str =
    "t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,thrust,gimbal_roll,gimbal_pitch,\
rpm_upper,rpm_lower,mode,landed,batt_voltage,batt_current,batt_remaining";

/// Writes telemetry rows to any writer.
pub struct CsvWriter<W: Write> {
    out: W,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header and returns the writer.
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(CsvWriter { out })
    }

    /// Writes one row; `mode` is a short label without commas.
    pub fn row(&mut self, s: &Snapshot, mode: &str) -> io::Result<()> {
        let v = [
            s.t,
            s.pos_n[0],
            s.pos_n[1],
            s.pos_n[2],
            s.vel_n[0],
            s.vel_n[1],
            s.vel_n[2],
            s.euler[0],
            s.euler[1],
            s.euler[2],
            s.rates_b[0],
            s.rates_b[1],
            s.rates_b[2],
            s.thrust,
            s.gimbal[0],
            s.gimbal[1],
            s.rpm[0],
            s.rpm[1],
        ];
        for x in v {
            write!(self.out, "{x},")?;
        }
        writeln!(
            self.out,
            "{mode},{},{},{},{}",
            u8::from(s.landed),
            s.batt_voltage,
            s.batt_current,
            s.batt_remaining
        )
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}
