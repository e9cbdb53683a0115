//! `coaxsim.Vehicle`: one simulated vehicle stepped from Python.

use coaxsim::control::gains::hover_linearisation;
use coaxsim::model::{Command, Disturbance, Params, Throttle};
use coaxsim::scenario::timeline::Turbulence;
use coaxsim::sim::plant::{ModelKind, Plant};
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{self, command, state_row, value_error, vec3, STATE_WIDTH};

/// Refuses a turbulence outside 0 to 50 m/s.
pub fn check_turbulence(sigma: f64) -> PyResult<()> {
    if sigma.is_finite() && (0.0..=50.0).contains(&sigma) {
        Ok(())
    } else {
        Err(value_error(format!(
            "turbulence {sigma}: expected 0 to 50 m/s"
        )))
    }
}

/// The disturbances a vehicle flies in: constant force (NED, N), torque (body FRD, N·m) and
/// wind (NED, m/s), plus seeded turbulence (m/s per axis) added to the wind.
#[derive(Debug, Clone)]
pub struct Weather {
    pub base: Disturbance,
    pub turbulence: Turbulence,
    pub sigma: f64,
    pub seed: u64,
}

impl Weather {
    pub fn calm(seed: u64, dt: f64) -> Self {
        Weather {
            base: Disturbance::default(),
            turbulence: Turbulence::new(seed, 0.0, dt),
            sigma: 0.0,
            seed,
        }
    }

    /// The same weather (force, torque, wind, turbulence strength) with its turbulence
    /// restarted from `seed`, which becomes its seed.
    pub fn restarted(&self, seed: u64, dt: f64) -> Self {
        Weather {
            base: self.base,
            turbulence: Turbulence::new(seed, self.sigma, dt),
            sigma: self.sigma,
            seed,
        }
    }

    /// Sets the turbulence to `sigma` m/s (restarted from its seed when it changes), refusing a
    /// value outside 0 to 50 m/s.
    pub fn set_turbulence(&mut self, sigma: f64, dt: f64) -> PyResult<()> {
        check_turbulence(sigma)?;
        if sigma != self.sigma {
            self.sigma = sigma;
            self.turbulence = Turbulence::new(self.seed, sigma, dt);
        }
        Ok(())
    }

    /// This step's disturbance.
    #[inline]
    pub fn next(&mut self) -> Disturbance {
        let mut d = self.base;
        if self.sigma > 0.0 {
            d.wind_n += self.turbulence.step();
        }
        d
    }
}

/// One vehicle: the thesis's CoaxUAV (or the parameters given), in NED/FRD with SI units.
///
/// `Vehicle(params=None, model="6dof", actuators="realistic", seed=0)`: `params` is None (the
/// embedded vehicle), a path to a TOML parameter file, or a dict of dotted-key overrides
/// (`{"vehicle.mass": 1.1}`); `model` "6dof" or "planar" (the thesis's planar model, ideal
/// actuators); `actuators` "realistic" (servo and rotor lags) or "ideal"; `seed` seeds the
/// turbulence. It starts at rest on the ground at home.
#[pyclass(module = "coaxsim._core")]
pub struct Vehicle {
    pub plant: Plant,
    pub params: Params,
    pub kind: ModelKind,
    pub weather: Weather,
}

impl Vehicle {
    /// A vehicle at rest at home.
    pub fn build(params: Params, kind: ModelKind, seed: u64) -> Self {
        let dt = params.simulation.dt;
        Vehicle {
            plant: Plant::new(kind, params.clone()),
            params,
            kind,
            weather: Weather::calm(seed, dt),
        }
    }

    /// Steps `steps` times with `cmd`.
    pub fn advance(&mut self, cmd: &Command, steps: u64) {
        for _ in 0..steps {
            let d = self.weather.next();
            self.plant.step(cmd, &d);
        }
    }
}

#[pymethods]
impl Vehicle {
    #[new]
    #[pyo3(signature = (params=None, model="6dof", actuators="realistic", seed=0))]
    fn new(
        params: Option<&Bound<'_, PyAny>>,
        model: &str,
        actuators: &str,
        seed: u64,
    ) -> PyResult<Self> {
        let kind = convert::model(model)?;
        let p = convert::params(params, actuators)?;
        Ok(Vehicle::build(p, kind, seed))
    }

    /// Puts the vehicle back at rest at home (or at the given position NED m, velocity NED
    /// m/s, Euler angles roll/pitch/yaw rad and body rates rad/s; in the air when position's
    /// down component is negative), with the turbulence restarted from its seed (or `seed`).
    #[pyo3(signature = (position=None, velocity=None, euler=None, body_rates=None, seed=None))]
    fn reset(
        &mut self,
        position: Option<Vec<f64>>,
        velocity: Option<Vec<f64>>,
        euler: Option<Vec<f64>>,
        body_rates: Option<Vec<f64>>,
        seed: Option<u64>,
    ) -> PyResult<()> {
        let pos = vec3(position, "position")?;
        let vel = vec3(velocity, "velocity")?;
        let eul = vec3(euler, "euler")?;
        let rates = vec3(body_rates, "body_rates")?;
        let seed = seed.unwrap_or(self.weather.seed);
        let dt = self.params.simulation.dt;
        self.plant = Plant::new(self.kind, self.params.clone());
        self.weather = self.weather.restarted(seed, dt);
        if pos.is_some() || vel.is_some() || eul.is_some() || rates.is_some() {
            self.plant.set_state(
                pos.unwrap_or([0.0; 3]),
                vel.unwrap_or([0.0; 3]),
                eul.unwrap_or([0.0; 3]),
                rates.unwrap_or([0.0; 3]),
            );
        }
        Ok(())
    }

