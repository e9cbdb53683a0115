//! Who may use the view: the Host and Origin checks that keep other web sites (and DNS
//! rebinding) away from it, the token that control needs off loopback, and the headers every
//! response carries.
//!
//! - **Host**: the request must name the view by an IP address (the bound one, or any when
//!   bound to every interface; loopback always), `localhost`, or a name given with
//!   `--web-allow-host`. A DNS-rebinding page reaches us under its own name, and is refused.
//! - **Origin**: when a browser sends one (it always does on a WebSocket upgrade), it must be
//!   the view's own — `http://` one of the accepted hosts and the served port — or one given
//!   with `--web-allow-origin`. A page of another site that opens `ws://127.0.0.1:8080/ws` is
//!   refused: browsers do not apply CORS to WebSockets, so this check is the defence.
//! - **Token**: `--web-control` on an address other than loopback needs one (32 random bytes,
//!   or `--web-token-file`); the page sends it in its first WebSocket message, a client may send
//!   it as `Authorization: Bearer …`; it is compared in constant time.
//!
//! Refusals are answered 403 and logged once per peer address, then counted.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::Mutex;

use subtle::ConstantTimeEq;

/// The most peers whose refusals are counted one by one (past it, all in one count).
const MAX_PEERS_LOGGED: usize = 1024;

/// What the view accepts, fixed at start.
#[derive(Debug)]
pub struct Guard {
    /// The address the view is bound to.
    pub bound: SocketAddr,
    /// Host names accepted besides IP addresses and `localhost` (`--web-allow-host`), lower case.
    pub allow_hosts: Vec<String>,
    /// Origins accepted besides the view's own (`--web-allow-origin`), as `scheme://host[:port]`.
    pub allow_origins: Vec<String>,
    /// The token control needs, hex (None: control needs none, the view is on loopback).
    pub token: Option<String>,
    refused: Mutex<HashMap<IpAddr, u64>>,
}

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// The Host header names something else.
    Host(String),
    /// The Origin header is another site's.
    Origin(String),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::Host(h) => write!(
                f,
                "Host `{h}` is not this view's (allow it with --web-allow-host)"
            ),
            Refusal::Origin(o) => write!(
                f,
                "Origin `{o}` is another site's (allow it with --web-allow-origin)"
            ),
        }
    }
}

impl Guard {
    /// A guard for a view bound to `bound`.
    pub fn new(
        bound: SocketAddr,
        allow_hosts: Vec<String>,
        allow_origins: Vec<String>,
        token: Option<String>,
    ) -> Guard {
        Guard {
            bound,
            allow_hosts: allow_hosts.iter().map(|h| h.to_ascii_lowercase()).collect(),
            allow_origins: allow_origins
                .iter()
                .map(|o| o.trim_end_matches('/').to_ascii_lowercase())
                .collect(),
            token,
            refused: Mutex::new(HashMap::new()),
        }
    }

    /// Whether `host` and `port` (a Host header's, or an origin's authority) name this view: an
    /// accepted IP address or `localhost` with the view's port (80 when none is given), or a
    /// name of `--web-allow-host` on any port (a reverse proxy forwards its own).
    fn names_us(&self, host: &str, port: Option<u16>, default_port: u16) -> bool {
        let host = host.to_ascii_lowercase();
        if self.allow_hosts.contains(&host) {
            return true;
        }
        let ours = host == "localhost"
            || match host.parse::<IpAddr>() {
                Ok(ip) => {
                    ip.is_loopback() || ip == self.bound.ip() || self.bound.ip().is_unspecified()
                }
                Err(_) => false,
            };
        ours && port.unwrap_or(default_port) == self.bound.port()
    }

    /// Checks a request's Host and Origin headers (`None` when absent).
    pub fn check(&self, host: Option<&str>, origin: Option<&str>) -> Result<(), Refusal> {
        let host_header = host.unwrap_or("");
        let (name, port) = split_host(host_header);
        if !self.names_us(name, port, 80) {
            return Err(Refusal::Host(host_header.to_string()));
        }
        if let Some(o) = origin {
            let o = o.trim_end_matches('/').to_ascii_lowercase();
            if self.allow_origins.contains(&o) {
                return Ok(());
            }
            let own = if let Some(a) = o.strip_prefix("http://") {
                let (h, p) = split_host(a);
                self.names_us(h, p, 80)
            } else if let Some(a) = o.strip_prefix("https://") {
                let (h, p) = split_host(a);
                self.names_us(h, p, 443)
            } else {
                false
            };
            if !own {
                return Err(Refusal::Origin(o));
            }
        }
        Ok(())
    }

    /// Whether `given` is the token (always, when none is needed); constant time in its bytes.
    pub fn authorised(&self, given: Option<&str>) -> bool {
        match &self.token {
            None => true,
            Some(t) => given.is_some_and(|g| bool::from(g.as_bytes().ct_eq(t.as_bytes()))),
        }
    }

