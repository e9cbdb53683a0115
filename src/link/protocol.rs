//! The vehicle's MAVLink personality, as a dispatcher: each inbound message goes to the handler
//! that owns its concern — parameters ([`ParamTable`]), streams ([`Emitter`]), mission transfer
//! ([`MissionTransfer`]), commands ([`Commands`]), position targets, manual input, the
//! ground-station failsafe ([`GcsFailsafe`]) — and what a handler returns is queued with an
//! explicit destination in the [`Outbox`]. Time comes in as an argument (`now`), so tests drive
//! it. Only this layer converts between domain types and `MavMessage`.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use mavlink::Message;

use super::ap_params::ApValues;
use super::budget::Budget;
use super::commands::Commands;
use super::emitter::Emitter;
use super::failsafe::{self, GcsFailsafe};
use super::mission;
use super::mission_transfer::{MissionTransfer, Outcome};
use super::modes::Identity;
use super::outbox::{Outbox, Say, To};
use super::param_table::{Change, ParamTable};
use super::physics::Physics;
use super::routes::LinkId;
use super::telemetry::{self, Context};
use super::transport::{Body, Dest, Incoming};
use super::unparsed::{self, Owed, OwedReply};
use super::{events, ftp, manual, targets};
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
}

/// The mode-switch position last seen and whether a radio failsafe is in force.
#[derive(Debug, Default)]
struct RadioSeen {
    switch: Option<usize>,
    failsafe: bool,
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
    /// [`super::failsafe`].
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

