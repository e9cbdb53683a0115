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
