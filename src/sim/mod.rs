//! The simulation layer: plants behind one interface, flight modes and logic, guidance, the
//! geodetic frame around home, and the real-time stepper.

pub mod craft;
pub mod flight;
pub mod flight_io;
pub mod geo;
pub mod geofence;
pub mod journal;
pub mod mode;
pub mod nav;
pub mod pacing;
pub mod plant;
pub mod pool;
pub mod port;
pub mod safety;
pub mod sensors;
pub mod sequence;
pub mod stepper;
pub mod stepping;
pub mod trajectory;
pub mod wind;

#[cfg(test)]
mod craft_batch_tests;

pub use flight::{Flight, FlightEvent, ManualInput, MissionEntry, MissionState, NavItem, Refusal};
pub use mode::Mode;
pub use plant::{Feedback, Inputs, ModelKind, Plant, Sample, Snapshot};
