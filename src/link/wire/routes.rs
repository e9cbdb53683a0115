//! Where replies and per-link telemetry go: one bounded queue per link, so no peer's traffic
//! can push out another peer's replies.
//!
//! A *link* is one TCP connection or one UDP socket (ArduPilot's "channel"): stream rates set
//! with SET_MESSAGE_INTERVAL apply to the link they arrived on. Replies (COMMAND_ACK,
//! PARAM_VALUE, mission items) go to the peer that asked, through its link's own queue; a link
//! whose queue is full loses its own frames (counted), never another link's.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use tokio::sync::mpsc;

/// A link's number, unique for the daemon's lifetime.
pub type LinkId = u32;

/// Frames one link's queue holds before it drops its own (a full parameter list is ~90).
pub const LINK_QUEUE_FRAMES: usize = 2048;

/// A frame for one link: to one of its peers (`Some`), or to all of them (`None`).
pub type LinkFrame = (Option<SocketAddr>, Arc<Vec<u8>>);

/// Every open link's queue, and which link each peer is heard on.
#[derive(Debug, Default)]
pub struct Routes {
    next: AtomicU32,
    inner: Mutex<Tables>,
    /// Frames dropped because their own link's queue was full.
    pub dropped: AtomicU64,
}

#[derive(Debug, Default)]
struct Tables {
    links: HashMap<LinkId, mpsc::Sender<LinkFrame>>,
    peers: HashMap<SocketAddr, LinkId>,
}

impl Routes {
    /// Opens a link: its number and the receiving end of its queue.
    pub fn open(&self) -> (LinkId, mpsc::Receiver<LinkFrame>) {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let (tx, rx) = mpsc::channel(LINK_QUEUE_FRAMES);
        self.tables().links.insert(id, tx);
        (id, rx)
    }

    /// Closes link `id` and forgets its peers.
    pub fn close(&self, id: LinkId) {
        let mut t = self.tables();
        t.links.remove(&id);
        t.peers.retain(|_, l| *l != id);
    }

    /// Notes that `peer` is reached through link `id` (the latest link it was heard on wins).
    pub fn bind_peer(&self, peer: SocketAddr, id: LinkId) {
        self.tables().peers.insert(peer, id);
    }

    /// Forgets `peer` if it is still bound to link `id`.
    pub fn unbind_peer(&self, peer: SocketAddr, id: LinkId) {
        let mut t = self.tables();
        if t.peers.get(&peer) == Some(&id) {
            t.peers.remove(&peer);
        }
    }

    /// Queues a reply for `peer`; false if it has no link, or (counted) if its queue is full.
    pub fn to_peer(&self, peer: SocketAddr, frame: Arc<Vec<u8>>) -> bool {
        let t = self.tables();
        let Some(tx) = t.peers.get(&peer).and_then(|l| t.links.get(l)) else {
            return false;
        };
        self.queued(tx.try_send((Some(peer), frame)).is_ok())
    }

    /// Queues a frame for every peer of link `id`; false if closed, or (counted) if full.
    pub fn to_link(&self, id: LinkId, frame: Arc<Vec<u8>>) -> bool {
        let t = self.tables();
        let Some(tx) = t.links.get(&id) else {
            return false;
        };
        self.queued(tx.try_send((None, frame)).is_ok())
    }

    /// Whether link `id` is open.
    pub fn is_open(&self, id: LinkId) -> bool {
        self.tables().links.contains_key(&id)
    }

    /// Every open link, in id order.
    pub fn open_links(&self) -> Vec<LinkId> {
        let mut v: Vec<LinkId> = self.tables().links.keys().copied().collect();
        v.sort_unstable();
        v
    }

    fn queued(&self, ok: bool) -> bool {
        if !ok {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        ok
    }

    fn tables(&self) -> std::sync::MutexGuard<'_, Tables> {
        // A panic elsewhere while holding the lock leaves plain maps: still usable.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_link_drops_only_its_own_frames() {
        let r = Routes::default();
        let (a, mut rx_a) = r.open();
        let (b, mut rx_b) = r.open();
        let (pa, pb): (SocketAddr, SocketAddr) = (
            "127.0.0.1:1".parse().unwrap(),
            "127.0.0.1:2".parse().unwrap(),
        );
        r.bind_peer(pa, a);
        r.bind_peer(pb, b);
        let f = Arc::new(vec![1u8]);
        for _ in 0..LINK_QUEUE_FRAMES {
            assert!(r.to_peer(pa, f.clone()));
        }
        assert!(!r.to_peer(pa, f.clone()), "a's queue is full");
        assert!(r.to_peer(pb, f.clone()), "b is unaffected");
        assert_eq!(r.dropped.load(Ordering::Relaxed), 1);
        assert_eq!(rx_b.try_recv().unwrap().0, Some(pb));
        assert_eq!(rx_a.try_recv().unwrap().0, Some(pa));
        r.close(a);
        assert!(!r.to_peer(pa, f.clone()), "closed links forget their peers");
        assert!(!r.is_open(a) && r.is_open(b));
        r.unbind_peer(pb, a); // not bound there: no effect
        assert!(r.to_link(b, f));
    }
}
