//! `coaxsim replay FLIGHT.tlog`: a recorded live session flown again in fast time, without
//! sockets, through the daemon's own event loop state ([`Hub`]) and protocols: each event of
//! the journal (`FLIGHT.tlog.journal`, see [`crate::record::journal`]) handed to the hub at
//! its recorded time, the physics ([`port::ReplayPort`]) applying each request at its recorded
//! step. The frames the replay sends are checked against the tlog's ([`compare`]); the same
//! inputs flown on another vehicle or controller give another flight, compared by its figures
//! of merit ([`merit`]).

pub mod compare;
pub mod merit;
pub mod port;
pub mod recording;
pub mod session;
pub mod summary;

use std::collections::VecDeque;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;
use num_traits::FromPrimitive;
use tokio::sync::broadcast;

use super::fleet::{fleet_params, protocols_on};
use super::hub::Hub;
use super::DaemonError;
use crate::control::{Controller6, GainSpec};
use crate::link::vehicle::physics::Physics;
use crate::link::wire::broadcast::CHANNEL_BATCHES;
use crate::link::wire::codec::{self, Decoded};
use crate::link::wire::routes::Routes;
use crate::link::wire::transport::{self, Incoming};
use crate::model::Params;
use crate::record::journal::Entry;
use crate::sim::craft::Craft;
use crate::sim::port::Pacing;
use crate::sim::{Plant, Snapshot};
use compare::Comparison;
use merit::{FlightMerit, MeritRecorder};
use port::ReplayPort;
pub use recording::Recording;
use session::SessionError;

/// Why a flight cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The tlog has no journal beside it.
    #[error("{tlog}: no replay journal beside it ({journal} is missing); record the flight with `coaxsim run --record FILE.tlog` (0.6 or later, not paired with SITL) to replay it")]
    NoJournal {
        /// The tlog.
        tlog: String,
        /// The journal looked for.
        journal: String,
    },
    /// The journal is not one, or has no header.
    #[error("{path}: {why}")]
    Journal {
        /// The journal.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// Its session cannot be used.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The fleet cannot be assembled.
    #[error(transparent)]
    Daemon(#[from] DaemonError),
    /// The change asked for cannot be made.
    #[error("--set {0}")]
    Change(String),
    /// The gains cannot be designed for the vehicle.
    #[error("gains {0}: {1}")]
    Gains(String, String),
}

/// One row of a replayed vehicle.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    /// Its state.
    pub snap: Snapshot,
    /// Its mode's name.
    pub mode: &'static str,
}

/// A replay's outcome.
pub struct Run {
    /// The frames it sent, in order.
    pub frames: Vec<Vec<u8>>,
    /// Where its physics departed from the record (empty when it followed it).
    pub problems: Vec<String>,
    /// Steps taken.
    pub steps: u64,
    /// Each vehicle's figures of merit.
    pub merits: Vec<FlightMerit>,
    /// The first vehicle's rows, every [`ROW_EVERY_S`].
    pub rows: Vec<Row>,
}

/// Time between rows and merit samples, s.
pub const ROW_EVERY_S: f64 = 0.01;

/// What a replay changes of the recorded vehicle.
#[derive(Debug, Clone, Default)]
pub struct Change {
    /// Another parameter file in place of the recorded one.
    pub params: Option<Params>,
    /// Parameters set by name (dotted key or MAVLink name), after `params`.
    pub set: Vec<(String, f64)>,
    /// Another controller's gains (designed for each vehicle, at the start).
    pub gains: Option<GainSpec>,
}

impl Change {
    /// Whether it changes anything.
    pub fn is_some(&self) -> bool {
        self.params.is_some() || !self.set.is_empty() || self.gains.is_some()
    }

    /// The parameters it flies, from the recorded ones.
    pub fn params(&self, recorded: &Params) -> Result<Params, ReplayError> {
        let mut p = self.params.clone().unwrap_or_else(|| recorded.clone());
        for (k, v) in &self.set {
            p.set(k, *v)
                .map_err(|e| ReplayError::Change(format!("{k}={v}: {e}")))?;
        }
        Ok(p)
    }
}

struct Observed {
    every: u64,
    merits: Vec<MeritRecorder>,
    rows: Vec<Row>,
}

impl Observed {
    fn observe(&mut self, crafts: &[Craft]) {
        let Some(first) = crafts.first() else {
            return;
        };
        if !first.vehicle.steps.is_multiple_of(self.every) {
            return;
        }
        for (m, c) in self.merits.iter_mut().zip(crafts) {
            m.push(c);
        }
        self.rows.push(Row {
            snap: Plant::snapshot_of(&first.vehicle),
            mode: first.flight.mode.name(),
        });
    }
}

/// The inbound frame of an `Incoming` record as the transport would have handed it on (the
/// signature was checked live: a refused frame is not recorded).
fn incoming(link: u32, group: u32, from: std::net::SocketAddr, frame: &[u8]) -> Option<Incoming> {
    let f = match codec::decode(frame) {
        Decoded::Frame(f) => f,
        Decoded::Bad => return None,
    };
    transport::incoming(f, frame.to_vec(), from, link, group as usize, None).map(|(i, _)| i)
}

