//! The daemon: wires the physics thread, the protocol task and the transports, and owns
//! shutdown. Sockets are bound by the caller and injected, so tests bind port 0.
//!
//! ```text
//! transports ──Incoming──▶ protocol task ──Request──▶ physics thread (Stepper)
//!      ▲                        │  ▲                          │
//!      └──── frames (broadcast) ┘  └── Status (watch), FlightEvent (mpsc) ──┘
//! ```

use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{MavSeverity, MISSION_ITEM_INT_DATA};
use tokio::sync::{broadcast, mpsc, watch};

use crate::link::clock::TickClock;
use crate::link::driver::Driver;
use crate::link::endpoint::Bound;
use crate::link::modes::Identity;
use crate::link::physics::Physics;
use crate::link::protocol::Protocol;
use crate::link::routes::Routes;
use crate::link::signing::{Signer, SigningSetup};
use crate::link::transport::{self, Dest, LinkStats, Outgoing, Wiring};
use crate::model::swarm::GROUP_VEHICLES;
use crate::model::{Params, Vehicle};
use crate::record::recorder::Recorder;
use crate::sim::geo::Home;
use crate::sim::port::Pacing;
use crate::sim::stepper::Stepper;
use crate::sitl::{server, ChannelMap, Lockstep, LockstepStats, StepSize};

/// Why the daemon could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The preloaded mission cannot be flown.
    #[error("mission: {0}")]
    Mission(String),
    /// The physics thread could not be started.
    #[error("physics thread: {0}")]
    Thread(String),
    /// The fleet does not fit.
    #[error("fleet: {0}")]
    Fleet(String),
    /// The record file could not be created.
    #[error("record {path}: {source}")]
    Record {
        /// File.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
}

/// ArduPilot SITL drives the physics instead of the internal stepper.
#[derive(Debug)]
pub struct SitlSetup {
    /// The bound physics socket (UDP 9002 + 10·instance by default).
    pub socket: std::net::UdpSocket,
    /// PWM channel map.
    pub map: ChannelMap,
    /// Step-size policy.
    pub step: StepSize,
    /// Send `no_time_sync: 1` (SITL then runs as fast as we answer).
    pub no_time_sync: bool,
}

/// What the daemon flies and how.
#[derive(Debug)]
pub struct DaemonConfig {
    /// Vehicle parameters.
    pub params: Params,
    /// Identity on the link.
    pub identity: Identity,
    /// Pacing of the internal stepper (ignored with `sitl`).
    pub pacing: Pacing,
    /// Mission to preload.
    pub mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
    /// Pair with ArduPilot SITL: its servo packets drive the physics.
    pub sitl: Option<SitlSetup>,
    /// Vehicles in the fleet (system ids `identity.sysid` onward; 1 with SITL).
    pub vehicles: usize,
    /// Record every sent and received frame to this `.tlog`.
    pub record: Option<std::path::PathBuf>,
    /// Ground-station link-loss failsafe time, s (0 = off); see [`Protocol::set_failsafe`].
    pub failsafe_s: f64,
    /// MAVLink 2 signing (off when `None`).
    pub signing: Option<SigningSetup>,
    /// Bounds on what peers and records may take.
    pub limits: Limits,
}

/// Bounds on what peers and records may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most peers one UDP socket serves (`--max-udp-peers`).
    pub max_udp_peers: usize,
    /// Largest `.tlog` file, bytes (`--record-max-mb`); recording stops there, said once.
    pub record_max_bytes: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_udp_peers: crate::link::udp::MAX_UDP_PEERS,
            record_max_bytes: DEFAULT_RECORD_MAX_MB * 1_000_000,
        }
    }
}

/// The default cap on a `.tlog`, MB (about 8 hours of one vehicle's default telemetry).
pub const DEFAULT_RECORD_MAX_MB: u64 = 1000;

