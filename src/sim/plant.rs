//! A plant the simulator can fly: the thesis's planar model or the 6-DOF vehicle, behind one
//! interface that speaks NED/FRD, so scenarios, records and telemetry do not care which.
//!
//! The planar model is embedded in the North–Down plane: planar x = North, y = −Down,
//! θ = −pitch, ψ = gimbal pitch, planar torque = −(body y torque).

use nalgebra::Vector3;

use crate::control::{Controller6, Gain, PlanarController, Setpoint};
use crate::model::thrust::ThrustModel;
use crate::model::{
    Command, Disturbance, Params, PlanarDisturbance, PlanarModel, PlanarState, Throttle, Vehicle,
};

/// Which model a plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ModelKind {
    /// The thesis's planar model (ideal actuators).
    #[serde(rename = "planar")]
    Planar,
    /// The 6-DOF rigid body with the configured actuators.
    #[serde(rename = "6dof")]
    SixDof,
}

/// Everything an observer may want of the vehicle at one instant. NED/FRD, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Snapshot {
    /// Simulated time, s.
    pub t: f64,
    /// Position from home, NED, m.
    pub pos_n: [f64; 3],
    /// Velocity, NED, m/s.
    pub vel_n: [f64; 3],
    /// Roll, pitch, yaw (ZYX), rad.
    pub euler: [f64; 3],
    /// Attitude quaternion body→NED (w, x, y, z).
    pub quat: [f64; 4],
    /// Body rates p, q, r (FRD), rad/s.
    pub rates_b: [f64; 3],
    /// Specific force, body FRD, m/s².
    pub accel_b: [f64; 3],
    /// Total thrust delivered, N.
    pub thrust: f64,
    /// Gimbal (roll, pitch) angles, rad.
    pub gimbal: [f64; 2],
    /// Rotor speeds (upper, lower), rpm.
    pub rpm: [f64; 2],
    /// On the ground.
    pub landed: bool,
    /// Battery voltage, V.
    pub batt_voltage: f64,
    /// Battery current, A.
    pub batt_current: f64,
    /// Battery remaining, %.
    pub batt_remaining: f64,
    /// Battery consumed, mAh.
    pub batt_consumed_mah: f64,
}

/// What the figures of merit need of one step: the state and the input applied from then on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Position, NED from home, m.
    pub pos_n: [f64; 3],
    /// Roll, pitch, yaw (ZYX), rad.
    pub euler: [f64; 3],
    /// Thrust, N.
    pub thrust: f64,
    /// Gimbal roll and pitch, rad.
    pub gimbal: [f64; 2],
}

impl From<&Snapshot> for Sample {
    fn from(s: &Snapshot) -> Sample {
        Sample {
            t: s.t,
            pos_n: s.pos_n,
            euler: s.euler,
            thrust: s.thrust,
            gimbal: s.gimbal,
        }
    }
}

/// The inputs a plant applies over its current step: thrust, gimbal angles, rotor speeds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Total thrust, N.
    pub thrust: f64,
    /// Gimbal (roll, pitch), rad.
    pub gimbal: [f64; 2],
    /// Rotor speeds (upper, lower), rpm.
    pub rpm: [f64; 2],
}

impl Inputs {
    /// Writes these inputs into a snapshot (whose state stays as it is).
    pub fn apply_to(&self, s: &mut Snapshot) {
        s.thrust = self.thrust;
        s.gimbal = self.gimbal;
        s.rpm = self.rpm;
    }
}

/// The planar plant's state and constants.
#[derive(Debug, Clone)]
pub struct PlanarPlant {
    /// Model constants.
    pub model: PlanarModel,
    /// State `[x, ẋ, y, ẏ, θ, θ̇]`.
    pub x: PlanarState,
    /// Last applied input `[Ft, ψ]`.
    pub u: [f64; 2],
    /// Time, s.
    pub t: f64,
    /// Steps taken.
    pub steps: u64,
    dt: f64,
    thrust: ThrustModel,
}

/// A plant: planar or 6-DOF.
#[derive(Debug, Clone)]
pub enum Plant {
    /// The planar model.
    Planar(Box<PlanarPlant>),
    /// The 6-DOF vehicle.
    SixDof(Box<Vehicle>),
}

/// A controller for the plant's model.
#[derive(Debug, Clone, Copy)]
pub enum Feedback {
    /// Planar state feedback.
    Planar(PlanarController),
    /// 6-DOF state feedback.
    SixDof(Controller6),
}

