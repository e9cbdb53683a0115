//! The UDP transport: one socket, its own table of peers that earned telemetry, one link.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::net::UdpSocket;
use tokio::sync::broadcast;

use super::broadcast::Gaps;
use super::codec::Decoder;
use super::restamp::LinkSeq;
use super::routes::{LinkId, Routes};
use super::transport::{drain, Wiring, PEER_TIMEOUT};

/// Peers one UDP socket sends telemetry to unless `--max-udp-peers` says otherwise; when
/// full, the longest idle is dropped.
pub const MAX_UDP_PEERS: usize = 256;

/// Most new UDP peers admitted per second (a flood of fresh source addresses cannot crowd out
/// the peers already served).
pub const UDP_ADMISSIONS_PER_S: u32 = 20;

/// A UDP socket's peers: those that have sent a valid (with signing, a verified) frame in the
/// last [`PEER_TIMEOUT`]; bounded, and admissions rate-limited. Replies reach a peer only
/// while it is in the table.
#[derive(Debug)]
struct UdpPeers {
    seen: HashMap<SocketAddr, Instant>,
    /// Each peer's own sequence numbers (and the `udpout` target's), kept while it is a peer.
    seqs: HashMap<SocketAddr, LinkSeq>,
    /// Where a frame is stamped for one peer (kept: no allocation per frame and peer).
    scratch: Vec<u8>,
    /// When idle peers were last looked for.
    swept: Option<Instant>,
    window: Option<Instant>,
    admitted: u32,
    max: usize,
    routes: Arc<Routes>,
    link: LinkId,
}

impl UdpPeers {
    fn new(max: usize, routes: Arc<Routes>, link: LinkId) -> UdpPeers {
        UdpPeers {
            seen: HashMap::new(),
            seqs: HashMap::new(),
            scratch: Vec::with_capacity(300),
            swept: None,
            window: None,
            admitted: 0,
            max: max.max(1),
            routes,
            link,
        }
    }

    /// Notes a valid frame from `from`; returns whether it is (now) a peer.
    fn earned(&mut self, from: SocketAddr, now: Instant) -> bool {
        if let Some(t) = self.seen.get_mut(&from) {
            *t = now;
            return true;
        }
        match self.window {
            Some(w) if now.duration_since(w) < Duration::from_secs(1) => {}
            _ => {
                self.window = Some(now);
                self.admitted = 0;
            }
        }
        if self.admitted >= UDP_ADMISSIONS_PER_S {
            return false;
        }
        self.expire(now);
        if self.seen.len() >= self.max {
            if let Some(oldest) = self.seen.iter().min_by_key(|(_, t)| **t).map(|(a, _)| *a) {
                self.drop_peer(oldest);
            }
        }
        self.admitted += 1;
        self.seen.insert(from, now);
        self.routes.bind_peer(from, self.link);
        true
    }

    /// [`UdpPeers::expire`] at most once a second (it runs for every frame sent).
    fn sweep(&mut self, now: Instant) {
        if self
            .swept
            .is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1))
        {
            self.swept = Some(now);
            self.expire(now);
        }
    }

    /// Drops the peers not heard from for [`PEER_TIMEOUT`].
    fn expire(&mut self, now: Instant) {
        let old: Vec<SocketAddr> = self
            .seen
            .iter()
            .filter(|(_, t)| now.duration_since(**t) >= PEER_TIMEOUT)
            .map(|(a, _)| *a)
            .collect();
        for a in old {
            self.drop_peer(a);
        }
    }

    fn drop_peer(&mut self, a: SocketAddr) {
        self.seen.remove(&a);
        self.seqs.remove(&a);
        self.routes.unbind_peer(a, self.link);
    }
}

/// Sends `frame` to `to`, counted, stamped with the next sequence numbers of `to`
/// (each peer counts its own: [`LinkSeq`]).
async fn send(
    sock: &UdpSocket,
    frame: &[u8],
    to: SocketAddr,
    seqs: &mut HashMap<SocketAddr, LinkSeq>,
    scratch: &mut Vec<u8>,
    w: &Wiring,
) {
    scratch.clear();
    scratch.extend_from_slice(frame);
    seqs.entry(to)
        .or_default()
        .stamp(scratch, w.signer.as_deref());
    let _ = sock.send_to(scratch, to).await;
    w.stats.tx_packets.fetch_add(1, Ordering::Relaxed);
}