    /// Logs a refusal: the first from a peer with its reason, later ones counted (every 100th
    /// logged with the count).
    pub fn log_refusal(&self, peer: SocketAddr, why: &Refusal) {
        let Ok(mut seen) = self.refused.lock() else {
            return;
        };
        let key = if seen.len() < MAX_PEERS_LOGGED || seen.contains_key(&peer.ip()) {
            peer.ip()
        } else {
            IpAddr::from([0, 0, 0, 0])
        };
        let n = seen.entry(key).or_insert(0);
        *n += 1;
        if *n == 1 {
            tracing::warn!(
                "web view: refused {peer}: {why} (403; further refusals of this peer are counted)"
            );
        } else if n.is_multiple_of(100) {
            tracing::warn!("web view: refused {} requests of {} in all", n, peer.ip());
        }
    }

    /// Refusals counted for `ip`.
    pub fn refusals(&self, ip: IpAddr) -> u64 {
        self.refused
            .lock()
            .map(|s| s.get(&ip).copied().unwrap_or(0))
            .unwrap_or(0)
    }
}

/// A Host header (or an origin's authority) split into host and port.
fn split_host(s: &str) -> (&str, Option<u16>) {
    if let Some(rest) = s.strip_prefix('[') {
        // [v6]:port
        return match rest.split_once(']') {
            Some((h, tail)) => (h, tail.strip_prefix(':').and_then(|p| p.parse().ok())),
            None => (s, None),
        };
    }
    match s.rsplit_once(':') {
        Some((h, p)) if !h.contains(':') => match p.parse() {
            Ok(port) => (h, Some(port)),
            Err(_) => (s, Some(0)), // a port that is not a number never matches
        },
        _ => (s, None),
    }
}

/// A fresh token: 32 random bytes from the operating system, hex.
pub fn new_token() -> std::io::Result<String> {
    let mut b = [0u8; 32];
    getrandom::fill(&mut b).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

/// The Content-Security-Policy for a page served under `host` (a checked Host header): its own
/// script and style, WebSockets to its own origin, no frames.
pub fn csp(host: &str) -> String {
    format!(
        "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; \
         connect-src 'self' ws://{host}; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard(bound: &str) -> Guard {
        Guard::new(
            bound.parse().unwrap(),
            vec!["sim.lab".into()],
            vec!["http://grafana.lab:3000".into()],
            None,
        )
    }

    #[test]
    fn hosts_and_origins() {
        let g = guard("127.0.0.1:8080");
        assert!(g.check(Some("127.0.0.1:8080"), None).is_ok());
        assert!(g
            .check(Some("localhost:8080"), Some("http://localhost:8080"))
            .is_ok());
        assert!(g
            .check(Some("LOCALHOST:8080"), Some("http://127.0.0.1:8080"))
            .is_ok());
        assert!(g
            .check(Some("[::1]:8080"), Some("http://[::1]:8080"))
            .is_ok());
        assert!(g
            .check(Some("sim.lab:8080"), Some("http://sim.lab:8080"))
            .is_ok());
        assert!(g
            .check(Some("127.0.0.1:8080"), Some("http://grafana.lab:3000"))
            .is_ok());
        assert_eq!(
            g.check(Some("evil.example:8080"), None),
            Err(Refusal::Host("evil.example:8080".into()))
        );
        assert!(g.check(None, None).is_err(), "HTTP/1.1 needs a Host");
        assert!(g.check(Some("127.0.0.1:8081"), None).is_err());
        assert!(g.check(Some("localhost"), None).is_err(), "no port: 80");
        assert!(g
            .check(Some("127.0.0.1:8080"), Some("http://evil.example"))
            .is_err());
        assert!(g
            .check(Some("127.0.0.1:8080"), Some("http://127.0.0.1:9999"))
            .is_err());
        assert!(g.check(Some("127.0.0.1:8080"), Some("null")).is_err());
        assert!(
            g.check(Some("10.1.2.3:8080"), None).is_err(),
            "not the bound address"
        );
        let any = guard("0.0.0.0:8080");
        assert!(any
            .check(Some("10.1.2.3:8080"), Some("http://10.1.2.3:8080"))
            .is_ok());
        assert!(any.check(Some("rebind.evil.example:8080"), None).is_err());
    }

    #[test]
    fn tokens_and_refusal_counts() {
        let mut g = guard("0.0.0.0:8080");
        assert!(g.authorised(None));
        let t = new_token().unwrap();
        assert_eq!(t.len(), 64);
        assert_ne!(t, new_token().unwrap());
        g.token = Some(t.clone());
        assert!(g.authorised(Some(&t)));
        assert!(!g.authorised(Some(&t[..63])));
        assert!(!g.authorised(Some("")));
        assert!(!g.authorised(None));
        let peer: SocketAddr = "192.0.2.7:5000".parse().unwrap();
        for _ in 0..3 {
            g.log_refusal(peer, &Refusal::Host("x".into()));
        }
        assert_eq!(g.refusals(peer.ip()), 3);
    }
}
