//! A recorded flight read back: the tlog and the journal beside it, and what of the journal
//! the replay's physics follows.

use std::path::{Path, PathBuf};

use super::port::Script;
use super::session::Session;
use super::ReplayError;
use crate::record::journal::{self, Entry, Journal};
use crate::record::tlog;

/// A recorded flight: its tlog and journal, read.
pub struct Recording {
    /// The tlog.
    pub path: PathBuf,
    /// What the session started from.
    pub session: Session,
    /// The journal's records after its header, and where it was cut if it was.
    pub journal: Journal,
    /// The tlog's records: (µs since the Unix epoch, frame).
    pub tlog: Vec<(u64, Vec<u8>)>,
}

impl Recording {
    /// Reads `tlog` and the journal beside it.
    pub fn load(tlog_path: &Path) -> Result<Recording, ReplayError> {
        let io = |p: &Path| {
            let path = p.display().to_string();
            move |source| ReplayError::Io { path, source }
        };
        let bytes = std::fs::read(tlog_path).map_err(io(tlog_path))?;
        let jpath = journal::path_for(tlog_path);
        if !jpath.exists() {
            return Err(ReplayError::NoJournal {
                tlog: tlog_path.display().to_string(),
                journal: jpath.display().to_string(),
            });
        }
        let jbytes = std::fs::read(&jpath).map_err(io(&jpath))?;
        let jerr = |why: String| ReplayError::Journal {
            path: jpath.display().to_string(),
            why,
        };
        let mut j = journal::read(&jbytes).map_err(jerr)?;
        let header = match j.entries.first() {
            Some(Entry::Header(h)) => h.clone(),
            _ => return Err(jerr("it has no session header".into())),
        };
        j.entries.remove(0);
        Ok(Recording {
            path: tlog_path.to_path_buf(),
            session: Session::parse(&header)?,
            journal: j,
            tlog: tlog::read(&bytes),
        })
    }

    /// Whether the record ends before the session did (cut short, or stopped at its cap).
    pub fn cut(&self) -> bool {
        self.journal.cut.is_some()
            || !self
                .journal
                .entries
                .iter()
                .any(|e| matches!(e, Entry::End { .. }))
    }

    /// The physics' part of the journal.
    pub(super) fn script(&self, dt: f64) -> Script {
        let mut s = Script::default();
        let mut last_ns = 0;
        for e in &self.journal.entries {
            match e {
                Entry::Sent { vehicle, note } => s.sent.push_back((*vehicle as usize, *note)),
                Entry::Applied { vehicle, step } => s.applied.push_back((*vehicle as usize, *step)),
                Entry::Read { step, requests } => s.reads.push_back((*step, *requests)),
                Entry::Emitted { step, .. } => s.emitted.push_back(*step),
                Entry::End { step } => s.end = Some(*step),
                Entry::Incoming { now_ns, .. } | Entry::Tick { now_ns } => last_ns = *now_ns,
                _ => {}
            }
        }
        // Without its end (a record cut short), no further than its duration at its pace
        // allows, with room to spare; as fast as possible, a day of simulated time.
        let wall = last_ns as f64 * 1e-9 + 1.0;
        let sim = self
            .session
            .speedup
            .map_or(86_400.0, |k| 2.0 * k * wall + 60.0);
        s.limit = s.end.unwrap_or((sim / dt.max(1e-6)) as u64);
        s
    }

    /// The inbound frames, in order.
    pub fn inbound(&self) -> Vec<&[u8]> {
        let frames = self.journal.entries.iter().filter_map(|e| match e {
            Entry::Incoming { frame, .. } => Some(frame.as_slice()),
            _ => None,
        });
        frames.collect()
    }
}
