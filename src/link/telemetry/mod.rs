//! Telemetry: the vehicle's state as MAVLink messages ([`messages`], with SYS_STATUS and
//! BATTERY_STATUS in [`power`]), the schedules of streamed messages, default and per link
//! ([`streams`]), their emission when due ([`emitter`]) and how late it was ([`lateness`]),
//! and what every link is told when something happens in flight ([`events`]).
//!
//! Imports: [`super::wire`], [`super::vehicle`], `model` and `sim`. Called by the dispatcher and
//! the commands handler (SET_MESSAGE_INTERVAL, REQUEST_MESSAGE).

pub mod emitter;
pub mod events;
pub mod lateness;
#[allow(deprecated)]
pub mod messages;
pub mod power;
pub mod sensor_messages;
#[allow(deprecated)]
pub mod streams;
pub mod time;
