//! Transports: tasks that move bytes between sockets and the protocol task (the UDP one in
//! [`super::udp`], the TCP one in [`super::tcp`]); this file holds what they share.
//!
//! Inbound frames are decoded here and passed on through a bounded channel; a full channel
//! makes each link wait its turn (no peer crowds out the others' frames). Telemetry is fanned
//! out through a bounded broadcast channel, in batches ([`super::broadcast`]): a link that cannot
//! keep up skips frames (counted), it never slows the physics or the other links. Replies, and
//! telemetry at rates one link asked for, go through that link's own queue ([`super::routes`]).
//! Each UDP socket keeps its own peer table, so any number of ground stations can share one port
//! (mavlink's own `udpin` answers only the latest).

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::MavHeader;
use tokio::sync::{broadcast, mpsc, watch};

use mavlink::Message;

use super::broadcast::Broadcast;
use super::codec::{Decoder, Frame};
use super::listeners::Listeners;
use super::routes::{LinkId, Routes};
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
    /// The link (TCP connection or UDP socket) it arrived on.
    pub link: LinkId,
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

/// Who an outbound frame is for.
#[derive(Debug, Clone, PartialEq)]
pub enum Dest {
    /// Every link but those listed (links with stream rates of their own get their telemetry
    /// through [`Dest::Link`] instead): telemetry at default rates, events.
    All {
        /// Links that skip it.
        except: Arc<[LinkId]>,
    },
    /// Only the peer a request came from (replies: ACKs, parameter values, mission items).
    Peer(SocketAddr),
    /// Every peer of one link (telemetry at the rates that link set).
    Link(LinkId),
}

/// An outbound frame and who it is for.
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// Its destination.
    pub to: Dest,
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
    /// Inbound frames dropped because the protocol task had stopped.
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
    /// TCP clients disconnected for not reading within [`TCP_SEND_DEADLINE`].
    pub stalled_clients: AtomicU64,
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

    /// The counters now, as plain numbers.
    pub fn counts(&self) -> LinkCounts {
        let ld = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LinkCounts {
            rx_frames: ld(&self.rx_frames),
            bad_frames: ld(&self.bad_frames),
            unparsed_frames: ld(&self.unparsed_frames),
            dropped_in: ld(&self.dropped_in),
            lagged_out: ld(&self.lagged_out),
            tx_packets: ld(&self.tx_packets),
            stalled_clients: ld(&self.stalled_clients),
        }
    }

    /// Frames refused by signing so far.
    pub fn refused(&self) -> u64 {
        self.refused_unsigned.load(Ordering::Relaxed)
            + self.refused_bad_signature.load(Ordering::Relaxed)
            + self.refused_replayed.load(Ordering::Relaxed)
            + self.refused_future.load(Ordering::Relaxed)
    }
}

/// One transport's counters at a moment (what [`LinkStats::counts`] reads).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkCounts {
    /// Frames decoded.
    pub rx_frames: u64,
    /// Frames that failed their CRC.
    pub bad_frames: u64,
    /// Frames with a valid CRC that the dialect cannot represent.
    pub unparsed_frames: u64,
    /// Inbound frames dropped because the protocol task had stopped.
    pub dropped_in: u64,
    /// Outbound frames a slow peer skipped.
    pub lagged_out: u64,
    /// Datagrams or segments sent.
    pub tx_packets: u64,
    /// TCP clients disconnected for not reading.
    pub stalled_clients: u64,
}

impl std::ops::AddAssign for LinkCounts {
    fn add_assign(&mut self, o: LinkCounts) {
        self.rx_frames += o.rx_frames;
        self.bad_frames += o.bad_frames;
        self.unparsed_frames += o.unparsed_frames;
        self.dropped_in += o.dropped_in;
        self.lagged_out += o.lagged_out;
        self.tx_packets += o.tx_packets;
        self.stalled_clients += o.stalled_clients;
    }
}