impl Plant {
    /// A plant of `kind` at rest on the ground at home.
    pub fn new(kind: ModelKind, p: Params) -> Self {
        match kind {
            ModelKind::Planar => Plant::Planar(Box::new(PlanarPlant {
                model: PlanarModel::new(&p),
                x: [0.0; 6],
                u: [0.0; 2],
                t: 0.0,
                steps: 0,
                dt: p.simulation.dt,
                thrust: ThrustModel::new(&p),
            })),
            ModelKind::SixDof => Plant::SixDof(Box::new(Vehicle::new(p))),
        }
    }

    /// The feedback controller for this plant's model and gain `k`.
    pub fn feedback(&self, k: Gain, p: &Params) -> Feedback {
        match self {
            Plant::Planar(_) => Feedback::Planar(PlanarController::new(k, p)),
            Plant::SixDof(_) => Feedback::SixDof(Controller6::new(k, p)),
        }
    }

    /// Sets position (NED), velocity (NED), Euler angles and body rates.
    pub fn set_state(&mut self, pos: [f64; 3], vel: [f64; 3], euler: [f64; 3], rates: [f64; 3]) {
        match self {
            Plant::Planar(pp) => pp.x = [pos[0], vel[0], -pos[2], -vel[2], -euler[1], -rates[1]],
            Plant::SixDof(v) => {
                v.state.p_n = Vector3::from(pos);
                v.state.v_n = Vector3::from(vel);
                v.state.q_nb =
                    crate::model::RigidState::quat_from_euler(euler[0], euler[1], euler[2]);
                v.state.w_b = Vector3::from(rates);
                v.landed = pos[2] >= 0.0;
            }
        }
    }

    /// The command state feedback gives toward `sp`.
    pub fn feedback_command(&self, fb: &Feedback, sp: &Setpoint) -> Command {
        match (self, fb) {
            (Plant::Planar(pp), Feedback::Planar(c)) => {
                let xr = [sp.pos_n.x, sp.vel_n.x, -sp.pos_n.z, -sp.vel_n.z, 0.0, 0.0];
                let [ft, psi] = c.control(&pp.x, &xr);
                Command {
                    throttle: Throttle::Thrust {
                        thrust_n: ft,
                        yaw_torque_nm: 0.0,
                    },
                    gimbal_rad: [0.0, psi],
                }
            }
            (Plant::SixDof(v), Feedback::SixDof(c)) => c.control(&v.state, sp),
            _ => Command::default(),
        }
    }

    /// Replaces the parameters mid-run (6-DOF; the planar model keeps its own).
    pub fn set_params(&mut self, p: Params) {
        if let Plant::SixDof(v) = self {
            v.set_params(p);
        }
    }

    /// Advances one step with `cmd` and disturbance `dist` (NED force, body torque, wind).
    pub fn step(&mut self, cmd: &Command, dist: &Disturbance) {
        match self {
            Plant::Planar(pp) => {
                let ft = match cmd.throttle {
                    Throttle::Thrust { thrust_n, .. } => thrust_n,
                    Throttle::Rotors { rpm } => pp.thrust.thrust(rpm[0], rpm[1]),
                };
                pp.u = pp.model.saturate([ft, cmd.gimbal_rad[1]]);
                let w = PlanarDisturbance {
                    fx: dist.force_n.x,
                    fy: -dist.force_n.z,
                    tau: -dist.torque_b.y,
                };
                pp.x = pp.model.step(&pp.x, pp.u, &w, pp.dt);
                pp.steps += 1;
                pp.t = pp.steps as f64 * pp.dt;
            }
            Plant::SixDof(v) => v.step(cmd, dist),
        }
    }

