//! `coaxsim.Feedback`: the thesis's state-feedback controller as a callable.

use coaxsim::control::gains::{closed_loop_eigenvalues, linear_model, resolve};
use coaxsim::control::{Controller6, Gain, GainSpec, Setpoint};
use coaxsim::model::Params;
use coaxsim::sim::plant::{Feedback as PlantFeedback, ModelKind, Plant};
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{self, command_values, value_error};
use crate::fleet::{finite_rows, Fleet, Member};
use crate::vehicle::Vehicle;

/// The thesis's linear state feedback `u = u_hover − K·(x − x_ref)` in both vertical planes with
/// yaw hold (6-DOF), or the planar controller of the thesis (planar).
///
/// `Feedback(gains="computed", params=None, model="6dof")`: `gains` is "computed" (designed
/// from the parameters by pole placement), "thesis-printed" (the thesis's rounded K),
/// "thesis-matlab" (MATLAB's full precision), or a 2 × 6 array K (rows thrust N and gimbal rad,
/// columns x, ẋ, y, ẏ, θ, θ̇ of the planar model).
#[pyclass(module = "coaxsim._core")]
pub struct Feedback {
    gain: Gain,
    label: String,
    params: Params,
    kind: ModelKind,
    fb: PlantFeedback,
}

fn setpoint(p: &[f64], yaw: f64, what: &str) -> PyResult<Setpoint> {
    if p.len() != 3 || p.iter().any(|v| !v.is_finite()) || !yaw.is_finite() {
        return Err(value_error(format!(
            "{what}: expected a finite NED position [n, e, d] m and yaw rad"
        )));
    }
    Ok(Setpoint::hold(Vector3::new(p[0], p[1], p[2]), yaw))
}

impl Feedback {
    fn six(&self) -> PyResult<&Controller6> {
        match &self.fb {
            PlantFeedback::SixDof(c) => Ok(c),
            PlantFeedback::Planar(_) => Err(value_error("the attitude loop needs model=\"6dof\"")),
        }
    }

