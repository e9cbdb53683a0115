//! The wire: bytes and links, below any knowledge of the vehicle.
//!
//! Holds the endpoint specifications and binding ([`endpoint`]), the transports behind one
//! [`driver`] interface ([`transport`]'s shared types, [`tcp`], [`udp`]), framing ([`codec`]),
//! MAVLink 2 signing ([`signing`]), per-link sequence numbers ([`restamp`]), the frames the dialect
//! cannot represent ([`unparsed`]), per-link reply queues ([`routes`]), each endpoint group's
//! batched broadcasts ([`broadcast`]) and open links ([`listeners`]), and per-peer budgets on
//! expensive requests ([`budget`]).
//!
//! Imports: the `mavlink` crate and the standard library; nothing else of the crate. Called by
//! the rooms above it in `link/` and by the daemon, which binds and spawns the transports.

pub mod broadcast;
pub mod budget;
pub mod codec;
pub mod driver;
pub mod endpoint;
pub mod listeners;
pub mod restamp;
pub mod routes;
#[allow(deprecated)]
pub mod signing;
pub mod tcp;
pub mod transport;
pub mod udp;
pub mod unparsed;
