//! The vehicle's MAVLink personality: one task that owns the protocol state (streams, parameters,
//! mission store), answers every message addressed to us, and schedules telemetry. Only this
//! layer converts between domain types and `MavMessage`.

use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavHeader, Message};
use tokio::sync::{oneshot, watch};

use super::ap_params::ApValues;
use super::budget::Budget;
use super::failsafe::{Action, GcsFailsafe};
use super::mission;
use super::mission_transfer::{MissionTransfer, Outcome, To};
use super::modes::{self, Identity};
use super::param_table::{Change, ParamTable};
use super::routes::LinkId;
use super::signing::Signer;
use super::streams::Schedules;
use super::telemetry::{self, Context};
use super::transport::{Body, Dest, Incoming, Outgoing};
use super::unparsed::{self, Owed, OwedReply};
use crate::model::Params;
use crate::sim::flight::{FlightEvent, ManualInput, Refusal};
use crate::sim::geo::Home;
use crate::sim::port::{Addressed, Fleet, Reply, Request, Status};
use std::net::SocketAddr;

/// A frame waiting to be encoded: a message of the dialect, or raw parts (for answers that the
/// dialect cannot represent, such as a COMMAND_ACK for an unknown command number).
// A MavMessage is moved by value everywhere in this layer; boxing it would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Pending {
    Msg(MavMessage),
    Raw {
        msg_id: u32,
        extra_crc: u8,
        payload: Vec<u8>,
    },
}

/// Protocol state.
pub struct Protocol {
    /// Who we are.
    pub id: Identity,
    seq: u8,
    /// The parameters in force (the vehicle's, as the physics has them, and ArduPilot's names).
    pub table: ParamTable,
    home: Home,
    index: usize,
    requests: Sender<Addressed>,
    status: watch::Receiver<Fleet>,
    streams: Schedules,
    /// The mission and its transfers.
    pub missions: MissionTransfer,
    out: Vec<(Dest, Pending)>,
    /// The peer whose message is being handled: what is sent meanwhile is a reply to it.
    reply_to: Option<SocketAddr>,
    /// The link that message arrived on (stream rates it sets are that link's).
    reply_link: Option<LinkId>,
    /// No links (events go to every link).
    no_links: Arc<[LinkId]>,
    /// Commands answered (for reports).
    pub commands_acked: u64,
    /// How late each telemetry emission was relative to its schedule, µs (after the first
    /// second, first samples only).
    pub lateness_us: Vec<u32>,
    started: Instant,
    fault_reported: bool,
    /// The ground-station link-loss failsafe.
    pub failsafe: GcsFailsafe,
    signer: Option<Arc<Signer>>,
    text_id: u16,
    /// Per-peer budget on requests that cost many replies.
    budget: Budget,
}

/// `text` in ASCII, as ground stations show STATUSTEXT (pymavlink prints other bytes as
/// U+FFFD): units and symbols written out (`m/s^2`, `kg*m^2`, `deg`), anything else as `?`.
pub fn ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            c if c.is_ascii() => out.push(c),
            '²' => out.push_str("^2"),
            '³' => out.push_str("^3"),
            '·' | '×' => out.push('*'),
            '°' => out.push_str("deg"),
            'µ' | 'μ' => out.push('u'),
            '−' | '–' | '—' => out.push('-'),
            '≤' => out.push_str("<="),
            '≥' => out.push_str(">="),
            'θ' => out.push_str("theta"),
            'ψ' => out.push_str("psi"),
            'Ω' => out.push_str("ohm"),
            _ => out.push('?'),
        }
    }
    out
}

/// Whether a message commands the vehicle (its sender takes control, for the failsafe).
fn commands(msg: &MavMessage) -> bool {
    matches!(
        msg,
        MavMessage::COMMAND_LONG(_)
            | MavMessage::COMMAND_INT(_)
            | MavMessage::SET_MODE(_)
            | MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)
            | MavMessage::SET_POSITION_TARGET_GLOBAL_INT(_)
            | MavMessage::MANUAL_CONTROL(_)
            | MavMessage::RC_CHANNELS_OVERRIDE(_)
            | MavMessage::SET_ACTUATOR_CONTROL_TARGET(_)
            | MavMessage::MISSION_SET_CURRENT(_)
    )
}

/// Streams that carry no vehicle state and keep going after a numerical fault.
const FAULT_SAFE: &[u32] = &[0, 1, 2, 42, 242, 436];

