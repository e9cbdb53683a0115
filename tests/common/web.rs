//! The view in the browser for integration tests: a daemon with the view on a free loopback
//! port, HTTP requests and WebSocket pages over real sockets.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use coaxsim::daemon::{self, DaemonConfig, Report};
use coaxsim::link::wire::endpoint::{bind, Endpoint};
use coaxsim::model::Params;
use coaxsim::sim::port::Pacing;
use coaxsim::web::Access;
use tungstenite::{connect, Message};

/// A daemon of `vehicles` in real time with the view on a free port.
pub struct Served {
    /// The view's address.
    pub web: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<thread::JoinHandle<Report>>,
}

impl Served {
    pub fn start(vehicles: usize) -> Served {
        Served::start_with(vehicles, false)
    }

    pub fn start_with(vehicles: usize, control: bool) -> Served {
        Served::start_access(vehicles, control, Access::default())
    }

    /// With the view's access set (token, allowed hosts and origins, most pages).
    pub fn start_access(vehicles: usize, control: bool, access: Access) -> Served {
        let web = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = web.local_addr().unwrap();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let (ready_tx, ready_rx) = mpsc::channel();
        let thread = thread::spawn(move || {
            let rt = super::runtime();
            rt.block_on(async move {
                let tcp = bind(Endpoint::TcpIn("127.0.0.1:0".parse().unwrap()))
                    .await
                    .unwrap();
                ready_tx.send(()).unwrap();
                let cfg = DaemonConfig {
                    vehicles,
                    web: Some(daemon::WebSetup {
                        listener: web,
                        control,
                        access,
                    }),
                    ..DaemonConfig::new(Params::default(), Pacing::Speedup(1.0))
                };
                daemon::run(cfg, vec![tcp], async move {
                    let _ = stop_rx.await;
                })
                .await
                .unwrap()
            })
        });
        ready_rx.recv_timeout(Duration::from_secs(10)).unwrap();
        Served {
            web: addr,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    pub fn stop(mut self) -> Report {
        let _ = self.stop.take().unwrap().send(());
        self.thread.take().unwrap().join().unwrap()
    }
}

/// GET `path`: status code and body.
pub fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    let (code, _, body) = request(addr, path, &[("Host", &addr.to_string())]);
    (code, body)
}

/// GET `path` with `headers`: status code, the headers (names lower case) and body.
pub fn request(addr: SocketAddr, path: &str, headers: &[(&str, &str)]) -> (u16, String, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut req = format!("GET {path} HTTP/1.1\r\n");
    for (k, v) in headers {
        req += &format!("{k}: {v}\r\n");
    }
    req += "Connection: close\r\n\r\n";
    s.write_all(req.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let code = out[9..12].parse().unwrap();
    let (head, body) = out.split_once("\r\n\r\n").unwrap_or((&out, ""));
    (code, head.to_ascii_lowercase(), body.to_string())
}

pub type Ws = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

pub fn ws(addr: SocketAddr) -> Ws {
    let (mut w, _) = connect(format!("ws://{addr}/ws")).expect("WebSocket");
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = w.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    }
    w
}

/// State frames received on `w` over `secs`, and the last one (other messages skipped).
pub fn frames(w: &mut Ws, secs: f64) -> (usize, serde_json::Value) {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let (mut n, mut last) = (0, serde_json::Value::Null);
    while Instant::now() < end {
        if let Ok(Message::Text(t)) = w.read() {
            let v: serde_json::Value = serde_json::from_str(&t).expect("frames are JSON");
            if v.get("vehicles").is_some() {
                last = v;
                n += 1;
            }
        }
    }
    (n, last)
}

/// Sends `cmd` and returns the answer's `result` (frames in between are skipped).
pub fn command(w: &mut Ws, cmd: &str) -> String {
    w.send(Message::Text(cmd.into())).unwrap();
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        if let Ok(Message::Text(t)) = w.read() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if let Some(r) = v.get("result") {
                return r.as_str().unwrap().to_string();
            }
        }
    }
    panic!("no answer to {cmd}");
}
