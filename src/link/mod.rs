//! The MAVLink side: the vehicle as ground stations and autopilots see it.
//!
//! Rooms, bottom up (an import only points to a room lower in this list or within its own room;
//! `scripts/check_structure.py` checks it):
//! - [`wire`]: bytes and links — endpoints, TCP and UDP transports, framing, signing, sequence
//!   restamping, per-link queues, broadcasts, request budgets. Knows frames, not the vehicle.
//! - [`vehicle`]: what every handler speaks with — the vehicle's identity, heartbeat and modes on
//!   the wire, its outbox, its end of the physics port.
//! - the handlers, one room per concern, each owning its state and returning what to send:
//!   [`pilot`] (RC mapping, manual input, the radio and link-loss failsafes), [`params`] (the
//!   parameter table with ArduPilot's names), [`telemetry`] (messages, stream schedules, their
//!   emission, flight events), [`mission`] (mission, fence and rally transfer; mission files),
//!   [`ftp`] (refused), and [`command`] (COMMAND_LONG/INT, position targets, guided items).
//! - [`protocol`]: the dispatcher, a table from message to handler; and [`clock`], the telemetry
//!   clock thread that wakes it.
//!
//! Callers: the daemon (`daemon/`) binds endpoints, runs the transports and one [`protocol`] per
//! vehicle; scenarios read mission files; the view reads mission waypoints.
//!
//! Ground stations still send superseded messages and frames (SET_MODE, MISSION_ITEM,
//! REQUEST_DATA_STREAM, `*_INT` frames), so this layer handles them on purpose: deprecation
//! warnings are allowed where they are.

pub mod clock;
pub mod command;
pub mod ftp;
pub mod mission;
pub mod params;
pub mod pilot;
#[allow(deprecated)]
pub mod protocol;
pub mod telemetry;
pub mod vehicle;
pub mod wire;
