//! `coaxsim bench --jitter`: the ATTITUDE stream's regularity as a ground station sees it. A
//! `coaxsim run` daemon in a process of its own, this process its client over TCP or UDP on
//! loopback asking system 1 for ATTITUDE at 50 Hz; |inter-arrival − 20 ms| at p50, p99 and
//! p99.9, with 1 and 250 vehicles, the host idle or one core kept busy by another process.
//! The floor is the same measurement of a plain timer loop (a process that sleeps to absolute
//! 20 ms deadlines and sends one fixed frame each time): what the kernel and the machine allow.

use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use coaxsim::daemon::quantile;
use coaxsim::link::wire::codec::encode;
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavConnection, MavHeader};
use serde_json::{json, Value};

use super::read_timeout::timed_out;
use super::stats::median;

/// The stream's period, µs.
const PERIOD_US: f64 = 20_000.0;

/// Transport of one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// TCP, the daemon listening.
    Tcp,
    /// UDP, the daemon listening.
    Udp,
}

impl Transport {
    fn name(self) -> &'static str {
        match self {
            Transport::Tcp => "tcp",
            Transport::Udp => "udp",
        }
    }
}

/// A child process killed when dropped.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A free loopback port for `t` (bound, read and released; the child binds it next).
fn free_port(t: Transport) -> Result<u16> {
    Ok(match t {
        Transport::Tcp => TcpListener::bind("127.0.0.1:0")?.local_addr()?.port(),
        Transport::Udp => UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port(),
    })
}

/// This executable with `args`, output discarded.
fn spawn_self(args: &[String]) -> Result<Guard> {
    let child = Command::new(std::env::current_exe()?)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .context("starting a coaxsim process")?;
    Ok(Guard(child))
}

/// Connects a `mavlink` client, retrying for 10 s while the child starts.
fn connect(t: Transport, port: u16) -> Result<impl MavConnection<MavMessage>> {
    let addr = format!("127.0.0.1:{port}");
    let deadline = Instant::now() + Duration::from_secs(10);
    // A datagram sent before the child has bound its port is lost, and the client's reads
    // block: wait until the port is taken.
    while t == Transport::Udp && UdpSocket::bind(&addr).is_ok() {
        if Instant::now() > deadline {
            bail!("nothing bound {addr} within 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    loop {
        let c = match t {
            Transport::Tcp => mavlink::connect::<MavMessage>(&format!("tcpout:{addr}")),
            Transport::Udp => mavlink::connect::<MavMessage>(&format!("udpout:{addr}")),
        };
        match c {
            Ok(c) => return Ok(c),
            Err(e) if Instant::now() > deadline => bail!("connecting to {addr}: {e}"),
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// Asks system 1 for ATTITUDE every 20 ms.
fn ask_attitude(c: &impl MavConnection<MavMessage>) -> Result<()> {
    let header = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    c.send(
        &header,
        &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: 30.0,
            param2: PERIOD_US as f32,
            param3: 0.0,
            param4: 0.0,
            param5: 0.0,
            param6: 0.0,
            param7: 0.0,
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        }),
    )?;
    Ok(())
}

/// |inter-arrival − 20 ms| of system 1's ATTITUDE, µs, over `secs` after a 1 s warm-up.
fn attitude_deviations(c: &impl MavConnection<MavMessage>, secs: f64) -> Result<Vec<u32>> {
    let start = Instant::now();
    let warmup = Duration::from_secs(1);
    let mut last: Option<Instant> = None;
    let mut out = Vec::with_capacity((secs * 50.0) as usize + 16);
    let mut asked = Instant::now();
    ask_attitude(c)?;
    while start.elapsed().as_secs_f64() < secs + 1.0 {
        // A UDP request can be lost: ask again while nothing comes.
        if last.is_none() && asked.elapsed() > Duration::from_millis(500) {
            ask_attitude(c)?;
            asked = Instant::now();
        }
        let (h, m) = match c.recv() {
            Ok(got) => got,
            // The socket's read timeout: nothing came yet.
            Err(e) if timed_out(&e) => continue,
            Err(e) => bail!("reading the stream: {e}"),
        };
        if h.system_id != 1 || !matches!(m, MavMessage::ATTITUDE(_)) {
            continue;
        }
        let t = Instant::now();
        if let Some(prev) = last.filter(|_| t.duration_since(start) > warmup) {
            let dt_us = t.duration_since(prev).as_secs_f64() * 1e6;
            out.push((dt_us - PERIOD_US).abs() as u32);
        }
        last = Some(t);
    }
    Ok(out)
}

/// p50, p99 and p99.9 of µs samples, in ms.
fn tails(mut v: Vec<u32>) -> Value {
    let n = v.len();
    let q = |v: &mut Vec<u32>, q: f64| f64::from(quantile(v, q)) / 1000.0;
    json!({
        "p50_ms": q(&mut v, 0.5),
        "p99_ms": q(&mut v, 0.99),
        "p999_ms": q(&mut v, 0.999),
        "max_ms": q(&mut v, 1.0),
        "samples": n,
    })
}

/// One run against a `coaxsim run` of `vehicles`.
fn daemon_run(t: Transport, vehicles: usize, secs: f64) -> Result<Value> {
    let port = free_port(t)?;
    let endpoint = format!("{}in:127.0.0.1:{port}", t.name());
    let _daemon = spawn_self(&[
        "run".into(),
        "--no-default-endpoints".into(),
        "--endpoint".into(),
        endpoint,
        "--vehicles".into(),
        vehicles.to_string(),
    ])?;
    let c = connect(t, port)?;
    Ok(tails(attitude_deviations(&c, secs)?))
}

/// One run against the plain timer loop.
fn floor_run(t: Transport, secs: f64) -> Result<Value> {
    let port = free_port(t)?;
    let _ticker = spawn_self(&[
        "bench".into(),
        "--ticker".into(),
        format!("{}:127.0.0.1:{port}", t.name()),
    ])?;
    let c = connect(t, port)?;
    Ok(tails(attitude_deviations(&c, secs)?))
}

/// The median over runs of each tail figure, with the runs themselves.
fn summarise(runs: Vec<Value>) -> Value {
    let of = |key: &str| median(runs.iter().filter_map(|r| r[key].as_f64()));
    json!({
        "p50_ms": of("p50_ms"),
        "p99_ms": of("p99_ms"),
        "p999_ms": of("p999_ms"),
        "runs": runs,
    })
}

/// What one configuration measures.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Transport.
    pub transport: Transport,
    /// Vehicles in the daemon (None: the plain timer loop).
    pub vehicles: Option<usize>,
    /// Whether another process keeps one core busy meanwhile.
    pub busy: bool,
}

impl Case {
    /// The case's name in the JSON, e.g. `tcp_1_idle`, `udp_floor_busy`.
    pub fn name(&self) -> String {
        let who = self.vehicles.map_or("floor".into(), |n| n.to_string());
        let load = if self.busy { "busy" } else { "idle" };
        format!("{}_{who}_{load}", self.transport.name())
    }

    /// `runs` runs of `secs` s: the medians of their tails and each run's.
    pub fn measure(&self, runs: usize, secs: f64) -> Result<Value> {
        let _burn = if self.busy {
            Some(spawn_self(&["bench".into(), "--burn".into()])?)
        } else {
            None
        };
        let mut out = Vec::new();
        for _ in 0..runs {
            out.push(match self.vehicles {
                Some(n) => daemon_run(self.transport, n, secs)?,
                None => floor_run(self.transport, secs)?,
            });
        }
        Ok(summarise(out))
    }
}

/// Every case: TCP and UDP; 1 vehicle, 250 vehicles and the floor; idle and one core busy.
pub fn all_cases() -> Vec<Case> {
    let mut v = Vec::new();
    for busy in [false, true] {
        for transport in [Transport::Tcp, Transport::Udp] {
            for vehicles in [Some(1), Some(250), None] {
                v.push(Case {
                    transport,
                    vehicles,
                    busy,
                });
            }
        }
    }
    v
}

/// The measurements of `cases`, keyed by name.
pub fn jitter_figures(cases: &[Case], runs: usize, secs: f64) -> Result<Value> {
    let mut out = serde_json::Map::new();
    for c in cases {
        eprintln!("jitter: {} ({runs} x {secs} s)", c.name());
        out.insert(c.name(), c.measure(runs, secs)?);
    }
    Ok(Value::Object(out))
}

/// Keeps one core busy until killed, or until the process that started it is gone (the
/// "busy" cases' load).
pub fn burn() -> Result<()> {
    let parent = std::os::unix::process::parent_id();
    let mut x = 0u64;
    loop {
        for _ in 0..10_000_000 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        if std::os::unix::process::parent_id() != parent {
            return Ok(());
        }
    }
}

/// How long the timer loop waits for its client.
const CLIENT_WAIT: Duration = Duration::from_secs(10);

/// The first connection to `l` within `wait`.
fn accept_within(l: &TcpListener, wait: Duration) -> Result<TcpStream> {
    l.set_nonblocking(true)?;
    let deadline = Instant::now() + wait;
    loop {
        match l.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false)?;
                return Ok(s);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => bail!("no client came: {e}"),
        }
    }
}