    /// Handles one inbound message at `now`; replies go to its sender only.
    pub async fn handle(&mut self, inc: Incoming, now: Instant) {
        let Incoming {
            header,
            body,
            from,
            link,
            ..
        } = inc;
        if header.system_id == self.id.sysid as u32 && header.component_id == self.id.compid {
            return; // our own frame echoed back
        }
        let peer = (header.system_id as u8, header.component_id);
        let msg = match body {
            Body::Msg(m) => m,
            Body::Owed(o) => {
                self.failsafe.on_frame(peer, false, false, now);
                return self.answer_unparsed(o, peer, from);
            }
        };
        let gcs_hb = matches!(&msg, MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_GCS);
        let for_us = self.for_us(&msg);
        let commanding = for_us && failsafe::takes_control(&msg);
        self.failsafe.on_frame(peer, gcs_hb, commanding, now);
        if matches!(msg, MavMessage::HEARTBEAT(_)) || !for_us {
            return;
        }
        let reply = Dest::Peer(from);
        if let MavMessage::MISSION_ITEM_INT(it) = &msg {
            if it.current == 2 || it.current == 3 {
                let ack = self.guided_item(it, peer).await;
                return self.out.push(reply, ack);
            }
        }
        let (fence, physics) = (&self.table.ap.fence, &self.physics);
        let current = || physics.status().mission_seq;
        if let Some(o) = self.missions.on_message(&msg, peer, now, fence, current) {
            return self.apply(o, Some(from));
        }
        if let MavMessage::RC_CHANNELS_OVERRIDE(rc) = &msg {
            self.radio_modes(rc).await;
        }
        if let Some(input) = manual::input(&msg, self.id.sysid, &self.table.ap.radio) {
            return self.physics.tell(Request::Manual(input));
        }
        let mut replies = Vec::new();
        match msg {
            MavMessage::COMMAND_LONG(c) => replies = self.commands(link, now).long(c, peer).await,
            MavMessage::COMMAND_INT(c) => replies = self.commands(link, now).int(c, peer).await,
            MavMessage::SET_MODE(m)
                if m.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) =>
            {
                if let Some(mode) = crate::sim::Mode::from_number(m.custom_mode) {
                    let _ = self.physics.ask(|r| Request::SetMode(mode, r)).await;
                }
            }
            // One list per peer per second (see `budget`): a flood costs the others nothing.
            MavMessage::PARAM_REQUEST_LIST(_) if self.budget.allow(from, now) => {
                replies = self.table.list();
            }
            MavMessage::PARAM_REQUEST_READ(r) => replies.extend(self.table.read(&r)),
            MavMessage::PARAM_SET(p) => self.param_set(&p, from),
            MavMessage::MISSION_SET_CURRENT(c) => {
                let _ = self.physics.ask(|r| Request::SetCurrent(c.seq, r)).await;
                replies.push(telemetry::mission_current(&self.status()));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) => targets::local(&self.physics, &t).await,
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => {
                targets::global(&self.physics, self.home, &t).await
            }
            MavMessage::REQUEST_DATA_STREAM(r) => {
                self.emitter.streams.request_data_stream(link, &r, now)
            }
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                replies.push(telemetry::timesync_answer(&t, &self.status(), peer))
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => replies.push(ftp::nak(&f, peer)),
            _ => {}
        }
        if matches!(replies.first(), Some(MavMessage::COMMAND_ACK(_))) {
            self.commands_acked += 1;
        }
        for m in replies {
            self.out.push(reply.clone(), m);
        }
    }

    /// The commands handler for a command that arrived on `link` at `now`.
    fn commands(&mut self, link: LinkId, now: Instant) -> Commands<'_> {
        Commands {
            id: &self.id,
            physics: &self.physics,
            home: self.home,
            params: &self.table.params,
            streams: &mut self.emitter.streams,
            ap: &mut self.table.ap,
            link: Some(link),
            now,
        }
    }

    /// A MISSION_ITEM_INT with `current` 2 (fly there: QGroundControl's "Go to location" for
    /// ArduPilot) or 3 (change altitude only), in GUIDED as ArduCopter takes it; answered by
    /// MISSION_ACK (ACCEPTED, or ERROR outside GUIDED or for a bad position).
    async fn guided_item(&mut self, it: &MISSION_ITEM_INT_DATA, peer: (u8, u8)) -> MavMessage {
        use MavMissionResult::*;
        let t = it.mission_type;
        let s = self.physics.status();
        let amsl = matches!(
            it.frame,
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT
        );
        let relative = matches!(
            it.frame,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        );
        if s.mode != crate::sim::Mode::Guided || !(amsl || relative) || !it.z.is_finite() {
            return mission::ack(peer, MAV_MISSION_ERROR, t);
        }
        let mut pos = s.target_n;
        if it.current == 2 {
            let (lat, lon) = (f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7);
            if lat.abs() > 90.0 || lon.abs() > 180.0 {
                return mission::ack(peer, MAV_MISSION_INVALID_PARAM5_X, t);
            }
            let ned = self.home.to_ned(lat, lon, self.home.alt_m);
            pos[0] = ned[0];
            pos[1] = ned[1];
        }
        pos[2] = if amsl {
            self.home.alt_m - f64::from(it.z)
        } else {
            -f64::from(it.z)
        };
        let r = self.physics.ask(|r| Request::Goto(pos, None, r)).await;
        let result = if r == MavResult::MAV_RESULT_ACCEPTED {
            MAV_MISSION_ACCEPTED
        } else {
            MAV_MISSION_ERROR
        };
        mission::ack(peer, result, t)
    }

    /// What an override's mode switch and throttle ask, as ArduCopter reads them: a new switch
    /// position selects its `FLTMODEn`; a throttle below `FS_THR_VALUE` while flying is a radio
    /// failsafe (once, until the throttle is back).
    async fn radio_modes(&mut self, rc: &RC_CHANNELS_OVERRIDE_DATA) {
        let radio = self.table.ap.radio;
        let s = self.physics.status();
        if radio.throttle_failed(rc) {
            if !self.radio.failsafe && s.armed && !s.snap.landed {
                self.radio.failsafe = true;
                self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Radio Failsafe");
                if let Some(m) = radio.failsafe_mode(s.mode) {
                    let _ = self.physics.ask(|r| Request::SetMode(m, r)).await;
                }
            }
            return;
        }
        self.radio.failsafe = false;
        let Some(pos) = radio.switch_position(rc) else {
            return;
        };
        if self.radio.switch == Some(pos) {
            return;
        }
        self.radio.switch = Some(pos);
        if let Some(m) = radio.mode_at(pos) {
            if self.physics.ask(|r| Request::SetMode(m, r)).await != MavResult::MAV_RESULT_ACCEPTED
            {
                let text = format!("Flight mode change failed: {}", m.name());
                self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
            }
        }
    }

    /// Answers a valid frame the dialect cannot represent, as the protocol requires (see
    /// [`super::unparsed`]), if it is addressed to us.
    fn answer_unparsed(&mut self, o: Owed, peer: (u8, u8), from: SocketAddr) {
        if !unparsed::for_us(&o, self.id.sysid, self.id.compid) {
            return;
        }
        match o.reply {
            OwedReply::CommandAck { .. } => self.commands_acked += 1,
            OwedReply::MissionAck { .. } => self.missions.end_upload_of(peer), // ends the transfer
        }
        let (id, payload) = unparsed::answer(o.reply, peer);
        self.out.push_raw(Dest::Peer(from), id, payload);
    }

    /// Whether a message with this target is for us.
    fn for_us(&self, msg: &MavMessage) -> bool {
        let ours = |t: Option<u8>, me: u8| t.is_none_or(|t| t == 0 || t == me);
        ours(msg.target_system_id(), self.id.sysid)
            && ours(msg.target_component_id(), self.id.compid)
    }

    /// PARAM_SET: the echo and any refusal to the requester, a fault notice to everyone, the
    /// change to the physics.
    fn param_set(&mut self, p: &PARAM_SET_DATA, from: SocketAddr) {
        let mut o = self.table.set(p);
        self.say(o.say(self.id.sysid), Some(from));
        if o.change == Change::ArduPilot {
            self.failsafe.timeout = self.table.ap.gcs_timeout();
        }
        if let Some(r) = self.table.request_for(o.change) {
            self.physics.tell(r);
        }
    }

    /// Sends what the mission handler produced while answering `from` (`None`: nobody).
    fn apply(&mut self, mut o: Outcome, from: Option<SocketAddr>) {
        if let Some((shapes, rally)) = o.plan.take() {
            self.physics.tell(Request::Plan(shapes, rally));
        }
        let (said, mission) = o.say();
        self.say(said, from);
        if let Some(entries) = mission {
            self.physics.tell(Request::Mission(entries));
        }
    }

    /// Queues what a handler said, each for its destination while answering `from`.
    fn say(&mut self, said: Vec<(To, Say)>, from: Option<SocketAddr>) {
        for (to, s) in said {
            let dest = match (to, from) {
                (To::Requester, Some(p)) => Dest::Peer(p),
                _ => self.everyone.clone(),
            };
            self.out.say(dest, s);
        }
    }

    /// Loads a mission (for `--mission FILE`): items with seq 0..n as the personality expects.
    pub fn preload_mission(
        &mut self,
        items: Vec<MISSION_ITEM_INT_DATA>,
    ) -> Result<usize, mission::ItemError> {
        let entries = self.missions.preload(items)?;
        let n = entries.len();
        self.physics.tell(Request::Mission(entries));
        Ok(n)
    }
}
