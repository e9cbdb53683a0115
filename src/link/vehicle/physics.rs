//! The protocol's end of the physics port for one vehicle: send it requests, wait for their
//! verdicts, read its latest [`Status`]. Live, through the physics thread's channels (and a
//! journal of what went by, when the session is recorded); in a replay, from a
//! [`ScriptedPort`] that follows a recorded session.

use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::MavResult;
use tokio::sync::{oneshot, watch};

use crate::sim::flight::Refusal;
use crate::sim::journal::{Note, PortJournal, ScriptedPort};
use crate::sim::port::{Addressed, Fleet, Reply, Request, Status};

/// How long a request's verdict is waited for before the command is answered FAILED.
pub const VERDICT_TIMEOUT: Duration = Duration::from_secs(2);

/// Where the port leads.
#[derive(Clone)]
enum Backend {
    /// The physics thread, with a journal when the session is recorded (`notes`: write every
    /// request whole, as the view's are).
    Live {
        requests: Sender<Addressed>,
        status: watch::Receiver<Fleet>,
        journal: Option<(Arc<dyn PortJournal>, bool)>,
    },
    /// A replay.
    Scripted(Arc<dyn ScriptedPort>),
}

/// Vehicle `index` of the fleet, as the protocol reaches it.
#[derive(Clone)]
pub struct Physics {
    index: usize,
    backend: Backend,
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Physics({})", self.index)
    }
}

impl Physics {
    /// Vehicle `index`, reached through `requests`, its status read from `status`.
    pub fn new(index: usize, requests: Sender<Addressed>, status: watch::Receiver<Fleet>) -> Self {
        Physics {
            index,
            backend: Backend::Live {
                requests,
                status,
                journal: None,
            },
        }
    }

    /// Vehicle `index` of a replay.
    pub fn scripted(index: usize, port: Arc<dyn ScriptedPort>) -> Self {
        Physics {
            index,
            backend: Backend::Scripted(port),
        }
    }

    /// This port with what goes by written to `journal`; `notes`: each request is written whole
    /// (for senders whose requests no recorded frame makes again: the view's buttons).
    pub fn journaled(mut self, journal: Arc<dyn PortJournal>, notes: bool) -> Self {
        if let Backend::Live { journal: j, .. } = &mut self.backend {
            *j = Some((journal, notes));
        }
        self
    }

    /// The latest status the physics published.
    pub fn status(&self) -> Status {
        match &self.backend {
            Backend::Live {
                status, journal, ..
            } => {
                let s = status.borrow()[self.index];
                if let Some((j, _)) = journal {
                    j.read(s.world_steps, s.requests);
                }
                s
            }
            Backend::Scripted(p) => p.status(self.index),
        }
    }

    /// The whole fleet's latest statuses (shared, not copied: a caller ticking many vehicles
    /// takes this once instead of one status per vehicle).
    pub fn fleet(&self) -> Fleet {
        match &self.backend {
            Backend::Live {
                status, journal, ..
            } => {
                let f = status.borrow().clone();
                if let Some((j, _)) = journal {
                    // Every status of a fleet carries the fleet's steps and requests.
                    let first = f.first();
                    j.read(
                        first.map_or(0, |s| s.world_steps),
                        first.map_or(0, |s| s.requests),
                    );
                }
                f
            }
            Backend::Scripted(p) => p.fleet(),
        }
    }

    /// Sends a request and waits (at most [`VERDICT_TIMEOUT`]) for its verdict.
    pub async fn ask(&self, make: impl FnOnce(Reply) -> Request) -> MavResult {
        let (tx, rx) = oneshot::channel();
        let reply = Reply::new(move |v| {
            let _ = tx.send(v);
        });
        if !self.send(make(reply), true) {
            return MavResult::MAV_RESULT_FAILED;
        }
        let verdict = match &self.backend {
            // A replay applies the request before `send` returns: the verdict is in.
            Backend::Scripted(_) => rx.await.ok(),
            Backend::Live { .. } => tokio::time::timeout(VERDICT_TIMEOUT, rx)
                .await
                .ok()
                .and_then(Result::ok),
        };
        verdict.map_or(MavResult::MAV_RESULT_FAILED, result_of)
    }

    /// Sends a request that needs no answer.
    pub fn tell(&self, r: Request) {
        self.send(r, false);
    }

    /// Sends `r` (`wait`: its verdict is awaited); false if the physics is gone.
    fn send(&self, r: Request, wait: bool) -> bool {
        match &self.backend {
            Backend::Live {
                requests, journal, ..
            } => match journal {
                None => requests.send((self.index, r)).is_ok(),
                Some((j, notes)) => {
                    let note = if *notes { Note::of(&r) } else { None };
                    let mut r = Some(r);
                    let mut ok = false;
                    j.sent(self.index, note, &mut || {
                        ok = r
                            .take()
                            .is_some_and(|r| requests.send((self.index, r)).is_ok());
                        ok
                    });
                    ok
                }
            },
            Backend::Scripted(p) => {
                p.send(self.index, r, wait);
                true
            }
        }
    }
}

/// A physics verdict as a MAV_RESULT.
pub fn result_of(r: Result<(), Refusal>) -> MavResult {
    match r {
        Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
        Err(Refusal::Denied) => MavResult::MAV_RESULT_DENIED,
        Err(Refusal::Temporary) => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
        Err(Refusal::PreArm(_)) => MavResult::MAV_RESULT_FAILED,
    }
}