/// Sends one frame to the timer loop's client.
type SendFrame = dyn FnMut(&[u8]) -> std::io::Result<()>;

/// The plain timer loop: serves `spec` (`tcp:ADDR` or `udp:ADDR`), sending one fixed ATTITUDE
/// frame at absolute 20 ms deadlines (the thread sleeps to each) to the first client (on UDP,
/// whoever sends the first datagram).
pub fn ticker(spec: &str) -> Result<()> {
    let (kind, addr) = spec
        .split_once(':')
        .context("--ticker tcp:ADDR:PORT or udp:ADDR:PORT")?;
    let addr: SocketAddr = addr.parse().context("--ticker address")?;
    let frame = encode(
        1,
        1,
        0,
        &MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 0,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            rollspeed: 0.0,
            pitchspeed: 0.0,
            yawspeed: 0.0,
        }),
    );
    let mut send: Box<SendFrame> = match kind {
        "tcp" => {
            let mut s = accept_within(&TcpListener::bind(addr)?, CLIENT_WAIT)?;
            s.set_nodelay(true)?;
            Box::new(move |f| s.write_all(f))
        }
        "udp" => {
            let s = UdpSocket::bind(addr)?;
            s.set_read_timeout(Some(CLIENT_WAIT))?;
            let mut b = [0u8; 512];
            let (_, peer) = s.recv_from(&mut b).context("no client came")?;
            Box::new(move |f| s.send_to(f, peer).map(drop))
        }
        k => bail!("--ticker {k}: tcp or udp"),
    };
    let period = Duration::from_micros(PERIOD_US as u64);
    let parent = std::os::unix::process::parent_id();
    let mut next = Instant::now();
    // Until the client goes, or the process that started this one.
    while std::os::unix::process::parent_id() == parent {
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        if send(&frame).is_err() {
            return Ok(()); // the client went
        }
    }
    Ok(())
}
