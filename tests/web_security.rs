//! The view is safe to leave open: other sites' pages cannot command or read it (Origin), a
//! DNS-rebinding name is refused (Host), control off loopback needs the token, every answer
//! carries the security headers, and pages beyond `--web-max-pages` get a clear refusal. All
//! over real loopback sockets, as a browser or an attacker's script would send it.

mod common;

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use coaxsim::web::Access;
use common::web::{command, frames, request, Served, Ws};
use tungstenite::client::IntoClientRequest;
use tungstenite::{connect, Message};

/// A WebSocket upgrade of `/ws` with extra headers: the page or the refusal's HTTP status.
fn ws_with(addr: SocketAddr, headers: &[(&str, &str)]) -> Result<Ws, u16> {
    let mut req = format!("ws://{addr}/ws").into_client_request().unwrap();
    for (k, v) in headers {
        req.headers_mut().insert(
            tungstenite::http::HeaderName::from_bytes(k.as_bytes()).unwrap(),
            v.parse().unwrap(),
        );
    }
    match connect(req) {
        Ok((mut w, _)) => {
            if let tungstenite::stream::MaybeTlsStream::Plain(s) = w.get_mut() {
                s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
            }
            Ok(w)
        }
        Err(tungstenite::Error::Http(r)) => Err(r.status().as_u16()),
        Err(e) => panic!("upgrade failed otherwise: {e}"),
    }
}

