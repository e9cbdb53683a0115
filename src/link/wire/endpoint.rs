//! Endpoint specifications (`tcpin:ADDR:PORT`, `udpin:ADDR:PORT`, `udpout:ADDR:PORT`) and binding
//! them, with a clear error when a port is in use. ADDR is an IPv4 address, an IPv6 address in
//! brackets (`[::1]`), or a host name (`localhost`, `host.docker.internal`), resolved once when
//! the endpoint is parsed (at start-up), preferring an IPv4 address when the name has both.

use std::net::{SocketAddr, ToSocketAddrs};

use tokio::net::{TcpListener, UdpSocket};

/// Why an endpoint could not be used.
#[derive(Debug, thiserror::Error)]
pub enum EndpointError {
    /// The text is not `kind:addr:port`.
    #[error("endpoint `{0}`: expected tcpin:ADDR:PORT, udpin:ADDR:PORT or udpout:ADDR:PORT")]
    Syntax(String),
    /// The host name does not resolve.
    #[error("endpoint `{spec}`: cannot resolve `{host}`: {reason}")]
    Resolve {
        /// The endpoint as given.
        spec: String,
        /// The host name.
        host: String,
        /// Why.
        reason: String,
    },
    /// Binding failed (for example the port is in use).
    #[error("cannot bind {spec}: {source}")]
    Bind {
        /// The endpoint.
        spec: String,
        /// The OS error.
        source: std::io::Error,
    },
}

/// One endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    /// TCP server.
    TcpIn(SocketAddr),
    /// UDP server: answers every peer that sends to it.
    UdpIn(SocketAddr),
    /// UDP client: sends to a ground station listening at the address (and to every peer that
    /// answers).
    UdpOut(SocketAddr),
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Endpoint::TcpIn(a) => write!(f, "tcpin:{a}"),
            Endpoint::UdpIn(a) => write!(f, "udpin:{a}"),
            Endpoint::UdpOut(a) => write!(f, "udpout:{a}"),
        }
    }
}

impl std::str::FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (kind, addr) = s
            .split_once(':')
            .ok_or_else(|| EndpointError::Syntax(s.into()))?;
        if !matches!(kind, "tcpin" | "tcp" | "udpin" | "udpout" | "udp") {
            return Err(EndpointError::Syntax(s.into()));
        }
        let addr = match addr.parse::<SocketAddr>() {
            Ok(a) => a,
            Err(_) => resolve(s, addr)?,
        };
        match kind {
            "tcpin" | "tcp" => Ok(Endpoint::TcpIn(addr)),
            "udpin" => Ok(Endpoint::UdpIn(addr)),
            "udpout" | "udp" => Ok(Endpoint::UdpOut(addr)),
            _ => Err(EndpointError::Syntax(s.into())),
        }
    }
}

/// Resolves `host:port` (the `addr` part of endpoint `spec`), preferring IPv4.
fn resolve(spec: &str, addr: &str) -> Result<SocketAddr, EndpointError> {
    let (host, port) = addr
        .rsplit_once(':')
        .filter(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok())
        .ok_or_else(|| EndpointError::Syntax(spec.into()))?;
    let fail = |reason: String| EndpointError::Resolve {
        spec: spec.into(),
        host: host.into(),
        reason,
    };
    let all: Vec<SocketAddr> = addr
        .to_socket_addrs()
        .map_err(|e| fail(e.to_string()))?
        .collect();
    all.iter()
        .find(|a| a.is_ipv4())
        .or_else(|| all.first())
        .copied()
        .ok_or_else(|| fail(format!("no address for port {port}")))
}

impl Endpoint {
    /// The address it listens on (`tcpin`, `udpin`) or sends to (`udpout`).
    pub fn addr(&self) -> SocketAddr {
        match self {
            Endpoint::TcpIn(a) | Endpoint::UdpIn(a) | Endpoint::UdpOut(a) => *a,
        }
    }

    /// The same endpoint with its port shifted by `by` (for `--instance`).
    pub fn shifted(self, by: u16) -> Endpoint {
        let sh = |mut a: SocketAddr| {
            a.set_port(a.port().wrapping_add(by));
            a
        };
        match self {
            Endpoint::TcpIn(a) => Endpoint::TcpIn(sh(a)),
            Endpoint::UdpIn(a) => Endpoint::UdpIn(sh(a)),
            Endpoint::UdpOut(a) => Endpoint::UdpOut(sh(a)),
        }
    }
}

