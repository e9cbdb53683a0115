//! Transports: tasks that move bytes between sockets and the protocol task.
//!
//! Inbound frames are decoded here and passed on through a bounded channel (a full channel drops
//! the frame and counts it, so no peer can block the others). Outbound frames are fanned out
//! through a bounded broadcast channel: a peer that cannot keep up skips frames (counted), it
//! never slows the physics or the other peers. Replies go only to the peer that asked. Each UDP socket keeps its own peer table, so any
//! number of ground stations can share one port (mavlink's own `udpin` answers only the latest).

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::MavHeader;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream, UdpSocket};
use tokio::sync::{broadcast, mpsc, watch};

use mavlink::Message;

use super::codec::{Decoder, Frame};
use super::signing::{Auth, Signer};
use super::unparsed::{owed, Owed};

/// What arrived: a message of the dialect, or a valid frame it cannot represent that is owed
/// an answer.
// A MavMessage is moved by value everywhere in this layer; boxing it would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Body {
    /// A message.
    Msg(MavMessage),
    /// An unparsed frame and the answer it is owed.
    Owed(Owed),
}

/// A decoded inbound message.
#[derive(Debug, Clone)]
pub struct Incoming {
    /// Sender's header (system, component, sequence).
    pub header: MavHeader,
    /// The message.
    pub body: Body,
    /// Where it came from.
    pub from: SocketAddr,
    /// The frame as received (for records).
    pub raw: Arc<Vec<u8>>,
    /// Its signature, as checked on arrival ([`Auth::Unsigned`] when no key is set).
    pub auth: Auth,
    /// The endpoint group it arrived through (0 unless the fleet is larger than 250).
    pub group: usize,
}

impl Incoming {
    /// The system it is addressed to (0 = broadcast, and for messages without a target).
    pub fn target_system(&self) -> u8 {
        match &self.body {
            Body::Msg(m) => m.target_system_id().unwrap_or(0),
            Body::Owed(o) => o.target.0,
        }
    }
}

/// An outbound frame and who it is for: every peer (`to: None`: telemetry, events) or only the
/// peer a request came from (replies: ACKs, parameter values, mission items).
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// The requesting peer's address, or `None` for everyone.
    pub to: Option<SocketAddr>,
    /// The encoded frame.
    pub frame: Vec<u8>,
}

/// Counters shared by all transports.
#[derive(Debug, Default)]
pub struct LinkStats {
    /// Frames decoded.
    pub rx_frames: AtomicU64,
    /// Frames that failed their CRC.
    pub bad_frames: AtomicU64,
    /// Frames with a valid CRC that the dialect cannot represent (unknown enum values).
    pub unparsed_frames: AtomicU64,
    /// Bytes skipped while looking for frames.
    pub skipped_bytes: AtomicU64,
    /// Inbound frames dropped because the protocol task was busy.
    pub dropped_in: AtomicU64,
    /// Outbound frames a slow peer skipped.
    pub lagged_out: AtomicU64,
    /// Datagrams or segments sent.
    pub tx_packets: AtomicU64,
    /// Frames refused because they were not signed (signing on).
    pub refused_unsigned: AtomicU64,
    /// Frames refused because their signature was wrong.
    pub refused_bad_signature: AtomicU64,
    /// Correctly signed frames refused as replays (old timestamp).
    pub refused_replayed: AtomicU64,
    /// Signed frames stamped more than a minute ahead of our clock.
    pub refused_future: AtomicU64,
}

impl LinkStats {
    /// Counts a frame refused for `auth`.
    pub fn refuse(&self, auth: Auth) {
        let c = match auth {
            Auth::Unsigned => &self.refused_unsigned,
            Auth::BadSignature => &self.refused_bad_signature,
            Auth::Replayed => &self.refused_replayed,
            Auth::Future => &self.refused_future,
            Auth::Signed => return,
        };
        c.fetch_add(1, Ordering::Relaxed);
    }

    /// Frames refused by signing so far.
    pub fn refused(&self) -> u64 {
        self.refused_unsigned.load(Ordering::Relaxed)
            + self.refused_bad_signature.load(Ordering::Relaxed)
            + self.refused_replayed.load(Ordering::Relaxed)
            + self.refused_future.load(Ordering::Relaxed)
    }
}

/// Most bytes a TCP client's writer gathers from the queue into one write.
const TCP_BATCH_BYTES: usize = 16 * 1024;

/// UDP peers that have not been heard from for this long stop receiving telemetry.
pub const PEER_TIMEOUT: Duration = Duration::from_secs(30);

