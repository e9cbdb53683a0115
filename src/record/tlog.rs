//! MAVLink telemetry logs (`.tlog`, as MAVProxy and QGroundControl write them): each record is an
//! 8-byte big-endian timestamp (µs since the Unix epoch) followed by the raw MAVLink frame.
//! Written through a buffer flushed every [`FLUSH_EVERY`] (by a caller that ticks that often),
//! so a SIGKILL loses little more than that, and flushed and synced at shutdown, so a SIGTERM
//! loses nothing.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Longest time records stay in the buffer.
pub const FLUSH_EVERY: Duration = Duration::from_millis(50);

/// A tlog being written.
pub struct TlogWriter {
    out: BufWriter<File>,
    last_flush: Instant,
    /// Records written.
    pub records: u64,
}

/// Microseconds since the Unix epoch now.
pub fn now_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0)
}

impl TlogWriter {
    /// Creates (truncates) the file.
    pub fn create(path: &Path) -> io::Result<TlogWriter> {
        Ok(TlogWriter::from_file(File::create(path)?))
    }

    /// Writes to `file` from its current position.
    pub fn from_file(file: File) -> TlogWriter {
        TlogWriter {
            out: BufWriter::with_capacity(64 * 1024, file),
            last_flush: Instant::now(),
            records: 0,
        }
    }

    /// Appends one frame stamped `ts_us`.
    pub fn write(&mut self, ts_us: u64, frame: &[u8]) -> io::Result<()> {
        self.out.write_all(&ts_us.to_be_bytes())?;
        self.out.write_all(frame)?;
        self.records += 1;
        Ok(())
    }

    /// Flushes if the buffer is older than [`FLUSH_EVERY`]; returns whether it did.
    pub fn maybe_flush(&mut self) -> io::Result<bool> {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.out.flush()?;
            self.last_flush = Instant::now();
            return Ok(true);
        }
        Ok(false)
    }

    /// Flushes and syncs to disk.
    pub fn finish(&mut self) -> io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()
    }
}

/// Reads a tlog back: (timestamp µs, frame) pairs, up to the last complete record.
pub fn read(bytes: &[u8]) -> Vec<(u64, Vec<u8>)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 9 <= bytes.len() {
        let ts = u64::from_be_bytes(bytes[i..i + 8].try_into().expect("8 bytes"));
        let f = &bytes[i + 8..];
        let len = match f[0] {
            0xFE if f.len() >= 2 => f[1] as usize + 8,
            0xFD if f.len() >= 3 => f[1] as usize + 12 + if f[2] & 1 != 0 { 13 } else { 0 },
            _ => break,
        };
        if f.len() < len {
            break;
        }
        out.push((ts, f[..len].to_vec()));
        i += 8 + len;
    }
    out
}
