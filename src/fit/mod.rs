//! Fitting the vehicle's models to test-stand recordings, as the thesis did with a spreadsheet
//! regression and MATLAB's System Identification Toolbox (its sections 3.3 and 4.3):
//!
//! - [`thrust`]: thrust against rotor speed — eq 3.22's quadratic regression through the
//!   origin, optionally with a linear term, and the correction C and linear term D of eq 3.25
//!   against the disc-theory thrust of the vehicle's rotors; the rotor torque coefficient;
//! - [`tfest`]: transfer functions from one sampled signal to another (rotor speed → thrust in
//!   the thesis, Table 4.1 and eq 4.4), output-error models with n poles and m zeros;
//! - [`table`]: the CSV recordings both read; [`synth`]: recordings made by the simulator.
//!
//! Pure: no I/O beyond the text handed in, no clock. Every refusal is a [`FitError`] with a
//! one-line reason.

pub mod error;
pub mod factors;
pub mod order;
pub mod regress;
pub mod synth;
pub mod table;
pub mod tf;
pub mod tfest;
pub mod thrust;

pub use error::FitError;
pub use order::{fit_percent, Order};
pub use regress::{Coefficient, Residuals};
pub use table::Table;
pub use tf::TransferFunction;
pub use tfest::TfEstimate;
pub use thrust::{ThrustData, ThrustFit};
