//! The MAVLink side: framing, endpoints and transports with their own peer tables, and the
//! protocol (identity, modes, commands, parameters, missions, telemetry streams).
//!
//! Ground stations still send superseded messages and frames (SET_MODE, MISSION_ITEM,
//! REQUEST_DATA_STREAM, `*_INT` frames), so this layer handles them on purpose: deprecation
//! warnings are allowed here.

pub mod ap_params;
pub mod broadcast;
pub mod budget;
pub mod clock;
pub mod codec;
#[allow(deprecated)]
pub mod commands;
pub mod driver;
pub mod emitter;
pub mod endpoint;
pub mod events;
#[allow(deprecated)]
pub mod failsafe;
pub mod ftp;
pub mod listeners;
pub mod manual;
#[allow(deprecated)]
pub mod mission;
#[allow(deprecated)]
pub mod mission_transfer;
pub mod missionfile;
#[allow(deprecated)]
pub mod modes;
pub mod outbox;
pub mod param_table;
pub mod physics;
pub mod plan_items;
pub mod power;
#[allow(deprecated)]
pub mod protocol;
pub mod rc;
pub mod restamp;
pub mod routes;
#[allow(deprecated)]
pub mod signing;
#[allow(deprecated)]
pub mod streams;
#[allow(deprecated)]
pub mod targets;
pub mod tcp;
#[allow(deprecated)]
pub mod telemetry;
pub mod transport;
pub mod udp;
pub mod unparsed;
