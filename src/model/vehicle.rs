//! The flying 6-DOF vehicle: rigid body + actuators + battery, advanced in fixed steps.
//!
//! Step stages (as PX4's SIH names them): actuators → forces and torques → equations of motion
//! (RK4) → ground projection → derived outputs (landed flag, specific force, battery).

use super::actuators::{ActuatorState, Actuators};
pub use super::actuators::{Command, Throttle};
use super::battery::BatteryState;
use super::params::Params;
use super::rest::{self, Rest};
use super::rigid::{BodyLoads, Disturbance, RigidModel, RigidState};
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
    /// What the acceleration of the centre of mass at the end of the last step follows from
    /// (None before the first step); the IMU's specific force is derived from it on demand.
    end: Option<End>,
    /// The last step, when it left the body exactly where it was ([`super::rest`]).
    /// Boxed: it is large and rarely there, and the vehicle stays small in the cache.
    rest: Option<Box<Rest>>,
}

/// What the end-of-step acceleration follows from.
#[derive(Debug, Clone, Copy)]
enum End {
    /// The loads of the last step: the acceleration is the model's at the state under them,
    /// evaluated when asked for (telemetry asks far less often than the vehicle steps).
    Loads(BodyLoads),
    /// The acceleration itself, NED, m/s² (kept when the model changed since the step).
    Accel(Vector3<f64>),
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
            end: None,
            rest: None,
            params,
        }
    }

    /// Replaces the parameters (already validated), keeping the state.
    pub fn set_params(&mut self, params: Params) {
        // The last step's end acceleration is the old model's: fix it before the model goes.
        self.end = self.end_accel().map(End::Accel);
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
        let loads = self.begin(cmd, dist, dt);
        let (state, normal_n) = rest::step(&mut self.rest, &self.model, &self.state, &loads, dt);
        self.finish(state, normal_n, loads, dt);
    }

    /// The step's first stage: the actuators move toward `cmd` and the loads they and `dist`
    /// put on the body over the step (held constant over it) follow.
    #[inline]
    pub(crate) fn begin(&mut self, cmd: &Command, dist: &Disturbance, dt: f64) -> BodyLoads {
        let w = self.begin_inputs(cmd, dist, dt);
        // The inputs are held over the step: one set of loads for the step and the end state.
        self.model.body_loads(&self.act.out, &w)
    }

    /// [`Vehicle::begin`] up to the loads: the actuators moved (their output in `self.act.out`)
    /// and the disturbance with the configured wind added, which the loads take. (Kept out of
    /// line: inlined into the step, the scalar step measured 10–15 % slower for the same
    /// instructions.)
    #[inline(never)]
    pub(crate) fn begin_inputs(
        &mut self,
        cmd: &Command,
        dist: &Disturbance,
        dt: f64,
    ) -> Disturbance {
        self.actuators.supply = self.battery.supply_ratio;
        self.act = self.actuators.step(&self.act, cmd, dt);
        self.wind_with(dist)
    }

    /// `dist` with the configured wind added (`[environment] wind_ned`, `SIM_WIND_*`), NED.
    #[inline]
    pub(crate) fn wind_with(&self, dist: &Disturbance) -> Disturbance {
        let mut w = *dist;
        w.wind_n += Vector3::from(self.params.environment.wind_ned);
        if self.params.sim.wind_speed > 0.0 {
            w.wind_n += Vector3::from(self.params.sim.wind_n()); // SIM_WIND_SPD, SIM_WIND_DIR
        }
        w
    }

    /// The step's last stage, after the body moved to `state` under `loads` (with the ground
    /// normal force there, N, when it is known): the landed flag, the battery, the count.
    #[inline]
    pub(crate) fn finish(
        &mut self,
        state: RigidState,
        normal_n: Option<f64>,
        loads: BodyLoads,
        dt: f64,
    ) {
        self.state = state;
        // The end state's normal force is evaluated only near the ground, where it can be > 0.
        self.landed = self.state.p_n.z >= -1e-6
            && normal_n.unwrap_or_else(|| self.model.evaluate_loads(&state, &loads).normal_n) > 0.0
            && self.state.v_n.z.abs() < 0.05;
        self.end = Some(End::Loads(loads));
        self.battery = self.battery.step(&self.params, self.act.out.thrust_n, dt);
        self.steps += 1;
    }

    /// The resting memo and what the rigid body's step needs (for the batched step).
    pub(crate) fn parts(&mut self) -> (&mut Option<Box<Rest>>, &RigidModel, &RigidState) {
        (&mut self.rest, &self.model, &self.state)
    }

    /// Acceleration of the centre of mass at the end of the last step, NED, m/s² (None before
    /// the first step).
    fn end_accel(&self) -> Option<Vector3<f64>> {
        Some(match self.end.as_ref()? {
            End::Accel(a) => *a,
            End::Loads(l) => self.model.evaluate_loads(&self.state, l).deriv.v_n,
        })
    }

    /// Specific force measured by an IMU at the centre of mass, body FRD, m/s²: `Rᵀ(a − g)`
    /// after the last step, `[0, 0, −g]` before the first.
    pub fn accel_b(&self) -> Vector3<f64> {
        match self.end_accel() {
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

/// Every number of a vehicle's state, as bits (rigid body, specific force, actuators,
/// battery, time, landed, steps): what the bit-for-bit tests compare.
#[cfg(test)]
pub(crate) fn words(v: &Vehicle) -> Vec<u64> {
    let s = &v.state;
    let b = &v.battery;
    [s.p_n.as_slice(), s.v_n.as_slice(), s.w_b.as_slice()]
        .concat()
        .into_iter()
        .chain([s.q_nb.w, s.q_nb.i, s.q_nb.j, s.q_nb.k])
        .chain(v.accel_b().iter().copied())
        .chain(v.act.rpm)
        .chain(v.act.gimbal)
        .chain([v.act.out.thrust_n, v.act.out.rotor_torque_nm])
        .chain([b.voltage, b.current, b.consumed_mah, b.soc, b.supply_ratio])
        .chain([v.time_s])
        .map(f64::to_bits)
        .chain([u64::from(v.landed), v.steps])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Throttle;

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
    fn the_end_acceleration_is_the_step_s_even_after_new_parameters() {
        let mut v = Vehicle::new(Params::default());
        v.state.p_n.z = -5.0;
        v.landed = false;
        let cmd = Command {
            throttle: Throttle::Thrust {
                thrust_n: 12.0,
                yaw_torque_nm: 0.0,
            },
            gimbal_rad: [0.05, -0.03],
        };
        for _ in 0..400 {
            v.step(&cmd, &Disturbance::default());
        }
        // Evaluated from the loads on demand: the model's acceleration at the end state.
        let loads = v.model.body_loads(&v.act.out, &Disturbance::default());
        let a = v.model.evaluate_loads(&v.state, &loads).deriv.v_n;
        let g = Vector3::new(0.0, 0.0, v.model.g);
        let expected = super::super::rigid::rotation(&v.state.q_nb).transpose() * (a - g);
        assert_eq!(v.accel_b(), expected);
        assert!(
            v.accel_b().z < -9.0,
            "the rotors up to 12 N: {}",
            v.accel_b()
        );
        // A heavier vehicle from now on: the last step's acceleration stays what it was.
        let mut p = v.params.clone();
        p.vehicle.mass *= 2.0;
        v.set_params(p);
        assert_eq!(v.accel_b(), expected);
        v.step(&cmd, &Disturbance::default());
        assert!(v.accel_b().z > expected.z, "the next step feels the mass");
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
