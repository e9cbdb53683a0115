//! What every handler speaks with: the vehicle the protocol speaks for.
//!
//! Holds its identity, heartbeat, AUTOPILOT_VERSION and the mapping of mode requests onto its
//! modes ([`modes`]), the queue of what it is about to send, each message with an explicit
//! destination ([`outbox`]), and its end of the physics port ([`physics`]).
//!
//! Imports: [`super::wire`] (framing, signing, destinations) and `sim` (modes, the port). Called
//! by the handlers, the dispatcher and the daemon.

#[allow(deprecated)]
pub mod modes;
pub mod outbox;
pub mod physics;
