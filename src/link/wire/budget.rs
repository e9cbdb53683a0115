//! Per-peer budgets on requests that cost many replies: one peer's flood of PARAM_REQUEST_LIST
//! (each answered with every parameter) cannot take the protocol task from everyone else.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// Shortest time between two answered PARAM_REQUEST_LISTs of one peer; one sooner is ignored
/// (the peer is still receiving the list it asked for).
pub const PARAM_LIST_EVERY: Duration = Duration::from_secs(1);

/// Peers remembered before the oldest are forgotten.
const MAX_PEERS: usize = 1024;

/// When each peer last had an expensive request answered.
#[derive(Debug, Default)]
pub struct Budget {
    last: HashMap<SocketAddr, Instant>,
    /// Requests ignored for being too soon.
    pub ignored: u64,
}

impl Budget {
    /// Whether `peer`'s request at `now` is answered (and, if so, charged).
    pub fn allow(&mut self, peer: SocketAddr, now: Instant) -> bool {
        if let Some(t) = self.last.get(&peer) {
            if now.duration_since(*t) < PARAM_LIST_EVERY {
                self.ignored += 1;
                return false;
            }
        }
        if self.last.len() >= MAX_PEERS {
            self.last
                .retain(|_, t| now.duration_since(*t) < PARAM_LIST_EVERY);
        }
        self.last.insert(peer, now);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_list_per_peer_per_second() {
        let mut b = Budget::default();
        let (a, c): (SocketAddr, SocketAddr) = (
            "127.0.0.1:1".parse().unwrap(),
            "127.0.0.1:2".parse().unwrap(),
        );
        let t0 = Instant::now();
        assert!(b.allow(a, t0));
        assert!(!b.allow(a, t0 + Duration::from_millis(500)));
        assert!(
            b.allow(c, t0 + Duration::from_millis(500)),
            "another peer is not charged"
        );
        assert!(b.allow(a, t0 + PARAM_LIST_EVERY));
        assert_eq!(b.ignored, 1);
    }
}
