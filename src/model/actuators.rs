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
        }
    }

    /// Advances the actuators by `dt` s toward `cmd`. Non-finite commands are treated as zero.
    pub fn step(&self, s: &ActuatorState, cmd: &Command, dt: f64) -> ActuatorState {
        let g = self.gimbal_max;
        let gimbal_cmd = [
            clamp_finite(cmd.gimbal_rad[0], -g, g),
            clamp_finite(cmd.gimbal_rad[1], -g, g),
        ];
        let ideal = self.kind == ActuatorKind::Ideal;
        let gimbal = if ideal {
            gimbal_cmd
        } else {
            let a = 1.0 - (-dt / self.servo_tau).exp();
            let lim = self.servo_rate * dt;
            let mv = |cur: f64, tgt: f64| cur + ((tgt - cur) * a).clamp(-lim, lim);
            [
                mv(s.gimbal[0], gimbal_cmd[0]),
                mv(s.gimbal[1], gimbal_cmd[1]),
            ]
        };
        let (rpm, thrust_n, rotor_torque) = match (cmd.throttle, ideal) {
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
            (throttle, ideal) => {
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
                let target = target.map(|w| clamp_finite(w, 0.0, self.rpm_max));
                let rpm = if ideal {
                    target
                } else {
                    let a = 1.0 - (-dt / self.rotor_tau).exp();
                    [
                        s.rpm[0] + (target[0] - s.rpm[0]) * a,
                        s.rpm[1] + (target[1] - s.rpm[1]) * a,
                    ]
                };
                let f = self.thrust.thrust(rpm[0], rpm[1]);
                (rpm, f, self.thrust.yaw_torque(rpm[0], rpm[1]))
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
mod tests {
    use super::*;

    fn thrust_cmd(f: f64, g: f64) -> Command {
        Command {
            throttle: Throttle::Thrust {
                thrust_n: f,
                yaw_torque_nm: 0.0,
            },
            gimbal_rad: [0.0, g],
        }
    }

    #[test]
    fn ideal_is_instant_and_clamped() {
        let mut p = Params::default();
        p.simulation.actuators = ActuatorKind::Ideal;
        let a = Actuators::new(&p);
        let s = a.step(&ActuatorState::default(), &thrust_cmd(25.0, 1.0), 1e-3);
        assert_eq!(s.out.thrust_n, 18.0);
        assert_eq!(s.out.gimbal_pitch, 14f64.to_radians());
        assert!((s.rpm[0] - 4378.0).abs() < 10.0);
    }

    #[test]
    fn realistic_lags_and_rate_limits() {
        let a = Actuators::new(&Params::default());
        let mut s = ActuatorState::default();
        s = a.step(&s, &thrust_cmd(8.829, 0.2), 1e-3);
        assert!(s.out.thrust_n < 1.0, "rotor must lag");
        assert!(
            s.gimbal[1] <= 400f64.to_radians() * 1e-3 + 1e-12,
            "servo must be rate-limited"
        );
        for _ in 0..2000 {
            s = a.step(&s, &thrust_cmd(8.829, 0.2), 1e-3);
        }
        assert!(
            (s.out.thrust_n - 8.829).abs() < 1e-3,
            "settles to {}",
            s.out.thrust_n
        );
        assert!((s.gimbal[1] - 0.2).abs() < 1e-6);
    }

    #[test]
    fn nan_commands_are_harmless() {
        let a = Actuators::new(&Params::default());
        let cmd = Command {
            throttle: Throttle::Rotors {
                rpm: [f64::NAN, f64::INFINITY],
            },
            gimbal_rad: [f64::NAN, f64::NEG_INFINITY],
        };
        let s = a.step(&ActuatorState::default(), &cmd, 1e-3);
        assert!(s.rpm.iter().chain(s.gimbal.iter()).all(|v| v.is_finite()));
        assert!(s.out.thrust_n.is_finite());
    }
}
