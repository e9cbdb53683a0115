//! The view: HTTP request heads and WebSocket messages into the view's own router
//! ([`coaxsim::web::router`], its guard and its page sessions) served by hyper, as
//! `coaxsim run --web` serves it, over an in-memory connection on a paused clock, for a live
//! vehicle ([`coaxsim::daemon::sandbox::Sandbox`]) read-only or with `--web-control`.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::connect_info::MockConnectInfo;
use coaxsim::daemon::sandbox::Sandbox;
use coaxsim::model::Params;
use coaxsim::web::{router, Access, Live, Served, Source};
use hyper_util::rt::TokioIo;
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncReadExt, AsyncWriteExt, DuplexStream};
use tokio::sync::watch;

use crate::Bytes;

/// Where the view is bound.
const BOUND: ([u8; 4], u16) = ([127, 0, 0, 1], 8080);

/// The token of a view that needs one.
pub const TOKEN: &str = "0123456789abcdef";

/// The view of a one-vehicle sandbox; `control`: `--web-control`; `token`: one is needed;
/// `peer`: the browser's address.
fn served(sb: &Sandbox, control: bool, token: bool) -> Served {
    let (_tx, status) = watch::channel(sb.fleet());
    let (_wtx, waypoints) = watch::channel(Arc::new(vec![Vec::new()]));
    let live = Live {
        status,
        sysids: vec![1],
        offsets: vec![[0.0; 3]],
        waypoints,
        control: control.then(|| Arc::new(vec![sb.physics(0)])),
    };
    let access = Access {
        token: token.then(|| TOKEN.to_string()),
        ..Access::default()
    };
    Served::new(Source::Live(live), access, SocketAddr::from(BOUND))
}

/// Serves one connection of `served` to `peer` on `io`.
fn connection(io: DuplexStream, served: Served, peer: SocketAddr) {
    let app = router(served).layer(MockConnectInfo(peer));
    let svc = TowerToHyperService::new(app);
    tokio::spawn(async move {
        let _ = hyper::server::conn::http1::Builder::new()
            .serve_connection(TokioIo::new(io), svc)
            .with_upgrades()
            .await;
    });
}

fn runtime() -> tokio::runtime::Runtime {
    match tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .start_paused(true)
        .build()
    {
        Ok(rt) => rt,
        Err(e) => panic!("no runtime: {e}"),
    }
}

fn sandbox() -> Sandbox {
    match Sandbox::new(Params::default(), 1, None) {
        Ok(s) => s,
        Err(e) => panic!("the default vehicle does not start: {e}"),
    }
}

/// Reads what the server sends until it closes (or 60 s of the paused clock pass).
async fn read_all(c: &mut DuplexStream) -> Vec<u8> {
    let mut got = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(60), c.read_to_end(&mut got)).await;
    got
}

