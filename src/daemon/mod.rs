//! The daemon: assembles the physics thread, one protocol per vehicle and the transports, runs
//! the event loop ([`hub::Hub`]) and owns shutdown. Sockets are bound by the caller and
//! injected, so tests bind port 0.
//!
//! ```text
//! transports ──Incoming──▶ event loop (protocols) ──Request──▶ physics thread (Stepper)
//!      ▲                        │  ▲                          │
//!      └──── frames (broadcast) ┘  └── Status (watch), FlightEvent (mpsc) ──┘
//! ```

pub mod config;
pub mod fleet;
pub mod hub;
pub mod physics;
pub mod replay;
pub mod report;
pub mod sandbox;
pub mod view;
pub mod visits;
pub mod waypoints;

use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::{broadcast, mpsc, watch};

pub use config::{DaemonConfig, Limits, SitlSetup, WebSetup, DEFAULT_RECORD_MAX_MB};
pub use fleet::{fleet_params, group_size, groups_needed};
pub use report::{quantile, DriverReport, Report};

use crate::link::clock::TickClock;
use crate::link::wire::broadcast::{Broadcast, CHANNEL_BATCHES};
use crate::link::wire::driver::Driver;
use crate::link::wire::endpoint::Bound;
use crate::link::wire::listeners::Listeners;
use crate::link::wire::routes::Routes;
use crate::link::wire::signing::Signer;
use crate::link::wire::transport::{LinkStats, Wiring};
use crate::model::Params;
use crate::record::journal;
use crate::record::journal_writer::JournalWriter;
use crate::record::recorder::Recorder;
use crate::sim::journal::PortJournal;
use crate::sim::port::Pacing;
use hub::Hub;