/// What happened, reported at shutdown.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// sim / wall.
    pub realtime_factor: f64,
    /// Physics steps.
    pub steps: u64,
    /// Times the stepper fell over 0.5 s behind.
    pub overruns: u64,
    /// Frames decoded.
    pub rx_frames: u64,
    /// Bad frames skipped.
    pub bad_frames: u64,
    /// Frames with a valid CRC that the dialect could not represent (unknown enum values);
    /// those the protocol owes an answer were answered.
    pub unparsed_frames: u64,
    /// Inbound frames dropped (protocol busy).
    pub dropped_in: u64,
    /// Outbound frames a slow peer skipped.
    pub lagged_out: u64,
    /// Replies and per-link frames dropped because their own link's queue was full.
    pub link_queue_drops: u64,
    /// TCP clients disconnected for not reading.
    pub stalled_clients: u64,
    /// Commands acknowledged.
    pub commands_acked: u64,
    /// Frames refused by signing: unsigned.
    pub refused_unsigned: u64,
    /// Frames refused by signing: wrong signature.
    pub refused_bad_signature: u64,
    /// Frames refused by signing: replayed (old timestamp).
    pub refused_replayed: u64,
    /// Signed frames refused for a timestamp more than a minute ahead of our clock.
    pub refused_future: u64,
    /// Median lateness of telemetry emissions against their schedule, ms.
    pub telemetry_lateness_p50_ms: f64,
    /// 99th-percentile lateness of telemetry emissions, ms.
    pub telemetry_lateness_p99_ms: f64,
    /// SITL lockstep counters (SITL mode only).
    pub sitl: Option<LockstepStats>,
}

