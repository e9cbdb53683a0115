//! The view in the browser: an HTTP server (axum) that serves one page, embedded in the binary
//! (`page.html`: Canvas 2D, no libraries, works offline), and streams the vehicles' state to it
//! over a WebSocket at the rate the page asks for (default 30 Hz, at most 60).
//!
//! The state comes from the same `watch` snapshots the MAVLink side reads: the physics never
//! waits for a browser. Each connection has its own task; a send that takes longer than
//! [`SEND_DEADLINE`] (a browser that does not read) ends that connection, and a slow one only
//! skips frames. The view is read-only unless the daemon runs with `--web-control`: then the
//! page may arm, disarm, change mode and take off ([`control`]).
//!
//! `coaxsim view DIR` serves the same page for recorded telemetry CSVs ([`replay`]).

pub mod control;
pub mod frame;
pub mod replay;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{ConnectInfo, State};
use axum::http::header;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::watch;

use crate::sim::port::Fleet;

/// The page.
pub const PAGE: &str = include_str!("page.html");

/// Longest a WebSocket send may take before the connection is dropped.
pub const SEND_DEADLINE: Duration = Duration::from_secs(5);

/// Frame rates a page may ask for, Hz.
pub const RATES_HZ: std::ops::RangeInclusive<f64> = 1.0..=60.0;

/// Default frame rate, Hz.
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// What the live view shows.
#[derive(Clone)]
pub struct Live {
    /// Every vehicle's status (the physics' own snapshots).
    pub status: watch::Receiver<Fleet>,
    /// System id of each vehicle.
    pub sysids: Vec<u8>,
    /// Each vehicle's home from the scene's origin (the first vehicle's home), NED m.
    pub offsets: Vec<[f64; 3]>,
    /// Each vehicle's mission waypoints (NED from its home, m), republished when one changes.
    pub waypoints: watch::Receiver<Arc<Vec<Vec<[f64; 3]>>>>,
    /// Each vehicle's physics, when the page may command it (`--web-control`).
    pub control: Option<Arc<Vec<crate::link::physics::Physics>>>,
}

/// What the server serves: the live daemon, or a recorded replay.
#[derive(Clone)]
pub enum Source {
    /// The running daemon.
    Live(Live),
    /// Recorded telemetry, as `/replay.json` serves it.
    Replay(Arc<String>),
}

/// Serves the page on `listener` until `shutdown` resolves.
pub async fn serve(
    listener: std::net::TcpListener,
    source: Source,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    listener.set_nonblocking(true)?;
    let listener = tokio::net::TcpListener::from_std(listener)?;
    let app = Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/config.json", get(config))
        .route("/replay.json", get(replay_json))
        .route("/ws", get(upgrade))
        .with_state(source);
    axum::serve(
        listener,
        app.into_make_service_with_connect_info::<SocketAddr>(),
    )
    .with_graceful_shutdown(shutdown)
    .await
}

