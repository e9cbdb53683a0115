//! Writing the replay journal ([`super::journal`]): shared by the event loop, the view and the
//! physics thread, buffered, capped, and stopped (with a notice) at its cap or a write error.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use super::journal::{encode, Entry, MAGIC};
use crate::sim::journal::{Note, PortJournal};

struct Inner {
    out: Option<BufWriter<File>>,
    bytes: u64,
    scratch: Vec<u8>,
    notice: Option<String>,
}

/// A journal being written, shared by the event loop, the view and the physics thread.
pub struct JournalWriter {
    inner: Mutex<Inner>,
    max_bytes: u64,
    /// When the session began (what the events' times count from).
    pub epoch: Instant,
}

impl JournalWriter {
    /// Creates (truncates) `path` and writes the magic line and `header`; the file will not
    /// grow past `max_bytes`; times count from `epoch`.
    pub fn create(
        path: &Path,
        max_bytes: u64,
        epoch: Instant,
        header: String,
    ) -> io::Result<JournalWriter> {
        let mut out = BufWriter::with_capacity(64 * 1024, File::create(path)?);
        out.write_all(MAGIC)?;
        let w = JournalWriter {
            inner: Mutex::new(Inner {
                out: Some(out),
                bytes: MAGIC.len() as u64,
                scratch: Vec::new(),
                notice: None,
            }),
            max_bytes,
            epoch,
        };
        w.write(&Entry::Header(header));
        Ok(w)
    }

    /// Nanoseconds from the epoch to `now`.
    pub fn ns(&self, now: Instant) -> u64 {
        now.saturating_duration_since(self.epoch).as_nanos() as u64
    }

    /// Appends `e` (nothing once stopped).
    pub fn write(&self, e: &Entry) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        Self::write_locked(&mut g, self.max_bytes, e);
    }

    fn write_locked(g: &mut Inner, max_bytes: u64, e: &Entry) {
        if g.out.is_none() {
            return;
        }
        let mut buf = std::mem::take(&mut g.scratch);
        buf.clear();
        encode(e, &mut buf);
        let res = if g.bytes + buf.len() as u64 > max_bytes {
            Err("reached its size cap (--record-max-mb)".to_string())
        } else if let Some(out) = g.out.as_mut() {
            out.write_all(&buf).map_err(|e| e.to_string())
        } else {
            Ok(())
        };
        match res {
            Ok(()) => g.bytes += buf.len() as u64,
            Err(why) => Self::stop_locked(g, &why),
        }
        g.scratch = buf;
    }

    fn stop_locked(g: &mut Inner, why: &str) {
        if let Some(mut out) = g.out.take() {
            let _ = out.flush();
            g.notice = Some(format!(
                "Replay journal stopped: {why}; a replay runs to this point"
            ));
        }
    }

    /// Stops writing (the tlog beside it stopped), keeping what is written.
    pub fn stop(&self, why: &str) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        Self::stop_locked(&mut g, why);
    }

    /// A notice for the ground stations, once, when writing stopped.
    pub fn take_notice(&self) -> Option<String> {
        self.inner
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .notice
            .take()
    }

    /// Writes the buffer out (the tlog's clock calls this).
    pub fn flush(&self) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(Err(e)) = g.out.as_mut().map(|o| o.flush()) {
            Self::stop_locked(&mut g, &e.to_string());
        }
    }

    /// Flushes and syncs to disk.
    pub fn finish(&self) -> io::Result<()> {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        match g.out.as_mut() {
            Some(o) => {
                o.flush()?;
                o.get_ref().sync_all()
            }
            None => Ok(()),
        }
    }
}

impl PortJournal for JournalWriter {
    fn sent(&self, index: usize, note: Option<Note>, send: &mut dyn FnMut() -> bool) {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        if send() {
            let e = Entry::Sent {
                vehicle: index as u32,
                note,
            };
            Self::write_locked(&mut g, self.max_bytes, &e);
        }
    }

    fn applied(&self, index: usize, step: u64) {
        self.write(&Entry::Applied {
            vehicle: index as u32,
            step,
        });
    }

    fn emitted(&self, index: usize, step: u64) {
        self.write(&Entry::Emitted {
            vehicle: index as u32,
            step,
        });
    }

    fn read(&self, step: u64, requests: u64) {
        self.write(&Entry::Read { step, requests });
    }

    fn ended(&self, step: u64) {
        self.write(&Entry::End { step });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::journal::read;

    #[test]
    fn the_writer_stops_at_its_cap_and_says_so_once() {
        let dir = std::env::temp_dir().join(format!("coaxsim-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("cap.journal");
        let w = JournalWriter::create(&path, 200, Instant::now(), "{}".into()).expect("create");
        for s in 0..100 {
            w.read(s, 0);
        }
        w.finish().expect("finish");
        assert!(w.take_notice().expect("notice").contains("size cap"));
        assert_eq!(w.take_notice(), None);
        let j = read(&std::fs::read(&path).expect("read")).expect("journal");
        assert!(std::fs::metadata(&path).expect("meta").len() <= 200);
        assert_eq!(j.cut, None);
        assert!(j.entries.len() > 5, "{}", j.entries.len());
        let _ = std::fs::remove_dir_all(dir);
    }
}
