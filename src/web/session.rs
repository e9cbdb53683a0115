//! One page's WebSocket: frames at the rate it asks for, its commands (with `--web-control`,
//! and the token where one is needed), and the limits that keep a page from costing the daemon
//! more than its share: at most `--web-max-pages` at once, messages of at most
//! [`MAX_MESSAGE`] bytes, and a page that stops reading for [`SEND_DEADLINE`] is dropped.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{ConnectInfo, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

use super::{control, Live, Served, Source, DEFAULT_RATE_HZ, RATES_HZ, SEND_DEADLINE};

/// Largest message a page may send, bytes.
pub const MAX_MESSAGE: usize = 4096;

/// WebSocket close code for "try again later" (RFC 6455 registry: 1013).
const TRY_AGAIN_LATER: u16 = 1013;

/// What a page may send: its token, the frame rate it wants, or (with `--web-control`) a
/// command.
#[derive(Debug, serde::Deserialize)]
#[serde(untagged, deny_unknown_fields)]
enum Ask {
    /// `{"token": "…"}`: the token printed at start, for control off loopback.
    Token {
        /// The token, hex.
        token: String,
    },
    /// `{"rate_hz": 30}`.
    Rate {
        /// Frames per second.
        rate_hz: f64,
    },
    /// A command for one vehicle (see [`control::Command`]).
    Command(control::Command),
}

/// The token of an `Authorization: Bearer …` header, if any.
fn bearer(headers: &HeaderMap) -> Option<String> {
    let v = headers
        .get(axum::http::header::AUTHORIZATION)?
        .to_str()
        .ok()?;
    v.strip_prefix("Bearer ").map(|t| t.trim().to_string())
}

/// Upgrades `/ws` for the live view: a page's session, or a refusal when too many are open.
pub async fn upgrade(
    ws: WebSocketUpgrade,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    headers: HeaderMap,
    State(s): State<Served>,
) -> Response {
    let Source::Live(live) = s.source.clone() else {
        return (axum::http::StatusCode::NOT_FOUND, "replay").into_response();
    };
    let ws = ws.max_message_size(MAX_MESSAGE).max_frame_size(MAX_MESSAGE);
    let authorised = s.guard.authorised(bearer(&headers).as_deref());
    match s.pages.clone().try_acquire_owned() {
        Ok(permit) => ws.on_upgrade(move |socket| async move {
            stream(socket, live, s, peer, authorised).await;
            drop(permit);
        }),
        Err(_) => {
            let n = s.pages_refused.fetch_add(1, Ordering::Relaxed) + 1;
            if n == 1 || n.is_multiple_of(100) {
                tracing::warn!(
                    "web view: refused a page of {peer}: {} pages are open, the most allowed (--web-max-pages); {n} refused in all",
                    s.max_pages
                );
            }
            let why = format!(
                "too many pages: {} are open, the most this view allows (--web-max-pages)",
                s.max_pages
            );
            ws.on_upgrade(move |mut socket| async move {
                let text = serde_json::json!({ "error": why }).to_string();
                let _ = socket.send(Message::Text(text.into())).await;
                let _ = socket
                    .send(Message::Close(Some(CloseFrame {
                        code: TRY_AGAIN_LATER,
                        reason: "too many pages".into(),
                    })))
                    .await;
            })
        }
    }
}

/// Sends `text`, dropping a page that has not read for [`SEND_DEADLINE`]; false when the page
/// is gone.
async fn send(socket: &mut WebSocket, text: &str, peer: SocketAddr) -> bool {
    match tokio::time::timeout(SEND_DEADLINE, socket.send(Message::Text(text.into()))).await {
        Ok(Ok(())) => true,
        Ok(Err(_)) => false,
        Err(_) => {
            tracing::warn!(
                "web view: {peer} has not read for {} s; disconnected",
                SEND_DEADLINE.as_secs()
            );
            false
        }
    }
}

