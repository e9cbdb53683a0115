//! Parameters: the vehicle's own (their MAVLink names, from `model::params`) followed by
//! ArduPilot's names for the settings coaxsim shares with ArduCopter ([`ardupilot`]), as one
//! indexed table that answers PARAM_REQUEST_LIST / _READ / PARAM_SET ([`table`]).
//!
//! Imports: [`super::vehicle`], [`super::pilot`] (the radio's settings), `model` and `sim`.
//! Called by the dispatcher and the commands handler; the daemon and the SITL parameter file
//! read [`ardupilot`]'s table.

pub mod ardupilot;
pub mod table;