/// Channels a transport task needs.
#[derive(Clone)]
pub struct Wiring {
    /// Inbound messages to the protocol task.
    pub inbound: mpsc::Sender<Incoming>,
    /// Outbound frames from the protocol task.
    pub outbound: broadcast::Sender<Arc<Outgoing>>,
    /// Becomes true at shutdown.
    pub shutdown: watch::Receiver<bool>,
    /// Counters.
    pub stats: Arc<LinkStats>,
    /// Checks signatures on arrival, when a key is set.
    pub signer: Option<Arc<Signer>>,
    /// The endpoint group this transport serves.
    pub group: usize,
}

/// Whether `signer` lets a frame found `auth` and carrying `body` act: a message by
/// [`Signer::admits`]; an unparsed frame only when correctly signed (it is never read-only).
pub fn admitted(signer: &Signer, auth: Auth, body: &Body) -> bool {
    match body {
        Body::Msg(m) => signer.admits(auth, m),
        Body::Owed(_) => auth == Auth::Signed,
    }
}

/// Decodes what `dec` holds and passes it on; returns whether any frame was valid and, with
/// signing on, admitted by the signature check (what a UDP peer must send to earn telemetry).
fn drain(dec: &mut Decoder, from: SocketAddr, w: &Wiring) -> bool {
    let mut earned = false;
    while let Some((frame, raw)) = dec.next_any() {
        w.stats.rx_frames.fetch_add(1, Ordering::Relaxed);
        let (header, body) = match frame {
            Frame::Message(h, m) => (h, Body::Msg(m)),
            Frame::Unparsed(u) => match owed(&u) {
                Some(o) => (u.header, Body::Owed(o)),
                None => continue, // counted in the decoder's unparsed_frames
            },
        };
        let auth = w.signer.as_ref().map_or(Auth::Unsigned, |s| s.check(&raw));
        earned |= w.signer.as_ref().is_none_or(|s| admitted(s, auth, &body));
        let raw = Arc::new(raw);
        if w.inbound
            .try_send(Incoming {
                header,
                body,
                from,
                raw,
                auth,
                group: w.group,
            })
            .is_err()
        {
            w.stats.dropped_in.fetch_add(1, Ordering::Relaxed);
        }
    }
    w.stats
        .unparsed_frames
        .fetch_add(std::mem::take(&mut dec.unparsed_frames), Ordering::Relaxed);
    w.stats
        .bad_frames
        .fetch_add(std::mem::take(&mut dec.bad_frames), Ordering::Relaxed);
    w.stats
        .skipped_bytes
        .fetch_add(std::mem::take(&mut dec.skipped_bytes), Ordering::Relaxed);
    earned
}

/// Most peers one UDP socket sends telemetry to; when full, the longest idle is dropped.
pub const MAX_UDP_PEERS: usize = 256;

/// Most new UDP peers admitted per second (a flood of fresh source addresses cannot crowd out
/// the peers already served).
pub const UDP_ADMISSIONS_PER_S: u32 = 20;

/// A UDP socket's peers: those that have sent a valid (with signing, a verified) frame in the
/// last [`PEER_TIMEOUT`]; bounded, and admissions rate-limited.
#[derive(Debug, Default)]
struct UdpPeers {
    seen: HashMap<SocketAddr, Instant>,
    window: Option<Instant>,
    admitted: u32,
}

impl UdpPeers {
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
        self.seen
            .retain(|_, t| now.duration_since(*t) < PEER_TIMEOUT);
        if self.seen.len() >= MAX_UDP_PEERS {
            if let Some(oldest) = self.seen.iter().min_by_key(|(_, t)| **t).map(|(a, _)| *a) {
                self.seen.remove(&oldest);
            }
        }
        self.admitted += 1;
        self.seen.insert(from, now);
        true
    }
}