/// Flies `rec` again with `change` (nothing changed: the recorded flight).
pub fn run(rec: &Recording, change: &Change) -> Result<Run, ReplayError> {
    let s = &rec.session;
    let base = change.params(&s.params()?)?;
    let params: Vec<Params> = (0..s.vehicles).map(|i| fleet_params(&base, i)).collect();
    let every = (ROW_EVERY_S / base.simulation.dt).round().max(1.0) as u64;
    let observed = Arc::new(Mutex::new(Observed {
        every,
        merits: vec![MeritRecorder::default(); params.len()],
        rows: Vec::new(),
    }));
    let obs = observed.clone();
    let observer = Box::new(move |c: &[Craft]| {
        obs.lock().unwrap_or_else(|p| p.into_inner()).observe(c);
    });
    let port = Arc::new(ReplayPort::new(
        params.clone(),
        rec.script(base.simulation.dt),
        observer,
    ));
    if let Some(g) = &change.gains {
        let mut err = None;
        port.with_crafts(|crafts| {
            for c in crafts {
                match crate::control::gains::resolve(g, &c.vehicle.params) {
                    Ok(k) => c.flight.controller = Controller6::new(k, &c.vehicle.params),
                    Err(e) => err = Some(e.to_string()),
                }
            }
        });
        if let Some(e) = err {
            return Err(ReplayError::Gains(g.label(), e));
        }
    }
    let cfg = s.config(base)?;
    let epoch = Instant::now();
    let scripted = port.clone();
    let port_of = move |i| Physics::scripted(i, scripted.clone());
    let protos = protocols_on(&cfg, &params, s.per, port_of, None, epoch)?;
    let groups = s.vehicles.div_ceil(s.per.max(1));
    let outs = (0..groups)
        .map(|_| broadcast::channel(CHANNEL_BATCHES).0)
        .collect();
    let routes = Arc::new(Routes::default());
    let (per, sysid) = (s.per, s.sysid);
    let mut hub = Hub::new(
        protos,
        outs,
        routes,
        None,
        per,
        sysid,
        None,
        Pacing::Fast,
        epoch,
    );
    let open = rec.journal.entries.iter().filter_map(|e| match e {
        Entry::Open { links } => Some(links.clone()),
        _ => None,
    });
    hub.open_links = Some(open.collect::<VecDeque<_>>());
    hub.capture = Some(Vec::new());
    let rt = tokio::runtime::Builder::new_current_thread()
        .build()
        .map_err(DaemonError::Thread)?;
    let at = |ns: u64| epoch.checked_add(Duration::from_nanos(ns)).unwrap_or(epoch);
    for e in &rec.journal.entries {
        match e {
            Entry::Incoming {
                now_ns,
                link,
                group,
                from,
                frame,
            } => {
                if let Some(inc) = incoming(*link, *group, *from, frame) {
                    rt.block_on(hub.on_incoming(inc, at(*now_ns)));
                }
            }
            Entry::Tick { now_ns } => hub.on_tick(at(*now_ns)),
            Entry::Event { vehicle, what } => {
                if let Some(ev) = port.event(*vehicle as usize, what) {
                    hub.on_event(*vehicle as usize, ev);
                }
            }
            Entry::Notice { severity, text } => {
                let sev = MavSeverity::from_u8(*severity).unwrap_or(MavSeverity::MAV_SEVERITY_INFO);
                hub.tell_all(sev, text);
            }
            _ => continue,
        }
        hub.send_frames();
    }
    port.finish();
    let (steps, problems, _) = port.outcome();
    let frames = hub.capture.take().unwrap_or_default();
    drop(hub);
    let o = observed.lock().unwrap_or_else(|p| p.into_inner());
    Ok(Run {
        frames,
        problems,
        steps,
        merits: o.merits.iter().map(MeritRecorder::finish).collect(),
        rows: o.rows.clone(),
    })
}

/// A recorded flight replayed: the check against the record, and the changed flight if asked.
pub struct FlightReplay {
    /// The recording.
    pub recording: Recording,
    /// The flight as recorded, flown again.
    pub recorded: Run,
    /// Its frames against the record's.
    pub comparison: Comparison,
    /// The flight with the change, when one was asked for.
    pub changed: Option<Run>,
}

impl FlightReplay {
    /// Whether the replay of the recorded flight sent exactly what the record holds, its
    /// physics following the record throughout.
    pub fn identical(&self) -> bool {
        self.comparison.identical() && self.recorded.problems.is_empty()
    }

    /// A warning when another build recorded it.
    pub fn version_note(&self) -> Option<String> {
        let v = &self.recording.session.version;
        (v != env!("CARGO_PKG_VERSION")).then(|| {
            format!("recorded by coaxsim {v}, replayed by {}: replaying anyway; a difference in behaviour between the two shows as a divergence", env!("CARGO_PKG_VERSION"))
        })
    }
}

/// Replays the flight recorded in `tlog` and checks it; with a `change`, flies it again changed.
pub fn replay(tlog: &Path, change: &Change) -> Result<FlightReplay, ReplayError> {
    let recording = Recording::load(tlog)?;
    let recorded = run(&recording, &Change::default())?;
    let inbound = recording.inbound();
    let out = compare::outbound(&recording.tlog, &inbound);
    let comparison = compare::compare(&out, &recorded.frames, recording.cut());
    let changed = if change.is_some() {
        Some(run(&recording, change)?)
    } else {
        None
    };
    Ok(FlightReplay {
        recording,
        recorded,
        comparison,
        changed,
    })
}
