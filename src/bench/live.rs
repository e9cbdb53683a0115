//! The live part of `coaxsim bench`: a daemon on loopback measured from `mavlink`-crate clients
//! (telemetry jitter, command latency, fleets that hold real time, memory).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Result;
use coaxsim::daemon::{self, quantile, DaemonConfig, Report};
use coaxsim::link::wire::endpoint::{bind, Endpoint};
use coaxsim::model::Params;
use coaxsim::sim::port::Pacing;
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavConnection, MavHeader};
use serde_json::json;

use super::read_timeout::timed_out;

/// The client's header.
const CLIENT: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

/// A COMMAND_LONG to system `sys`, component 1, with its first two parameters.
fn command(sys: u8, command: MavCmd, p1: f32, p2: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p1,
        param2: p2,
        param3: 0.0,
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command,
        target_system: sys,
        target_component: 1,
        confirmation: 0,
    })
}

/// Asks systems 1..=`members` on `conn` for ATTITUDE (id 30) at 50 Hz.
fn attitude_at_50hz<C: MavConnection<MavMessage>>(conn: &C, members: usize) -> Result<()> {
    for sys in 1..=members {
        let sys = u8::try_from(sys)?;
        conn.send(
            &CLIENT,
            &command(sys, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 30.0, 20_000.0),
        )?;
    }
    Ok(())
}

/// The `q`-quantile of µs samples, in ms.
fn pct(v: &mut [u32], q: f64) -> f64 {
    quantile(v, q) as f64 / 1000.0
}

/// A daemon of `vehicles` on its own thread and runtime, one loopback TCP endpoint per group.
struct LiveDaemon {
    /// Each endpoint group's TCP address.
    addrs: Vec<std::net::SocketAddr>,
    stop: tokio::sync::oneshot::Sender<()>,
    thread: JoinHandle<Result<Report>>,
}

impl LiveDaemon {
    fn start(vehicles: usize) -> Result<LiveDaemon> {
        let (addr_tx, addr_rx) = std::sync::mpsc::channel();
        let (stop, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || -> Result<Report> {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(async move {
                let mut groups = Vec::new();
                let mut addrs = Vec::new();
                for _ in 0..daemon::groups_needed(vehicles, 1) {
                    let tcp = bind(Endpoint::TcpIn("127.0.0.1:0".parse()?)).await?;
                    addrs.push(tcp.local_addr()?);
                    groups.push(vec![tcp]);
                }
                addr_tx.send(addrs)?;
                let cfg = DaemonConfig {
                    vehicles,
                    ..DaemonConfig::new(Params::default(), Pacing::Speedup(1.0))
                };
                Ok(daemon::run_grouped(cfg, groups, async move {
                    let _ = stop_rx.await;
                })
                .await?)
            })
        });
        let addrs = addr_rx.recv_timeout(Duration::from_secs(10))?;
        Ok(LiveDaemon {
            addrs,
            stop,
            thread,
        })
    }

    fn stop(self) -> Result<Report> {
        let _ = self.stop.send(());
        self.thread
            .join()
            .map_err(|_| anyhow::anyhow!("daemon thread panicked"))?
    }
}

/// A client that reads everything of one endpoint group (ATTITUDE asked at 50 Hz of its
/// `members`) until `on` clears; returns (messages, ATTITUDE messages).
fn drain_group(
    addr: std::net::SocketAddr,
    members: usize,
    on: Arc<AtomicBool>,
    counting: Arc<AtomicBool>,
) -> Result<JoinHandle<(u64, u64)>> {
    let c = mavlink::connect::<MavMessage>(&format!("tcpout:{addr}"))?;
    attitude_at_50hz(&c, members)?;
    Ok(std::thread::spawn(move || {
        let (mut got, mut att) = (0u64, 0u64);
        while on.load(Ordering::Relaxed) {
            let counted = u64::from(counting.load(Ordering::Relaxed));
            match c.recv() {
                Ok((_, MavMessage::ATTITUDE(_))) => att += counted,
                Ok(_) => {}
                // The connection's read timeout (no frame for a while, as at the start of a
                // busy fleet) is not the end of the stream.
                Err(e) if timed_out(&e) => continue,
                Err(_) => break,
            }
            got += counted;
        }
        (got, att)
    }))
}

