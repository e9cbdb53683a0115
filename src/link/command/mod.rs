//! Commands: COMMAND_LONG and COMMAND_INT, each answered by exactly one COMMAND_ACK
//! ([`handler`]), position targets in GUIDED ([`targets`]), MISSION_ITEM_INT sent as a guided
//! "go to" ([`guided`]), and MAV_CMD_INJECT_FAILURE ([`failure`]).
//!
//! Imports: [`super::vehicle`], [`super::params`], [`super::telemetry`], [`super::mission`] and
//! [`super::wire`]'s link ids, `model` and `sim`. Called by the dispatcher.

pub mod failure;
#[allow(deprecated)]
pub mod guided;
#[allow(deprecated)]
pub mod handler;
#[allow(deprecated)]
pub mod targets;
