//! Actuators: the two gimbal servos and the two rotors, ideal (instant) or realistic (servo rate
//! limit and first-order lag, rotor first-order lag, thrust from rotor speed).
//!
//! Actuators advance by the exact discretisation of their first-order lags once per step, before
//! the rigid body's RK4 step, and are held over it (zero-order hold).

use super::params::{ActuatorKind, Params};
use super::planar::clamp_finite;
use super::rigid::AirframeInput;
use super::thrust::ThrustModel;

/// How the rotors are commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Throttle {
    /// Total thrust (N) and yaw torque (N·m, positive yaws right); the rotor speeds follow.
    Thrust {
        /// Total thrust, N.
        thrust_n: f64,
        /// Yaw torque, N·m.
        yaw_torque_nm: f64,
    },
    /// Rotor speeds directly, rpm: (upper CCW, lower CW).
    Rotors {
        /// Commanded speeds, rpm.
        rpm: [f64; 2],
    },
}

/// A full actuator command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Rotor command.
    pub throttle: Throttle,
    /// Gimbal angles (roll, pitch), rad; see [`AirframeInput`] for the signs.
    pub gimbal_rad: [f64; 2],
}

impl Default for Command {
    /// Rotors stopped, gimbal centred.
    fn default() -> Self {
        Command {
            throttle: Throttle::Thrust {
                thrust_n: 0.0,
                yaw_torque_nm: 0.0,
            },
            gimbal_rad: [0.0, 0.0],
        }
    }
}

/// The actuators' state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActuatorState {
    /// Rotor speeds (upper, lower), rpm.
    pub rpm: [f64; 2],
    /// Gimbal angles (roll, pitch), rad.
    pub gimbal: [f64; 2],
    /// What the airframe receives this step.
    pub out: AirframeInput,
}

/// Actuator constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// Ideal or realistic.
    pub kind: ActuatorKind,
    /// Thrust model.
    pub thrust: ThrustModel,
    /// Thrust limit, N.
    pub thrust_max: f64,
    /// Rotor speed limit, rpm.
    pub rpm_max: f64,
    /// Gimbal limit, rad.
    pub gimbal_max: f64,
    /// Servo slew limit, rad/s.
    pub servo_rate: f64,
    /// Servo time constant, s.
    pub servo_tau: f64,
    /// Rotor time constant, s.
    pub rotor_tau: f64,
    /// Yaw torque limit for thrust commands, N·m (from the rotor model at full differential).
    pub yaw_torque_max: f64,
    /// Rotor efficiencies (upper, lower) from the injected faults, 1 (0 = stopped).
    pub efficiency: [f64; 2],
    /// Servos stuck (roll, pitch).
    pub stuck: [bool; 2],
    /// Whether any fault is injected (the general, slower path).
    pub faulty: bool,
    /// Fraction of `rpm_max` the supply allows (battery sag), 1; set by the vehicle each step.
    pub supply: f64,
    /// The lags' step factors `1 − e^(−dt/τ)` (servo, rotor) for the parameters' dt, computed
    /// once: the same bits as computing them in every step.
    lag: Lag,
}

/// [`Actuators::lag`]: the step factors at one dt and pair of time constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lag {
    key: [f64; 3],
    servo: f64,
    rotor: f64,
}

impl Lag {
    fn new(dt: f64, servo_tau: f64, rotor_tau: f64) -> Lag {
        Lag {
            key: [dt, servo_tau, rotor_tau],
            servo: 1.0 - (-dt / servo_tau).exp(),
            rotor: 1.0 - (-dt / rotor_tau).exp(),
        }
    }
}

impl Actuators {
    /// Actuators of a parameter set.
    pub fn new(p: &Params) -> Self {
        let thrust = ThrustModel::new(p);
        Actuators {
            kind: p.simulation.actuators,
            thrust,
            thrust_max: p.limits.thrust_max,
            rpm_max: p.limits.rotor_rpm_max,
            gimbal_max: p.gimbal_max_rad(),
            servo_rate: p.servo.rate_max_deg_s.to_radians(),
            servo_tau: p.servo.time_constant,
            rotor_tau: p.rotor.time_constant,
            yaw_torque_max: 0.5 * thrust.kq * p.limits.rotor_rpm_max.powi(2),
            // The parameter file's fault times ArduPilot SITL's engine failure (SIM_ENGINE_*);
            // with no SIM_ENGINE_FAIL the multiplier is exactly 1.
            efficiency: [
                p.faults.rotor_upper_efficiency * p.sim.engine_multiplier(0),
                p.faults.rotor_lower_efficiency * p.sim.engine_multiplier(1),
            ],
            stuck: [
                p.faults.servo_roll_stuck != 0,
                p.faults.servo_pitch_stuck != 0,
            ],
            faulty: p.faults.any() || p.sim.engine_fail != 0,
            supply: 1.0,
            lag: Lag::new(
                p.simulation.dt,
                p.servo.time_constant,
                p.rotor.time_constant,
            ),
        }
    }

