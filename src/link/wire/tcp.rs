//! The TCP transport: an accept loop, and per client a reader and a writer with its own link.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{broadcast, mpsc};

use super::broadcast::{Broadcast, Gaps};
use super::codec::Decoder;
use super::restamp::LinkSeq;
use super::routes::{LinkFrame, LinkId};
use super::transport::{drain, Wiring, TCP_SEND_BUFFER, TCP_SEND_DEADLINE};

/// Most bytes a TCP client's writer gathers into one write.
const TCP_BATCH_BYTES: usize = 16 * 1024;

/// Pause after a failed accept.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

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
                    // A bounded kernel buffer: what a client that stops reading can hold up.
                    let _ = socket2::SockRef::from(&stream).set_send_buffer_size(TCP_SEND_BUFFER);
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

/// Gathers more of what is queued for this client, replies first, onto `batch` (up to
/// [`TCP_BATCH_BYTES`]); returns the frames gathered.
fn gather(
    batch: &mut Vec<u8>,
    own: &mut mpsc::Receiver<LinkFrame>,
    rx: &mut broadcast::Receiver<Arc<Broadcast>>,
    gaps: &mut Gaps,
    link: LinkId,
    w: &Wiring,
) -> u64 {
    let mut frames = 0;
    while batch.len() < TCP_BATCH_BYTES {
        match own.try_recv() {
            Ok((_, f)) => {
                batch.extend_from_slice(&f);
                frames += 1;
            }
            Err(_) => break,
        }
    }
    while batch.len() < TCP_BATCH_BYTES {
        match rx.try_recv() {
            Ok(b) => frames += take(batch, &b, gaps, link, w),
            // The frames skipped are counted from the next batch's number.
            Err(broadcast::error::TryRecvError::Lagged(_)) => {}
            Err(_) => break,
        }
    }
    frames
}

/// Appends broadcast `b` to `batch` if it is for `link`; counts the frames skipped before it.
/// Returns the frames appended.
fn take(batch: &mut Vec<u8>, b: &Broadcast, gaps: &mut Gaps, link: LinkId, w: &Wiring) -> u64 {
    gaps.count_into(b, &w.stats.lagged_out);
    if !b.for_link(link) {
        return 0;
    }
    batch.extend_from_slice(&b.frames);
    b.count
}

/// Writes what is queued for one client until it closes, shutdown, or its socket takes no
/// write for [`TCP_SEND_DEADLINE`] (it is not reading: disconnected, logged).
async fn writer(
    mut wr: tokio::net::tcp::OwnedWriteHalf,
    from: SocketAddr,
    link: LinkId,
    mut own: mpsc::Receiver<LinkFrame>,
    w: Wiring,
) {
    let mut rx = w.outbound.subscribe();
    let mut shutdown = w.shutdown.clone();
    let mut batch = Vec::with_capacity(TCP_BATCH_BYTES);
    let mut gaps = Gaps::default();
    // This connection's own sequence numbers (each sender's), stamped as frames go out.
    let mut seqs = LinkSeq::default();
    loop {
        let frames = tokio::select! {
            biased;
            _ = shutdown.changed() => break,
            m = own.recv() => match m {
                Some((_, f)) => {
                    batch.clear();
                    batch.extend_from_slice(&f);
                    1 + gather(&mut batch, &mut own, &mut rx, &mut gaps, link, &w)
                }
                None => break,
            },
            m = rx.recv() => match m {
                Ok(b) => {
                    batch.clear();
                    let first = take(&mut batch, &b, &mut gaps, link, &w);
                    if first == 0 {
                        continue;
                    }
                    first + gather(&mut batch, &mut own, &mut rx, &mut gaps, link, &w)
                }
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => break,
            },
        };
        seqs.stamp_all(&mut batch, w.signer.as_deref());
        match tokio::time::timeout(TCP_SEND_DEADLINE, wr.write_all(&batch)).await {
            Ok(Ok(())) => {
                w.stats.tx_packets.fetch_add(frames, Ordering::Relaxed);
            }
            Ok(Err(_)) => break,
            Err(_) => {
                w.stats.stalled_clients.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(
                    "TCP client {from} has not read for {} s: disconnected",
                    TCP_SEND_DEADLINE.as_secs()
                );
                break;
            }
        }
    }
    let _ = wr.shutdown().await;
}

async fn tcp_client(stream: TcpStream, from: SocketAddr, w: Wiring) {
    let (mut rd, wr) = stream.into_split();
    let (link, own) = w.routes.open();
    w.routes.bind_peer(from, link);
    w.listeners.add(link);
    let mut write = tokio::spawn(writer(wr, from, link, own, w.clone()));
    let mut shutdown = w.shutdown.clone();
    let mut buf = vec![0u8; 4096];
    let mut dec = Decoder::new();
    loop {
        tokio::select! {
            r = rd.read(&mut buf) => match r {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    dec.push(&buf[..n]);
                    drain(&mut dec, from, link, &w).await;
                }
            },
            // The writer gave up (a stalled or closed client): so does the reader.
            _ = &mut write => break,
            _ = shutdown.changed() => break,
        }
    }
    w.listeners.remove(link);
    w.routes.close(link);
    write.abort();
}