/// The `q`-quantile (0..1) of `v` (sorted in place), or 0 for no samples.
pub fn quantile(v: &mut [u32], q: f64) -> u32 {
    if v.is_empty() {
        return 0;
    }
    v.sort_unstable();
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Appends a frame to the tlog, if recording.
fn record(tlog: &mut Option<Recorder>, frame: &[u8]) {
    if let Some(t) = tlog.as_mut() {
        t.record(frame);
    }
}

/// Starts the transports of every endpoint group, each group with its own outbound channel
/// (sized for its `per` or fewer of the fleet's `n` vehicles) and group number in place of
/// `template`'s; the rest of the wiring is shared. Returns the tasks and the groups' channels.
fn spawn_transports(
    groups: impl Iterator<Item = Vec<Bound>>,
    n: usize,
    per: usize,
    template: Wiring,
) -> (
    Vec<tokio::task::JoinHandle<()>>,
    Vec<broadcast::Sender<Arc<Outgoing>>>,
) {
    let mut tasks = Vec::new();
    let mut outs = Vec::new();
    for (group, endpoints) in groups.enumerate() {
        let members = per.min(n - group * per);
        let (out_tx, _) = broadcast::channel(4096 * members.min(16));
        let wiring = Wiring {
            outbound: out_tx.clone(),
            group,
            ..template.clone()
        };
        for b in endpoints {
            tracing::debug!("group {group}: serving {}", b.describe());
            tasks.push(tokio::spawn(b.serve(wiring.clone())));
        }
        outs.push(out_tx);
    }
    (tasks, outs)
}

/// Sends (and records) what every vehicle has queued: telemetry for every link through its
/// group's channel, replies and per-link telemetry through their link's own queue.
fn send_frames(
    protos: &mut [Protocol],
    outs: &[broadcast::Sender<Arc<Outgoing>>],
    routes: &Routes,
    per: usize,
    tlog: &mut Option<Recorder>,
) {
    for (i, p) in protos.iter_mut().enumerate() {
        for f in p.out.take_frames() {
            record(tlog, &f.frame);
            match f.to {
                Dest::All { .. } => {
                    let _ = outs[i / per].send(Arc::new(f));
                }
                Dest::Peer(a) => {
                    routes.to_peer(a, Arc::new(f.frame));
                }
                Dest::Link(l) => {
                    routes.to_link(l, Arc::new(f.frame));
                }
            }
        }
    }
}

/// The parameters of vehicle `i` of a fleet: vehicle 0 at home, the others where the
/// `[swarm]` layout puts them (by default 3 m apart toward East).
pub fn fleet_params(p: &Params, i: usize) -> Params {
    let mut q = p.clone();
    if i > 0 {
        let (lat, lon, _) = Home::of(p).to_global(p.swarm.offset(i));
        q.simulation.home_lat_deg = lat;
        q.simulation.home_lon_deg = lon;
    }
    q
}

/// Vehicles per endpoint group for a fleet whose first system id is `base_sysid`: 250, or fewer
/// so that no system id passes 254.
pub fn group_size(base_sysid: u8) -> usize {
    GROUP_VEHICLES.min(255usize.saturating_sub(base_sysid.max(1) as usize))
}

/// Endpoint groups a fleet of `n` from system id `base_sysid` needs (vehicle `i` is in group
/// `i / group_size`, with system id `base_sysid + i % group_size`).
pub fn groups_needed(n: usize, base_sysid: u8) -> usize {
    n.max(1).div_ceil(group_size(base_sysid))
}

/// Runs the daemon on already-bound endpoints until `shutdown` resolves; returns a report.
/// Every vehicle is on these endpoints, so the fleet must fit one group (see [`run_grouped`]).
pub async fn run(
    cfg: DaemonConfig,
    endpoints: Vec<Bound>,
    shutdown: impl Future<Output = ()>,
) -> Result<Report, DaemonError> {
    run_grouped(cfg, vec![endpoints], shutdown).await
}

/// Runs the daemon with one set of bound endpoints per group of up to 250 vehicles (see
/// [`groups_needed`]); group `g`'s vehicles are reached, and heard, only through `groups[g]`.
pub async fn run_grouped(
    cfg: DaemonConfig,
    groups: Vec<Vec<Bound>>,
    shutdown: impl Future<Output = ()>,
) -> Result<Report, DaemonError> {
    let n = if cfg.sitl.is_some() {
        1
    } else {
        cfg.vehicles.max(1)
    };
    let per = group_size(cfg.identity.sysid);
    let need = groups_needed(n, cfg.identity.sysid);
    if need > groups.len() {
        return Err(DaemonError::Fleet(format!(
            "{n} vehicles from system id {} need {need} endpoint groups of {per} (MAVLink system ids are 8 bits), but {} were given",
            cfg.identity.sysid,
            groups.len()
        )));
    }
    let params: Vec<Params> = (0..n).map(|i| fleet_params(&cfg.params, i)).collect();
    let mut tlog = match &cfg.record {
        None => None,
        Some(path) => Some(Recorder::create(path, cfg.limits.record_max_bytes).map_err(
            |source| DaemonError::Record {
                path: path.display().to_string(),
                source,
            },
        )?),
    };
    let (req_tx, req_rx) = std::sync::mpsc::channel();
    let (ev_tx, mut ev_rx) = mpsc::unbounded_channel();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let builder = std::thread::Builder::new().name("physics".into());
    // Lock-step SITL follows the autopilot's clock: no real-time pace to warn about.
    let report_pacing = if cfg.sitl.is_some() {
        Pacing::Fast
    } else {
        cfg.pacing
    };
    let (physics, status_rx) = match cfg.sitl {
        None => {
            let (stepper, status_rx) = Stepper::new(params.clone(), cfg.pacing, req_rx, ev_tx);
            let h = builder.spawn(move || {
                stepper.run(|| stop2.load(Ordering::Relaxed));
                None
            });
            (h, status_rx)
        }
        Some(setup) => {
            drop(ev_tx);
            let vehicle = Vehicle::new(cfg.params.clone());
            let ls = Lockstep::new(vehicle, setup.map, setup.step, setup.no_time_sync);
            let (tx, status_rx) = watch::channel(server::initial_status(&ls));
            let sock = setup.socket;
            let fast = setup.no_time_sync;
            let h = builder.spawn(move || {
                // As fast as the autopilot goes: busy-poll for its next packet. At a set pace
                // the packets are far apart, and blocking costs nothing.
                let waiting = server::Waiting {
                    busy_poll: if fast {
                        server::BUSY_POLL
                    } else {
                        Duration::ZERO
                    },
                };
                Some(server::serve_with(
                    sock,
                    ls,
                    req_rx,
                    tx,
                    || stop2.load(Ordering::Relaxed),
                    waiting,
                ))
            });
            (h, status_rx)
        }
    };
    let physics = physics.map_err(|e| DaemonError::Thread(e.to_string()))?;

    let signer = cfg
        .signing
        .as_ref()
        .map(|s| Arc::new(Signer::new(&s.key, 0, s.allow_unsigned_read)));
    let mut protos: Vec<Protocol> = params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let id = Identity {
                sysid: cfg.identity.sysid + (i % per) as u8,
                ..cfg.identity
            };
            let physics = Physics::new(i, req_tx.clone(), status_rx.clone());
            let mut proto = Protocol::new(id, p.clone(), physics, Instant::now());
            proto.set_failsafe(cfg.failsafe_s);
            if let Some(s) = &signer {
                proto.out.set_signer(s.clone());
            }
            proto
        })
        .collect();
    drop(req_tx);
    if let Some(items) = &cfg.mission {
        for proto in protos.iter_mut() {
            let k = proto
                .preload_mission(items.clone())
                .map_err(|e| DaemonError::Mission(e.to_string()))?;
            tracing::debug!("mission preloaded on system {}: {k} items", proto.id.sysid);
        }
    }

    let (in_tx, mut in_rx) = mpsc::channel(4096);
    let (sd_tx, sd_rx) = watch::channel(false);
    let stats = Arc::new(LinkStats::default());
    let routes = Arc::new(Routes::default());
    let template = Wiring {
        inbound: in_tx,
        outbound: broadcast::channel(1).0, // replaced per group
        shutdown: sd_rx,
        stats: stats.clone(),
        signer: signer.clone(),
        group: 0,
        routes: routes.clone(),
        max_udp_peers: cfg.limits.max_udp_peers,
    };
    let (tasks, outs) = spawn_transports(groups.into_iter().take(need), n, per, template);

    let base_sysid = cfg.identity.sysid;
    let start = Instant::now();
    let mut last_report = Instant::now();
    let mut report_sim_t = protos.first().map_or(0.0, |p| p.status().snap.t);
    let mut last_refusal_notice = Instant::now()
        .checked_sub(Duration::from_secs(5))
        .unwrap_or_else(Instant::now);
    let mut refused_told = 0u64;
    let ld = |a: &std::sync::atomic::AtomicU64| a.load(Ordering::Relaxed);
    tokio::pin!(shutdown);
    let mut flush = tokio::time::interval(crate::record::tlog::FLUSH_EVERY);
    flush.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut clock = TickClock::start().map_err(|e| DaemonError::Thread(e.to_string()))?;
    loop {
        let now = Instant::now();
        let due = protos.iter().map(|p| p.next_due(now)).min().unwrap_or(now);
        clock.arm(due);
        let mut run_tick = false;
        tokio::select! {
            _ = &mut shutdown => break,
            Some(inc) = in_rx.recv() => {
                // Refused frames are counted, not recorded: an unauthenticated flood cannot
                // fill the disk.
                if let Some(s) = &signer {
                    if !transport::admitted(s, inc.auth, &inc.body) {
                        stats.refuse(inc.auth);
                        continue;
                    }
                }
                record(&mut tlog, &inc.raw);
                // Route by target system within the group it came through: one vehicle, or all
                // of the group's for broadcasts and heartbeats.
                let first = inc.group * per;
                let members = &mut protos[first..(first + per).min(n)];
                let target = inc.target_system();
                if target == 0 {
                    for p in members.iter_mut() {
                        p.handle(inc.clone(), Instant::now()).await;
                    }
                } else if let Some(p) = (target as usize).checked_sub(base_sysid as usize).and_then(|i| members.get_mut(i)) {
                    p.handle(inc, Instant::now()).await;
                }
            }
            Some((i, ev)) = ev_rx.recv() => {
                if let Some(p) = protos.get_mut(i) {
                    p.on_event(ev);
                }
            }
            _ = clock.ticked() => run_tick = true,
            // The tlog is flushed on a clock of its own, whatever the traffic.
            _ = flush.tick(), if tlog.is_some() => {
                if let Some(t) = tlog.as_mut() {
                    t.tick(Instant::now());
                    for text in t.take_notices() {
                        for p in protos.iter_mut() {
                            p.statustext(MavSeverity::MAV_SEVERITY_ERROR, &text);
                        }
                    }
                }
            }
            // A fallback should a wake-up from the clock thread ever be missed.
            _ = tokio::time::sleep_until((due + Duration::from_millis(20)).into()) => run_tick = true,
        }
        if run_tick {
            clock.consumed();
            let now = Instant::now();
            for p in protos.iter_mut() {
                p.tick(now);
            }
            let refused = stats.refused();
            if refused > refused_told && last_refusal_notice.elapsed() >= Duration::from_secs(5) {
                last_refusal_notice = Instant::now();
                let text = format!("Signing: refused {} frame(s) (unsigned {}, bad signature {}, replayed {}, future {} in all)", refused - refused_told, ld(&stats.refused_unsigned), ld(&stats.refused_bad_signature), ld(&stats.refused_replayed), ld(&stats.refused_future));
                refused_told = refused;
                tracing::warn!("{text}");
                for p in protos.iter_mut() {
                    p.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
                }
            }
            if last_report.elapsed() >= Duration::from_secs(10) {
                let wall = last_report.elapsed().as_secs_f64();
                last_report = Instant::now();
                let s = protos[0].status();
                if let Some(w) = behind_real_time(&report_pacing, s.snap.t - report_sim_t, wall) {
                    tracing::warn!("fell behind real time: {w:.3} of the requested pace over the last {wall:.1} s ({} overrun(s) so far)", s.overruns);
                }
                report_sim_t = s.snap.t;
                for p in protos.iter_mut() {
                    p.forget_closed_links(|l| routes.is_open(l));
                }
                let mode = if s.external {
                    "external (ArduPilot flies it)"
                } else {
                    s.mode.name()
                };
                tracing::info!("t = {:.1} s, real-time factor {:.3}, {} vehicle(s); system {}: mode {mode}, armed {}", s.snap.t, s.realtime_factor, n, base_sysid, s.armed);
            }
        }
        send_frames(&mut protos, &outs, &routes, per, &mut tlog);
    }
    // Shutdown: stop the physics, let transports send what is queued, then stop them.
    stop.store(true, Ordering::Relaxed);
    let sitl_stats = tokio::task::spawn_blocking(move || physics.join().ok().flatten())
        .await
        .ok()
        .flatten();
    while let Ok((i, ev)) = ev_rx.try_recv() {
        if let Some(p) = protos.get_mut(i) {
            p.on_event(ev);
        }
    }
    send_frames(&mut protos, &outs, &routes, per, &mut tlog);
    if let Some(t) = tlog.as_mut() {
        if let Err(e) = t.finish() {
            tracing::error!("tlog: {e}");
        }
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let _ = sd_tx.send(true);
    for t in tasks {
        let _ = tokio::time::timeout(Duration::from_secs(2), t).await;
    }
    let proto = &mut protos[0];
    let wall = start.elapsed().as_secs_f64();
    let s = proto.status();
    Ok(Report {
        sim_time_s: s.snap.t,
        wall_time_s: wall,
        realtime_factor: if wall > 0.0 { s.snap.t / wall } else { 0.0 },
        steps: s.steps,
        overruns: s.overruns,
        rx_frames: ld(&stats.rx_frames),
        bad_frames: ld(&stats.bad_frames),
        unparsed_frames: ld(&stats.unparsed_frames),
        dropped_in: ld(&stats.dropped_in),
        lagged_out: ld(&stats.lagged_out),
        link_queue_drops: ld(&routes.dropped),
        stalled_clients: ld(&stats.stalled_clients),
        commands_acked: proto.commands_acked,
        refused_unsigned: ld(&stats.refused_unsigned),
        refused_bad_signature: ld(&stats.refused_bad_signature),
        refused_replayed: ld(&stats.refused_replayed),
        refused_future: ld(&stats.refused_future),
        telemetry_lateness_p50_ms: quantile(&mut proto.emitter.lateness_us, 0.5) as f64 / 1000.0,
        telemetry_lateness_p99_ms: quantile(&mut proto.emitter.lateness_us, 0.99) as f64 / 1000.0,
        sitl: sitl_stats,
    })
}

/// The fraction of the requested pace achieved over a report window, when it is below 0.95
/// (a warning is due); `None` when on pace or when the pace is not real time (`fast`, SITL).
fn behind_real_time(pacing: &Pacing, sim_s: f64, wall_s: f64) -> Option<f64> {
    match pacing {
        Pacing::Speedup(speed) if wall_s > 0.0 && sim_s > 0.0 => {
            let achieved = sim_s / wall_s / speed;
            (achieved < 0.95).then_some(achieved)
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_below_95_percent_of_the_pace_is_reported() {
        let one = Pacing::Speedup(1.0);
        assert_eq!(behind_real_time(&one, 9.6, 10.0), None);
        let w = behind_real_time(&one, 7.2, 10.0).unwrap();
        assert!((w - 0.72).abs() < 1e-12);
        // At 5x, 40 simulated seconds in 10 s is 0.8 of the pace.
        assert!((behind_real_time(&Pacing::Speedup(5.0), 40.0, 10.0).unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(behind_real_time(&Pacing::Fast, 1.0, 10.0), None);
    }
}