/// Sends `frame` to the target (unless it is a peer already) and every peer.
async fn send_all(
    sock: &UdpSocket,
    frame: &[u8],
    target: Option<SocketAddr>,
    table: &mut UdpPeers,
    w: &Wiring,
) {
    table.sweep(Instant::now());
    if let Some(t) = target.filter(|t| !table.seen.contains_key(t)) {
        send(sock, frame, t, &mut table.seqs, &mut table.scratch, w).await;
    }
    for p in table.seen.keys() {
        send(sock, frame, *p, &mut table.seqs, &mut table.scratch, w).await;
    }
}

/// Serves one UDP socket until shutdown. `target` is the `udpout` ground station, if any;
/// it receives telemetry from the start, other peers once they have earned it.
pub async fn udp(sock: UdpSocket, target: Option<SocketAddr>, w: Wiring) {
    let mut rx = w.outbound.subscribe();
    let mut gaps = Gaps::default();
    let (link, mut own) = w.routes.open();
    w.listeners.add(link);
    if let Some(t) = target {
        w.routes.bind_peer(t, link);
    }
    let mut shutdown = w.shutdown.clone();
    let mut table = UdpPeers::new(w.max_udp_peers, w.routes.clone(), link);
    let mut buf = vec![0u8; 65536];
    let mut dec = Decoder::new();
    loop {
        tokio::select! {
            biased;
            _ = shutdown.changed() => break,
            r = sock.recv_from(&mut buf) => {
                if let Ok((n, from)) = r {
                    // A peer must earn telemetry with a valid frame: a spoofed or junk datagram
                    // gets nothing back (no reflection), and costs one decode.
                    dec.push(&buf[..n]);
                    if drain(&mut dec, from, link, &w).await {
                        table.earned(from, Instant::now());
                    }
                    dec.clear();
                }
            }
            Some((to, frame)) = own.recv() => match to {
                // A reply: only to its requester while it is a peer (or the target).
                Some(p) if table.seen.contains_key(&p) || Some(p) == target => send(&sock, &frame, p, &mut table.seqs, &mut table.scratch, &w).await,
                Some(_) => {}
                None => send_all(&sock, &frame, target, &mut table, &w).await,
            },
            m = rx.recv() => match m {
                Ok(b) => {
                    gaps.count_into(&b, &w.stats.lagged_out);
                    if b.for_link(link) {
                        // One datagram per frame, as ground stations expect.
                        for frame in b.each() {
                            send_all(&sock, frame, target, &mut table, &w).await;
                        }
                    }
                }
                // The frames skipped are counted from the next batch's number.
                Err(broadcast::error::RecvError::Lagged(_)) => {}
                Err(broadcast::error::RecvError::Closed) => break,
            },
        }
    }
    w.listeners.remove(link);
    w.routes.close(link);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_bounded_and_admissions_are_rate_limited() {
        let routes = Arc::new(Routes::default());
        let (link, _rx) = routes.open();
        let mut t = UdpPeers::new(3, routes.clone(), link);
        let t0 = Instant::now();
        let addr = |p: u16| SocketAddr::from(([127, 0, 0, 1], p));
        for p in 1..=4 {
            assert!(t.earned(addr(p), t0 + Duration::from_millis(u64::from(p))));
        }
        assert_eq!(t.seen.len(), 3);
        assert!(
            !t.seen.contains_key(&addr(1)),
            "the oldest idle peer is evicted"
        );
        assert!(!routes.to_peer(addr(1), Arc::new(vec![0])), "and unrouted");
        assert!(routes.to_peer(addr(4), Arc::new(vec![0])));
        // 20 admissions per second: the 21st fresh address within the second is refused.
        let mut big = UdpPeers::new(1000, routes, link);
        let admitted = (0..40u16).filter(|p| big.earned(addr(100 + p), t0)).count();
        assert_eq!(admitted, UDP_ADMISSIONS_PER_S as usize);
        assert!(big.earned(addr(500), t0 + Duration::from_millis(1001)));
    }
}
