//! One vehicle's MAVLink personality: its handlers' state, its ticks (streams, mission-upload
//! retries, the link-loss failsafe) and what the daemon asks of it. Which inbound message goes
//! to which handler is the dispatcher's table, in [`dispatch`]. Time comes in as an argument
//! (`now`), so tests drive it.

pub mod dispatch;

use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;

use super::mission::items;
use super::mission::transfer::MissionTransfer;
use super::params::ardupilot::ApValues;
use super::params::table::ParamTable;
use super::pilot::failsafe::GcsFailsafe;
use super::pilot::radio::RadioSeen;
use super::telemetry::emitter::Emitter;
use super::telemetry::events;
use super::telemetry::messages::Context;
use super::vehicle::modes::Identity;
use super::vehicle::outbox::Outbox;
use super::vehicle::physics::Physics;
use super::wire::budget::Budget;
use super::wire::routes::LinkId;
use super::wire::transport::Dest;
use crate::model::Params;
use crate::sim::flight::FlightEvent;
use crate::sim::geo::Home;
use crate::sim::port::{Request, Status};

/// The longest a vehicle goes between ticks (its link-loss failsafe is checked on ticks; a
/// mission upload's retry time is a due time of its own).
const MAX_TICK_GAP: Duration = Duration::from_millis(100);

/// One vehicle's protocol state: its handlers and its outgoing queue.
pub struct Protocol {
    /// Who we are.
    pub id: Identity,
    /// The parameters in force (the vehicle's, as the physics has them, and ArduPilot's names).
    pub table: ParamTable,
    home: Home,
    physics: Physics,
    /// The telemetry streams (and how late they went out).
    pub emitter: Emitter,
    /// The mission and its transfers.
    pub missions: MissionTransfer,
    /// What is about to be sent (the daemon takes the frames; signing is set here).
    pub out: Outbox,
    /// Every link (events, notices and the default streams).
    everyone: Dest,
    /// Commands answered (for reports).
    pub commands_acked: u64,
    /// The ground-station link-loss failsafe.
    pub failsafe: GcsFailsafe,
    /// Per-peer budget on requests that cost many replies.
    budget: Budget,
    /// What the radio's overrides last showed.
    radio: RadioSeen,
    /// Links the vehicle does not hear (an injected MAVLink-signal failure).
    deaf: Vec<LinkId>,
}

impl Protocol {
    /// Protocol state for a vehicle with `params`, reached through `physics`, at `now`.
    pub fn new(id: Identity, params: Params, physics: Physics, now: Instant) -> Self {
        let home = Home::of(&params);
        let ap = ApValues::new(id.sysid, 0.0, params.battery.capacity_mah);
        Protocol {
            id,
            table: ParamTable { params, ap },
            home,
            physics,
            emitter: Emitter::new(now),
            missions: MissionTransfer::new(home, id.autopilot),
            out: Outbox::new(id.sysid, id.compid),
            everyone: Dest::All {
                except: Arc::from(Vec::new()),
            },
            commands_acked: 0,
            failsafe: GcsFailsafe::new(None),
            budget: Budget::default(),
            radio: RadioSeen::default(),
            deaf: Vec::new(),
        }
    }

    /// The latest status from the physics.
    pub fn status(&self) -> Status {
        self.physics.status()
    }

    /// Queues a STATUSTEXT for every link.
    pub fn statustext(&mut self, severity: MavSeverity, text: &str) {
        self.out.statustext(self.everyone.clone(), severity, text);
    }

    /// Sends every stream that is due at `now`; runs mission-upload retries and the failsafe.
    pub fn tick(&mut self, now: Instant) {
        let s = self.status();
        self.tick_with(now, &s, true);
    }

    /// [`Protocol::tick`] with the vehicle's status `s` already at hand; `default_heard`: whether
    /// any open link takes the default schedule (its streams are not built otherwise).
    pub fn tick_with(&mut self, now: Instant, s: &Status, default_heard: bool) {
        let c = Context {
            id: &self.id,
            params: &self.table.params,
            home: &self.home,
        };
        self.emitter
            .tick(now, &c, s, &mut self.out, &self.everyone, default_heard);
        let o = self.missions.tick(now);
        if !o.is_empty() {
            self.apply(o, None);
        }
        if self.table.params.sim.rc_fail != 0 {
            if let Some((text, mode)) = self.radio.on_signal_lost(&self.table.ap.radio, s) {
                self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, text);
                if let Some(m) = mode {
                    self.physics
                        .tell(Request::SetMode(m, crate::sim::port::Reply::ignored()));
                }
            }
        } else {
            self.radio.on_signal_back();
        }
        if let Some(a) = self.failsafe.check(now, s.armed, s.mode) {
            let (severity, text, mode) = a.notice(self.id.sysid);
            self.statustext(severity, text);
            if let Some(m) = mode {
                self.physics
                    .tell(Request::SetMode(m, crate::sim::port::Reply::ignored()));
            }
        }
    }

    /// The links with a schedule of their own.
    pub fn custom_links(&self) -> &[LinkId] {
        self.emitter.streams.custom_links()
    }

    /// The whole fleet's latest statuses, as [`Physics::fleet`].
    pub fn fleet(&self) -> crate::sim::port::Fleet {
        self.physics.fleet()
    }

    /// When the next tick is due after `now`: the earliest of its streams' due times and of its
    /// mission upload's retry, and at most [`MAX_TICK_GAP`] away.
    pub fn next_due(&self, now: Instant) -> Instant {
        let streams = self.emitter.next_due(now, MAX_TICK_GAP);
        self.missions.next_due().map_or(streams, |m| m.min(streams))
    }

    /// Sets the ground-station link-loss failsafe's timeout, s (0 = off); the rule is in
    /// [`super::pilot::failsafe`].
    pub fn set_failsafe(&mut self, secs: f64) {
        self.table.ap.set_failsafe(secs);
        self.failsafe.timeout = self.table.ap.gcs_timeout();
    }

    /// Drops the stream rates of links that `open` says have closed.
    pub fn forget_closed_links(&mut self, open: impl Fn(LinkId) -> bool) {
        self.emitter.streams.forget_closed(open);
    }

    /// Reports a flight event to every link.
    pub fn on_event(&mut self, e: FlightEvent) {
        for s in events::say(e, &self.id, self.status()) {
            self.out.say(self.everyone.clone(), s);
        }
    }

    /// Loads a mission (for `--mission FILE`): items with seq 0..n as the personality expects.
    pub fn preload_mission(
        &mut self,
        items: Vec<MISSION_ITEM_INT_DATA>,
    ) -> Result<usize, items::ItemError> {
        let entries = self.missions.preload(items)?;
        let n = entries.len();
        self.physics.tell(Request::Mission(entries));
        Ok(n)
    }
}