/// Whether a Host header's value names a loopback address or `localhost` (the only hosts a
/// view bound to loopback without `--web-allow-host` may answer).
fn names_loopback(host: &str) -> bool {
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or(""),
        None => host.rsplit_once(':').map_or(host, |(h, _)| h),
    };
    name.eq_ignore_ascii_case("localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// One HTTP exchange: the input's first byte sets the view up (bit 0 `--web-control`, bit 1 a
/// token needed, bit 2 a peer off loopback), the rest is written as the request.
///
/// Checked: the answer is HTTP/1.1; one the view's router made carries its security headers;
/// a page (200) is served only for a Host naming this view.
pub fn http(data: &[u8]) {
    let mut b = Bytes(data);
    let setup = b.u8();
    let request = b.take(usize::MAX);
    let sb = sandbox();
    let rt = runtime();
    let got = rt.block_on(async {
        let peer: SocketAddr = if setup & 4 != 0 {
            ([192, 168, 1, 9], 50000).into()
        } else {
            ([127, 0, 0, 1], 50000).into()
        };
        let (mut client, server) = tokio::io::duplex(1 << 16);
        connection(server, served(&sb, setup & 1 != 0, setup & 2 != 0), peer);
        let _ = client.write_all(request).await;
        let _ = client.shutdown().await;
        read_all(&mut client).await
    });
    if got.is_empty() {
        return;
    }
    let mut headers = [httparse::EMPTY_HEADER; 32];
    let mut res = httparse::Response::new(&mut headers);
    let Ok(httparse::Status::Complete(_)) = res.parse(&got) else {
        panic!(
            "the view's answer is not HTTP: {:?}",
            String::from_utf8_lossy(&got)
        );
    };
    let code = res.code.unwrap_or(0);
    let has = |name: &str| {
        res.headers
            .iter()
            .any(|h| h.name.eq_ignore_ascii_case(name))
    };
    // hyper answers a head it cannot parse itself (400, 431, 505) before the router sees it.
    if ![400, 431, 505].contains(&code) {
        assert!(
            has("content-security-policy") && has("x-content-type-options"),
            "a {code} answer without the security headers"
        );
    }
    if code == 200 {
        let mut rh = [httparse::EMPTY_HEADER; 64];
        let mut req = httparse::Request::new(&mut rh);
        if let Ok(httparse::Status::Complete(_)) = req.parse(request) {
            let host = req
                .headers
                .iter()
                .find(|h| h.name.eq_ignore_ascii_case("host"))
                .map(|h| String::from_utf8_lossy(h.value).to_string());
            assert!(
                host.as_deref().is_some_and(names_loopback),
                "a page served for Host {host:?}"
            );
        }
    }
}

/// A WebSocket frame from the page: masked, as a browser sends it.
fn ws_frame(opcode: u8, payload: &[u8]) -> Vec<u8> {
    let mut f = vec![0x80 | opcode];
    let n = payload.len();
    if n < 126 {
        f.push(0x80 | n as u8);
    } else {
        f.push(0x80 | 126);
        f.extend_from_slice(&(n as u16).to_be_bytes());
    }
    let mask = [0x37, 0xfa, 0x21, 0x3d];
    f.extend_from_slice(&mask);
    f.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
    f
}

/// The text messages of the server's frames (unmasked), until a close or the end.
fn texts(mut b: &[u8]) -> Vec<String> {
    let mut out = Vec::new();
    while b.len() >= 2 {
        let op = b[0] & 0x0f;
        let (n, head) = match b[1] & 0x7f {
            126 if b.len() >= 4 => (u16::from_be_bytes([b[2], b[3]]) as usize, 4),
            127 if b.len() >= 10 => {
                let mut x = [0u8; 8];
                x.copy_from_slice(&b[2..10]);
                (u64::from_be_bytes(x) as usize, 10)
            }
            n if n < 126 => (n as usize, 2),
            _ => break,
        };
        assert!(b[1] & 0x80 == 0, "the server masked a frame");
        let Some(payload) = b.get(head..head + n) else {
            break;
        };
        if op == 1 {
            out.push(String::from_utf8_lossy(payload).to_string());
        }
        if op == 8 {
            break;
        }
        b = &b[head + n..];
    }
    out
}

/// The page's messages a structured chunk makes (`{"command": …}` and the rest).
fn ask(b: &mut Bytes) -> String {
    let id = b.u8() % 3;
    let alt = (b.u16() as f64 - 1000.0) / 2.0;
    match b.u8() % 9 {
        0 => format!(r#"{{"command":"arm","id":{id}}}"#),
        1 => format!(r#"{{"command":"disarm","id":{id}}}"#),
        2 => format!(r#"{{"command":"mode","id":{id},"mode":"GUIDED"}}"#),
        3 => format!(r#"{{"command":"mode","id":{id},"mode":"LAND"}}"#),
        4 => format!(r#"{{"command":"takeoff","id":{id},"alt":{alt}}}"#),
        5 => format!(r#"{{"token":"{TOKEN}"}}"#),
        6 => r#"{"token":"wrong"}"#.to_string(),
        7 => format!(r#"{{"rate_hz":{alt}}}"#),
        _ => format!(r#"{{"command":"mode","id":{id},"mode":"AUTO"}}"#),
    }
}

/// A page's session: the input's first byte sets the view up (bit 0 `--web-control`, bit 1 a
/// token needed, bit 2 the token given in the upgrade's `Authorization` header), then chunks,
/// each a tag byte: 0 a text message of the input's bytes (a length byte), 1 raw bytes on the
/// socket, 2 a well-formed message (commands, token, rate), 3 time passes (a byte × 10 ms),
/// 4 a ping, 5 a binary message.
///
/// Checked: the upgrade is answered 101; every text the server sends is a JSON object; a
/// command is answered READ_ONLY when the view is read-only and never ACCEPTED for a page
/// without the token.
pub fn ws(data: &[u8]) {
    let mut b = Bytes(data);
    let setup = b.u8();
    let (control, token, given) = (setup & 1 != 0, setup & 2 != 0, setup & 4 != 0);
    let sb = sandbox();
    let rt = runtime();
    let mut sent_token = false;
    let (head, frames) = rt.block_on(async {
        let (mut client, server) = tokio::io::duplex(1 << 20);
        connection(server, served(&sb, control, token), ([127, 0, 0, 1], 50000).into());
        let auth = if given {
            format!("Authorization: Bearer {TOKEN}\r\n")
        } else {
            String::new()
        };
        let upgrade = format!("GET /ws HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n{auth}\r\n");
        let _ = client.write_all(upgrade.as_bytes()).await;
        while !b.is_empty() {
            let bytes = match b.u8() % 6 {
                0 => {
                    let n = b.u8() as usize;
                    ws_frame(1, b.take(n))
                }
                1 => {
                    let n = b.u8() as usize;
                    b.take(n).to_vec()
                }
                2 => {
                    let m = ask(&mut b);
                    sent_token |= m.contains(TOKEN);
                    ws_frame(1, m.as_bytes())
                }
                3 => {
                    tokio::time::sleep(Duration::from_millis(b.u8() as u64 * 10)).await;
                    continue;
                }
                4 => ws_frame(9, b"ping"),
                _ => {
                    let n = b.u8() as usize;
                    ws_frame(2, b.take(n))
                }
            };
            if client.write_all(&bytes).await.is_err() {
                break;
            }
        }
        let _ = client.write_all(&ws_frame(8, &[0x03, 0xe8])).await;
        let _ = client.shutdown().await;
        let got = read_all(&mut client).await;
        let end = got.windows(4).position(|w| w == b"\r\n\r\n").map_or(got.len(), |i| i + 4);
        (got[..end].to_vec(), got[end..].to_vec())
    });
    let head = String::from_utf8_lossy(&head);
    assert!(
        head.starts_with("HTTP/1.1 101"),
        "the upgrade was answered {head:?}"
    );
    for t in texts(&frames) {
        let v: serde_json::Value = match serde_json::from_str(&t) {
            Ok(v) => v,
            Err(e) => panic!("the view sent a text that is not JSON ({e}): {t}"),
        };
        assert!(v.is_object(), "the view sent {t}");
        let Some(result) = v.get("result").and_then(|r| r.as_str()) else {
            continue;
        };
        if !control {
            assert_eq!(result, "READ_ONLY", "a read-only view answered {t}");
        }
        if token && !given && !sent_token {
            assert_ne!(
                result, "ACCEPTED",
                "a page without the token commanded: {t}"
            );
        }
    }
}