/// Port stride between endpoint groups (and between `--instance`s), as ArduPilot SITL's `-I`.
pub const GROUP_PORT_STRIDE: u16 = 10;

/// The endpoints of group `g` of a large fleet: every port shifted by `10·g` (an ephemeral port
/// 0 stays 0). `None` if a port would pass 65535.
pub fn group_endpoints(specs: &[Endpoint], g: usize) -> Option<Vec<Endpoint>> {
    let by = u16::try_from(g).ok()?.checked_mul(GROUP_PORT_STRIDE)?;
    specs
        .iter()
        .map(|e| {
            let port = e.addr().port();
            if port == 0 {
                Some(*e)
            } else {
                port.checked_add(by).map(|_| e.shifted(by))
            }
        })
        .collect()
}

/// A bound endpoint, ready to hand to the daemon.
#[derive(Debug)]
pub enum Bound {
    /// A listening TCP socket.
    Tcp(TcpListener),
    /// A UDP socket, with the ground station to send to for `udpout`.
    Udp(UdpSocket, Option<SocketAddr>),
}

impl Bound {
    /// The local address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        match self {
            Bound::Tcp(l) => l.local_addr(),
            Bound::Udp(u, _) => u.local_addr(),
        }
    }
}

/// Binds an endpoint.
pub async fn bind(e: Endpoint) -> Result<Bound, EndpointError> {
    let err = |source| EndpointError::Bind {
        spec: e.to_string(),
        source,
    };
    match e {
        Endpoint::TcpIn(a) => Ok(Bound::Tcp(TcpListener::bind(a).await.map_err(err)?)),
        Endpoint::UdpIn(a) => Ok(Bound::Udp(udp(a).await.map_err(err)?, None)),
        Endpoint::UdpOut(a) => {
            let local: SocketAddr = if a.is_ipv4() { "0.0.0.0:0" } else { "[::]:0" }
                .parse()
                .expect("literal");
            Ok(Bound::Udp(udp(local).await.map_err(err)?, Some(a)))
        }
    }
}

/// Receive buffer asked for on UDP sockets, bytes: a burst of a few thousand small datagrams
/// (a flood from many sources) waits in it instead of pushing a ground station's command out.
/// The kernel caps it at `net.core.rmem_max`; a smaller grant is kept without complaint.
pub const UDP_RECV_BUFFER: usize = 2 << 20;

async fn udp(addr: SocketAddr) -> std::io::Result<UdpSocket> {
    let s = UdpSocket::bind(addr).await?;
    let _ = socket2::SockRef::from(&s).set_recv_buffer_size(UDP_RECV_BUFFER);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_names_resolve_and_bad_ones_name_the_endpoint() {
        let e: Endpoint = "udpout:localhost:14550".parse().unwrap();
        assert_eq!(e.addr().port(), 14550);
        assert!(e.addr().ip().is_loopback());
        let v6: Endpoint = "udpin:[::1]:0".parse().unwrap();
        assert!(v6.addr().is_ipv6());
        let err = "udpout:no-such-host.invalid:1"
            .parse::<Endpoint>()
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("udpout:no-such-host.invalid:1") && err.contains("cannot resolve"),
            "{err}"
        );
        assert!(matches!(
            "udpout:localhost".parse::<Endpoint>(),
            Err(EndpointError::Syntax(_))
        ));
        assert!(matches!(
            "ftp:localhost:1".parse::<Endpoint>(),
            Err(EndpointError::Syntax(_))
        ));
    }

    #[test]
    fn groups_shift_ports_by_ten_and_keep_ephemeral_ports() {
        let specs: Vec<Endpoint> = [
            "tcpin:0.0.0.0:5760",
            "udpout:127.0.0.1:14550",
            "udpin:127.0.0.1:0",
        ]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
        assert_eq!(group_endpoints(&specs, 0).unwrap(), specs);
        let g2: Vec<String> = group_endpoints(&specs, 2)
            .unwrap()
            .iter()
            .map(|e| e.to_string())
            .collect();
        assert_eq!(
            g2,
            [
                "tcpin:0.0.0.0:5780",
                "udpout:127.0.0.1:14570",
                "udpin:127.0.0.1:0"
            ]
        );
        let high = ["tcpin:0.0.0.0:65530".parse().unwrap()];
        assert!(group_endpoints(&high, 1).is_none());
    }
}