#[test]
fn another_sites_page_cannot_arm_and_a_rebinding_name_is_refused() {
    let d = Served::start_with(1, true);
    let own = format!("http://{}", d.web);
    // As a page of evil.example opens ws://127.0.0.1:PORT/ws: refused before the upgrade.
    assert_eq!(
        ws_with(d.web, &[("Origin", "http://evil.example")]).err(),
        Some(403)
    );
    assert_eq!(ws_with(d.web, &[("Origin", "null")]).err(), Some(403));
    // The same port on another scheme's origin or another port of localhost is another site.
    let other_port = format!("http://127.0.0.1:{}", d.web.port().wrapping_add(1));
    assert_eq!(ws_with(d.web, &[("Origin", &other_port)]).err(), Some(403));
    // DNS rebinding: evil.example resolves to 127.0.0.1, the browser sends its name as Host.
    let rebound = format!("evil.example:{}", d.web.port());
    assert_eq!(ws_with(d.web, &[("Host", &rebound)]).err(), Some(403));
    let (code, _, body) = request(d.web, "/", &[("Host", &rebound)]);
    assert_eq!(code, 403);
    assert!(body.contains("evil.example"), "{body}");
    let (code, _, _) = request(d.web, "/config.json", &[("Host", "localhost")]);
    assert_eq!(code, 403, "Host without the port of the view is another");
    // The view's own page, under each of its names, still commands.
    for origin in [own.clone(), format!("http://localhost:{}", d.web.port())] {
        let mut w = ws_with(d.web, &[("Origin", &origin)]).expect("own origin");
        assert_eq!(
            command(&mut w, r#"{"command":"mode","id":1,"mode":"GUIDED"}"#),
            "ACCEPTED"
        );
    }
    let (_, last) = frames(&mut ws_with(d.web, &[]).unwrap(), 0.5);
    assert_eq!(last["vehicles"][0]["armed"], false, "nothing armed it");
    d.stop();
}

#[test]
fn allowed_origins_and_hosts_are_accepted() {
    let access = Access {
        allow_origins: vec!["http://dashboard.lab:3000".into()],
        allow_hosts: vec!["sim.lab".into()],
        ..Access::default()
    };
    let d = Served::start_access(1, false, access);
    assert!(ws_with(d.web, &[("Origin", "http://dashboard.lab:3000")]).is_ok());
    let host = format!("sim.lab:{}", d.web.port());
    let (code, _, _) = request(d.web, "/", &[("Host", &host)]);
    assert_eq!(code, 200);
    d.stop();
}

#[test]
fn every_answer_carries_the_security_headers() {
    let d = Served::start(1);
    let host = d.web.to_string();
    for path in ["/", "/page.js", "/page.css", "/config.json", "/nothing"] {
        let (code, head, _) = request(d.web, path, &[("Host", &host)]);
        assert!(code == 200 || path == "/nothing", "{path}: {code}");
        for h in [
            "content-security-policy: default-src 'none'; script-src 'self'",
            "frame-ancestors 'none'",
            &format!("connect-src 'self' ws://{host}"),
            "x-content-type-options: nosniff",
            "x-frame-options: deny",
            "referrer-policy: no-referrer",
        ] {
            assert!(head.contains(h), "{path}: no `{h}` in\n{head}");
        }
    }
    let (_, head, _) = request(d.web, "/page.js", &[("Host", &host)]);
    assert!(head.contains("content-type: text/javascript"), "{head}");
    // The page has no inline script or style for the CSP to block.
    let (_, _, page) = request(d.web, "/", &[("Host", &host)]);
    assert!(page.contains("<script src=\"/page.js\"></script>"));
    assert!(!page.contains("<script>") && !page.contains("<style") && !page.contains("style="));
    // A refused request carries them too.
    let (code, head, _) = request(d.web, "/", &[("Host", "evil.example")]);
    assert_eq!(code, 403);
    assert!(head.contains("x-frame-options: deny"));
    d.stop();
}

#[test]
fn control_with_a_token_needs_it_and_reading_does_not() {
    let token = "0123456789abcdef0123456789abcdef";
    let access = Access {
        token: Some(token.into()),
        ..Access::default()
    };
    let d = Served::start_access(1, true, access);
    // No token: frames stream, commands are UNAUTHORIZED.
    let mut w = ws_with(d.web, &[]).unwrap();
    assert!(frames(&mut w, 0.4).0 > 0);
    assert_eq!(
        command(&mut w, r#"{"command":"arm","id":1}"#),
        "UNAUTHORIZED"
    );
    // A wrong token is refused, and so are commands after it.
    w.send(Message::Text(
        r#"{"token":"0123456789abcdef0123456789abcdee"}"#.into(),
    ))
    .unwrap();
    assert_eq!(auth(&mut w), "UNAUTHORIZED");
    assert_eq!(
        command(&mut w, r#"{"command":"mode","id":1,"mode":"GUIDED"}"#),
        "UNAUTHORIZED"
    );
    // The right one, as the page sends it in its first message.
    w.send(Message::Text(format!(r#"{{"token":"{token}"}}"#).into()))
        .unwrap();
    assert_eq!(auth(&mut w), "OK");
    assert_eq!(
        command(&mut w, r#"{"command":"mode","id":1,"mode":"GUIDED"}"#),
        "ACCEPTED"
    );
    // Or as a header, for scripts.
    let bearer = format!("Bearer {token}");
    let mut w = ws_with(d.web, &[("Authorization", &bearer)]).unwrap();
    assert_eq!(command(&mut w, r#"{"command":"arm","id":1}"#), "ACCEPTED");
    let mut w = ws_with(d.web, &[("Authorization", "Bearer nope")]).unwrap();
    assert_eq!(
        command(&mut w, r#"{"command":"disarm","id":1}"#),
        "UNAUTHORIZED"
    );
    d.stop();
}

/// The answer to a token message.
fn auth(w: &mut Ws) -> String {
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        if let Ok(Message::Text(t)) = w.read() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if let Some(a) = v.get("auth") {
                return a.as_str().unwrap().to_string();
            }
        }
    }
    panic!("no answer to the token");
}

#[test]
fn forty_pages_get_thirty_two_streams_and_a_clear_refusal_for_the_rest() {
    let d = Served::start(1);
    let mut pages: Vec<Ws> = (0..40).map(|_| ws_with(d.web, &[]).unwrap()).collect();
    let (mut streaming, mut refused) = (0, 0);
    for p in pages.iter_mut() {
        match first_word(p) {
            Some(Ok(())) => streaming += 1,
            Some(Err(why)) => {
                assert!(why.contains("too many pages: 32 are open"), "{why}");
                refused += 1;
            }
            None => panic!("a page got neither frames nor a refusal"),
        }
    }
    assert_eq!((streaming, refused), (32, 8));
    // A page that closes makes room for another.
    drop(pages.pop());
    drop(pages.remove(0));
    let mut late = None;
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        let mut p = ws_with(d.web, &[]).unwrap();
        if first_word(&mut p) == Some(Ok(())) {
            late = Some(p);
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(late.is_some(), "a closed page's place is given again");
    // A message over the size limit closes that page only.
    // (pages[0] and pages[1] were the second and third to open: both stream.)
    let mut other = pages.remove(1);
    let mut big = pages.remove(0);
    let _ = big.send(Message::Text("x".repeat(64 * 1024).into()));
    let end = Instant::now() + Duration::from_secs(3);
    let closed = loop {
        match big.read() {
            Err(_) | Ok(Message::Close(_)) => break true,
            Ok(_) if Instant::now() > end => break false,
            Ok(_) => {}
        }
    };
    assert!(closed, "the page that sent 64 KiB is closed");
    assert!(frames(&mut other, 0.5).0 > 0, "the others stream on");
    d.stop();
}

/// What a new page gets first: frames (Ok) or the refusal's text (Err); None if nothing.
fn first_word(p: &mut Ws) -> Option<Result<(), String>> {
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        match p.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if let Some(e) = v.get("error") {
                    return Some(Err(e.as_str().unwrap_or("").to_string()));
                }
                if v.get("vehicles").is_some() {
                    return Some(Ok(()));
                }
            }
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    None
}
