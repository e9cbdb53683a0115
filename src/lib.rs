//! # coaxsim
//!
//! A real-time simulator of the thrust-vector coaxial UAV ("CoaxUAV") of Andrew W. North's MSc
//! thesis *Modeling, Control, and Hardware Development of a Thrust-Vector Coaxial UAV*
//! (Embry-Riddle Aeronautical University), presented to the world as a MAVLink vehicle.
//!
//! Layers (bottom up; `docs/ARCHITECTURE.md` describes each and how data flows through them):
//! - [`model`]: parameters, planar and 6-DOF equations of motion, thrust, actuators, battery,
//!   RK4, linearisation. Pure: no I/O, no async, no clock.
//! - [`control`]: controllability, pole placement (KNV, block design), LQR, state feedback. Pure.
//! - [`sim`]: plants behind one NED/FRD interface, the craft (a vehicle with its flight logic),
//!   flight modes, guidance and safety checks, the geodetic frame, the physics port (requests in,
//!   status out), and the one stepping loop with its pacing policies (real time, as fast as
//!   possible; lock-step lives with `sitl`).
//! - [`link`]: MAVLink, in rooms: the wire (transports, framing, signing, per-link queues),
//!   the vehicle every handler speaks for (identity, outbox, physics port), the handlers by
//!   concern (pilot input and failsafes, parameters, telemetry, missions, FTP, commands), the
//!   dispatcher and the telemetry clock.
//! - [`sitl`]: ArduPilot SITL's JSON physics backend (lock-step as a pacer of the stepping
//!   loop, channel mapping, replies) and the ArduCopter parameters derived from the vehicle.
//! - [`record`]: telemetry CSV, tlogs, figures.
//! - [`scenario`]: scenario files, deterministic replay, metrics, swarms.
//! - [`sweep`]: disturbance-recovery envelopes.
//! - [`fit`]: thrust regressions and transfer functions fitted to test-stand recordings.
//! - [`web`]: the view in the browser (live and replays), served by the daemon.
//! - [`daemon`]: assembles the fleet, the physics thread, protocols and transports of
//!   `coaxsim run`, runs its event loop and reports.

// No unsafe code but the one call into the batched plant's kernel compiled for the vector unit the
// CPU was found to have (`model::batch`).
#![deny(unsafe_code)]

pub mod control;
pub mod daemon;
pub mod fit;
pub mod link;
pub mod model;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod sitl;
pub mod sweep;
pub mod web;