    /// The lags' step factors (servo, rotor) when a step toward `cmd` takes the plain path —
    /// realistic actuators, no fault, a finite thrust command, a rotor torque coefficient, the
    /// factors already known for this `dt` — which the batched plant computes in lanes
    /// ([`crate::model::batch`]).
    #[inline]
    pub(crate) fn plain_lags(&self, cmd: &Command, dt: f64) -> Option<(f64, f64)> {
        let Throttle::Thrust {
            thrust_n,
            yaw_torque_nm,
        } = cmd.throttle
        else {
            return None;
        };
        let finite = [
            thrust_n,
            yaw_torque_nm,
            cmd.gimbal_rad[0],
            cmd.gimbal_rad[1],
        ]
        .iter()
        .all(|x| x.is_finite());
        let plain =
            self.kind == ActuatorKind::Realistic && !self.faulty && finite && self.thrust.kq != 0.0;
        (plain && [dt, self.servo_tau, self.rotor_tau] == self.lag.key)
            .then_some((self.lag.servo, self.lag.rotor))
    }

    /// Advances the actuators by `dt` s toward `cmd`. Non-finite commands are treated as zero.
    #[inline]
    pub fn step(&self, s: &ActuatorState, cmd: &Command, dt: f64) -> ActuatorState {
        let g = self.gimbal_max;
        let gimbal_cmd = [
            clamp_finite(cmd.gimbal_rad[0], -g, g),
            clamp_finite(cmd.gimbal_rad[1], -g, g),
        ];
        let ideal = self.kind == ActuatorKind::Ideal;
        let lag = if [dt, self.servo_tau, self.rotor_tau] == self.lag.key {
            self.lag
        } else {
            Lag::new(dt, self.servo_tau, self.rotor_tau)
        };
        let mut gimbal = if ideal {
            gimbal_cmd
        } else {
            let a = lag.servo;
            let lim = self.servo_rate * dt;
            let mv = |cur: f64, tgt: f64| cur + ((tgt - cur) * a).clamp(-lim, lim);
            [
                mv(s.gimbal[0], gimbal_cmd[0]),
                mv(s.gimbal[1], gimbal_cmd[1]),
            ]
        };
        if self.faulty {
            for (g, (stuck, held)) in gimbal.iter_mut().zip(self.stuck.iter().zip(s.gimbal)) {
                if *stuck {
                    *g = held;
                }
            }
        }
        let (rpm, thrust_n, rotor_torque) = match (cmd.throttle, ideal && !self.faulty) {
            (
                Throttle::Thrust {
                    thrust_n,
                    yaw_torque_nm,
                },
                true,
            ) => {
                let f = clamp_finite(thrust_n, 0.0, self.thrust_max);
                let tq = clamp_finite(yaw_torque_nm, -self.yaw_torque_max, self.yaw_torque_max);
                let (u, l) = self.thrust.split(f, tq);
                ([u, l], f, tq)
            }
            (throttle, _) => {
                let target = match throttle {
                    Throttle::Thrust {
                        thrust_n,
                        yaw_torque_nm,
                    } => {
                        let f = clamp_finite(thrust_n, 0.0, self.thrust_max);
                        let tq =
                            clamp_finite(yaw_torque_nm, -self.yaw_torque_max, self.yaw_torque_max);
                        let (u, l) = self.thrust.split(f, tq);
                        [u, l]
                    }
                    Throttle::Rotors { rpm } => rpm,
                };
                let cap = self.rpm_max * self.supply.clamp(0.0, 1.0);
                let mut target = target.map(|w| clamp_finite(w, 0.0, cap));
                for (t, e) in target.iter_mut().zip(self.efficiency) {
                    if e == 0.0 {
                        *t = 0.0; // a stopped rotor
                    }
                }
                let rpm = if ideal {
                    target
                } else {
                    let a = lag.rotor;
                    [
                        s.rpm[0] + (target[0] - s.rpm[0]) * a,
                        s.rpm[1] + (target[1] - s.rpm[1]) * a,
                    ]
                };
                if self.faulty {
                    let [eu, el] = self.efficiency;
                    let f = self.thrust.rotor_thrust(rpm[0]) * eu
                        + self.thrust.rotor_thrust(rpm[1]) * el;
                    let tq = self.thrust.kq * (eu * rpm[0] * rpm[0] - el * rpm[1] * rpm[1]);
                    (rpm, f, tq)
                } else {
                    let f = self.thrust.thrust(rpm[0], rpm[1]);
                    (rpm, f, self.thrust.yaw_torque(rpm[0], rpm[1]))
                }
            }
        };
        ActuatorState {
            rpm,
            gimbal,
            out: AirframeInput {
                thrust_n,
                gimbal_roll: gimbal[0],
                gimbal_pitch: gimbal[1],
                rotor_torque_nm: rotor_torque,
            },
        }
    }
}

#[cfg(test)]
#[path = "actuators_tests.rs"]
mod tests;