/// A TCP client whose socket has not taken a write for this long is disconnected (it is not
/// reading): its kernel buffers are bounded ([`TCP_SEND_BUFFER`]) and freed.
pub const TCP_SEND_DEADLINE: Duration = Duration::from_secs(5);

/// The send buffer asked of the kernel for each TCP client, bytes (Linux doubles it).
pub const TCP_SEND_BUFFER: usize = 128 * 1024;

/// UDP peers that have not been heard from for this long stop receiving telemetry.
pub const PEER_TIMEOUT: Duration = Duration::from_secs(30);

/// Channels a transport task needs.
#[derive(Clone)]
pub struct Wiring {
    /// Inbound messages to the protocol task.
    pub inbound: mpsc::Sender<Incoming>,
    /// Outbound frames for every link of the group from the protocol task, batched.
    pub outbound: broadcast::Sender<Arc<Broadcast>>,
    /// Becomes true at shutdown.
    pub shutdown: watch::Receiver<bool>,
    /// Counters.
    pub stats: Arc<LinkStats>,
    /// Checks signatures on arrival, when a key is set.
    pub signer: Option<Arc<Signer>>,
    /// The endpoint group this transport serves.
    pub group: usize,
    /// Every link's own queue (replies, per-link telemetry).
    pub routes: Arc<Routes>,
    /// Most peers a UDP socket serves (`--max-udp-peers`).
    pub max_udp_peers: usize,
    /// The group's open links (each transport adds its own while open).
    pub listeners: Arc<Listeners>,
}

/// Whether `signer` lets a frame found `auth` and carrying `body` act: a message by
/// [`Signer::admits`]; an unparsed frame only when correctly signed (it is never read-only).
pub fn admitted(signer: &Signer, auth: Auth, body: &Body) -> bool {
    match body {
        Body::Msg(m) => signer.admits(auth, m),
        Body::Owed(_) => auth == Auth::Signed,
    }
}

/// The inbound message a decoded `frame` (`raw` its bytes) makes as it arrived from `from` on
/// `link` of `group`, its signature checked by `signer`, and whether it earns its sender
/// telemetry (valid, and admitted by the signature check when signing is on); `None` for a
/// frame the dialect cannot represent that is owed no answer. Every transport, and the
/// socketless [`crate::daemon::sandbox`], make their inbound messages here.
pub fn incoming(
    frame: Frame,
    raw: Vec<u8>,
    from: SocketAddr,
    link: LinkId,
    group: usize,
    signer: Option<&Signer>,
) -> Option<(Incoming, bool)> {
    let (header, body) = match frame {
        Frame::Message(h, m) => (h, Body::Msg(m)),
        Frame::Unparsed(u) => (u.header, Body::Owed(owed(&u)?)),
    };
    let auth = signer.map_or(Auth::Unsigned, |s| s.check(&raw));
    let earned = signer.is_none_or(|s| admitted(s, auth, &body));
    let inc = Incoming {
        header,
        body,
        from,
        raw: Arc::new(raw),
        auth,
        group,
        link,
    };
    Some((inc, earned))
}

/// Decodes what `dec` holds and passes it on; returns whether any frame was valid and, with
/// signing on, admitted by the signature check (what a UDP peer must send to earn telemetry).
pub(super) async fn drain(dec: &mut Decoder, from: SocketAddr, link: LinkId, w: &Wiring) -> bool {
    let mut earned = false;
    while let Some((frame, raw)) = dec.next_any() {
        w.stats.rx_frames.fetch_add(1, Ordering::Relaxed);
        // An unparsed frame owed nothing is counted in the decoder's unparsed_frames.
        let Some((inc, ok)) = incoming(frame, raw, from, link, w.group, w.signer.as_deref()) else {
            continue;
        };
        earned |= ok;
        // Waiting for room is what makes the inbound queue fair: senders get it in turn, so
        // a flooding link waits (and, over TCP, is slowed by its own socket) instead of
        // crowding out the others' frames.
        if w.inbound.send(inc).await.is_err() {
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
