//! What a recorded session must keep for a replay to make it again, as seen from the physics
//! port: every request sent (in the order the physics takes them), the step each took effect
//! at, and the step of every status the protocol read. A live daemon writes these through a
//! [`PortJournal`]; a replay answers the protocol from a [`ScriptedPort`] that follows them.
//! Nothing here knows files or formats.

use super::mode::Mode;
use super::port::{Fleet, Reply, Request, Status};

/// A request that did not come from a MAVLink frame (the view's buttons), kept whole so that a
/// replay can make it again; a protocol's requests are made again by its replayed frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Note {
    /// Arm (true) or disarm, forced or not.
    Arm {
        /// Arm or disarm.
        arm: bool,
        /// Forced.
        force: bool,
    },
    /// A mode change (ArduCopter's mode number).
    SetMode(u32),
    /// A take-off to this altitude above home, m.
    Takeoff(f64),
}

impl Note {
    /// The note of `r`, if it is a kind a note can carry.
    pub fn of(r: &Request) -> Option<Note> {
        match r {
            Request::Arm { arm, force, .. } => Some(Note::Arm {
                arm: *arm,
                force: *force,
            }),
            Request::SetMode(m, _) => Some(Note::SetMode(*m as u32)),
            Request::Takeoff(alt, _) => Some(Note::Takeoff(*alt)),
            _ => None,
        }
    }

    /// The request again, its verdict for nobody (`None`: a mode this build does not have).
    pub fn request(self) -> Option<Request> {
        let reply = Reply::ignored();
        Some(match self {
            Note::Arm { arm, force } => Request::Arm { arm, force, reply },
            Note::SetMode(n) => Request::SetMode(Mode::from_number(n)?, reply),
            Note::Takeoff(alt) => Request::Takeoff(alt, reply),
        })
    }
}

/// Where a live session's port traffic is written. Called from the protocol's thread (`sent`,
/// `read`), the view's (`sent`) and the physics thread (`applied`, `ended`).
pub trait PortJournal: Send + Sync {
    /// A request to vehicle `index` is being sent (`note`: kept whole, for requests no frame
    /// makes); `send` puts it on the physics' channel while the journal is held, so that the
    /// journal's order of requests is the order the physics takes them in (a request `send`
    /// could not deliver, returning false, is not written).
    fn sent(&self, index: usize, note: Option<Note>, send: &mut dyn FnMut() -> bool);
    /// The physics applied its next request (to vehicle `index`) with `step` steps taken.
    fn applied(&self, index: usize, step: u64);
    /// The physics emitted a flight event of vehicle `index` in its step to `step` steps.
    fn emitted(&self, index: usize, step: u64);
    /// The protocol read a status published after `step` steps and `requests` requests.
    fn read(&self, step: u64, requests: u64);
    /// The physics stopped after `step` steps.
    fn ended(&self, step: u64);
}

/// The physics as a replay offers it to the protocol: statuses at the recorded steps, requests
/// applied at the recorded steps (at once, stepping up to it, when the asker waits).
pub trait ScriptedPort: Send + Sync {
    /// Vehicle `index`'s status at the step of the next recorded read.
    fn status(&self, index: usize) -> Status;
    /// Every vehicle's status at the step of the next recorded read.
    fn fleet(&self) -> Fleet;
    /// A request to vehicle `index`; `wait`: its verdict is awaited, so apply it now.
    fn send(&self, index: usize, r: Request, wait: bool);
}