fn interval(hz: f64) -> tokio::time::Interval {
    let mut every = tokio::time::interval(Duration::from_secs_f64(1.0 / hz));
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    every
}

/// Streams frames to one page until it goes away, stops reading, or the daemon stops.
async fn stream(
    mut socket: WebSocket,
    mut live: Live,
    s: Served,
    peer: SocketAddr,
    mut authorised: bool,
) {
    tracing::debug!("web view: {peer} connected");
    let mut every = interval(DEFAULT_RATE_HZ);
    let mut sent_waypoints = false;
    // Bad messages are logged once per connection, then counted (a page cannot flood the log).
    let mut bad = 0u64;
    let mut note_bad = |what: &str| {
        bad += 1;
        if bad == 1 {
            tracing::warn!("web view: {peer}: {what} (further ones are counted)");
        }
    };
    loop {
        tokio::select! {
            msg = socket.recv() => match msg {
                Some(Ok(Message::Text(t))) => match serde_json::from_str::<Ask>(&t) {
                    Ok(Ask::Token { token }) => {
                        authorised = s.guard.authorised(Some(&token));
                        if !authorised {
                            note_bad("sent a wrong token");
                        }
                        let answer = serde_json::json!({
                            "auth": if authorised { "OK" } else { "UNAUTHORIZED" }
                        });
                        if !send(&mut socket, &answer.to_string(), peer).await {
                            break;
                        }
                    }
                    Ok(Ask::Rate { rate_hz }) if rate_hz.is_finite() => {
                        every = interval(rate_hz.clamp(*RATES_HZ.start(), *RATES_HZ.end()));
                    }
                    Ok(Ask::Rate { .. }) => note_bad("asked for a rate that is not finite; ignored"),
                    Ok(Ask::Command(c)) => {
                        let answer = if authorised || live.control.is_none() {
                            control::answer(&live, &c, peer).await
                        } else {
                            note_bad("sent a command without the token; UNAUTHORIZED");
                            control::refused(&c, "UNAUTHORIZED")
                        };
                        if !send(&mut socket, &answer, peer).await {
                            break;
                        }
                    }
                    Err(e) => note_bad(&format!("ignored a malformed message: {e}")),
                },
                Some(Ok(Message::Close(_))) | None => break,
                Some(Err(e)) => {
                    note_bad(&format!("closed on a bad frame: {e}"));
                    break;
                }
                Some(Ok(_)) => {} // binary, ping, pong
            },
            _ = every.tick() => {
                let changed = live.waypoints.has_changed().unwrap_or(false);
                if !sent_waypoints || changed {
                    live.waypoints.borrow_and_update();
                    let w = super::cache::render_waypoints(&live);
                    if !send(&mut socket, &w, peer).await {
                        break;
                    }
                    sent_waypoints = true;
                }
                let frame = s.frames.frame(&live).await;
                if !send(&mut socket, &frame, peer).await {
                    break;
                }
            }
        }
    }
    if bad > 1 {
        tracing::warn!("web view: {peer} sent {bad} bad messages in all");
    }
    tracing::debug!("web view: {peer} gone");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asks_parse_as_the_page_sends_them() {
        assert!(matches!(
            serde_json::from_str::<Ask>(r#"{"token":"ab"}"#),
            Ok(Ask::Token { .. })
        ));
        assert!(matches!(
            serde_json::from_str::<Ask>(r#"{"rate_hz":10}"#),
            Ok(Ask::Rate { .. })
        ));
        assert!(matches!(
            serde_json::from_str::<Ask>(r#"{"command":"arm","id":1}"#),
            Ok(Ask::Command(_))
        ));
        assert!(serde_json::from_str::<Ask>(r#"{"token":1}"#).is_err());
        let mut h = HeaderMap::new();
        h.insert("authorization", "Bearer abc".parse().unwrap());
        assert_eq!(bearer(&h).as_deref(), Some("abc"));
    }
}
