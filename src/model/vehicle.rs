//! The flying 6-DOF vehicle: rigid body + actuators + battery, advanced in fixed steps.
//!
//! Step stages (as PX4's SIH names them): actuators → forces and torques → equations of motion
//! (RK4) → ground projection → derived outputs (landed flag, specific force, battery).

use super::actuators::{ActuatorState, Actuators};
pub use super::actuators::{Command, Throttle};
use super::battery::BatteryState;
use super::params::Params;
use super::rigid::{Disturbance, RigidModel, RigidState};
use nalgebra::Vector3;

/// The 6-DOF vehicle and everything it carries.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Parameters it was built from.
    pub params: Params,
    /// Rigid-body constants.
    pub model: RigidModel,
    /// Actuator constants.
    pub actuators: Actuators,
    /// Rigid-body state.
    pub state: RigidState,
    /// Actuator state (rotor speeds in rpm, gimbal angles).
    pub act: ActuatorState,
    /// Battery state.
    pub battery: BatteryState,
    /// Simulated time, s (advances only in `step`).
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// On the ground and held by it.
    pub landed: bool,
    /// Acceleration of the centre of mass at the end of the last step, NED, m/s² (None before
    /// the first step); the IMU's specific force is derived from it on demand.
    accel_n: Option<Vector3<f64>>,
}

impl Vehicle {
    /// A vehicle at rest on the ground at home, rotors stopped.
    ///
    /// ```
    /// let mut v = coaxsim::model::Vehicle::new(coaxsim::model::Params::default());
    /// v.step(&Default::default(), &Default::default());
    /// assert!(v.landed && v.state.p_n.z == 0.0);
    /// ```
    pub fn new(params: Params) -> Self {
        let model = RigidModel::new(&params);
        let actuators = Actuators::new(&params);
        let battery = BatteryState::full(&params);
        Vehicle {
            model,
            actuators,
            battery,
            state: RigidState::default(),
            act: ActuatorState::default(),
            time_s: 0.0,
            steps: 0,
            landed: true,
            accel_n: None,
            params,
        }
    }

    /// Replaces the parameters (already validated), keeping the state.
    pub fn set_params(&mut self, params: Params) {
        self.model = RigidModel::new(&params);
        self.actuators = Actuators::new(&params);
        self.params = params;
    }

    /// Integration step, s.
    pub fn dt(&self) -> f64 {
        self.params.simulation.dt
    }

    /// Advances one fixed step of `params.simulation.dt`.
    pub fn step(&mut self, cmd: &Command, dist: &Disturbance) {
        let dt = self.dt();
        self.advance(cmd, dist, dt);
        self.time_s = self.steps as f64 * dt;
    }

    /// Advances one step of `dt` s (for a driver with its own step, such as ArduPilot SITL's
    /// lockstep); simulated time accumulates the steps.
    pub fn step_dt(&mut self, cmd: &Command, dist: &Disturbance, dt: f64) {
        self.advance(cmd, dist, dt);
        self.time_s += dt;
    }

    fn advance(&mut self, cmd: &Command, dist: &Disturbance, dt: f64) {
        self.actuators.supply = self.battery.supply_ratio;
        self.act = self.actuators.step(&self.act, cmd, dt);
        let mut w = *dist;
        w.wind_n += Vector3::from(self.params.environment.wind_ned);
        // The inputs are held over the step: one set of loads for the step and the end state.
        let loads = self.model.body_loads(&self.act.out, &w);
        self.state = self.model.step_loads(&self.state, &loads, dt);
        let e = self.model.evaluate_loads(&self.state, &loads);
        self.landed =
            self.state.p_n.z >= -1e-6 && e.normal_n > 0.0 && self.state.v_n.z.abs() < 0.05;
        self.accel_n = Some(e.deriv.v_n);
        self.battery = self.battery.step(&self.params, self.act.out.thrust_n, dt);
        self.steps += 1;
    }

    /// Specific force measured by an IMU at the centre of mass, body FRD, m/s²: `Rᵀ(a − g)`
    /// after the last step, `[0, 0, −g]` before the first.
    pub fn accel_b(&self) -> Vector3<f64> {
        match self.accel_n {
            None => Vector3::new(0.0, 0.0, -self.model.g),
            Some(a) => {
                let g = Vector3::new(0.0, 0.0, self.model.g);
                super::rigid::rotation(&self.state.q_nb).transpose() * (a - g)
            }
        }
    }

    /// Whether every state quantity is finite (a numerical guard).
    pub fn is_finite(&self) -> bool {
        let s = &self.state;
        s.p_n
            .iter()
            .chain(s.v_n.iter())
            .chain(s.w_b.iter())
            .all(|v| v.is_finite())
            && s.q_nb.coords.iter().all(|v| v.is_finite())
            && self.act.rpm.iter().all(|v| v.is_finite())
    }
}
