//! The vehicle model: parameters, planar and 6-DOF equations of motion, thrust, actuators,
//! battery, RK4 integration and linearisation.
//!
//! Pure: no I/O, no async, no clock. Same inputs, same bits.

pub mod actuators;
pub mod batch;
pub mod battery;
pub mod integrator;
pub mod linearize;
pub mod noise;
pub mod param_type;
pub mod params;
pub mod planar;
pub mod quat;
pub mod rest;
pub mod rigid;
pub mod sim_params;
pub mod swarm;
pub mod sysid;
pub mod thrust;
pub mod toml_error;
pub mod trig;
pub mod vehicle;

pub use params::{ActuatorKind, Design, ParamError, Params};
pub use planar::{PlanarDisturbance, PlanarModel, PlanarState};
pub use rigid::{AirframeInput, Disturbance, RigidModel, RigidState};
pub use vehicle::{Command, Throttle, Vehicle};