/// Telemetry lateness samples kept for the report.
const LATENESS_SAMPLES: usize = 1 << 20;

/// `text` cut into STATUSTEXT chunks of at most 50 bytes on character boundaries (at most 255);
/// a text that fills its last chunk exactly gets an empty chunk to end it.
pub fn statustext_chunks(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for ch in text.chars() {
        if cur.len() + ch.len_utf8() > 50 {
            out.push(std::mem::take(&mut cur));
        }
        cur.push(ch);
    }
    let full = cur.len() == 50;
    out.push(cur);
    if full && out.len() > 1 {
        out.push(String::new());
    }
    out.truncate(255);
    out
}

/// Result of a physics-thread request as a MAV_RESULT.
pub fn result_of(r: Result<(), Refusal>) -> MavResult {
    match r {
        Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
        Err(Refusal::Denied) => MavResult::MAV_RESULT_DENIED,
        Err(Refusal::Temporary) => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
    }
}

impl Protocol {
    /// Protocol state for a vehicle with `params`, talking to the physics thread.
    pub fn new(
        id: Identity,
        params: Params,
        index: usize,
        requests: Sender<Addressed>,
        status: watch::Receiver<Fleet>,
    ) -> Self {
        let now = Instant::now();
        let streams = Schedules::new(now);
        let capacity_mah = params.battery.capacity_mah;
        let s = &params.simulation;
        let home = Home {
            lat_deg: s.home_lat_deg,
            lon_deg: s.home_lon_deg,
            alt_m: s.home_alt_m,
        };
        let missions = MissionTransfer::new(home, id.autopilot);
        Protocol {
            id,
            seq: 0,
            table: ParamTable {
                params,
                ap: ApValues::new(id.sysid, 0.0, capacity_mah),
            },
            home,
            index,
            requests,
            status,
            streams,
            missions,
            out: Vec::new(),
            reply_to: None,
            reply_link: None,
            no_links: Arc::from(Vec::new()),
            commands_acked: 0,
            lateness_us: Vec::new(),
            started: now,
            fault_reported: false,
            failsafe: GcsFailsafe::new(None),
            signer: None,
            text_id: 0,
            budget: Budget::default(),
        }
    }

    /// Home.
    pub fn home(&self) -> Home {
        self.home
    }

    /// The latest status from the physics thread.
    pub fn status(&self) -> Status {
        self.status.borrow()[self.index]
    }

    /// Queues a message for sending: to the requester while a message is being handled,
    /// otherwise to everyone.
    pub fn send(&mut self, m: MavMessage) {
        let to = self.dest();
        self.out.push((to, Pending::Msg(m)));
    }

    /// Where what is sent now goes: to the requester while a message is being handled,
    /// otherwise to every link.
    fn dest(&self) -> Dest {
        match self.reply_to {
            Some(p) => Dest::Peer(p),
            None => Dest::All {
                except: self.no_links.clone(),
            },
        }
    }

    /// Encodes and removes the queued messages (each with the next sequence number).
    pub fn take_frames(&mut self) -> Vec<Outgoing> {
        let out = std::mem::take(&mut self.out);
        out.iter()
            .map(|(to, m)| {
                let (sys, comp, seq) = (self.id.sysid, self.id.compid, self.seq);
                let frame = match (m, &self.signer) {
                    (Pending::Msg(m), Some(s)) => s.encode(sys, comp, seq, m),
                    (Pending::Msg(m), None) => super::codec::encode(sys, comp, seq, m),
                    (
                        Pending::Raw {
                            msg_id,
                            extra_crc,
                            payload,
                        },
                        signer,
                    ) => {
                        let flags = u8::from(signer.is_some());
                        let f = super::codec::encode_raw(
                            sys, comp, seq, *msg_id, *extra_crc, payload, flags,
                        );
                        match signer {
                            Some(s) => s.sign_raw(&f),
                            None => f,
                        }
                    }
                };
                self.seq = self.seq.wrapping_add(1);
                Outgoing {
                    to: to.clone(),
                    frame,
                }
            })
            .collect()
    }

    /// Signs every frame sent from now on with `signer`.
    pub fn set_signer(&mut self, signer: Arc<Signer>) {
        self.signer = Some(signer);
    }

