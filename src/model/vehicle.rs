//! The flying 6-DOF vehicle: rigid body + actuators + battery, advanced in fixed steps.
//!
//! Step stages (as PX4's SIH names them): actuators → forces and torques → equations of motion
//! (RK4) → ground projection → derived outputs (landed flag, specific force, battery).

use super::actuators::{ActuatorState, Actuators};
pub use super::actuators::{Command, Throttle};
use super::battery::BatteryState;
use super::params::Params;
use super::rest::{self, Rest};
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
    /// The last step, when it left the body exactly where it was ([`super::rest`]).
    /// Boxed: it is large and rarely there, and the vehicle stays small in the cache.
    rest: Option<Box<Rest>>,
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
            rest: None,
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
        let (state, accel_n, normal_n) =
            rest::step(&mut self.rest, &self.model, &self.state, &loads, dt);
        self.state = state;
        self.landed = self.state.p_n.z >= -1e-6 && normal_n > 0.0 && self.state.v_n.z.abs() < 0.05;
        self.accel_n = Some(accel_n);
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
        let (s, q) = (&self.state, &self.state.q_nb);
        let [r1, r2] = self.act.rpm;
        [
            s.p_n.x, s.p_n.y, s.p_n.z, s.v_n.x, s.v_n.y, s.v_n.z, s.w_b.x, s.w_b.y, s.w_b.z, q.w,
            q.i, q.j, q.k, r1, r2,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Throttle;

    fn words(v: &Vehicle) -> Vec<u64> {
        let s = &v.state;
        let b = &v.battery;
        [s.p_n.as_slice(), s.v_n.as_slice(), s.w_b.as_slice()]
            .concat()
            .into_iter()
            .chain([s.q_nb.w, s.q_nb.i, s.q_nb.j, s.q_nb.k])
            .chain(v.accel_b().iter().copied())
            .chain([b.voltage, b.current, b.consumed_mah, v.time_s])
            .chain(v.act.rpm)
            .map(f64::to_bits)
            .chain([u64::from(v.landed)])
            .collect()
    }

    #[test]
    fn any_non_finite_state_word_or_rotor_speed_is_caught() {
        let v = Vehicle::new(Params::default());
        assert!(v.is_finite());
        let setters: [fn(&mut Vehicle, f64); 15] = [
            |v, x| v.state.p_n.x = x,
            |v, x| v.state.p_n.y = x,
            |v, x| v.state.p_n.z = x,
            |v, x| v.state.v_n.x = x,
            |v, x| v.state.v_n.y = x,
            |v, x| v.state.v_n.z = x,
            |v, x| v.state.w_b.x = x,
            |v, x| v.state.w_b.y = x,
            |v, x| v.state.w_b.z = x,
            |v, x| v.state.q_nb.coords.w = x,
            |v, x| v.state.q_nb.coords.x = x,
            |v, x| v.state.q_nb.coords.y = x,
            |v, x| v.state.q_nb.coords.z = x,
            |v, x| v.act.rpm[0] = x,
            |v, x| v.act.rpm[1] = x,
        ];
        for (i, set) in setters.iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut w = v.clone();
                set(&mut w, bad);
                assert!(!w.is_finite(), "word {i} = {bad}");
            }
        }
    }

    #[test]
    fn a_resting_body_gets_the_bits_of_one_integrated_every_step() {
        let mut p = Params::default();
        p.environment.wind_ned = [2.0, -1.0, 0.0];
        let mut remembered = Vehicle::new(p);
        let mut integrated = remembered.clone();
        let thrust = |f: f64, g: f64| Command {
            throttle: Throttle::Thrust {
                thrust_n: f,
                yaw_torque_nm: 0.0,
            },
            gimbal_rad: [g, -g],
        };
        // At rest, spinning up below lift-off, flying, falling back, resting again.
        let phases = [
            (300, 0.0, 0.0),
            (200, 4.0, 0.0),
            (100, 13.0, 0.0),
            (400, 13.0, 0.05),
            (12_000, 0.0, 0.0),
        ];
        let mut hits = 0;
        for (steps, f, g) in phases {
            for _ in 0..steps {
                let was = remembered.rest.clone();
                remembered.step(&thrust(f, g), &Disturbance::default());
                integrated.rest = None;
                integrated.step(&thrust(f, g), &Disturbance::default());
                hits += usize::from(was.is_some() && remembered.rest == was);
                assert_eq!(
                    words(&remembered),
                    words(&integrated),
                    "step {}",
                    remembered.steps
                );
            }
        }
        assert!(
            integrated.state.p_n.z == 0.0 && integrated.landed,
            "landed again"
        );
        assert!(hits > 2000, "the rest was used ({hits} steps)");
    }
}
