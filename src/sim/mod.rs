//! The simulation layer: plants (planar or 6-DOF) behind one interface, and their snapshots.

pub mod plant;

pub use plant::{Feedback, ModelKind, Plant, Snapshot};