    /// Sends a request to the physics thread and waits for its verdict.
    pub async fn ask(&self, make: impl FnOnce(Reply) -> Request) -> MavResult {
        let (tx, rx) = oneshot::channel();
        let reply = Reply::new(move |v| {
            let _ = tx.send(v);
        });
        if self.requests.send((self.index, make(reply))).is_err() {
            return MavResult::MAV_RESULT_FAILED;
        }
        match tokio::time::timeout(Duration::from_secs(2), rx).await {
            Ok(Ok(r)) => result_of(r),
            _ => MavResult::MAV_RESULT_FAILED,
        }
    }

    /// Sends a request that needs no answer.
    pub fn tell(&self, r: Request) {
        let _ = self.requests.send((self.index, r));
    }

    /// Builds the messages of stream `id` now.
    pub fn build(&self, id: u32) -> Vec<MavMessage> {
        let s = self.status();
        let c = Context {
            id: &self.id,
            params: &self.table.params,
            home: &self.home,
        };
        telemetry::build(id, &c, &s)
    }

    /// Sends every stream that is due; also runs mission-upload timeouts.
    pub fn tick(&mut self, now: Instant) {
        let finite = self.status().finite;
        if !finite && !self.fault_reported {
            self.fault_reported = true;
            tracing::error!("system {}: the vehicle state is no longer finite; it is frozen and its state is not sent", self.id.sysid);
            self.statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Numerical fault: state not finite, vehicle frozen",
            );
        }
        let warm = now.duration_since(self.started) > Duration::from_secs(1);
        // Never send a non-finite state.
        for due in self
            .streams
            .due(now, |id| finite || FAULT_SAFE.contains(&id))
        {
            if let Some(late) = due.late.filter(|_| warm) {
                if self.lateness_us.len() < LATENESS_SAMPLES {
                    self.lateness_us
                        .push(late.as_micros().min(u32::MAX as u128) as u32);
                }
            }
            let msgs = self.build(due.id);
            self.out
                .extend(msgs.into_iter().map(|m| (due.to.clone(), Pending::Msg(m))));
        }
        let o = self.missions.tick(now);
        self.apply(o);
        self.run_failsafe(now);
    }

    /// Sets the ground-station link-loss failsafe's timeout (`FS_GCS_TIMEOUT`), s; 0 turns it
    /// off (`FS_GCS_ENABLE` 0). The rule is in [`super::failsafe`].
    pub fn set_failsafe(&mut self, secs: f64) {
        let on = secs > 0.0 && secs.is_finite();
        self.table.ap.fs_gcs_enable = f64::from(u8::from(on));
        if on {
            self.table.ap.fs_gcs_timeout = secs;
        }
        self.apply_failsafe();
    }

    /// The failsafe's timeout from `FS_GCS_ENABLE` / `FS_GCS_TIMEOUT` (the one place it is kept).
    fn apply_failsafe(&mut self) {
        let fs = self.table.ap.failsafe_s();
        self.failsafe.timeout = (fs > 0.0).then(|| Duration::from_secs_f64(fs));
    }

    fn run_failsafe(&mut self, now: Instant) {
        let st = self.status();
        let mode_to = |m: crate::sim::Mode| Request::SetMode(m, Reply::ignored());
        let sysid = self.id.sysid;
        match self.failsafe.check(now, st.armed, st.mode) {
            Some(Action::Hold) => {
                tracing::warn!("system {sysid}: ground-station link lost, holding (LOITER)");
                self.statustext(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Failsafe: GCS link lost, LOITER",
                );
                self.tell(mode_to(crate::sim::Mode::Loiter));
            }
            Some(Action::Land) => {
                tracing::warn!("system {sysid}: ground-station link still lost, landing");
                self.statustext(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Failsafe: GCS link lost, LAND",
                );
                self.tell(mode_to(crate::sim::Mode::Land));
            }
            Some(Action::Regained) => {
                tracing::info!("system {sysid}: ground-station link regained");
                self.statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    "GCS link regained: ground station in control",
                );
            }
            None => {}
        }
    }

    /// When the next stream is due (at most 100 ms ahead, for upload timeouts).
    pub fn next_due(&self) -> Instant {
        let cap = Instant::now() + Duration::from_millis(100);
        self.streams.next_due().map_or(cap, |t| t.min(cap))
    }

    /// Sets the interval of stream `id` for the link of the message being handled (the
    /// default schedule outside a message): `None` = off, `Some(None)` = default. False if
    /// unknown. Floors in [`super::streams`].
    pub fn set_interval(&mut self, id: u32, iv: Option<Option<Duration>>) -> bool {
        self.streams.set(self.reply_link, id, iv)
    }

    /// Current interval of stream `id` for the link of the message being handled, µs (−1
    /// off, 0 unknown).
    pub fn interval_us(&self, id: u32) -> i32 {
        self.streams.interval_us(self.reply_link, id)
    }

    /// Drops the stream rates of links that `open` says have closed.
    pub fn forget_closed_links(&mut self, open: impl Fn(LinkId) -> bool) {
        self.streams.forget_closed(open);
    }

    /// Texts longer than 50 bytes go out in chunks with a common nonzero `id` and increasing
    /// `chunk_seq`, as the MAVLink spec describes (QGroundControl and pymavlink join them).
    pub fn statustext(&mut self, severity: MavSeverity, text: &str) {
        let chunks = statustext_chunks(&ascii(text));
        let id = if chunks.len() > 1 {
            self.text_id = self.text_id.wrapping_add(1).max(1);
            self.text_id
        } else {
            0
        };
        for (k, c) in chunks.iter().enumerate() {
            self.send(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: c.as_str().into(),
                id,
                chunk_seq: k as u8,
            }));
        }
    }

    /// Reports a flight event.
    pub fn on_event(&mut self, e: FlightEvent) {
        use MavSeverity::*;
        match e {
            FlightEvent::Armed => self.statustext(MAV_SEVERITY_INFO, "Armed"),
            FlightEvent::Disarmed(why) => {
                self.statustext(MAV_SEVERITY_INFO, &format!("Disarmed ({why})"))
            }
            FlightEvent::ModeChanged(m) => {
                self.statustext(MAV_SEVERITY_INFO, &format!("Mode {}", m.name()));
                self.send(modes::current_mode(m));
                let s = self.status();
                self.send(modes::heartbeat(&self.id, &Status { mode: m, ..s }));
            }
            FlightEvent::ItemReached(seq) => {
                self.send(MavMessage::MISSION_ITEM_REACHED(
                    MISSION_ITEM_REACHED_DATA { seq },
                ));
                self.statustext(MAV_SEVERITY_INFO, &format!("Reached command #{seq}"));
            }
            FlightEvent::CurrentItem(seq) => {
                // The event's own number: the published status may lag it.
                let s = Status {
                    mission_seq: seq,
                    ..self.status()
                };
                self.send(telemetry::mission_current(&s));
            }
            FlightEvent::MissionComplete => self.statustext(MAV_SEVERITY_INFO, "Mission complete"),
            FlightEvent::Landed => self.statustext(MAV_SEVERITY_INFO, "Landed"),
            FlightEvent::Skipped(seq, cmd) => self.statustext(
                MAV_SEVERITY_WARNING,
                &format!("Skipped item {seq}: command {cmd} not flown"),
            ),
            FlightEvent::Alarm(a) => {
                let text = crate::sim::safety::alarm_text(a);
                tracing::warn!("system {}: {text}", self.id.sysid);
                self.statustext(MAV_SEVERITY_CRITICAL, text);
            }
        }
    }

    /// Answers a valid frame the dialect cannot represent, as the protocol requires (see
    /// [`super::unparsed`]), if it is addressed to us.
    fn answer_unparsed(&mut self, o: Owed, header: MavHeader) {
        let (sys, comp) = o.target;
        if !((sys == 0 || sys == self.id.sysid) && (comp == 0 || comp == self.id.compid)) {
            return;
        }
        let peer = (header.system_id as u8, header.component_id);
        let ((msg_id, extra_crc), payload) = match o.reply {
            OwedReply::CommandAck { command } => {
                self.commands_acked += 1;
                let unsupported = MavResult::MAV_RESULT_UNSUPPORTED as u8;
                (
                    unparsed::COMMAND_ACK,
                    unparsed::command_ack_payload(command, unsupported, peer),
                )
            }
            OwedReply::MissionAck {
                result,
                mission_type,
            } => {
                self.missions.end_upload_of(peer); // an error ACK ends the transfer
                (
                    unparsed::MISSION_ACK,
                    unparsed::mission_ack_payload(result, mission_type, peer),
                )
            }
        };
        let to = self.dest();
        self.out.push((
            to,
            Pending::Raw {
                msg_id,
                extra_crc,
                payload,
            },
        ));
    }

    /// Whether a message with this target is for us.
    fn for_us(&self, msg: &MavMessage) -> bool {
        let sys_ok = msg
            .target_system_id()
            .map(|t| t == 0 || t == self.id.sysid)
            .unwrap_or(true);
        let comp_ok = msg
            .target_component_id()
            .map(|t| t == 0 || t == self.id.compid)
            .unwrap_or(true);
        sys_ok && comp_ok
    }

    /// Handles one inbound message; replies go to its sender only.
    pub async fn handle(&mut self, inc: Incoming) {
        self.reply_to = Some(inc.from);
        self.reply_link = Some(inc.link);
        self.handle_inner(inc).await;
        self.reply_to = None;
        self.reply_link = None;
    }

    async fn handle_inner(&mut self, inc: Incoming) {
        let Incoming { header, body, .. } = inc;
        if header.system_id == self.id.sysid as u32 && header.component_id == self.id.compid {
            return; // our own frame echoed back
        }
        let peer = (header.system_id as u8, header.component_id);
        let now = Instant::now();
        let msg = match body {
            Body::Msg(m) => m,
            Body::Owed(o) => {
                self.failsafe.on_frame(peer, false, false, now);
                return self.answer_unparsed(o, header);
            }
        };
        let gcs_heartbeat =
            matches!(&msg, MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_GCS);
        let for_us = self.for_us(&msg);
        self.failsafe
            .on_frame(peer, gcs_heartbeat, for_us && commands(&msg), now);
        if matches!(msg, MavMessage::HEARTBEAT(_)) || !for_us {
            return;
        }
        match msg {
            MavMessage::COMMAND_LONG(c) => self.command_long(c, peer).await,
            MavMessage::COMMAND_INT(c) => self.command_int(c, peer).await,
            MavMessage::SET_MODE(m)
                if m.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) =>
            {
                if let Some(mode) = crate::sim::Mode::from_number(m.custom_mode) {
                    let _ = self.ask(|r| Request::SetMode(mode, r)).await;
                }
            }
            // One list per peer per second (see `budget`): a flood costs the others nothing.
            MavMessage::PARAM_REQUEST_LIST(_)
                if self.reply_to.is_none_or(|p| self.budget.allow(p, now)) =>
            {
                for m in self.table.list() {
                    self.send(m);
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                if let Some(m) = self.table.read(&r) {
                    self.send(m);
                }
            }
            MavMessage::PARAM_SET(p) => self.param_set(&p),
            MavMessage::MISSION_COUNT(c) => {
                let o = self.missions.count(&c, peer, now);
                self.apply(o);
            }
            MavMessage::MISSION_ITEM_INT(it) => {
                let o = self.missions.item(it, peer, now, &self.table.ap.fence);
                self.apply(o);
            }
            MavMessage::MISSION_ITEM(it) => {
                let o =
                    self.missions
                        .item(mission::from_float(&it), peer, now, &self.table.ap.fence);
                self.apply(o);
            }
            MavMessage::MISSION_REQUEST_LIST(r) => {
                let o = self.missions.request_list(r.mission_type, peer);
                self.apply(o);
            }
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq, mission_type, ..
            })
            | MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq, mission_type, ..
            }) => {
                let current = self.status().mission_seq;
                let o = self.missions.request(seq, mission_type, peer, current);
                self.apply(o);
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                let o = self.missions.clear(c.mission_type, peer);
                self.apply(o);
            }
            MavMessage::MISSION_SET_CURRENT(c) => {
                let seq = c.seq;
                let _ = self.ask(|r| Request::SetCurrent(seq, r)).await;
                let s = self.status();
                self.send(telemetry::mission_current(&s));
            }
            MavMessage::MANUAL_CONTROL(m) => self.manual_control(&m),
            MavMessage::RC_CHANNELS_OVERRIDE(rc) => self.rc_override(&rc),
            MavMessage::SET_ACTUATOR_CONTROL_TARGET(a) => {
                let c = a.controls.map(|v| v as f64);
                self.tell(Request::Manual(ManualInput {
                    roll: Some(c[0]).filter(|v| v.is_finite()),
                    pitch: Some(c[1]).filter(|v| v.is_finite()),
                    yaw: Some(c[2]).filter(|v| v.is_finite()),
                    thrust: Some(c[3]).filter(|v| v.is_finite()),
                }));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) => self.position_target_local(&t).await,
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => self.position_target_global(&t).await,
            MavMessage::REQUEST_DATA_STREAM(r) => {
                let iv = if r.start_stop == 0 || r.req_message_rate == 0 {
                    None
                } else {
                    Some(Some(Duration::from_secs_f64(
                        1.0 / r.req_message_rate as f64,
                    )))
                };
                for id in telemetry::stream_group(r.req_stream_id) {
                    self.set_interval(*id, iv);
                }
            }
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                // Never 0: a TIMESYNC with tc1 = 0 is a request, not an answer (the physics
                // may not have stepped yet).
                let now_ns = (self.status().snap.t * 1e9).max(1.0);
                self.send(MavMessage::TIMESYNC(TIMESYNC_DATA {
                    tc1: now_ns as i64,
                    ts1: t.ts1,
                    target_system: peer.0,
                    target_component: peer.1,
                }));
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => self.ftp_nak(&f, peer),
            _ => {}
        }
    }

    /// Answers any MAVLink FTP request with a NAK (FileNotFound for opens and reads, else
    /// UnknownCommand), so clients fall back to the parameter and mission protocols at once.
    fn ftp_nak(&mut self, f: &FILE_TRANSFER_PROTOCOL_DATA, peer: (u8, u8)) {
        let p = &f.payload;
        let seq = u16::from_le_bytes([p[0], p[1]]).wrapping_add(1);
        let opcode = p[3];
        let err = if matches!(opcode, 3..=5 | 15) { 10 } else { 7 };
        let mut payload = [0u8; 251];
        payload[..2].copy_from_slice(&seq.to_le_bytes());
        payload[2] = p[2];
        payload[3] = 129; // NAK
        payload[4] = 1; // size
        payload[5] = opcode;
        payload[12] = err;
        self.send(MavMessage::FILE_TRANSFER_PROTOCOL(
            FILE_TRANSFER_PROTOCOL_DATA {
                target_network: 0,
                target_system: peer.0,
                target_component: peer.1,
                payload,
            },
        ));
    }

    /// PARAM_VALUE for index `i`: the vehicle's own parameters first, then ArduPilot's names.
    pub fn param_value(&mut self, i: usize) {
        if let Some(m) = self.table.value(i) {
            self.send(m);
        }
    }

    /// PARAM_SET: the echo and any refusal to the requester, a fault notice to everyone, the
    /// change to the physics.
    fn param_set(&mut self, p: &PARAM_SET_DATA) {
        let o = self.table.set(p);
        // The echo first (what a parameter client waits for), then the explanation.
        if let Some(m) = o.echo {
            self.send(m);
        }
        if let Some(why) = o.refused {
            self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &why);
        }
        if let Some(text) = o.announce {
            // Everyone should know, not only the peer that injected it.
            tracing::warn!("system {}: {text}", self.id.sysid);
            let to = self.reply_to.take();
            self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
            self.reply_to = to;
        }
        match o.change {
            Change::None => {}
            Change::Vehicle(next) => self.tell(Request::Params(next)),
            Change::ArduPilot => {
                self.apply_failsafe();
                let ap = &self.table.ap;
                let r = Request::Guidance(ap.limits, ap.rtl_alt_m, ap.fence, ap.safety);
                self.tell(r);
            }
        }
    }

    fn manual_control(&mut self, m: &MANUAL_CONTROL_DATA) {
        if m.target != self.id.sysid {
            return;
        }
        let axis = |v: i16| (v != i16::MAX).then_some(v as f64 / 1000.0);
        self.tell(Request::Manual(ManualInput {
            thrust: axis(m.z),
            pitch: axis(m.x).map(|x| -x),
            roll: axis(m.y),
            yaw: axis(m.r),
        }));
    }

    fn rc_override(&mut self, rc: &RC_CHANNELS_OVERRIDE_DATA) {
        let used = |v: u16| v != 0 && v != u16::MAX;
        let centred = |v: u16| used(v).then(|| (v as f64 - 1500.0) / 500.0);
        self.tell(Request::Manual(ManualInput {
            roll: centred(rc.chan1_raw),
            pitch: centred(rc.chan2_raw),
            thrust: used(rc.chan3_raw).then(|| (rc.chan3_raw as f64 - 1000.0) / 1000.0),
            yaw: centred(rc.chan4_raw),
        }));
    }

    /// Sends what the mission handler produced: replies to the requester (or everyone),
    /// warnings, a new mission for the physics.
    fn apply(&mut self, o: Outcome) {
        for (to, m) in o.send {
            match to {
                To::Requester => self.send(m),
                To::All => {
                    let held = self.reply_to.take();
                    self.send(m);
                    self.reply_to = held;
                }
            }
        }
        for w in o.warnings {
            self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &w);
        }
        if let Some(entries) = o.mission {
            self.tell(Request::Mission(entries));
        }
    }

    /// Loads a mission (for `--mission FILE`): items with seq 0..n as the personality expects.
    pub fn preload_mission(
        &mut self,
        items: Vec<MISSION_ITEM_INT_DATA>,
    ) -> Result<usize, mission::ItemError> {
        let entries = self.missions.preload(items)?;
        let n = entries.len();
        self.tell(Request::Mission(entries));
        Ok(n)
    }

    /// Acknowledges a command to its sender.
    pub fn ack(&mut self, command: MavCmd, result: MavResult, peer: (u8, u8)) {
        self.commands_acked += 1;
        self.send(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: peer.0,
            target_component: peer.1,
        }));
    }

    /// The sender header of a frame we send (for tests).
    pub fn header(&self) -> MavHeader {
        MavHeader {
            system_id: self.id.sysid as u32,
            component_id: self.id.compid,
            sequence: self.seq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::codec::Decoder;
    use crate::link::modes::AutopilotKind;
    use crate::sim::{MissionState, Mode, Snapshot};
    use std::sync::Arc;

    #[test]
    fn a_non_finite_state_is_reported_and_never_sent() {
        let snap = Snapshot {
            pos_n: [f64::NAN; 3],
            euler: [f64::NAN; 3],
            ..Default::default()
        };
        let st = Status {
            snap,
            mode: Mode::Loiter,
            armed: true,
            mission_seq: 0,
            mission_len: 0,
            mission_state: MissionState::NoMission,
            landing: false,
            realtime_factor: 1.0,
            steps: 10,
            overruns: 0,
            finite: false,
            external: false,
        };
        let (_tx, rx) = watch::channel(Arc::new(vec![st]));
        let (req, _r) = std::sync::mpsc::channel();
        let id = Identity {
            sysid: 1,
            compid: 1,
            autopilot: AutopilotKind::ArduPilot,
        };
        let mut p = Protocol::new(id, Params::default(), 0, req, rx);
        p.tick(Instant::now() + Duration::from_secs(2));
        let mut d = Decoder::new();
        for f in p.take_frames() {
            d.push(&f.frame);
        }
        let mut ids = Vec::new();
        let mut critical = false;
        while let Some((_, m, _)) = d.next_frame() {
            if let MavMessage::STATUSTEXT(t) = &m {
                critical |= t.severity == MavSeverity::MAV_SEVERITY_CRITICAL;
            }
            if let MavMessage::HEARTBEAT(h) = &m {
                assert_eq!(h.system_status, MavState::MAV_STATE_CRITICAL);
            }
            ids.push(m.message_id());
        }
        assert!(critical && ids.contains(&0));
        for state in [24u32, 30, 31, 32, 33, 74, 105, 141] {
            assert!(
                !ids.contains(&state),
                "message {state} sent with a non-finite state"
            );
        }
    }

    #[test]
    fn statustext_is_ascii() {
        assert_eq!(
            ascii("`vehicle.inertia_xx` = 20 is out of range [1e-5, 10] (kg·m²), 9.81 m/s² at 14°"),
            "`vehicle.inertia_xx` = 20 is out of range [1e-5, 10] (kg*m^2), 9.81 m/s^2 at 14deg"
        );
        assert_eq!(ascii("−1 ≤ ψ ≤ 1 あ"), "-1 <= psi <= 1 ?");
    }

    #[test]
    fn long_statustexts_are_chunked() {
        assert_eq!(statustext_chunks("short"), vec!["short".to_string()]);
        let t = "é".repeat(30); // 60 bytes, 2-byte characters
        let c = statustext_chunks(&t);
        assert_eq!(c.len(), 2);
        assert!(c.iter().all(|x| x.len() <= 50));
        assert_eq!(c.concat(), t);
        let exact = "x".repeat(100);
        let c = statustext_chunks(&exact);
        assert_eq!(c.len(), 3, "two full chunks and an empty end");
        assert_eq!(c[2], "");
    }
}
