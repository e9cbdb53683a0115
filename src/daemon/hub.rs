//! The daemon's event loop state: every vehicle's protocol, where their frames go, the record,
//! and the periodic notices. Each method is one kind of event; the loop in [`super`] only
//! waits for the next one.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;
use tokio::sync::broadcast;

use super::report::behind_real_time;
use super::visits::Visits;
use super::waypoints::Waypoints;
use crate::link::protocol::Protocol;
use crate::link::wire::broadcast::{Batcher, Broadcast};
use crate::link::wire::listeners::{default_heard, Listeners};
use crate::link::wire::routes::{LinkId, Routes};
use crate::link::wire::signing::Signer;
use crate::link::wire::transport::{self, Dest, Incoming, LinkStats};
use crate::record::journal::Entry;
use crate::record::journal_writer::JournalWriter;
use crate::record::recorder::Recorder;
use crate::sim::flight::FlightEvent;
use crate::sim::port::Pacing;

/// How often signing refusals are told to the ground stations, at most.
const REFUSAL_NOTICE_EVERY: Duration = Duration::from_secs(5);
/// How often progress is logged.
const PROGRESS_EVERY: Duration = Duration::from_secs(10);

/// The event loop's state.
pub struct Hub {
    /// One protocol per vehicle.
    pub protos: Vec<Protocol>,
    /// Each endpoint group's outbound channel.
    pub outs: Vec<broadcast::Sender<Arc<Broadcast>>>,
    /// Each group's batch being gathered.
    batchers: Vec<Batcher>,
    /// Each endpoint group's open links (empty: every group is taken as heard).
    pub listeners: Vec<Arc<Listeners>>,
    /// Every link's own queue.
    pub routes: Arc<Routes>,
    /// The `.tlog`, if recording.
    pub tlog: Option<Recorder>,
    /// The replay journal beside it (not with SITL pairing).
    pub journal: Option<Arc<JournalWriter>>,
    /// In a replay: the recorded sets of open links, one per progress report, in order.
    pub open_links: Option<std::collections::VecDeque<Vec<LinkId>>>,
    /// In a replay: every frame sent, in order, in place of the sockets.
    pub capture: Option<Vec<Vec<u8>>>,
    /// Vehicles per endpoint group.
    pub per: usize,
    /// The first vehicle's system id.
    pub base_sysid: u8,
    /// Checks signatures, when a key is set.
    pub signer: Option<Arc<Signer>>,
    /// Signing refusals.
    pub refusals: Arc<LinkStats>,
    /// The pace progress is measured against (fast for SITL: the autopilot's clock rules).
    pub pacing: Pacing,
    /// The view's waypoints, when the view is on.
    pub waypoints: Option<Waypoints>,
    /// Which vehicles a tick or a send visits.
    visits: Visits,
    /// The vehicles [`Hub::send_frames`] visits (kept for its allocation).
    sending: Vec<usize>,
    refused_told: u64,
    last_refusal_notice: Instant,
    last_progress: Instant,
    progress_sim_t: f64,
}

