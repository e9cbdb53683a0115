//! Receiving the autopilot's servo datagrams: polled for a while after each reply, then a
//! blocking receive. The socket stays in blocking mode throughout; a poll is one receive with
//! `MSG_DONTWAIT` (the `rustix` crate), so waiting costs no system calls that switch the
//! socket's mode, and a lock-step exchange costs what a do-nothing responder's does.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use rustix::io::Errno;
use rustix::net::RecvFlags;

/// A datagram received by [`next_datagram`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// Its length, bytes.
    pub len: usize,
    /// Its sender.
    pub from: SocketAddr,
    /// A poll found the socket empty at most [`FRESH`] before this datagram was read (or
    /// before the receive that waited for it began): whatever else is queued came within that
    /// window, so there is no stale backlog to skip.
    pub fresh: bool,
}

/// How soon after a poll that found the socket empty a datagram counts as
/// [`Received::fresh`]: far less than the autopilot's resend time, so a stall of this thread
/// between the poll and the read (when a backlog could build) is not taken for freshness.
pub const FRESH: Duration = Duration::from_micros(200);

/// One datagram if one is queued (`None`: the socket is empty), without waiting.
pub fn try_recv_from(
    sock: &UdpSocket,
    buf: &mut [u8],
) -> std::io::Result<Option<(usize, SocketAddr)>> {
    match rustix::net::recvfrom(sock, &mut *buf, RecvFlags::DONTWAIT) {
        Ok((len, _, Some(addr))) => match SocketAddr::try_from(addr) {
            Ok(from) => Ok(Some((len, from))),
            Err(_) => Err(std::io::Error::other("a datagram from a non-IP address")),
        },
        Ok((_, _, None)) => Err(std::io::Error::other("a datagram without a sender")),
        Err(Errno::AGAIN) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// Receives the next datagram: polled for `busy` (once when zero), then a blocking receive
/// (with the socket's read timeout, so that the caller looks at its stop flag and requests).
pub fn next_datagram(sock: &UdpSocket, buf: &mut [u8], busy: Duration) -> Option<Received> {
    next_datagram_within(sock, buf, busy, FRESH)
}

/// [`next_datagram`] with `window` in place of [`FRESH`] (tests widen it: whether a thread is
/// descheduled for 200 µs between two calls is up to the host, not to the code under test).
pub fn next_datagram_within(
    sock: &UdpSocket,
    buf: &mut [u8],
    busy: Duration,
    window: Duration,
) -> Option<Received> {
    let start = Instant::now();
    let mut empty_at: Option<Instant> = None;
    let empty_at = loop {
        match try_recv_from(sock, buf) {
            Ok(Some((len, from))) => {
                // Without an empty poll just before it, it may be the head of a backlog.
                let fresh = empty_at.is_some_and(|t| t.elapsed() <= window);
                return Some(Received { len, from, fresh });
            }
            Ok(None) => {
                let now = Instant::now();
                empty_at = Some(now);
                if now >= start + busy {
                    break now;
                }
                // Let a peer on the same core run (a no-op when the core is ours).
                std::thread::yield_now();
            }
            Err(_) => return None,
        }
    };
    let waiting_from = Instant::now();
    let (len, from) = sock.recv_from(buf).ok()?;
    Some(Received {
        len,
        from,
        fresh: waiting_from.duration_since(empty_at) <= window,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn pair() -> (UdpSocket, UdpSocket) {
        let server = UdpSocket::bind("127.0.0.1:0").unwrap();
        server
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        (server, UdpSocket::bind("127.0.0.1:0").unwrap())
    }

    #[test]
    fn a_poll_takes_a_queued_datagram_and_its_sender_or_says_empty() {
        let (server, client) = pair();
        let mut buf = [0u8; 64];
        assert!(try_recv_from(&server, &mut buf).unwrap().is_none());
        client
            .send_to(b"servo", server.local_addr().unwrap())
            .unwrap();
        std::thread::sleep(Duration::from_millis(10));
        let (len, from) = try_recv_from(&server, &mut buf).unwrap().expect("queued");
        assert_eq!(
            (&buf[..len], from),
            (&b"servo"[..], client.local_addr().unwrap())
        );
        assert!(try_recv_from(&server, &mut buf).unwrap().is_none());
    }

    #[test]
    fn polling_leaves_the_socket_blocking() {
        let (server, _client) = pair();
        let mut buf = [0u8; 64];
        assert!(next_datagram(&server, &mut buf, Duration::from_millis(2)).is_none());
        // A receive still waits for the read timeout (a non-blocking socket returns at once).
        let t = Instant::now();
        assert!(server.recv_from(&mut buf).is_err());
        assert!(
            t.elapsed() >= Duration::from_millis(80),
            "{:?}",
            t.elapsed()
        );
    }

    /// A freshness window no host stall reaches (the default's 200 µs is a scheduling slice).
    pub(crate) const WIDE: Duration = Duration::from_secs(2);

    #[test]
    fn a_datagram_that_a_blocking_receive_waited_for_is_fresh() {
        let (server, client) = pair();
        let addr = server.local_addr().unwrap();
        let sender = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            client.send_to(b"servo", addr).unwrap();
        });
        let mut buf = [0u8; 64];
        let r = next_datagram_within(&server, &mut buf, Duration::ZERO, WIDE);
        sender.join().unwrap();
        assert!(
            r.is_some_and(|r| r.fresh && r.len == 5),
            "a datagram waited for is fresh"
        );
        // One already queued is not (it may head a backlog).
        let (server, client) = pair();
        client
            .send_to(b"servo", server.local_addr().unwrap())
            .unwrap();
        std::thread::sleep(Duration::from_millis(10));
        let r =
            next_datagram_within(&server, &mut [0u8; 64], Duration::ZERO, WIDE).expect("queued");
        assert!(
            !r.fresh,
            "however wide the window: no empty poll came before it"
        );
    }
}
