//! The `coaxsim._core` extension module: the simulator's vehicles, fleets, the thesis's
//! controller, replays and fits, for Python. Everything here converts and delegates; the
//! physics, control and scenarios are the `coaxsim` crate's.

mod convert;
mod feedback;
mod fit;
mod fleet;
mod replay;
mod replay_flight;
mod sweep;
mod vehicle;

use pyo3::prelude::*;

/// Panics on purpose, for the test that a Rust panic arrives as a Python exception
/// (`pyo3_runtime.PanicException`) and leaves the interpreter running.
#[pyfunction]
fn _panic_for_test() {
    panic!("a panic raised on purpose by coaxsim._core._panic_for_test");
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<vehicle::Vehicle>()?;
    m.add_class::<fleet::Fleet>()?;
    m.add_class::<feedback::Feedback>()?;
    m.add_function(wrap_pyfunction!(replay::replay, m)?)?;
    m.add_function(wrap_pyfunction!(replay_flight::replay_flight, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_csv, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge_csv, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit_thrust, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit_tf, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("STATE_FIELDS", convert::STATE_FIELDS.to_vec())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
