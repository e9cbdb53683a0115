//! Telemetry CSV: one row per output sample. Columns (units): t (s), north, east, down (m, NED
//! from home), vn, ve, vd (m/s), roll, pitch, yaw (rad, ZYX), p, q, r (rad/s, body FRD),
//! thrust (N), gimbal_roll, gimbal_pitch (rad), rpm_upper, rpm_lower (rpm), mode, landed (0/1),
//! batt_voltage (V), batt_current (A), batt_remaining (%).
//!
//! Numbers are written with Rust's shortest round-trip formatting (`Display`, without exponent;
//! see [`super::number`]), so equal runs give equal files.
//!
//! Rows are buffered and written whole, at least every [`FLUSH_EVERY`] of wall time: a killed
//! run leaves a file of complete rows that lacks at most the last fraction of a second (a kill
//! in the middle of a write can cut the last line short).

use std::io::{self, Write};
use std::time::{Duration, Instant};

use super::number::push_f64;
use crate::sim::Snapshot;

/// The header line (without newline).
pub const HEADER: &str =
    "t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,thrust,gimbal_roll,gimbal_pitch,\
rpm_upper,rpm_lower,mode,landed,batt_voltage,batt_current,batt_remaining";

/// Longest wall time between writes of buffered rows.
pub const FLUSH_EVERY: Duration = Duration::from_millis(100);

/// More than a row takes (23 numbers of at most ~25 characters and a short label), so that the
/// buffer never grows past its first allocation.
const ROW_BYTES_MAX: usize = 4096;

/// Rows between readings of the clock for [`FLUSH_EVERY`].
const CLOCK_EVERY_ROWS: u32 = 16;

/// Buffered bytes that force a write regardless of time.
const FLUSH_BYTES: usize = 256 * 1024;

/// Writes telemetry rows to any writer (unbuffered is best: rows are buffered here).
pub struct CsvWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    last_flush: Instant,
    rows_since_flush: u32,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header and returns the writer.
    pub fn new(mut out: W) -> io::Result<Self> {
        out.write_all(format!("{HEADER}\n").as_bytes())?;
        out.flush()?;
        Ok(CsvWriter {
            out,
            buf: Vec::with_capacity(FLUSH_BYTES + ROW_BYTES_MAX),
            last_flush: Instant::now(),
            rows_since_flush: 0,
        })
    }

    /// Writes one row; `mode` is a short label without commas.
    pub fn row(&mut self, s: &Snapshot, mode: &str) -> io::Result<()> {
        self.format_row(s, mode);
        self.rows_since_flush += 1;
        // The clock is read every few rows only (a row takes well under a microsecond).
        let check_clock = self.rows_since_flush.is_multiple_of(CLOCK_EVERY_ROWS);
        if self.buf.len() >= FLUSH_BYTES
            || (check_clock && self.last_flush.elapsed() >= FLUSH_EVERY)
        {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffered rows out.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.write_all(&self.buf)?;
        self.buf.clear();
        self.out.flush()?;
        self.last_flush = Instant::now();
        self.rows_since_flush = 0;
        Ok(())
    }

    fn format_row(&mut self, s: &Snapshot, mode: &str) {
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
        let b = &mut self.buf;
        for x in v {
            push_f64(b, x);
            b.push(b',');
        }
        b.extend_from_slice(mode.as_bytes());
        b.extend_from_slice(if s.landed { b",1," } else { b",0," });
        push_f64(b, s.batt_voltage);
        b.push(b',');
        push_f64(b, s.batt_current);
        b.push(b',');
        push_f64(b, s.batt_remaining);
        b.push(b'\n');
    }

    /// Writes what is buffered and returns the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_buffer_keeps_its_first_allocation_and_rows_come_out_whole() {
        let mut w = CsvWriter::new(Vec::new()).expect("in memory");
        let cap = w.buf.capacity();
        let s = Snapshot {
            t: 0.1234567890123,
            pos_n: [-123.456789012345, 1e-7, -5.000343762968329],
            batt_voltage: 16.8,
            ..Default::default()
        };
        for _ in 0..20_000 {
            w.row(&s, "feedback").expect("in memory");
            assert_eq!(w.buf.capacity(), cap);
        }
        let text = String::from_utf8(w.finish().expect("in memory")).expect("ascii");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 20_001);
        assert_eq!(lines[0], HEADER);
        assert!(lines[1..].iter().all(|l| *l == lines[1]));
        assert!(lines[1].starts_with("0.1234567890123,-123.456789012345,0.0000001,"));
        assert_eq!(lines[1].split(',').count(), HEADER.split(',').count());
    }
}