async fn config(State(s): State<Source>) -> Response {
    let body = match &s {
        Source::Live(l) => serde_json::json!({
            "mode": "live",
            "vehicles": l.sysids.len(),
            "control": l.control.is_some(),
        }),
        Source::Replay(_) => serde_json::json!({"mode": "replay"}),
    };
    (
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

async fn replay_json(State(s): State<Source>) -> Response {
    match s {
        Source::Replay(json) => (
            [(header::CONTENT_TYPE, "application/json")],
            json.to_string(),
        )
            .into_response(),
        Source::Live(_) => (axum::http::StatusCode::NOT_FOUND, "live view").into_response(),
    }
}

async fn upgrade(
    ws: WebSocketUpgrade,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    State(s): State<Source>,
) -> Response {
    match s {
        Source::Live(live) => ws.on_upgrade(move |socket| stream(socket, live, peer)),
        Source::Replay(_) => (axum::http::StatusCode::NOT_FOUND, "replay").into_response(),
    }
}

/// What a page may send: the frame rate it wants, or (with `--web-control`) a command.
#[derive(Debug, serde::Deserialize)]
#[serde(untagged, deny_unknown_fields)]
enum Ask {
    /// `{"rate_hz": 30}`.
    Rate {
        /// Frames per second.
        rate_hz: f64,
    },
    /// A command for one vehicle (see [`control::Command`]).
    Command(control::Command),
}

/// Streams frames to one page until it goes away, stops reading, or the daemon stops.
async fn stream(mut socket: WebSocket, mut live: Live, peer: SocketAddr) {
    tracing::debug!("web view: {peer} connected");
    let mut every = tokio::time::interval(Duration::from_secs_f64(1.0 / DEFAULT_RATE_HZ));
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut sent_waypoints = false;
    // Bad messages are logged once per connection, then counted (a page cannot flood the log).
    let mut bad = 0u64;
    loop {
        tokio::select! {
            msg = socket.recv() => match msg {
                Some(Ok(Message::Text(t))) => match serde_json::from_str::<Ask>(&t) {
                    Ok(Ask::Rate { rate_hz }) if rate_hz.is_finite() => {
                        let hz = rate_hz.clamp(*RATES_HZ.start(), *RATES_HZ.end());
                        every = tokio::time::interval(Duration::from_secs_f64(1.0 / hz));
                        every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
                    }
                    Ok(Ask::Rate { .. }) => {
                        bad += 1;
                        if bad == 1 {
                            tracing::warn!("web view: {peer} asked for a rate that is not finite; ignored");
                        }
                    }
                    Ok(Ask::Command(c)) => {
                        let answer = control::answer(&live, &c, peer).await;
                        if socket.send(Message::Text(answer.into())).await.is_err() {
                            break;
                        }
                    }
                    Err(e) => {
                        bad += 1;
                        if bad == 1 {
                            tracing::warn!("web view: ignored a malformed message from {peer}: {e} (further ones are counted)");
                        }
                    }
                },
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => {} // binary, ping, pong
            },
            _ = every.tick() => {
                let changed = live.waypoints.has_changed().unwrap_or(false);
                let with_waypoints = !sent_waypoints || changed;
                let text = render(&live, with_waypoints);
                sent_waypoints = true;
                if changed {
                    live.waypoints.borrow_and_update();
                }
                match tokio::time::timeout(SEND_DEADLINE, socket.send(Message::Text(text.into()))).await {
                    Ok(Ok(())) => {}
                    Ok(Err(_)) => break,
                    Err(_) => {
                        tracing::warn!("web view: {peer} has not read for {} s; disconnected", SEND_DEADLINE.as_secs());
                        break;
                    }
                }
            }
        }
    }
    if bad > 1 {
        tracing::warn!("web view: {peer} sent {bad} malformed messages in all");
    }
    tracing::debug!("web view: {peer} gone");
}

/// One frame of every vehicle, as JSON (with the waypoints when asked).
pub fn render(live: &Live, with_waypoints: bool) -> String {
    let fleet = live.status.borrow().clone();
    let wps = live.waypoints.borrow().clone();
    let vehicles: Vec<frame::VehicleFrame> = fleet
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let off = live.offsets.get(i).copied().unwrap_or([0.0; 3]);
            let id = live.sysids.get(i).copied().unwrap_or(0);
            let mut v = frame::vehicle(id, s, off);
            if with_waypoints {
                let shift = |p: &[f64; 3]| [p[0] + off[0], p[1] + off[1], p[2] + off[2]];
                v.waypoints = Some(
                    wps.get(i)
                        .map_or_else(Vec::new, |w| w.iter().map(shift).collect()),
                );
            }
            v
        })
        .collect();
    serde_json::to_string(&frame::Frame {
        vehicles: &vehicles,
    })
    .unwrap_or_else(|_| "{\"vehicles\":[]}".to_string())
}