/// Why the daemon could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The preloaded mission cannot be flown.
    #[error("mission for system {sysid}: {source}")]
    Mission {
        /// The vehicle.
        sysid: u8,
        /// Why.
        source: crate::link::mission::items::ItemError,
    },
    /// A thread (physics, telemetry clock) could not be started.
    #[error("cannot start a thread: {0}")]
    Thread(#[source] std::io::Error),
    /// The fleet does not fit the endpoint groups given.
    #[error("fleet: {vehicles} vehicles from system id {sysid} need {need} endpoint groups of {per} (MAVLink system ids are 8 bits), but {given} were given")]
    Fleet {
        /// Vehicles asked for.
        vehicles: usize,
        /// The first system id.
        sysid: u8,
        /// Groups needed.
        need: usize,
        /// Vehicles per group.
        per: usize,
        /// Groups given.
        given: usize,
    },
    /// The record file could not be created.
    #[error("record {path}: {source}")]
    Record {
        /// File.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
}

/// The `.tlog` `cfg` asks for, created (or none), and beside it the replay journal (not with
/// SITL pairing: the autopilot's servo packets are not recorded), its times from `epoch`.
fn open_record(
    cfg: &DaemonConfig,
    per: usize,
    epoch: Instant,
) -> Result<(Option<Recorder>, Option<Arc<JournalWriter>>), DaemonError> {
    let Some(path) = &cfg.record else {
        return Ok((None, None));
    };
    let err = |p: &std::path::Path| {
        let path = p.display().to_string();
        move |source| DaemonError::Record { path, source }
    };
    let max = cfg.limits.record_max_bytes;
    let r = Recorder::create(path, max).map_err(err(path))?;
    if cfg.sitl.is_some() {
        tracing::info!("recording {}; with SITL pairing it cannot be replayed (the autopilot's servo packets are not in it)", path.display());
        return Ok((Some(r), None));
    }
    let jpath = journal::path_for(path);
    let header = serde_json::to_string(&replay::session::Session::of(cfg, per)).unwrap_or_default();
    let j = JournalWriter::create(&jpath, max, epoch, header).map_err(err(&jpath))?;
    Ok((Some(r), Some(Arc::new(j))))
}

/// Transports of every endpoint group: their tasks, each group's outbound channel, and each
/// transport's description, group and own counters.
struct Transports {
    tasks: Vec<tokio::task::JoinHandle<()>>,
    outs: Vec<broadcast::Sender<Arc<Broadcast>>>,
    /// Each group's open links.
    listeners: Vec<Arc<Listeners>>,
    drivers: Vec<(String, usize, Arc<LinkStats>)>,
}

/// Starts the transports of every endpoint group, each group with its own outbound channel
/// and group number in place of `template`'s, each transport with counters of its own.
fn spawn_transports(groups: impl Iterator<Item = Vec<Bound>>, template: Wiring) -> Transports {
    let mut t = Transports {
        tasks: Vec::new(),
        outs: Vec::new(),
        listeners: Vec::new(),
        drivers: Vec::new(),
    };
    for (group, endpoints) in groups.enumerate() {
        let (out_tx, _) = broadcast::channel(CHANNEL_BATCHES);
        let listeners = Arc::new(Listeners::default());
        for b in endpoints {
            let stats = Arc::new(LinkStats::default());
            let wiring = Wiring {
                outbound: out_tx.clone(),
                listeners: listeners.clone(),
                group,
                stats: stats.clone(),
                ..template.clone()
            };
            let what = b.describe();
            tracing::debug!("group {group}: serving {what}");
            t.drivers.push((what, group, stats));
            t.tasks.push(tokio::spawn(b.serve(wiring)));
        }
        t.outs.push(out_tx);
        t.listeners.push(listeners);
    }
    t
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
    mut cfg: DaemonConfig,
    groups: Vec<Vec<Bound>>,
    shutdown: impl Future<Output = ()>,
) -> Result<Report, DaemonError> {
    let shape = fleet::Shape::of(&cfg, groups.len())?;
    let params: Vec<Params> = (0..shape.vehicles)
        .map(|i| fleet_params(&cfg.params, i))
        .collect();
    let epoch = Instant::now();
    let (tlog, journal) = open_record(&cfg, shape.per, epoch)?;
    let port_journal = journal.clone().map(|j| j as Arc<dyn PortJournal>);
    let (req_tx, req_rx) = std::sync::mpsc::channel();
    let (ev_tx, mut ev_rx) = mpsc::unbounded_channel();
    let stop = Arc::new(AtomicBool::new(false));
    // Lock-step SITL follows the autopilot's clock: no real-time pace to warn about.
    let pacing = if cfg.sitl.is_some() {
        Pacing::Fast
    } else {
        cfg.pacing
    };
    let sitl = cfg.sitl.take();
    let (physics, status_rx) = physics::spawn(
        params.clone(),
        cfg.pacing,
        sitl,
        req_rx,
        ev_tx,
        stop.clone(),
        port_journal.clone(),
    )?;
    let signer = cfg
        .signing
        .as_ref()
        .map(|s| Arc::new(Signer::new(&s.key, 0, s.allow_unsigned_read)));
    let protos = fleet::protocols(
        &cfg,
        &params,
        shape.per,
        &req_tx,
        &status_rx,
        signer.as_ref(),
        epoch,
        port_journal.as_ref(),
    )?;

    let (in_tx, mut in_rx) = mpsc::channel(4096);
    let (sd_tx, sd_rx) = watch::channel(false);
    let routes = Arc::new(Routes::default());
    let template = Wiring {
        inbound: in_tx,
        outbound: broadcast::channel(1).0, // replaced per group
        shutdown: sd_rx.clone(),
        stats: Arc::new(LinkStats::default()), // replaced per transport
        signer: signer.clone(),
        group: 0,
        routes: routes.clone(),
        max_udp_peers: cfg.limits.max_udp_peers,
        listeners: Arc::new(Listeners::default()), // replaced per group
    };
    let groups = groups.into_iter().take(shape.groups);
    let transports = spawn_transports(groups, template);
    let web = cfg.web.take().map(|w| {
        let j = port_journal.as_ref();
        view::spawn(w, &params, &protos, &req_tx, &status_rx, sd_rx, j)
    });
    drop(req_tx);
    let mut hub = Hub::new(
        protos,
        transports.outs.clone(),
        routes,
        tlog,
        shape.per,
        cfg.identity.sysid,
        signer,
        pacing,
        epoch,
    );
    hub.journal = journal;
    hub.listeners = transports.listeners.clone();
    hub.waypoints = web.map(|w| w.1);
    hub.update_view();

    let start = Instant::now();
    event_loop(&mut hub, &mut in_rx, &mut ev_rx, shutdown).await?;
    shut_down(hub, physics, ev_rx, stop, sd_tx, transports, start).await
}

/// Waits for the next event and hands it to the hub, until `shutdown` resolves.
async fn event_loop(
    hub: &mut Hub,
    in_rx: &mut mpsc::Receiver<crate::link::wire::transport::Incoming>,
    ev_rx: &mut mpsc::UnboundedReceiver<(usize, crate::sim::flight::FlightEvent)>,
    shutdown: impl Future<Output = ()>,
) -> Result<(), DaemonError> {
    tokio::pin!(shutdown);
    let mut flush = tokio::time::interval(crate::record::tlog::FLUSH_EVERY);
    flush.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut clock = TickClock::start().map_err(DaemonError::Thread)?;
    loop {
        let due = hub.next_due();
        clock.arm(due);
        tokio::select! {
            _ = &mut shutdown => return Ok(()),
            Some(inc) = in_rx.recv() => {
                hub.on_incoming(inc, Instant::now()).await;
                hub.update_view();
            }
            Some((i, ev)) = ev_rx.recv() => hub.on_event(i, ev),
            _ = clock.ticked() => {
                clock.consumed();
                hub.on_tick(Instant::now());
            }
            // The tlog is flushed on a clock of its own, whatever the traffic.
            _ = flush.tick(), if hub.tlog.is_some() => hub.on_record_timer(Instant::now()),
            // A fallback should a wake-up from the clock thread ever be missed.
            _ = tokio::time::sleep_until((due + Duration::from_millis(20)).into()) => {
                clock.consumed();
                hub.on_tick(Instant::now());
            }
        }
        hub.send_frames();
    }
}

/// Stops the physics, sends the last events and queued frames, closes the record, stops the
/// transports, and reports.
async fn shut_down(
    mut hub: Hub,
    physics: physics::PhysicsThread,
    mut ev_rx: mpsc::UnboundedReceiver<(usize, crate::sim::flight::FlightEvent)>,
    stop: Arc<AtomicBool>,
    sd_tx: watch::Sender<bool>,
    transports: Transports,
    start: Instant,
) -> Result<Report, DaemonError> {
    stop.store(true, Ordering::Relaxed);
    let sitl = tokio::task::spawn_blocking(move || physics.join().ok().flatten())
        .await
        .ok()
        .flatten();
    while let Ok((i, ev)) = ev_rx.try_recv() {
        hub.on_event(i, ev);
    }
    hub.send_frames();
    if let Some(t) = hub.tlog.as_mut() {
        if let Err(e) = t.finish() {
            tracing::error!("tlog: {e}");
        }
    }
    if let Some(Err(e)) = hub.journal.as_ref().map(|j| j.finish()) {
        tracing::error!("replay journal: {e}");
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let _ = sd_tx.send(true);
    for t in transports.tasks {
        let _ = tokio::time::timeout(Duration::from_secs(2), t).await;
    }
    let link_queue_drops = hub.routes.dropped.load(Ordering::Relaxed);
    let proto = &mut hub.protos[0];
    Ok(Report::collect(report::Inputs {
        status: proto.status(),
        wall_s: start.elapsed().as_secs_f64(),
        drivers: &transports.drivers,
        refusals: &hub.refusals,
        link_queue_drops,
        commands_acked: proto.commands_acked,
        lateness: proto.emitter.lateness.as_deref(),
        sitl,
    }))
}