impl Hub {
    /// The state for `protos`; the rest as the fields say.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        protos: Vec<Protocol>,
        outs: Vec<broadcast::Sender<Arc<Broadcast>>>,
        routes: Arc<Routes>,
        tlog: Option<Recorder>,
        per: usize,
        base_sysid: u8,
        signer: Option<Arc<Signer>>,
        pacing: Pacing,
        now: Instant,
    ) -> Hub {
        let progress_sim_t = protos.first().map_or(0.0, |p| p.status().snap.t);
        let visits = Visits::new(protos.iter().map(|p| p.next_due(now)).collect(), now);
        Hub {
            protos,
            batchers: outs.iter().map(|_| Batcher::default()).collect(),
            outs,
            listeners: Vec::new(),
            routes,
            tlog,
            journal: None,
            open_links: None,
            capture: None,
            per,
            base_sysid,
            signer,
            refusals: Arc::new(LinkStats::default()),
            pacing,
            waypoints: None,
            visits,
            sending: Vec::new(),
            refused_told: 0,
            last_refusal_notice: now.checked_sub(REFUSAL_NOTICE_EVERY).unwrap_or(now),
            last_progress: now,
            progress_sim_t,
        }
    }

    /// When the next telemetry tick is due.
    pub fn next_due(&self) -> Instant {
        self.visits.next_due()
    }

    /// A frame from a transport: refused (counted, not recorded: an unauthenticated flood
    /// cannot fill the disk) or recorded and handled by the vehicle it is for — one, or all of
    /// its group's for broadcasts and heartbeats.
    pub async fn on_incoming(&mut self, inc: Incoming, now: Instant) {
        if let Some(s) = &self.signer {
            if !transport::admitted(s, inc.auth, &inc.body) {
                self.refusals.refuse(inc.auth);
                return;
            }
        }
        if let Some(t) = self.tlog.as_mut() {
            t.record(&inc.raw);
        }
        if let Some(j) = &self.journal {
            j.write(&Entry::Incoming {
                now_ns: j.ns(now),
                link: inc.link,
                group: inc.group as u32,
                from: inc.from,
                frame: inc.raw.to_vec(),
            });
        }
        let n = self.protos.len();
        let first = inc.group * self.per;
        let members = &mut self.protos[first.min(n)..(first + self.per).min(n)];
        let target = inc.target_system();
        if target == 0 {
            for (k, p) in members.iter_mut().enumerate() {
                p.handle(inc.clone(), now).await;
                self.visits.set_due(first + k, p.next_due(now));
                self.visits.touch(first + k);
            }
        } else if let Some(k) = (target as usize)
            .checked_sub(self.base_sysid as usize)
            .filter(|&k| k < members.len())
        {
            let p = &mut members[k];
            p.handle(inc, now).await;
            self.visits.set_due(first + k, p.next_due(now));
            self.visits.touch(first + k);
        }
    }

    /// Publishes mission waypoints to the view, if on and changed.
    pub fn update_view(&mut self) {
        if let Some(w) = self.waypoints.as_mut() {
            w.update(&self.protos);
        }
    }

    /// A flight event of vehicle `i`.
    pub fn on_event(&mut self, i: usize, ev: FlightEvent) {
        if let Some(j) = &self.journal {
            j.write(&Entry::Event {
                vehicle: i as u32,
                what: format!("{ev:?}"),
            });
        }
        if let Some(p) = self.protos.get_mut(i) {
            p.on_event(ev);
            self.visits.touch(i);
        }
    }

    /// The record's own clock: flush, and tell every vehicle's links about write trouble.
    pub fn on_record_timer(&mut self, now: Instant) {
        let Some(t) = self.tlog.as_mut() else {
            return;
        };
        t.tick(now);
        let mut notices = t.take_notices();
        if let Some(j) = &self.journal {
            if !t.is_writing() {
                j.stop("the tlog beside it stopped");
            }
            j.flush();
            notices.extend(j.take_notice());
        }
        for text in notices {
            self.tell_all(MavSeverity::MAV_SEVERITY_ERROR, &text);
        }
    }

    /// A telemetry tick: due streams, then the periodic notices and progress.
    pub fn on_tick(&mut self, now: Instant) {
        if let Some(j) = &self.journal {
            j.write(&Entry::Tick { now_ns: j.ns(now) });
        }
        // One shared borrow of the fleet's statuses for every vehicle, not a copy each.
        let fleet = self.protos.first().map(|p| p.fleet()).unwrap_or_default();
        // Each group's open links, to skip default streams nobody would read (all of them are
        // built while a record is kept: the record holds what a vehicle says).
        let links: Vec<Option<Arc<[LinkId]>>> = (0..self.outs.len())
            .map(|g| {
                self.listeners
                    .get(g)
                    .filter(|_| self.tlog.is_none())
                    .map(|l| l.now())
            })
            .collect();
        let (protos, per) = (&mut self.protos, self.per);
        // Only the vehicles with something due: most of a large fleet has nothing at a tick.
        self.visits.tick_due(now, |i| {
            let p = &mut protos[i];
            let heard = links
                .get(i / per)
                .and_then(|l| l.as_deref())
                .is_none_or(|l| default_heard(l, p.custom_links()));
            match fleet.get(i) {
                Some(s) => p.tick_with(now, s, heard),
                None => p.tick(now),
            }
            p.next_due(now)
        });
        self.refusal_notice(now);
        if now.duration_since(self.last_progress) >= PROGRESS_EVERY {
            self.progress(now);
        }
    }

    /// Tells every vehicle's links `text`.
    pub fn tell_all(&mut self, severity: MavSeverity, text: &str) {
        if let Some(j) = &self.journal {
            j.write(&Entry::Notice {
                severity: severity as u8,
                text: text.to_string(),
            });
        }
        self.visits.touch_all();
        for p in self.protos.iter_mut() {
            p.statustext(severity, text);
        }
    }

    /// Signing refusals since the last notice, told at most every 5 s.
    fn refusal_notice(&mut self, now: Instant) {
        let s = &self.refusals;
        let refused = s.refused();
        if refused <= self.refused_told
            || now.duration_since(self.last_refusal_notice) < REFUSAL_NOTICE_EVERY
        {
            return;
        }
        let ld = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let text = format!("Signing: refused {} frame(s) (unsigned {}, bad signature {}, replayed {}, future {} in all)", refused - self.refused_told, ld(&s.refused_unsigned), ld(&s.refused_bad_signature), ld(&s.refused_replayed), ld(&s.refused_future));
        self.last_refusal_notice = now;
        self.refused_told = refused;
        tracing::warn!("{text}");
        self.tell_all(MavSeverity::MAV_SEVERITY_WARNING, &text);
    }

    /// Logs progress (and a fall behind the pace); forgets the stream rates of closed links.
    fn progress(&mut self, now: Instant) {
        let wall = now.duration_since(self.last_progress).as_secs_f64();
        self.last_progress = now;
        let s = self.protos[0].status();
        if let Some(w) = behind_real_time(&self.pacing, s.snap.t - self.progress_sim_t, wall) {
            tracing::warn!("fell behind real time: {w:.3} of the requested pace over the last {wall:.1} s ({} overrun(s) so far)", s.overruns);
        }
        self.progress_sim_t = s.snap.t;
        let open = match self.open_links.as_mut() {
            Some(recorded) => recorded.pop_front().unwrap_or_default(),
            None => self.routes.open_links(),
        };
        if let Some(j) = &self.journal {
            j.write(&Entry::Open {
                links: open.clone(),
            });
        }
        for (i, p) in self.protos.iter_mut().enumerate() {
            p.forget_closed_links(|l| open.contains(&l));
            self.visits.set_due(i, p.next_due(now));
        }
        let mode = if s.external {
            "external (ArduPilot flies it)"
        } else {
            s.mode.name()
        };
        tracing::info!(
            "t = {:.1} s, real-time factor {:.3}, {} vehicle(s); system {}: mode {mode}, armed {}",
            s.snap.t,
            s.realtime_factor,
            self.protos.len(),
            self.base_sysid,
            s.armed
        );
    }

    /// Sends (and records) what every vehicle has queued: telemetry for every link through
    /// its group's channel (one batch per group and send), replies and per-link telemetry
    /// through their link's own queue.
    pub fn send_frames(&mut self) {
        self.visits.take_touched(&mut self.sending);
        for &i in &self.sending {
            let Some(p) = self.protos.get_mut(i) else {
                continue;
            };
            for f in p.out.drain_frames() {
                if let Some(t) = self.tlog.as_mut() {
                    t.record(&f.frame);
                }
                if let Some(c) = self.capture.as_mut() {
                    c.push(f.frame.clone());
                }
                match f.to {
                    Dest::All { except } => {
                        let g = i / self.per;
                        self.batchers[g].push(&except, &f.frame, &self.outs[g]);
                    }
                    Dest::Peer(a) => {
                        self.routes.to_peer(a, Arc::new(f.frame));
                    }
                    Dest::Link(l) => {
                        self.routes.to_link(l, Arc::new(f.frame));
                    }
                }
            }
        }
        for (b, tx) in self.batchers.iter_mut().zip(&self.outs) {
            b.flush(tx);
        }
    }
}
