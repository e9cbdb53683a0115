//! The view in the browser: an HTTP server (axum) that serves one page, embedded in the binary
//! (`page.html`: Canvas 2D, no libraries, works offline), and streams the vehicles' state to it
//! over a WebSocket at the rate the page asks for (default 30 Hz, at most 60).
//!
//! The state comes from the same `watch` snapshots the MAVLink side reads: the physics never
//! waits for a browser. Each connection has its own task ([`session`]); a send that takes longer
//! than [`SEND_DEADLINE`] (a browser that does not read) ends that connection, and a slow one
//! only skips frames. The state frame is serialised once per tick for all pages ([`cache`]).
//! The view is read-only unless the daemon runs with `--web-control`: then the page may arm,
//! disarm, change mode and take off ([`control`]).
//!
//! Every request passes [`guard`] first (Host and Origin, so other sites and DNS rebinding get
//! 403), and every response carries a Content-Security-Policy that allows only the page's own
//! script and its WebSocket, `frame-ancestors 'none'`, `nosniff` and `no-referrer`.
//!
//! `coaxsim view DIR` serves the same page for recorded telemetry CSVs ([`replay`]).

pub mod cache;
pub mod control;
pub mod frame;
pub mod guard;
pub mod replay;
pub mod session;

use std::net::SocketAddr;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::watch;

use crate::sim::port::Fleet;

/// The page.
pub const PAGE: &str = include_str!("page.html");

/// The page's script (served as `/page.js`: the CSP allows no inline script).
pub const SCRIPT: &str = concat!(include_str!("page.js"), include_str!("page_replay.js"));

/// The page's style sheet (`/page.css`).
pub const STYLE: &str = include_str!("page.css");

/// Longest a WebSocket send may take before the connection is dropped.
pub const SEND_DEADLINE: Duration = Duration::from_secs(5);

/// Frame rates a page may ask for, Hz.
pub const RATES_HZ: std::ops::RangeInclusive<f64> = 1.0..=60.0;

/// Default frame rate, Hz.
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// Default most pages open at once (`--web-max-pages`).
pub const DEFAULT_MAX_PAGES: usize = 32;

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
    pub control: Option<Arc<Vec<crate::link::vehicle::physics::Physics>>>,
}

/// What the server serves: the live daemon, or a recorded replay.
#[derive(Clone)]
pub enum Source {
    /// The running daemon.
    Live(Live),
    /// Recorded telemetry, as `/replay.json` serves it.
    Replay(Arc<String>),
}

/// Who may use the view, beyond its own address (see [`guard`]).
#[derive(Debug, Clone)]
pub struct Access {
    /// Host names accepted besides IP addresses and `localhost` (`--web-allow-host`).
    pub allow_hosts: Vec<String>,
    /// Origins accepted besides the view's own (`--web-allow-origin`), `scheme://host[:port]`.
    pub allow_origins: Vec<String>,
    /// The token control needs (None: none needed).
    pub token: Option<String>,
    /// Most pages open at once.
    pub max_pages: usize,
}

impl Default for Access {
    fn default() -> Self {
        Access {
            allow_hosts: Vec::new(),
            allow_origins: Vec::new(),
            token: None,
            max_pages: DEFAULT_MAX_PAGES,
        }
    }
}

/// What every handler shares.
#[derive(Clone)]
pub struct Served {
    /// Live or replay.
    pub source: Source,
    /// The Host, Origin and token checks.
    pub guard: Arc<guard::Guard>,
    /// One permit per open page.
    pub pages: Arc<tokio::sync::Semaphore>,
    /// `Access::max_pages`.
    pub max_pages: usize,
    /// Pages refused for want of a permit.
    pub pages_refused: Arc<AtomicU64>,
    /// The frame of the current tick.
    pub frames: Arc<cache::FrameCache>,
}

/// Serves the page on `listener` until `shutdown` resolves.
pub async fn serve(
    listener: std::net::TcpListener,
    source: Source,
    access: Access,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    listener.set_nonblocking(true)?;
    let bound = listener.local_addr()?;
    let listener = tokio::net::TcpListener::from_std(listener)?;
    let app = router(Served::new(source, access, bound));
    axum::serve(
        listener,
        app.into_make_service_with_connect_info::<SocketAddr>(),
    )
    .with_graceful_shutdown(shutdown)
    .await
}

impl Served {
    /// What the view bound to `bound` serves from `source`, for `access`.
    pub fn new(source: Source, access: Access, bound: SocketAddr) -> Served {
        Served {
            source,
            guard: Arc::new(guard::Guard::new(
                bound,
                access.allow_hosts,
                access.allow_origins,
                access.token,
            )),
            pages: Arc::new(tokio::sync::Semaphore::new(access.max_pages)),
            max_pages: access.max_pages,
            pages_refused: Arc::new(AtomicU64::new(0)),
            frames: Arc::new(cache::FrameCache::default()),
        }
    }
}

/// Every route of the view behind the guard (the peer's address comes from the
/// `ConnectInfo<SocketAddr>` the server puts on each request).
pub fn router(served: Served) -> Router {
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route(
            "/page.js",
            get(|| async { asset("text/javascript; charset=utf-8", SCRIPT) }),
        )
        .route(
            "/page.css",
            get(|| async { asset("text/css; charset=utf-8", STYLE) }),
        )
        .route("/config.json", get(config))
        .route("/replay.json", get(replay_json))
        .route("/ws", get(session::upgrade))
        .layer(axum::middleware::from_fn_with_state(
            served.clone(),
            checked,
        ))
        .with_state(served)
}

fn asset(kind: &'static str, body: &'static str) -> Response {
    ([(header::CONTENT_TYPE, kind)], body).into_response()
}

/// Refuses a request whose Host or Origin is not the view's (403, logged once per peer), and
/// adds the security headers to every answer.
async fn checked(State(s): State<Served>, req: Request, next: Next) -> Response {
    let (host, origin) = (
        header_text(req.headers(), header::HOST),
        header_text(req.headers(), header::ORIGIN),
    );
    let peer = req
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map_or(([0, 0, 0, 0], 0).into(), |c| c.0);
    let mut res = match s.guard.check(host.as_deref(), origin.as_deref()) {
        Ok(()) => next.run(req).await,
        Err(why) => {
            s.guard.log_refusal(peer, &why);
            (StatusCode::FORBIDDEN, format!("coaxsim view: {why}\n")).into_response()
        }
    };
    let h = res.headers_mut();
    let own = host.unwrap_or_default();
    if let Ok(v) = HeaderValue::from_str(&guard::csp(&own)) {
        h.insert(header::CONTENT_SECURITY_POLICY, v);
    }
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    res
}

fn header_text(h: &axum::http::HeaderMap, name: header::HeaderName) -> Option<String> {
    h.get(name)?.to_str().ok().map(str::to_string)
}

async fn config(State(s): State<Served>) -> Response {
    let body = match &s.source {
        Source::Live(l) => serde_json::json!({
            "mode": "live",
            "vehicles": l.sysids.len(),
            "control": l.control.is_some(),
            "token_needed": l.control.is_some() && s.guard.token.is_some(),
        }),
        Source::Replay(_) => serde_json::json!({"mode": "replay"}),
    };
    (
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

async fn replay_json(State(s): State<Served>) -> Response {
    match &s.source {
        Source::Replay(json) => (
            [(header::CONTENT_TYPE, "application/json")],
            json.to_string(),
        )
            .into_response(),
        Source::Live(_) => (StatusCode::NOT_FOUND, "live view").into_response(),
    }
}