    fn check(&self, kind: ModelKind) -> PyResult<()> {
        if kind != self.kind {
            return Err(value_error(format!(
                "this Feedback is for model {:?}, the vehicle is {kind:?}",
                self.kind
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl Feedback {
    #[new]
    #[pyo3(signature = (gains=None, params=None, model="6dof"))]
    fn new(
        gains: Option<&Bound<'_, PyAny>>,
        params: Option<&Bound<'_, PyAny>>,
        model: &str,
    ) -> PyResult<Self> {
        let kind = convert::model(model)?;
        let p = convert::params(params, "ideal")?;
        let (gain, label) = match gains {
            None => (
                resolve(&GainSpec::Computed, &p).map_err(value_error)?,
                "computed".to_string(),
            ),
            Some(g) => {
                if let Ok(name) = g.extract::<String>() {
                    let spec = GainSpec::preset(&name).ok_or_else(|| {
                        value_error(format!("gains {name:?}: expected \"computed\", \"thesis-printed\", \"thesis-matlab\" or a 2 x 6 array"))
                    })?;
                    (resolve(&spec, &p).map_err(value_error)?, name)
                } else {
                    let k: PyReadonlyArray2<'_, f64> = g.extract().map_err(|_| {
                        value_error("gains: expected a preset name or a 2 x 6 float64 array")
                    })?;
                    let r = finite_rows(&k, 2, 6, "gains")?;
                    (Gain::from_row_slice(r), "given".to_string())
                }
            }
        };
        let fb = Plant::new(kind, p.clone()).feedback(gain, &p);
        Ok(Feedback {
            gain,
            label,
            params: p,
            kind,
            fb,
        })
    }

    /// u = [thrust N, gimbal roll rad, gimbal pitch rad, yaw torque N·m] toward `setpoint`
    /// (NED m) and `yaw` (rad) for `vehicle`'s state.
    #[pyo3(signature = (vehicle, setpoint=vec![0.0, 0.0, -1.0], yaw=0.0))]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        vehicle: PyRef<'_, Vehicle>,
        setpoint: Vec<f64>,
        yaw: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.check(vehicle.kind)?;
        let sp = self::setpoint(&setpoint, yaw, "setpoint")?;
        let c = vehicle.plant.feedback_command(&self.fb, &sp);
        Ok(PyArray1::from_slice(py, &command_values(&c)))
    }

    /// The inner loop alone: thrust (N) as given, the gimbal toward `roll` and `pitch` (rad) by
    /// the tilt and rate rows of K, yaw toward `yaw` (rad). 6-DOF only.
    #[pyo3(signature = (vehicle, thrust, roll=0.0, pitch=0.0, yaw=0.0))]
    fn attitude<'py>(
        &self,
        py: Python<'py>,
        vehicle: PyRef<'_, Vehicle>,
        thrust: f64,
        roll: f64,
        pitch: f64,
        yaw: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = self.six()?;
        let Plant::SixDof(v) = &vehicle.plant else {
            return Err(value_error("the attitude loop needs a 6-DOF vehicle"));
        };
        if ![thrust, roll, pitch, yaw].iter().all(|x| x.is_finite()) {
            return Err(value_error("attitude: targets must be finite"));
        }
        Ok(PyArray1::from_slice(
            py,
            &command_values(&c.attitude(&v.state, thrust, roll, pitch, yaw)),
        ))
    }

    /// The commands for a whole fleet: row i toward row i of `setpoints` ((n, 3) NED m, yaw 0)
    /// — a (n, 4) array for `Fleet.step`.
    fn fleet<'py>(
        &self,
        py: Python<'py>,
        fleet: PyRef<'_, Fleet>,
        setpoints: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.check(fleet.kind)?;
        let n = fleet.members.len();
        let sp = finite_rows(&setpoints, n, 3, "setpoints")?;
        let out = commands(&fleet.members, |i, m| {
            let s = Setpoint::hold(Vector3::new(sp[3 * i], sp[3 * i + 1], sp[3 * i + 2]), 0.0);
            command_values(&m.plant.feedback_command(&self.fb, &s))
        });
        Ok(Array2::from_shape_vec((n, 4), out)
            .expect("shape")
            .into_pyarray(py))
    }

    /// The inner loop for a whole fleet: row i of `targets` ((n, 4): thrust N, roll, pitch,
    /// yaw rad) — a (n, 4) array for `Fleet.step`. 6-DOF only.
    fn fleet_attitude<'py>(
        &self,
        py: Python<'py>,
        fleet: PyRef<'_, Fleet>,
        targets: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = *self.six()?;
        let n = fleet.members.len();
        let t = finite_rows(&targets, n, 4, "targets")?;
        let out = commands(&fleet.members, |i, m| match &m.plant {
            Plant::SixDof(v) => command_values(&c.attitude(
                &v.state,
                t[4 * i],
                t[4 * i + 1],
                t[4 * i + 2],
                t[4 * i + 3],
            )),
            Plant::Planar(_) => [f64::NAN; 4],
        });
        Ok(Array2::from_shape_vec((n, 4), out)
            .expect("shape")
            .into_pyarray(py))
    }

    /// The gain and what it gives: `K` (2 × 6), `poles` (the closed-loop eigenvalues of the
    /// linear model at hover, complex), `label`.
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let k = Array2::from_shape_fn((2, 6), |(i, j)| self.gain[(i, j)]);
        d.set_item("K", k.into_pyarray(py))?;
        let lin = linear_model(&self.params);
        let poles: Vec<numpy::Complex64> = closed_loop_eigenvalues(&lin, &self.gain)
            .iter()
            .map(|z| numpy::Complex64::new(z.re, z.im))
            .collect();
        d.set_item("poles", poles.into_pyarray(py))?;
        d.set_item("label", &self.label)?;
        Ok(d)
    }
}

fn commands(members: &[Member], f: impl Fn(usize, &Member) -> [f64; 4]) -> Vec<f64> {
    let mut out = vec![0.0; members.len() * 4];
    for (i, (m, row)) in members.iter().zip(out.chunks_exact_mut(4)).enumerate() {
        row.copy_from_slice(&f(i, m));
    }
    out
}
