//! The protocol's end of the physics port for one vehicle: send it requests, wait for their
//! verdicts, read its latest [`Status`].

use std::sync::mpsc::Sender;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::MavResult;
use tokio::sync::{oneshot, watch};

use crate::sim::flight::Refusal;
use crate::sim::port::{Addressed, Fleet, Reply, Request, Status};

/// How long a request's verdict is waited for before the command is answered FAILED.
pub const VERDICT_TIMEOUT: Duration = Duration::from_secs(2);

/// Vehicle `index` of the fleet, as the protocol reaches it.
#[derive(Debug, Clone)]
pub struct Physics {
    index: usize,
    requests: Sender<Addressed>,
    status: watch::Receiver<Fleet>,
}

impl Physics {
    /// Vehicle `index`, reached through `requests`, its status read from `status`.
    pub fn new(index: usize, requests: Sender<Addressed>, status: watch::Receiver<Fleet>) -> Self {
        Physics {
            index,
            requests,
            status,
        }
    }

    /// The latest status the physics published.
    pub fn status(&self) -> Status {
        self.status.borrow()[self.index]
    }

    /// The whole fleet's latest statuses (shared, not copied: a caller ticking many vehicles
    /// takes this once instead of one status per vehicle).
    pub fn fleet(&self) -> Fleet {
        self.status.borrow().clone()
    }

    /// Sends a request and waits (at most [`VERDICT_TIMEOUT`]) for its verdict.
    pub async fn ask(&self, make: impl FnOnce(Reply) -> Request) -> MavResult {
        let (tx, rx) = oneshot::channel();
        let reply = Reply::new(move |v| {
            let _ = tx.send(v);
        });
        if self.requests.send((self.index, make(reply))).is_err() {
            return MavResult::MAV_RESULT_FAILED;
        }
        match tokio::time::timeout(VERDICT_TIMEOUT, rx).await {
            Ok(Ok(r)) => result_of(r),
            _ => MavResult::MAV_RESULT_FAILED,
        }
    }

    /// Sends a request that needs no answer.
    pub fn tell(&self, r: Request) {
        let _ = self.requests.send((self.index, r));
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
