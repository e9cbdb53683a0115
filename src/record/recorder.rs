//! The daemon's `--record` tlog: capped in size, flushed on a clock of its own, and resumed
//! after a write error (disk full) instead of given up, with notices for the ground station.

use std::fs::OpenOptions;
use std::io::{self, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::tlog::{now_us, TlogWriter};

/// How often a failed recording tries again.
pub const RETRY_EVERY: Duration = Duration::from_secs(5);

enum State {
    Writing(TlogWriter),
    /// The size cap was reached: recording is over.
    Full,
    /// A write failed at this time; frames are lost until a retry succeeds.
    Failed(Instant),
}

/// A tlog being recorded.
pub struct Recorder {
    path: PathBuf,
    state: State,
    max_bytes: u64,
    /// Bytes appended (buffered or on disk).
    bytes: u64,
    /// Bytes known to be on disk, whole records only (where a resumed file continues).
    flushed: u64,
    /// Frames lost to write errors.
    pub lost: u64,
    notices: Vec<String>,
}

impl Recorder {
    /// Creates (truncates) `path`; the file will not grow past `max_bytes`.
    pub fn create(path: &Path, max_bytes: u64) -> io::Result<Recorder> {
        Ok(Recorder {
            path: path.to_path_buf(),
            state: State::Writing(TlogWriter::create(path)?),
            max_bytes,
            bytes: 0,
            flushed: 0,
            lost: 0,
            notices: Vec::new(),
        })
    }

    /// Appends one frame stamped now (dropped once full, counted while failed).
    pub fn record(&mut self, frame: &[u8]) {
        let need = 8 + frame.len() as u64;
        let State::Writing(t) = &mut self.state else {
            if matches!(self.state, State::Failed(_)) {
                self.lost += 1;
            }
            return;
        };
        if self.bytes + need > self.max_bytes {
            let r = t.finish();
            self.state = State::Full;
            let mb = self.max_bytes as f64 / 1e6;
            self.notice(format!(
                "Recording stopped: {} reached its {mb:.0} MB cap (--record-max-mb)",
                self.name()
            ));
            if let Err(e) = r {
                self.failed(e);
            }
            return;
        }
        match t.write(now_us(), frame) {
            Ok(()) => self.bytes += need,
            Err(e) => self.failed(e),
        }
    }

    /// Flushes what is older than [`super::tlog::FLUSH_EVERY`] (call at least that often, whatever the
    /// traffic); retries a failed recording every [`RETRY_EVERY`].
    pub fn tick(&mut self, now: Instant) {
        match &mut self.state {
            State::Writing(t) => match t.maybe_flush() {
                Ok(true) => self.flushed = self.bytes,
                Ok(false) => {}
                Err(e) => self.failed(e),
            },
            State::Failed(since) if now.duration_since(*since) >= RETRY_EVERY => {
                match self.reopen() {
                    Ok(t) => {
                        self.bytes = self.flushed;
                        self.state = State::Writing(t);
                        tracing::info!(
                            "tlog: recording {} again ({} frames lost)",
                            self.name(),
                            self.lost
                        );
                        self.notices
                            .push(format!("Recording resumed, {} frames lost", self.lost));
                    }
                    Err(e) => {
                        // A reminder for ground stations that joined since (logged once).
                        self.state = State::Failed(now);
                        self.notices.push(format!(
                            "Recording failed: {e}; retrying every {} s",
                            RETRY_EVERY.as_secs()
                        ));
                    }
                }
            }
            _ => {}
        }
    }

    /// Flushes and syncs (shutdown).
    pub fn finish(&mut self) -> io::Result<()> {
        match &mut self.state {
            State::Writing(t) => t.finish(),
            _ => Ok(()),
        }
    }

    /// What the ground station should be told since the last call.
    pub fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notices)
    }

    /// Whether records are being written.
    pub fn is_writing(&self) -> bool {
        matches!(self.state, State::Writing(_))
    }

    fn failed(&mut self, e: io::Error) {
        self.lost += 1;
        self.state = State::Failed(Instant::now());
        self.notice(format!(
            "Recording failed: {e}; retrying every {} s",
            RETRY_EVERY.as_secs()
        ));
    }

    fn notice(&mut self, text: String) {
        tracing::error!("tlog: {text}");
        self.notices.push(text);
    }

    /// The file again, cut back to its last whole flushed record.
    fn reopen(&self) -> io::Result<TlogWriter> {
        let mut f = OpenOptions::new().write(true).open(&self.path)?;
        f.set_len(self.flushed)?;
        f.seek(SeekFrom::End(0))?;
        let t = TlogWriter::from_file(f);
        Ok(t)
    }

    fn name(&self) -> String {
        self.path
            .file_name()
            .map_or_else(|| "the tlog".into(), |n| n.to_string_lossy().into_owned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_stops_recording_once_and_says_so() {
        let path = std::env::temp_dir().join(format!("coaxsim-cap-{}.tlog", std::process::id()));
        let mut r = Recorder::create(&path, 1000).unwrap();
        for _ in 0..100 {
            r.record(&[0xFD; 40]);
        }
        r.finish().unwrap();
        let len = std::fs::metadata(&path).unwrap().len();
        assert!((1000 - 48..=1000).contains(&len), "{len} bytes");
        let n = r.take_notices();
        assert_eq!(n.len(), 1, "{n:?}");
        assert!(n[0].contains("cap"), "{}", n[0]);
        assert!(!r.is_writing());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_full_disk_is_reported_and_retried() {
        // /dev/full takes the open and refuses every write with ENOSPC.
        let Ok(mut r) = Recorder::create(Path::new("/dev/full"), u64::MAX) else {
            return; // no /dev/full on this system
        };
        for _ in 0..10_000 {
            r.record(&[0xFD; 40]); // more than the buffer: a write reaches the device
        }
        assert!(!r.is_writing());
        let n = r.take_notices();
        assert_eq!(n.len(), 1, "{n:?}");
        assert!(n[0].starts_with("Recording failed"), "{}", n[0]);
        let lost = r.lost;
        r.record(&[0xFD; 40]);
        assert_eq!(r.lost, lost + 1, "frames while failed are counted");
        // /dev/full cannot be cut back to its last record: the retry fails, and the ground
        // station is reminded.
        r.tick(Instant::now() + RETRY_EVERY);
        assert!(!r.is_writing());
        assert!(r.take_notices()[0].starts_with("Recording failed"));
    }

    #[test]
    fn a_resumed_recording_continues_after_its_last_whole_record() {
        let path = std::env::temp_dir().join(format!("coaxsim-resume-{}.tlog", std::process::id()));
        let mut r = Recorder::create(&path, u64::MAX).unwrap();
        let frame = crate::link::wire::codec::encode(
            1,
            1,
            0,
            &mavlink::dialects::ardupilotmega::MavMessage::HEARTBEAT(Default::default()),
        );
        r.record(&frame);
        std::thread::sleep(super::super::tlog::FLUSH_EVERY);
        r.tick(Instant::now());
        r.record(&frame[..5]); // half a record, as a failing write may leave
        r.tick(Instant::now() + super::super::tlog::FLUSH_EVERY);
        r.state = State::Failed(Instant::now());
        r.tick(Instant::now() + RETRY_EVERY);
        assert!(r.is_writing());
        assert!(r.take_notices()[0].starts_with("Recording resumed"));
        r.record(&frame);
        r.finish().unwrap();
        let back = super::super::tlog::read(&std::fs::read(&path).unwrap());
        assert_eq!(back.len(), 2, "whole records only");
        assert!(back.iter().all(|(_, f)| f == &frame));
        let _ = std::fs::remove_file(&path);
    }
}
