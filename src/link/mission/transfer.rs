//! The mission transfer handler: upload (vehicle-driven requests, asked again on timeout), download and
//! clear of the mission, the fence and the rally points, as a struct that owns the store and
//! returns what to send. It takes the time as an
//! argument, so tests drive its timeouts with a fake clock.

use std::sync::Arc;
use std::time::Instant;

use mavlink::dialects::ardupilotmega::*;

use super::items::{self, MissionStore};
use super::retry::Retry;
use crate::link::vehicle::modes::AutopilotKind;
use crate::sim::flight::Fence;
use crate::sim::geo::Home;
use crate::sim::geofence::Shapes;
use crate::sim::{MissionEntry, NavItem};

pub use super::outcome::{Outcome, Plan};
pub use crate::link::vehicle::outbox::To;

/// The mission store and its transfers.
#[derive(Debug, Clone)]
pub struct MissionTransfer {
    /// Stored items and any upload in progress.
    pub store: MissionStore,
    /// Counts changes of the stored mission (for views that redraw it).
    pub generation: u64,
    /// The fence's items, as uploaded.
    pub fence_items: Vec<MISSION_ITEM_INT_DATA>,
    /// The rally points' items, as uploaded.
    pub rally_items: Vec<MISSION_ITEM_INT_DATA>,
    /// What they mean.
    pub plan: Plan,
    /// The upload finished last, while no other has begun: its last item and ACK.
    finished: Option<items::Finished>,
    home: Home,
    autopilot: AutopilotKind,
}

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;
const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

impl MissionTransfer {
    /// An empty store (with home as item 0 for the ArduPilot personality).
    pub fn new(home: Home, autopilot: AutopilotKind) -> MissionTransfer {
        let mut store = MissionStore::default();
        if autopilot == AutopilotKind::ArduPilot {
            store.items.push(items::home_item(&home, (0, 0)));
        }
        MissionTransfer {
            store,
            generation: 0,
            fence_items: Vec::new(),
            rally_items: Vec::new(),
            plan: (Arc::new(Shapes::default()), Arc::from(Vec::new())),
            finished: None,
            home,
            autopilot,
        }
    }