/// What the measuring client on group 0 saw.
#[derive(Default)]
struct Samples {
    /// |ATTITUDE inter-arrival − 20 ms| of system 1, µs.
    jitter_us: Vec<u32>,
    /// COMMAND_LONG → COMMAND_ACK, µs.
    ack_us: Vec<u32>,
    /// Commands whose ACK did not come within [`ACK_TIMEOUT`] (sent again).
    ack_lost: u64,
    /// Messages received.
    received: u64,
    /// ATTITUDE messages received (any system).
    attitudes: u64,
    /// Seconds over which `received` and `attitudes` were counted (after the warm-up).
    counted_s: f64,
}

/// How long a command waits for its ACK before it counts as lost.
const ACK_TIMEOUT: Duration = Duration::from_secs(1);

/// Reads group 0 for `secs` s after a 1 s warm-up, timing system 1's ATTITUDE and a
/// MAV_CMD_REQUEST_MESSAGE every 100 ms.
fn measure<C: MavConnection<MavMessage>>(
    conn: &C,
    secs: f64,
    counting: &AtomicBool,
) -> Result<Samples> {
    let mut s = Samples::default();
    let start = Instant::now();
    let warmup = Duration::from_secs(1);
    let mut counted_from = None;
    let mut last_att: Option<Instant> = None;
    let mut sent_at: Option<Instant> = None;
    let mut next_cmd = start + warmup;
    while start.elapsed().as_secs_f64() < secs + 1.0 {
        let now = Instant::now();
        if sent_at.is_some_and(|t| now.duration_since(t) > ACK_TIMEOUT) {
            s.ack_lost += 1;
            sent_at = None;
        }
        if sent_at.is_none() && now >= next_cmd {
            conn.send(
                &CLIENT,
                &command(1, MavCmd::MAV_CMD_REQUEST_MESSAGE, 2.0, 0.0),
            )?;
            sent_at = Some(Instant::now());
            next_cmd = now + Duration::from_millis(100);
        }
        if counted_from.is_none() && now.duration_since(start) >= warmup {
            counted_from = Some(now);
            counting.store(true, Ordering::Relaxed);
        }
        let counted = u64::from(counted_from.is_some());
        let got = conn.recv();
        s.received += u64::from(got.is_ok()) * counted;
        match got {
            Ok((h, MavMessage::ATTITUDE(_))) => {
                s.attitudes += counted;
                if h.system_id != 1 {
                    continue;
                }
                let t = Instant::now();
                if let Some(prev) = last_att.filter(|_| t.duration_since(start) > warmup) {
                    let dt = t.duration_since(prev).as_secs_f64();
                    s.jitter_us.push(((dt - 0.020).abs() * 1e6) as u32);
                }
                last_att = Some(t);
            }
            Ok((_, MavMessage::COMMAND_ACK(a))) if a.command == MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                if let Some(sent) = sent_at.take() {
                    s.ack_us.push(sent.elapsed().as_micros() as u32);
                }
            }
            Ok(_) => {}
            Err(e) if timed_out(&e) => {}
            Err(_) => break,
        }
    }
    counting.store(false, Ordering::Relaxed);
    s.counted_s = counted_from.map_or(0.0, |t| t.elapsed().as_secs_f64());
    Ok(s)
}

/// Runs the daemon on loopback for `secs` and measures it from a client.
pub fn live(secs: f64) -> Result<serde_json::Value> {
    live_fleet(secs, 1).map(|(v, _)| v)
}

