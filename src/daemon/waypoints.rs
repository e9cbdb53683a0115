//! The mission waypoints the hub publishes for the view in the browser.

use std::sync::Arc;

use crate::link::protocol::Protocol;

/// Where the hub publishes every vehicle's mission waypoints for the view in the browser, and
/// the mission generations it last published.
pub struct Waypoints {
    tx: tokio::sync::watch::Sender<Arc<Vec<Vec<[f64; 3]>>>>,
    seen: Vec<u64>,
}

impl Waypoints {
    /// Publishing on `tx`.
    pub fn new(tx: tokio::sync::watch::Sender<Arc<Vec<Vec<[f64; 3]>>>>) -> Waypoints {
        Waypoints {
            tx,
            seen: Vec::new(),
        }
    }

    /// Publishes the waypoints if any vehicle's mission changed since the last time.
    pub fn update(&mut self, protos: &[Protocol]) {
        // Runs after every inbound frame: compare in place, allocate only on a change.
        let generations = protos.iter().map(|p| p.missions.generation);
        if generations.clone().eq(self.seen.iter().copied()) {
            return;
        }
        self.seen = generations.collect();
        let all = protos.iter().map(|p| p.missions.waypoints()).collect();
        self.tx.send_replace(Arc::new(all));
    }
}