/// Serves one UDP socket until shutdown. `target` is the `udpout` ground station, if any.
pub async fn udp(sock: UdpSocket, target: Option<SocketAddr>, w: Wiring) {
    let mut rx = w.outbound.subscribe();
    let mut shutdown = w.shutdown.clone();
    let mut table = UdpPeers::default();
    let mut buf = vec![0u8; 65536];
    let mut dec = Decoder::new();
    loop {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                if let Ok((n, from)) = r {
                    // A peer must earn telemetry with a valid frame: a spoofed or junk datagram
                    // gets nothing back (no reflection), and costs one decode.
                    dec.push(&buf[..n]);
                    if drain(&mut dec, from, &w) {
                        table.earned(from, Instant::now());
                    }
                    dec.clear();
                }
            }
            m = rx.recv() => match m {
                Ok(out) => {
                    let peers = &mut table.seen;
                    peers.retain(|_, seen| seen.elapsed() < PEER_TIMEOUT);
                    if let Some(to) = out.to {
                        // A reply: only to its requester, if the request came through this socket.
                        if peers.contains_key(&to) {
                            let _ = sock.send_to(&out.frame, to).await;
                            w.stats.tx_packets.fetch_add(1, Ordering::Relaxed);
                        }
                        continue;
                    }
                    if let Some(t) = target {
                        if !peers.contains_key(&t) {
                            let _ = sock.send_to(&out.frame, t).await;
                            w.stats.tx_packets.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    for p in peers.keys() {
                        let _ = sock.send_to(&out.frame, p).await;
                        w.stats.tx_packets.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    w.stats.lagged_out.fetch_add(n, Ordering::Relaxed);
                }
                Err(broadcast::error::RecvError::Closed) => break,
            },
            _ = shutdown.changed() => break,
        }
    }
}

/// Accepts TCP clients until shutdown.
pub async fn tcp(listener: TcpListener, w: Wiring) {
    let mut shutdown = w.shutdown.clone();
    let mut told = false;
    loop {
        tokio::select! {
            r = listener.accept() => match r {
                Ok((stream, from)) => {
                    told = false;
                    let _ = stream.set_nodelay(true);
                    tokio::spawn(tcp_client(stream, from, w.clone()));
                }
                Err(e) => {
                    // Out of file descriptors (EMFILE/ENFILE) or another accept error: the
                    // pending connection stays queued, so accepting again at once would spin.
                    // Back off, keep serving the clients there are, say so once.
                    if !told {
                        tracing::warn!("TCP accept failed: {e}; retrying every 100 ms (existing clients are served)");
                        told = true;
                    }
                    tokio::select! {
                        _ = tokio::time::sleep(ACCEPT_BACKOFF) => {}
                        _ = shutdown.changed() => break,
                    }
                }
            },
            _ = shutdown.changed() => break,
        }
    }
}

/// Pause after a failed accept.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

async fn tcp_client(stream: TcpStream, from: SocketAddr, w: Wiring) {
    let (mut rd, mut wr) = stream.into_split();
    let mut rx = w.outbound.subscribe();
    let mut shutdown = w.shutdown.clone();
    let stats = w.stats.clone();
    let mut writer_shutdown = w.shutdown.clone();
    let writer = tokio::spawn(async move {
        let mut batch = Vec::with_capacity(TCP_BATCH_BYTES);
        loop {
            tokio::select! {
                m = rx.recv() => match m {
                    Ok(out) => {
                        // Whatever else is already queued goes out in the same write: one
                        // system call per burst instead of per frame (a fleet's telemetry).
                        batch.clear();
                        let mut frames = 0;
                        let mut next = Some(out);
                        while let Some(out) = next.take() {
                            if out.to.is_none_or(|to| to == from) {
                                batch.extend_from_slice(&out.frame);
                                frames += 1;
                            }
                            if batch.len() < TCP_BATCH_BYTES {
                                next = match rx.try_recv() {
                                    Ok(o) => Some(o),
                                    Err(broadcast::error::TryRecvError::Lagged(n)) => {
                                        stats.lagged_out.fetch_add(n, Ordering::Relaxed);
                                        rx.try_recv().ok()
                                    }
                                    Err(_) => None,
                                };
                            }
                        }
                        if batch.is_empty() {
                            continue; // only replies to other peers
                        }
                        if wr.write_all(&batch).await.is_err() {
                            break;
                        }
                        stats.tx_packets.fetch_add(frames, Ordering::Relaxed);
                    }
                    Err(broadcast::error::RecvError::Lagged(n)) => {
                        stats.lagged_out.fetch_add(n, Ordering::Relaxed);
                    }
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                _ = writer_shutdown.changed() => break,
            }
        }
        let _ = wr.shutdown().await;
    });
    let mut buf = vec![0u8; 4096];
    let mut dec = Decoder::new();
    loop {
        tokio::select! {
            r = rd.read(&mut buf) => match r {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    dec.push(&buf[..n]);
                    drain(&mut dec, from, &w);
                }
            },
            _ = shutdown.changed() => break,
        }
    }
    writer.abort();
}