/// Runs a daemon with `vehicles` vehicles on loopback for `secs`, a client connected to each
/// endpoint group (250 vehicles each) and draining all telemetry; returns the figures (measured
/// on group 0) and the daemon's report.
pub fn live_fleet(secs: f64, vehicles: usize) -> Result<(serde_json::Value, Report)> {
    let d = LiveDaemon::start(vehicles)?;
    let per = daemon::group_size(1);
    let conn = mavlink::connect::<MavMessage>(&format!("tcpout:{}", d.addrs[0]))?;
    attitude_at_50hz(&conn, vehicles.min(per))?;
    // The other groups' telemetry is read too, as ground stations would.
    let on = Arc::new(AtomicBool::new(true));
    // Every client counts over the same window, after the measuring client's warm-up (the
    // fleet's start and the clients' rate requests are not the steady state).
    let counting = Arc::new(AtomicBool::new(false));
    let mut drains = Vec::new();
    for (g, addr) in d.addrs.iter().enumerate().skip(1) {
        let members = per.min(vehicles - g * per);
        drains.push(drain_group(*addr, members, on.clone(), counting.clone())?);
    }
    let mut s = measure(&conn, secs, &counting)?;
    on.store(false, Ordering::Relaxed);
    let wall = s.counted_s.max(1e-9);
    let report = d.stop()?;
    for h in drains {
        let (got, att) = h.join().unwrap_or((0, 0));
        s.received += got;
        s.attitudes += att;
    }
    let fig = json!({
        "daemon_realtime_factor": report.realtime_factor,
        "daemon_overruns": report.overruns,
        "physics_busy_share": report.physics_busy_share,
        "telemetry_lateness_p50_ms": report.telemetry_lateness_p50_ms,
        "telemetry_lateness_p99_ms": report.telemetry_lateness_p99_ms,
        "attitude_jitter_p50_ms": pct(&mut s.jitter_us, 0.5),
        "attitude_jitter_p99_ms": pct(&mut s.jitter_us, 0.99),
        "attitude_samples": s.jitter_us.len(),
        "command_ack_p50_ms": pct(&mut s.ack_us, 0.5),
        "command_ack_p99_ms": pct(&mut s.ack_us, 0.99),
        "command_samples": s.ack_us.len(),
        "command_acks_lost": s.ack_lost,
        "client_msgs_per_s": s.received as f64 / wall,
        "client_attitude_per_s_per_vehicle": s.attitudes as f64 / wall / vehicles as f64,
        "lagged_out": report.lagged_out,
        "stalled_clients": report.stalled_clients,
        "link_queue_drops": report.link_queue_drops,
    });
    Ok((fig, report))
}

/// Whether a live fleet's figures hold real time with its telemetry: 1 kHz physics with no
/// overrun and a real-time factor above 0.97; every vehicle's telemetry (ATTITUDE at 50 Hz, the
/// rest at default rates) delivered to a client on each endpoint group without a frame skipped,
/// at least 95 % of 50 ATTITUDE/s per vehicle arriving, emission lateness p99 < 5 ms.
pub fn holds(fig: &serde_json::Value, r: &Report) -> bool {
    let rate = fig["client_attitude_per_s_per_vehicle"]
        .as_f64()
        .unwrap_or(0.0);
    r.overruns == 0
        && r.realtime_factor > 0.97
        && r.lagged_out == 0
        && rate >= 0.95 * 50.0
        && r.telemetry_lateness_p99_ms < 5.0
}

/// The figures of a 3 s live fleet of `n` if it [`holds`] real time.
fn holds_real_time(n: usize) -> Result<Option<serde_json::Value>> {
    let (fig, r) = live_fleet(3.0, n)?;
    Ok(holds(&fig, &r).then_some(fig))
}

/// The largest fleet (up to the cap, [`coaxsim::model::swarm::MAX_VEHICLES`]) that holds real
/// time, and its figures.
pub fn max_realtime_vehicles() -> Result<(usize, serde_json::Value)> {
    let mut lo = (1, serde_json::Value::Null);
    let mut hi = coaxsim::model::swarm::MAX_VEHICLES;
    if let Some(fig) = holds_real_time(hi)? {
        return Ok((hi, fig));
    }
    while hi - lo.0 > (lo.0 / 10).max(1) {
        let mid = (lo.0 + hi) / 2;
        match holds_real_time(mid)? {
            Some(fig) => lo = (mid, fig),
            None => hi = mid,
        }
    }
    Ok(lo)
}

/// Resident memory of a `coaxsim run --vehicles n` process after 2 s, MB (Linux /proc).
pub fn rss_mb(n: usize) -> Result<Option<f64>> {
    let exe = std::env::current_exe()?;
    let mut child = std::process::Command::new(exe)
        .args([
            "run",
            "--no-default-endpoints",
            "--endpoint",
            "udpin:127.0.0.1:0",
            "--vehicles",
            &n.to_string(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    std::thread::sleep(Duration::from_secs(2));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).ok();
    let _ = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let _ = child.wait();
    Ok(status.and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("VmRSS:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map(|kb| kb / 1024.0)
    }))
}
