//! One interface over the transports (as mavlink-server's `Driver`): the daemon hands each
//! bound endpoint its [`Wiring`] and spawns what [`Driver::serve`] returns, without knowing TCP
//! from UDP.

use std::future::Future;

use super::endpoint::Bound;
use super::transport::Wiring;

/// A transport that moves frames between its sockets and the protocol task.
pub trait Driver: Send + 'static {
    /// Serves until the wiring's shutdown.
    fn serve(self, w: Wiring) -> impl Future<Output = ()> + Send + 'static;

    /// What it is, for logs (`tcpin 127.0.0.1:5760`).
    fn describe(&self) -> String;
}

impl Driver for Bound {
    async fn serve(self, w: Wiring) {
        match self {
            Bound::Tcp(l) => super::tcp::tcp(l, w).await,
            Bound::Udp(s, target) => super::udp::udp(s, target, w).await,
        }
    }

    fn describe(&self) -> String {
        let at = self
            .local_addr()
            .map_or_else(|_| "?".to_string(), |a| a.to_string());
        match self {
            Bound::Tcp(_) => format!("tcpin {at}"),
            Bound::Udp(_, None) => format!("udpin {at}"),
            Bound::Udp(_, Some(t)) => format!("udpout {at} -> {t}"),
        }
    }
}