    /// Advances one step with state feedback `fb` toward `sp` re-evaluated at every RK4 stage
    /// (a continuous-time controller; planar plants only: a 6-DOF plant takes the held
    /// command, as [`Plant::step`]).
    pub fn step_continuous(&mut self, fb: &Feedback, sp: &Setpoint, dist: &Disturbance) {
        match (&mut *self, fb) {
            (Plant::Planar(pp), Feedback::Planar(c)) => {
                let xr = [sp.pos_n.x, sp.vel_n.x, -sp.pos_n.z, -sp.vel_n.z, 0.0, 0.0];
                let w = PlanarDisturbance {
                    fx: dist.force_n.x,
                    fy: -dist.force_n.z,
                    tau: -dist.torque_b.y,
                };
                let (x, u) = pp
                    .model
                    .step_continuous(&pp.x, |s| c.control(s, &xr), &w, pp.dt);
                pp.x = x;
                pp.u = u;
                pp.steps += 1;
                pp.t = pp.steps as f64 * pp.dt;
            }
            _ => {
                let cmd = self.feedback_command(fb, sp);
                self.step(&cmd, dist);
            }
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        match self {
            Plant::Planar(pp) => pp.t,
            Plant::SixDof(v) => v.time_s,
        }
    }

    /// Altitude above the ground (−down), m.
    pub fn altitude(&self) -> f64 {
        match self {
            Plant::Planar(pp) => pp.x[2],
            Plant::SixDof(v) => -v.state.p_n.z,
        }
    }

    /// Whether the state is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Plant::Planar(pp) => pp.x.iter().all(|v| v.is_finite()),
            Plant::SixDof(v) => v.is_finite(),
        }
    }

    /// The snapshot of a 6-DOF vehicle.
    pub fn snapshot_of(v: &Vehicle) -> Snapshot {
        let s = &v.state;
        let (r, p, y) = s.euler();
        Snapshot {
            t: v.time_s,
            pos_n: s.p_n.into(),
            vel_n: s.v_n.into(),
            euler: [r, p, y],
            quat: [s.q_nb.w, s.q_nb.i, s.q_nb.j, s.q_nb.k],
            rates_b: s.w_b.into(),
            accel_b: v.accel_b().into(),
            thrust: v.act.out.thrust_n,
            gimbal: v.act.gimbal,
            rpm: v.act.rpm,
            landed: v.landed,
            batt_voltage: v.battery.voltage,
            batt_current: v.battery.current,
            batt_remaining: v.battery.remaining_pct(),
            batt_consumed_mah: v.battery.consumed_mah,
        }
    }

    /// The inputs of a 6-DOF vehicle's last step (its actuators' outputs, held over the step).
    pub fn inputs_of(v: &Vehicle) -> Inputs {
        Inputs {
            thrust: v.act.out.thrust_n,
            gimbal: v.act.gimbal,
            rpm: v.act.rpm,
        }
    }

    /// The inputs applied over the last step.
    pub fn inputs(&self) -> Inputs {
        match self {
            Plant::Planar(pp) => Inputs {
                thrust: pp.u[0],
                gimbal: [0.0, pp.u[1]],
                rpm: [pp.thrust.rpm_for_thrust(pp.u[0]); 2],
            },
            Plant::SixDof(v) => Plant::inputs_of(v),
        }
    }

    /// The thrust (N) and gimbal roll and pitch (rad) applied over the last step.
    pub fn thrust_gimbal(&self) -> (f64, [f64; 2]) {
        match self {
            Plant::Planar(pp) => (pp.u[0], [0.0, pp.u[1]]),
            Plant::SixDof(v) => (v.act.out.thrust_n, v.act.gimbal),
        }
    }

    /// The time, position and attitude now, with the last step's thrust and gimbal: what the
    /// figures of merit take of every step, without the snapshot's derived figures.
    pub fn sample(&self) -> Sample {
        match self {
            Plant::Planar(pp) => {
                let [x, _, y, _, th, _] = pp.x;
                Sample {
                    t: pp.t,
                    pos_n: [x, 0.0, -y],
                    euler: [0.0, -th, 0.0],
                    thrust: pp.u[0],
                    gimbal: [0.0, pp.u[1]],
                }
            }
            Plant::SixDof(v) => Sample::from(&Plant::snapshot_of(v)),
        }
    }

    /// The current snapshot.
    pub fn snapshot(&self) -> Snapshot {
        match self {
            Plant::Planar(pp) => {
                let [x, vx, y, vy, th, om] = pp.x;
                let w = pp.thrust.rpm_for_thrust(pp.u[0]);
                let q = crate::model::RigidState::quat_from_euler(0.0, -th, 0.0);
                let g = pp.model.g;
                let d = pp
                    .model
                    .derivative(&pp.x, pp.u, &PlanarDisturbance::default());
                // Specific force in the body: rotate (a − g) by the planar tilt.
                let (ax, az) = (d[1], -d[3] - g);
                let (s, c) = (-th).sin_cos();
                Snapshot {
                    t: pp.t,
                    pos_n: [x, 0.0, -y],
                    vel_n: [vx, 0.0, -vy],
                    euler: [0.0, -th, 0.0],
                    quat: [q.w, q.i, q.j, q.k],
                    rates_b: [0.0, -om, 0.0],
                    accel_b: [c * ax - s * az, 0.0, s * ax + c * az],
                    thrust: pp.u[0],
                    gimbal: [0.0, pp.u[1]],
                    rpm: [w, w],
                    landed: y <= 0.0 && vy.abs() < 0.05 && pp.u[0] < pp.model.m * g,
                    batt_voltage: 0.0,
                    batt_current: 0.0,
                    batt_remaining: 100.0,
                    batt_consumed_mah: 0.0,
                }
            }
            Plant::SixDof(v) => Plant::snapshot_of(v),
        }
    }
}
