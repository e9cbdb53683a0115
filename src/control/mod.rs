//! Control design and state feedback: controllability/observability, robust pole placement
//! (KNV), block design, LQR (Riccati), gain presets, and the controllers that fly the planar and
//! 6-DOF vehicles.
//!
//! Pure: no I/O, no async, no clock.

pub mod analysis;
pub mod feedback;
pub mod gains;
pub mod lqr;
pub mod place;

pub use feedback::{Controller6, PlanarController, Setpoint};
pub use gains::{Gain, GainSpec};
