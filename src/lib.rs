//! # coaxsim
//!
//! A real-time simulator of the thrust-vector coaxial UAV ("CoaxUAV") of the MSc thesis in
//! `shared/seed`, presented to the world as a MAVLink vehicle.
//!
//! Layers (bottom up; see DESIGN.md section 1):
//! - [`model`]: parameters, planar and 6-DOF equations of motion, thrust, actuators, battery,
//!   RK4, linearisation. Pure: no I/O, no async, no clock.
//! - [`control`]: controllability, pole placement (KNV, block design), LQR, state feedback. Pure.

pub mod control;
pub mod daemon;
pub mod link;
pub mod model;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod sitl;
pub mod sweep;
