//! The dispatcher: which inbound message goes to which handler. A handler owns its concern and
//! returns what to send; this file only routes, and queues the answers for their destination.

use std::net::SocketAddr;
use std::time::Instant;

use mavlink::dialects::ardupilotmega::*;
use mavlink::Message;

use super::Protocol;
use crate::link::command::failure::{self, Injected};
use crate::link::command::guided;
use crate::link::command::handler::{self, Commands};
use crate::link::command::targets;
use crate::link::ftp;
use crate::link::mission::transfer::Outcome;
use crate::link::params::table::Change;
use crate::link::pilot::{failsafe, manual};
use crate::link::telemetry::messages;
use crate::link::vehicle::outbox::{Say, To};
use crate::link::wire::routes::LinkId;
use crate::link::wire::transport::{Body, Dest, Incoming};
use crate::link::wire::unparsed::{self, Owed, OwedReply};
use crate::sim::port::Request;

/// The params (unit, type, instance) of a MAV_CMD_INJECT_FAILURE, if `msg` is one.
fn failure_command(msg: &MavMessage) -> Option<[f32; 3]> {
    match msg {
        MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_INJECT_FAILURE => {
            Some([c.param1, c.param2, c.param3])
        }
        MavMessage::COMMAND_INT(c) if c.command == MavCmd::MAV_CMD_INJECT_FAILURE => {
            Some([c.param1, c.param2, c.param3])
        }
        _ => None,
    }
}

impl Protocol {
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
        if self.deaf.contains(&link) && failure_command(&msg).is_none() {
            return; // an injected MAVLink-signal failure: only the command that ends it is heard
        }
        let gcs_hb = matches!(&msg, MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_GCS);
        let for_us = self.for_us(&msg);
        let commanding = for_us && failsafe::takes_control(&msg);
        self.failsafe.on_frame(peer, gcs_hb, commanding, now);
        if matches!(msg, MavMessage::HEARTBEAT(_)) || !for_us {
            return;
        }
        let reply = Dest::Peer(from);
        if let MavMessage::MISSION_ITEM_INT(it) = &msg {
            if guided::is_guided(it) {
                let ack = guided::item(&self.physics, self.home, it, peer).await;
                return self.out.push(reply, ack);
            }
        }
        let (fence, physics) = (&self.table.ap.fence, &self.physics);
        let current = || physics.status().mission_seq;
        if let Some(o) = self.missions.on_message(&msg, peer, now, fence, current) {
            return self.apply(o, Some(from));
        }
        let rc_lost = self.table.params.sim.rc_fail != 0;
        if rc_lost && matches!(msg, MavMessage::RC_CHANNELS_OVERRIDE(_)) {
            return; // SIM_RC_FAIL: no signal from the radio
        }
        if let Some(p) = failure_command(&msg) {
            let ack = self.inject_failure(p, peer, link);
            self.commands_acked += 1;
            return self.out.push(reply, ack);
        }
        if let MavMessage::RC_CHANNELS_OVERRIDE(rc) = &msg {
            let radio = &self.table.ap.radio;
            if let Some((severity, text)) = self.radio.on_override(rc, radio, &self.physics).await {
                self.statustext(severity, &text);
            }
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
                replies.push(messages::mission_current(&self.status()));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) => targets::local(&self.physics, &t).await,
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => {
                targets::global(&self.physics, self.home, &t).await
            }
            MavMessage::REQUEST_DATA_STREAM(r) => {
                self.emitter.streams.request_data_stream(link, &r, now)
            }
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                replies.push(messages::timesync_answer(&t, &self.status(), peer))
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => replies.push(ftp::nak(&f, peer)),
            // A ping for everyone is answered at once, aimed at its sender (as PX4's
            // `MavlinkReceiver::handle_message_ping` does): link tools time the link with it.
            MavMessage::PING(p) if p.target_system == 0 && p.target_component == 0 => {
                replies.push(MavMessage::PING(PING_DATA {
                    target_system: peer.0,
                    target_component: peer.1,
                    ..p
                }))
            }
            _ => {}
        }
        if matches!(replies.first(), Some(MavMessage::COMMAND_ACK(_))) {
            self.commands_acked += 1;
        }
        for m in replies {
            self.out.push(reply.clone(), m);
        }
    }

    /// MAV_CMD_INJECT_FAILURE with params `p` from `peer` on `link`: the fault state adopted
    /// (and announced) or the link made deaf; its COMMAND_ACK.
    fn inject_failure(&mut self, p: [f32; 3], peer: (u8, u8), link: LinkId) -> MavMessage {
        let result = match failure::inject(&self.table.params, p) {
            Ok(Injected::Params(next)) => {
                let (announce, change) = self.table.adopt(*next);
                if let Some(text) = announce {
                    tracing::warn!("system {}: {text}", self.id.sysid);
                    self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
                }
                if let Some(r) = self.table.request_for(change) {
                    self.physics.tell(r);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            Ok(Injected::MavlinkSignal(off)) => {
                self.deaf.retain(|l| *l != link);
                if off {
                    self.deaf.push(link);
                    self.statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Fault injected: MAVLink signal off",
                    );
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            Err(r) => r,
        };
        handler::ack(MavCmd::MAV_CMD_INJECT_FAILURE, result, peer)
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

    /// Answers a valid frame the dialect cannot represent, as the protocol requires (see
    /// [`super::wire::unparsed`]), if it is addressed to us.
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
    pub(super) fn apply(&mut self, mut o: Outcome, from: Option<SocketAddr>) {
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
}
