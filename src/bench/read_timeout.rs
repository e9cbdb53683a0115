//! The benches' MAVLink clients read with the `mavlink` crate, whose TCP connections have a
//! 100 ms read timeout: a read that times out means no frame came yet, not a closed stream.

use mavlink::error::MessageReadError;

/// Whether `e` is the connection's read timeout rather than a closed or broken stream.
pub fn timed_out(e: &MessageReadError) -> bool {
    matches!(e, MessageReadError::Io(io) if matches!(
        io.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::MavMessage;
    use mavlink::MavConnection;
    use std::net::TcpListener;

    #[test]
    fn a_silent_peer_is_a_timeout_and_a_closed_one_is_not() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let conn = mavlink::connect::<MavMessage>(&format!("tcpout:{addr}")).unwrap();
        let (peer, _) = listener.accept().unwrap();
        // Nothing sent: the read gives up at the connection's timeout.
        let e = conn.recv().expect_err("no frame was sent");
        assert!(timed_out(&e), "{e:?}");
        // The peer closes: that is not a timeout (a reader must stop).
        drop(peer);
        let closed = (0..20).find_map(|_| conn.recv().err().filter(|e| !timed_out(e)));
        assert!(closed.is_some(), "a closed stream reads as a timeout");
    }
}
