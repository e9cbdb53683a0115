//! Conversions shared by the classes: parameters from Python, the state vector's layout,
//! commands from arrays, and errors as Python exceptions with the CLI's messages.

use coaxsim::model::{ActuatorKind, Command, Params, Throttle};
use coaxsim::sim::plant::{ModelKind, Snapshot};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The state vector's fields, in order, with their widths: what `Vehicle.state_vector()` and
/// each row of `Fleet.states()` hold. NED/FRD, SI units, angles in rad, rotor speeds in rpm.
pub const STATE_FIELDS: [(&str, usize); 12] = [
    ("t", 1),
    ("position_ned", 3),
    ("velocity_ned", 3),
    ("quaternion", 4),
    ("euler", 3),
    ("body_rates", 3),
    ("rotor_rpm", 2),
    ("gimbal", 2),
    ("thrust", 1),
    ("battery_voltage", 1),
    ("battery_remaining", 1),
    ("on_ground", 1),
];

/// Width of the state vector.
pub const STATE_WIDTH: usize = 25;

/// Writes the state vector of `s` into `out` (`STATE_WIDTH` values).
pub fn state_row(s: &Snapshot, out: &mut [f64]) {
    out[0] = s.t;
    out[1..4].copy_from_slice(&s.pos_n);
    out[4..7].copy_from_slice(&s.vel_n);
    out[7..11].copy_from_slice(&s.quat);
    out[11..14].copy_from_slice(&s.euler);
    out[14..17].copy_from_slice(&s.rates_b);
    out[17..19].copy_from_slice(&s.rpm);
    out[19..21].copy_from_slice(&s.gimbal);
    out[21] = s.thrust;
    out[22] = s.batt_voltage;
    out[23] = s.batt_remaining;
    out[24] = if s.landed { 1.0 } else { 0.0 };
}

/// A ValueError with `msg`.
pub fn value_error(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// The parameters from `None` (the embedded vehicle), a path to a TOML file, or a dict of
/// dotted-key overrides of the embedded vehicle; then the actuators by name.
pub fn params(arg: Option<&Bound<'_, PyAny>>, actuators: &str) -> PyResult<Params> {
    let mut p = params_as_given(arg)?;
    p.simulation.actuators = match actuators {
        "realistic" => ActuatorKind::Realistic,
        "ideal" => ActuatorKind::Ideal,
        other => {
            return Err(value_error(format!(
                "actuators {other:?}: expected \"realistic\" or \"ideal\""
            )))
        }
    };
    Ok(p)
}

/// The parameters as [`params`] reads them, the file's actuators kept.
pub fn params_as_given(arg: Option<&Bound<'_, PyAny>>) -> PyResult<Params> {
    let p = match arg {
        None => Params::default(),
        Some(a) if a.is_none() => Params::default(),
        Some(a) => {
            if let Ok(d) = a.cast::<PyDict>() {
                let mut p = Params::default();
                for (k, v) in d.iter() {
                    let key: String = k.extract().map_err(|_| {
                        PyTypeError::new_err("params: keys are dotted parameter names (str)")
                    })?;
                    let value: f64 = v.extract().map_err(|_| {
                        PyTypeError::new_err(format!("params[{key:?}]: expected a number"))
                    })?;
                    p.set(&key, value).map_err(value_error)?;
                }
                p
            } else if a.is_instance_of::<PyString>() || a.hasattr("__fspath__")? {
                let path: std::path::PathBuf = a.extract()?;
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| value_error(format!("reading {}: {e}", path.display())))?;
                Params::from_toml(&text)
                    .map_err(|e| value_error(format!("{}: {e}", path.display())))?
            } else {
                return Err(PyTypeError::new_err(
                    "params: expected None, a path to a TOML file, or a dict of dotted-key overrides",
                ));
            }
        }
    };
    Ok(p)
}

/// The model by name.
pub fn model(name: &str) -> PyResult<ModelKind> {
    match name {
        "6dof" => Ok(ModelKind::SixDof),
        "planar" => Ok(ModelKind::Planar),
        other => Err(value_error(format!(
            "model {other:?}: expected \"6dof\" or \"planar\""
        ))),
    }
}

/// The command for u = [thrust N, gimbal roll rad, gimbal pitch rad, yaw torque N·m], refusing
/// a non-finite value as the daemon does (`what` names the input in the message).
pub fn command(u: &[f64], what: &str) -> PyResult<Command> {
    command_of(u, || what.to_string())
}

/// [`command`], the name of what is read formed only for an error (a fleet reads a row a
/// vehicle every step).
pub fn command_of(u: &[f64], what: impl Fn() -> String) -> PyResult<Command> {
    if u.len() != 4 {
        return Err(value_error(format!(
            "{}: expected 4 values [thrust N, gimbal roll rad, gimbal pitch rad, yaw torque N·m], got {}",
            what(),
            u.len()
        )));
    }
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        const NAMES: [&str; 4] = ["thrust", "gimbal roll", "gimbal pitch", "yaw torque"];
        return Err(value_error(format!(
            "{}: {} is {}: commands must be finite",
            what(),
            NAMES[i],
            u[i]
        )));
    }
    Ok(Command {
        throttle: Throttle::Thrust {
            thrust_n: u[0],
            yaw_torque_nm: u[3],
        },
        gimbal_rad: [u[1], u[2]],
    })
}

/// u = [thrust, gimbal roll, gimbal pitch, yaw torque] of a command.
pub fn command_values(c: &Command) -> [f64; 4] {
    let (f, tq) = match c.throttle {
        Throttle::Thrust {
            thrust_n,
            yaw_torque_nm,
        } => (thrust_n, yaw_torque_nm),
        Throttle::Rotors { .. } => (f64::NAN, f64::NAN),
    };
    [f, c.gimbal_rad[0], c.gimbal_rad[1], tq]
}

/// A 3-vector from Python, finite.
pub fn vec3(v: Option<Vec<f64>>, what: &str) -> PyResult<Option<[f64; 3]>> {
    match v {
        None => Ok(None),
        Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok(Some([v[0], v[1], v[2]])),
        Some(v) => Err(value_error(format!(
            "{what}: expected 3 finite values, got {v:?}"
        ))),
    }
}