    /// The outcome of a mission-protocol message from `peer` at `now` (`None` for other
    /// messages); `current` gives the item in flight (for MISSION_REQUEST answers).
    pub fn on_message(
        &mut self,
        msg: &MavMessage,
        peer: (u8, u8),
        now: Instant,
        fence: &Fence,
        current: impl FnOnce() -> u16,
    ) -> Option<Outcome> {
        Some(match msg {
            MavMessage::MISSION_COUNT(c) => self.count(c, peer, now),
            MavMessage::MISSION_ITEM_INT(it) => self.item(it.clone(), peer, now, fence),
            MavMessage::MISSION_ITEM(it) => self.item(items::from_float(it), peer, now, fence),
            MavMessage::MISSION_REQUEST_LIST(r) => self.request_list(r.mission_type, peer),
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq, mission_type, ..
            })
            | MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq, mission_type, ..
            }) => self.request(*seq, *mission_type, peer, current()),
            MavMessage::MISSION_CLEAR_ALL(c) => self.clear(c.mission_type, peer),
            _ => return None,
        })
    }

    /// MISSION_COUNT from `peer` at `now`: starts an upload (or refuses it).
    pub fn count(&mut self, c: &MISSION_COUNT_DATA, peer: (u8, u8), now: Instant) -> Outcome {
        let refuse = |r| Outcome::reply(items::ack(peer, r, c.mission_type));
        if ![MISSION, FENCE, RALLY].contains(&c.mission_type) {
            return refuse(MavMissionResult::MAV_MISSION_UNSUPPORTED);
        }
        if c.count > items::MAX_ITEMS {
            return refuse(MavMissionResult::MAV_MISSION_NO_SPACE);
        }
        if self.store.upload.as_ref().is_some_and(|up| up.peer != peer) {
            // Another peer's upload is alive (it times out as usual): refuse, as ArduPilot.
            return refuse(MavMissionResult::MAV_MISSION_DENIED);
        }
        if c.count == 0 {
            return self.clear(c.mission_type, peer);
        }
        self.finished = None;
        self.store.upload = Some(items::Upload {
            count: c.count,
            items: Vec::with_capacity(c.count as usize),
            peer,
            retry: Retry::new(now),
            mission_type: c.mission_type,
        });
        Outcome::reply(items::request_of(0, peer, c.mission_type))
    }

    /// MISSION_ITEM_INT from `peer` at `now`; the last item ends the upload, checked against
    /// `fence`.
    pub fn item(
        &mut self,
        it: MISSION_ITEM_INT_DATA,
        peer: (u8, u8),
        now: Instant,
        fence: &Fence,
    ) -> Outcome {
        let Some(up) = self.store.upload.as_mut() else {
            return self.acked_again(&it, peer);
        };
        if up.peer != peer || it.mission_type != up.mission_type {
            return Outcome::default();
        }
        let (expected, t) = (up.items.len() as u16, up.mission_type);
        if it.seq < expected {
            // A late or repeated item (a lossy link crosses requests and answers): the sender
            // is there; the item expected is asked for when its time comes. Not at once: each
            // answer to an extra request would be one more late item, and so on for the rest
            // of the upload. (ArduPilot answers INVALID_SEQUENCE, which ends MAVSDK's upload.)
            up.retry.heard_other(now);
            return Outcome::default();
        }
        if it.seq > expected {
            return Outcome::reply(items::request_of(expected, peer, t));
        }
        let seq = it.seq;
        up.items.push(it);
        if up.items.len() < up.count as usize {
            up.retry.answered(now);
            return Outcome::reply(items::request_of(up.items.len() as u16, peer, t));
        }
        let up = self.store.upload.take().expect("checked above");
        let o = self.complete(up, peer, fence);
        self.finished = o.send.iter().find_map(|(_, m)| match m {
            MavMessage::MISSION_ACK(_) => Some(items::Finished {
                peer,
                mission_type: t,
                last: seq,
                ack: m.clone(),
            }),
            _ => None,
        });
        o
    }

    /// The last item of the upload just finished, from `peer` again: its ACK was lost (a client
    /// sends the last item again when no ACK comes), so it is sent again; any other item with
    /// no upload in progress is ignored.
    fn acked_again(&self, it: &MISSION_ITEM_INT_DATA, peer: (u8, u8)) -> Outcome {
        match &self.finished {
            Some(f) if f.peer == peer && f.mission_type == it.mission_type && f.last == it.seq => {
                Outcome::reply(f.ack.clone())
            }
            _ => Outcome::default(),
        }
    }

    /// Stores (or refuses) what a finished upload `up` from `peer` holds, checked against
    /// `fence`: the outcome with its MISSION_ACK.
    fn complete(&mut self, up: items::Upload, peer: (u8, u8), fence: &Fence) -> Outcome {
        let t = up.mission_type;
        if t != MISSION {
            return self.plan_uploaded(t, up.items, peer);
        }
        let ack = |r| (To::Requester, items::ack(peer, r, MISSION));
        match items::to_entries(&up.items, &self.home, self.autopilot) {
            Ok(entries) => match entries.iter().find(|e| !fence.admits(&e.item)) {
                Some(e) => Outcome {
                    send: vec![ack(MavMissionResult::MAV_MISSION_INVALID)],
                    warnings: vec![format!(
                        "Mission refused: item {} lies beyond FENCE_RADIUS {} m / FENCE_ALT_MAX {} m",
                        e.seq, fence.radius_m, fence.alt_max_m
                    )],
                    ..Outcome::default()
                },
                None => {
                    self.store.items = up.items;
                    self.generation += 1;
                    Outcome {
                        send: vec![ack(MavMissionResult::MAV_MISSION_ACCEPTED)],
                        mission: Some(entries),
                        ..Outcome::default()
                    }
                }
            },
            Err(e) => {
                let result = match e {
                    items::ItemError::Frame(..) => {
                        MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
                    }
                    items::ItemError::Coordinates(..) => MavMissionResult::MAV_MISSION_INVALID,
                };
                Outcome {
                    send: vec![ack(result)],
                    warnings: vec![format!("Mission refused: {e}")],
                    ..Outcome::default()
                }
            }
        }
    }

    /// At `now`: asks again for an item not received within the re-request time, and
    /// cancels the upload when no item has come for [`retry::UPLOAD_TIMEOUT`] (see
    /// [`super::retry`]).
    pub fn tick(&mut self, now: Instant) -> Outcome {
        let Some(up) = self.store.upload.as_mut() else {
            return Outcome::default();
        };
        let (peer, t) = (up.peer, up.mission_type);
        if now >= up.retry.cancel_at() {
            self.store.upload = None;
            let cancelled = MavMissionResult::MAV_MISSION_OPERATION_CANCELLED;
            return Outcome {
                send: vec![(To::All, items::ack(peer, cancelled, t))],
                ..Outcome::default()
            };
        }
        if now < up.retry.ask_at() {
            return Outcome::default();
        }
        up.retry.asked_again(now);
        Outcome {
            send: vec![(To::All, items::request_of(up.items.len() as u16, peer, t))],
            ..Outcome::default()
        }
    }

    /// When [`MissionTransfer::tick`] next has something to do: the upload's next request
    /// or its cancel (`None` without an upload).
    pub fn next_due(&self) -> Option<Instant> {
        Some(self.store.upload.as_ref()?.retry.due())
    }

    /// Ends `peer`'s upload, if it has one (an error ACK for it was sent elsewhere).
    pub fn end_upload_of(&mut self, peer: (u8, u8)) {
        if self.store.upload.as_ref().is_some_and(|u| u.peer == peer) {
            self.store.upload = None;
        }
    }

    /// MISSION_REQUEST_LIST: the count (0 for other mission types).
    pub fn request_list(&self, t: MavMissionType, peer: (u8, u8)) -> Outcome {
        let count = self.items_of(t).map_or(0, |i| i.len() as u16);
        Outcome::reply(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: peer.0,
            target_component: peer.1,
            mission_type: t,
            opaque_id: 0,
        }))
    }

    /// MISSION_REQUEST(_INT) for `seq`; `current` is the item in progress.
    pub fn request(&self, seq: u16, t: MavMissionType, peer: (u8, u8), current: u16) -> Outcome {
        let Some(items) = self.items_of(t).filter(|i| (seq as usize) < i.len()) else {
            let invalid = MavMissionResult::MAV_MISSION_INVALID_SEQUENCE;
            return Outcome::reply(items::ack(peer, invalid, t));
        };
        if t != MISSION {
            let mut it = items[seq as usize].clone();
            (it.target_system, it.target_component, it.current) = (peer.0, peer.1, 0);
            return Outcome::reply(MavMessage::MISSION_ITEM_INT(it));
        }
        let mut it = if seq == 0 && self.autopilot == AutopilotKind::ArduPilot {
            items::home_item(&self.home, peer)
        } else {
            self.store.items[seq as usize].clone()
        };
        it.target_system = peer.0;
        it.target_component = peer.1;
        it.current = u8::from(seq == current);
        Outcome::reply(MavMessage::MISSION_ITEM_INT(it))
    }

    /// The stored mission's positions (waypoints, loiters, landings), NED from home, m.
    pub fn waypoints(&self) -> Vec<[f64; 3]> {
        let Ok(entries) = items::to_entries(&self.store.items, &self.home, self.autopilot) else {
            return Vec::new();
        };
        entries
            .iter()
            .filter_map(|e| match e.item {
                NavItem::Waypoint { pos_n, .. } | NavItem::LoiterTime { pos_n, .. } => Some(pos_n),
                NavItem::Land {
                    pos_n: Some([n, e]),
                } => Some([n, e, 0.0]),
                _ => None,
            })
            .collect()
    }

    /// MISSION_CLEAR_ALL (or a count of 0).
    pub fn clear(&mut self, t: MavMissionType, peer: (u8, u8)) -> Outcome {
        let mut out = Outcome::reply(items::ack(peer, MavMissionResult::MAV_MISSION_ACCEPTED, t));
        let all = t == MavMissionType::MAV_MISSION_TYPE_ALL;
        if t == MISSION || all {
            let keep = usize::from(self.autopilot == AutopilotKind::ArduPilot);
            self.store.items.truncate(keep);
            self.generation += 1;
            self.store.upload = None;
            out.mission = Some(Vec::new());
        }
        if t == FENCE || all {
            self.fence_items.clear();
            self.plan.0 = Arc::new(Shapes::default());
            out.plan = Some(self.plan.clone());
        }
        if t == RALLY || all {
            self.rally_items.clear();
            self.plan.1 = Arc::from(Vec::new());
            out.plan = Some(self.plan.clone());
        }
        out
    }

    /// The stored items of type `t` (None for types not offered).
    fn items_of(&self, t: MavMissionType) -> Option<&Vec<MISSION_ITEM_INT_DATA>> {
        match t {
            MISSION => Some(&self.store.items),
            FENCE => Some(&self.fence_items),
            RALLY => Some(&self.rally_items),
            _ => None,
        }
    }

    /// A whole fence or rally upload: read into zones or points (refused with the item and
    /// the reason), stored, and handed to the physics.
    fn plan_uploaded(
        &mut self,
        t: MavMissionType,
        items: Vec<MISSION_ITEM_INT_DATA>,
        peer: (u8, u8),
    ) -> Outcome {
        let read = if t == FENCE {
            super::plan_items::shapes(&items, &self.home).map(|s| self.plan.0 = Arc::new(s))
        } else {
            super::plan_items::rally(&items, &self.home).map(|r| self.plan.1 = Arc::from(r))
        };
        let what = if t == FENCE { "Fence" } else { "Rally points" };
        match read {
            Ok(()) => {
                if t == FENCE {
                    self.fence_items = items;
                } else {
                    self.rally_items = items;
                }
                Outcome {
                    send: vec![(
                        To::Requester,
                        items::ack(peer, MavMissionResult::MAV_MISSION_ACCEPTED, t),
                    )],
                    plan: Some(self.plan.clone()),
                    ..Outcome::default()
                }
            }
            Err((seq, why)) => Outcome {
                send: vec![(
                    To::Requester,
                    items::ack(peer, MavMissionResult::MAV_MISSION_INVALID, t),
                )],
                warnings: vec![format!("{what} refused: item {seq}: {why}")],
                ..Outcome::default()
            },
        }
    }

    /// Loads a mission (for `--mission FILE`): items with seq 0..n as the personality expects.
    pub fn preload(
        &mut self,
        items: Vec<MISSION_ITEM_INT_DATA>,
    ) -> Result<Vec<MissionEntry>, items::ItemError> {
        let entries = items::to_entries(&items, &self.home, self.autopilot)?;
        self.store.items = items;
        self.generation += 1;
        Ok(entries)
    }
}

#[cfg(test)]
#[path = "transfer_tests.rs"]
mod tests;