    /// Advances `steps` fixed steps of `dt` s holding u = [thrust N, gimbal roll rad, gimbal
    /// pitch rad, yaw torque N·m] (the actuators saturate it as the vehicle's limits say).
    #[pyo3(signature = (u, steps=1))]
    fn step(&mut self, u: Vec<f64>, steps: u64) -> PyResult<()> {
        let cmd = command(&u, "u")?;
        self.advance(&cmd, steps);
        Ok(())
    }

    /// Advances `steps` steps commanding the rotor speeds (upper, lower) rpm directly, with the
    /// gimbal (roll, pitch) rad.
    #[pyo3(signature = (rpm_upper, rpm_lower, gimbal_roll=0.0, gimbal_pitch=0.0, steps=1))]
    fn step_rpm(
        &mut self,
        rpm_upper: f64,
        rpm_lower: f64,
        gimbal_roll: f64,
        gimbal_pitch: f64,
        steps: u64,
    ) -> PyResult<()> {
        let v = [rpm_upper, rpm_lower, gimbal_roll, gimbal_pitch];
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(value_error(format!(
                "step_rpm: {x} is not finite: commands must be finite"
            )));
        }
        if rpm_upper < 0.0 || rpm_lower < 0.0 {
            return Err(value_error("step_rpm: rotor speeds are rpm ≥ 0"));
        }
        let cmd = Command {
            throttle: Throttle::Rotors {
                rpm: [rpm_upper, rpm_lower],
            },
            gimbal_rad: [gimbal_roll, gimbal_pitch],
        };
        self.advance(&cmd, steps);
        Ok(())
    }

    /// Sets the disturbances (each None leaves it as it is): a force on the centre of mass
    /// (NED, N), a torque (body FRD, N·m), a steady wind (NED, m/s), and turbulence (m/s per
    /// axis, 1 s correlation, seeded).
    #[pyo3(signature = (force_ned=None, torque_body=None, wind_ned=None, turbulence=None))]
    fn set_disturbance(
        &mut self,
        force_ned: Option<Vec<f64>>,
        torque_body: Option<Vec<f64>>,
        wind_ned: Option<Vec<f64>>,
        turbulence: Option<f64>,
    ) -> PyResult<()> {
        if let Some(f) = vec3(force_ned, "force_ned")? {
            self.weather.base.force_n = Vector3::from(f);
        }
        if let Some(t) = vec3(torque_body, "torque_body")? {
            self.weather.base.torque_b = Vector3::from(t);
        }
        if let Some(w) = vec3(wind_ned, "wind_ned")? {
            self.weather.base.wind_n = Vector3::from(w);
        }
        if let Some(s) = turbulence {
            self.weather.set_turbulence(s, self.params.simulation.dt)?;
        }
        Ok(())
    }

    /// The state as a dict of numpy arrays: `t` (s), `position_ned` (m), `velocity_ned` (m/s),
    /// `quaternion` (w, x, y, z body→NED), `euler` (roll, pitch, yaw rad), `body_rates` (FRD
    /// rad/s), `rotor_rpm` (upper, lower), `gimbal` (roll, pitch rad), `thrust` (N),
    /// `battery_voltage` (V), `battery_remaining` (%), `on_ground`.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut row = [0.0; STATE_WIDTH];
        state_row(&self.plant.snapshot(), &mut row);
        let d = PyDict::new(py);
        let mut at = 0;
        for (name, w) in convert::STATE_FIELDS {
            if w == 1 {
                if name == "on_ground" {
                    d.set_item(name, row[at] != 0.0)?;
                } else {
                    d.set_item(name, row[at])?;
                }
            } else {
                d.set_item(name, PyArray1::from_slice(py, &row[at..at + w]))?;
            }
            at += w;
        }
        Ok(d)
    }

    /// The state as one float64 array, laid out as `coaxsim.STATE_FIELDS`.
    fn state_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut row = vec![0.0; STATE_WIDTH];
        state_row(&self.plant.snapshot(), &mut row);
        row.into_pyarray(py)
    }

    /// The thesis's linear model at hover (its Appendix C): A (6 × 6) and B (6 × 2) for the
    /// planar states (x, ẋ, y, ẏ, θ, θ̇) and inputs (thrust N, gimbal rad).
    fn linearize<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>) {
        let (a, b) = hover_linearisation(&self.params);
        let m = |x: &nalgebra::DMatrix<f64>| {
            Array2::from_shape_fn((x.nrows(), x.ncols()), |(i, j)| x[(i, j)]).into_pyarray(py)
        };
        (m(&a), m(&b))
    }

    /// Changes a parameter mid-flight by dotted key or MAVLink name, refused out of its range
    /// with the CLI's message. The faults are parameters: `faults.rotor_upper_efficiency` and
    /// `faults.rotor_lower_efficiency` (1 healthy, 0 stopped), `faults.servo_roll_stuck` and
    /// `faults.servo_pitch_stuck` (1 stuck where it is), `faults.battery_sag_ohm`. The planar
    /// model keeps the parameters it started with.
    fn set_param(&mut self, name: &str, value: f64) -> PyResult<()> {
        self.params.set(name, value).map_err(value_error)?;
        self.plant.set_params(self.params.clone());
        Ok(())
    }

    /// A parameter's value by dotted key or MAVLink name.
    fn param(&self, name: &str) -> PyResult<f64> {
        self.params.get(name).map_err(value_error)
    }

    /// The integration step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.params.simulation.dt
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.plant.time()
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle(model={:?}, t={:.3} s)",
            self.kind,
            self.plant.time()
        )
    }
}
