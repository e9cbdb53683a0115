//! Vehicle, controller, environment and simulation parameters.
//!
//! The schema is `params/coaxuav_v2.toml` (embedded in the binary as the default). Every key has
//! a unit, a default and a valid range; [`Params::validate`] refuses a value outside its range and
//! names the key. The same table ([`SPECS`]) drives the MAVLink parameter set, so a parameter set
//! over MAVLink is checked against exactly the same ranges.

use serde::{Deserialize, Serialize};

pub use super::param_type::ParamType;

/// The default vehicle: the thesis's CoaxUAV v2, as shipped in `params/coaxuav_v2.toml`.
pub const DEFAULT_TOML: &str = include_str!("../../params/coaxuav_v2.toml");

/// Why a parameter file or value was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    /// The TOML did not parse or did not match the schema (unknown or missing key, wrong type).
    #[error("parameter file: {0}")]
    Syntax(String),
    /// A value lies outside its documented range (or is not finite).
    #[error("parameter `{key}` = {value} is out of range [{min}, {max}] ({unit})")]
    OutOfRange {
        /// Dotted TOML key, e.g. `vehicle.mass`.
        key: String,
        /// The refused value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Unit of the value.
        unit: &'static str,
    },
    /// A value is well-formed but inconsistent with another (e.g. a repeated pole).
    #[error("parameter `{key}`: {reason}")]
    Invalid {
        /// Dotted TOML key.
        key: String,
        /// Human-readable reason.
        reason: String,
    },
    /// No parameter of that name exists.
    #[error("no parameter named `{0}`")]
    Unknown(String),
}

/// Which actuator model the simulation uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorKind {
    /// Commands take effect instantly (reproduces the thesis as published).
    Ideal,
    /// Servo rate limit and lag, rotor-speed lag, thrust from rotor speed.
    Realistic,
}

/// Rigid-body and aerodynamic properties. Units in the field docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Total mass, kg.
    pub mass: f64,
    /// Inertia about body x (roll), kg·m².
    pub inertia_xx: f64,
    /// Inertia about body y (pitch), kg·m².
    pub inertia_yy: f64,
    /// Inertia about body z (yaw), kg·m².
    pub inertia_zz: f64,
    /// Distance d from the centre of mass up to where thrust acts, m.
    pub thrust_arm: f64,
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
    /// Quadratic drag coefficient per NED axis, N/(m/s)².
    pub drag_coeff: f64,
    /// Quadratic aerodynamic drag of the body against yaw rotation, N·m/(rad/s)² (0 in files
    /// written before it existed).
    #[serde(default)]
    pub yaw_drag_coeff: f64,
}

/// Input limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Maximum total thrust, N.
    pub thrust_max: f64,
    /// Maximum gimbal deflection per axis, degrees.
    pub gimbal_max_deg: f64,
    /// Maximum rotor speed, rpm.
    pub rotor_rpm_max: f64,
}

/// Thrust and rotor model (thesis eq 3.19–3.25).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    /// Air density, kg/m³.
    pub air_density: f64,
    /// Disc (annulus) area, m².
    pub disc_area: f64,
    /// Blade pitch, m.
    pub blade_pitch: f64,
    /// Correction factor C, 1.
    pub thrust_correction: f64,
    /// Linear term D, N/rpm, applied once to the coaxial total.
    pub thrust_linear: f64,
    /// Drag torque coefficient per rotor, N·m/rpm².
    pub drag_torque_coeff: f64,
    /// First-order rotor-speed time constant, s.
    pub time_constant: f64,
}

/// Gimbal servos.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Servo {
    /// Slew-rate limit, deg/s.
    pub rate_max_deg_s: f64,
    /// First-order time constant, s.
    pub time_constant: f64,
}

/// Battery and power model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Battery {
    /// Series cells.
    pub cells: u32,
    /// Capacity, mAh.
    pub capacity_mah: f64,
    /// Internal resistance, ohm.
    pub internal_resistance: f64,
    /// Electrical power at `peak_thrust_n`, W.
    pub peak_power_w: f64,
    /// Thrust at which `peak_power_w` was measured, N.
    pub peak_thrust_n: f64,
    /// Power with rotors stopped, W.
    pub idle_power_w: f64,
}

/// Ground contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Coulomb friction coefficient, 1.
    pub friction: f64,
}

/// Environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Steady wind, NED, m/s.
    pub wind_ned: [f64; 3],
}

/// State-feedback controller design inputs (gains are computed from these at start-up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Poles of the vertical block, 1/s.
    pub poles_y: [f64; 2],
    /// Poles of the horizontal/tilt block, 1/s.
    pub poles_xtheta: [f64; 4],
    /// Yaw hold proportional gain, N·m/rad.
    pub yaw_kp: f64,
    /// Yaw hold rate gain, N·m/(rad/s).
    pub yaw_kd: f64,
    /// Yaw torque limit, N·m.
    pub yaw_torque_max: f64,
    /// How the gain is designed.
    pub design: Design,
    /// LQR state weights (diagonal of Q).
    pub lqr_q: [f64; 6],
    /// LQR input weights (diagonal of R).
    pub lqr_r: [f64; 2],
}

/// How the state-feedback gain is designed from the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Design {
    /// Block pole placement at `poles_y` and `poles_xtheta`.
    Poles,
    /// LQR with `lqr_q` and `lqr_r`.
    Lqr,
}

/// Simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Integration step, s.
    pub dt: f64,
    /// Actuator model.
    pub actuators: ActuatorKind,
    /// Home latitude, degrees.
    pub home_lat_deg: f64,
    /// Home longitude, degrees.
    pub home_lon_deg: f64,
    /// Home altitude AMSL, m.
    pub home_alt_m: f64,
}

/// Injected vehicle faults (6-DOF model). All healthy by default; a file without a `[faults]`
/// section is healthy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// Upper rotor's thrust and drag torque as a fraction of healthy (0 = stopped: it spins
    /// down and reports 0 rpm), 1.
    pub rotor_upper_efficiency: f64,
    /// Lower rotor's thrust and drag torque as a fraction of healthy, 1.
    pub rotor_lower_efficiency: f64,
    /// Gimbal roll servo stuck where it is (1) or free (0).
    pub servo_roll_stuck: u32,
    /// Gimbal pitch servo stuck where it is (1) or free (0).
    pub servo_pitch_stuck: u32,
    /// Battery sag: extra internal resistance, ohm; the terminal voltage drops under load and
    /// the rotors' top speed falls in proportion.
    pub battery_sag_ohm: f64,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            rotor_upper_efficiency: 1.0,
            rotor_lower_efficiency: 1.0,
            servo_roll_stuck: 0,
            servo_pitch_stuck: 0,
            battery_sag_ohm: 0.0,
        }
    }
}

impl Faults {
    /// Whether anything is faulty.
    pub fn any(&self) -> bool {
        *self != Faults::default()
    }

    /// A short description of each active fault, for reports and STATUSTEXT.
    pub fn describe(&self) -> Vec<String> {
        let mut v = Vec::new();
        for (name, e) in [
            ("upper", self.rotor_upper_efficiency),
            ("lower", self.rotor_lower_efficiency),
        ] {
            if e == 0.0 {
                v.push(format!("{name} rotor stopped"));
            } else if e < 1.0 {
                v.push(format!("{name} rotor at {:.0} % efficiency", 100.0 * e));
            }
        }
        if self.servo_roll_stuck != 0 {
            v.push("roll servo stuck".into());
        }
        if self.servo_pitch_stuck != 0 {
            v.push("pitch servo stuck".into());
        }
        if self.battery_sag_ohm > 0.0 {
            v.push(format!("battery sag +{} ohm", self.battery_sag_ohm));
        }
        v
    }
}

/// The whole parameter set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Rigid body and drag.
    pub vehicle: Vehicle,
    /// Input limits.
    pub limits: Limits,
    /// Rotors and thrust.
    pub rotor: Rotor,
    /// Gimbal servos.
    pub servo: Servo,
    /// Battery.
    pub battery: Battery,
    /// Ground contact.
    pub ground: Ground,
    /// Environment.
    pub environment: Environment,
    /// Controller design.
    pub controller: Controller,
    /// Simulation.
    pub simulation: Simulation,
    /// Injected faults (healthy when absent).
    #[serde(default)]
    pub faults: Faults,
    /// How many vehicles the daemon flies and where their homes are (one when absent).
    #[serde(default)]
    pub swarm: super::swarm::Swarm,
    /// Simulated sensors, failures and wind under ArduPilot SITL's `SIM_*` names (its
    /// defaults when absent).
    #[serde(default)]
    pub sim: super::sim_params::SimParams,
}

impl Default for Params {
    /// The embedded CoaxUAV v2 parameters.
    fn default() -> Self {
        Params::from_toml(DEFAULT_TOML).expect("embedded default parameters are valid")
    }
}

impl Params {
    /// Parses and validates a TOML parameter file.
    ///
    /// ```
    /// let p = coaxsim::model::Params::from_toml(coaxsim::model::params::DEFAULT_TOML).unwrap();
    /// assert_eq!(p.vehicle.mass, 0.9);
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, ParamError> {
        let p: Params = toml::from_str(text)
            .map_err(|e| ParamError::Syntax(super::toml_error::describe(text, &e)))?;
        p.validate()?;
        Ok(p)
    }

    /// Checks every value against its documented range, then cross-field consistency.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in SPECS {
            let v = (spec.get)(self);
            if !(v >= spec.min && v <= spec.max) {
                return Err(ParamError::OutOfRange {
                    key: spec.key.to_string(),
                    value: v,
                    min: spec.min,
                    max: spec.max,
                    unit: spec.unit,
                });
            }
            if spec.ty.is_integer() && v.fract() != 0.0 {
                return Err(ParamError::Invalid {
                    key: spec.key.to_string(),
                    reason: format!("{v} is not a whole number ({} is an integer)", spec.mav),
                });
            }
        }
        let distinct = |key: &str, poles: &[f64]| -> Result<(), ParamError> {
            for (i, a) in poles.iter().enumerate() {
                if poles[i + 1..].iter().any(|b| (a - b).abs() < 1e-6) {
                    return Err(ParamError::Invalid {
                        key: key.to_string(),
                        reason: "poles must be distinct".into(),
                    });
                }
            }
            Ok(())
        };
        if ![0, 1, 4].contains(&self.sim.fail_batt) {
            return Err(ParamError::Invalid {
                key: "sim.fail_batt".into(),
                reason: format!("{}: 0 ok, 1 off or 4 wrong", self.sim.fail_batt),
            });
        }
        if let Some((key, reason)) = self.swarm.problem() {
            return Err(ParamError::Invalid {
                key: key.into(),
                reason,
            });
        }
        distinct("controller.poles_y", &self.controller.poles_y)?;
        distinct("controller.poles_xtheta", &self.controller.poles_xtheta)?;
        let hover = self.vehicle.mass * self.vehicle.gravity;
        if self.limits.thrust_max <= hover {
            return Err(ParamError::Invalid {
                key: "limits.thrust_max".into(),
                reason: format!(
                    "{} N cannot lift the vehicle's weight of {:.3} N",
                    self.limits.thrust_max, hover
                ),
            });
        }
        Ok(())
    }

    /// Reads a parameter by its dotted key or its MAVLink name.
    pub fn get(&self, name: &str) -> Result<f64, ParamError> {
        find_spec(name)
            .map(|s| (s.get)(self))
            .ok_or_else(|| ParamError::Unknown(name.to_string()))
    }

    /// Sets a parameter by dotted key or MAVLink name, refusing (and leaving `self` unchanged) a
    /// value that is out of range, not finite or inconsistent with the rest.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let spec = find_spec(name).ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let mut next = self.clone();
        (spec.set)(&mut next, value);
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// Gimbal limit, rad.
    pub fn gimbal_max_rad(&self) -> f64 {
        self.limits.gimbal_max_deg.to_radians()
    }

    /// Hover thrust m·g, N.
    pub fn hover_thrust(&self) -> f64 {
        self.vehicle.mass * self.vehicle.gravity
    }
}

/// One documented, range-checked parameter.
pub struct ParamSpec {
    /// Dotted TOML key.
    pub key: &'static str,
    /// MAVLink parameter id (at most 16 characters).
    pub mav: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
    /// How it is stored and typed on the wire: `Real32` for a physical quantity; an integer
    /// type for a count, a flag or an enumeration, and ArduCopter's type for a name it shares.
    pub ty: ParamType,
    /// Reads the value.
    pub get: fn(&Params) -> f64,
    /// Writes the value (no checks; [`Params::set`] validates).
    pub set: fn(&mut Params, f64),
}

/// Looks a parameter up by dotted key or MAVLink name (case-sensitive).
pub fn find_spec(name: &str) -> Option<&'static ParamSpec> {
    SPECS.iter().find(|s| s.key == name || s.mav == name)
}

/// Rows: key, MAVLink name, unit, range, field, and the storage type when it is not `Real32`.
macro_rules! specs {
    (@ty) => { ParamType::Real32 };
    (@ty $ty:ident) => { ParamType::$ty };
    ($( $key:literal, $mav:literal, $unit:literal, [$min:expr, $max:expr], |$p:ident| $field:expr $(, $ty:ident)? ;)*) => {
        /// Every parameter, in MAVLink index order.
        pub static SPECS: &[ParamSpec] = &[
            $( ParamSpec {
                key: $key, mav: $mav, unit: $unit, min: $min, max: $max, ty: specs!(@ty $($ty)?),
                get: |$p: &Params| $field as f64,
                set: |$p: &mut Params, v: f64| { $field = FromF64::from_f64(v); },
            }, )*
        ];
    };
}

/// Conversion used by the parameter table's setters.
trait FromF64 {
    fn from_f64(v: f64) -> Self;
}
impl FromF64 for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}
impl FromF64 for u32 {
    fn from_f64(v: f64) -> Self {
        // Out-of-range values saturate; the range check in `validate` then refuses them.
        if v.is_finite() && v.fract() == 0.0 && v >= 0.0 && v <= u32::MAX as f64 {
            v as u32
        } else {
            u32::MAX
        }
    }
}

specs! {
    "vehicle.mass", "VEH_MASS", "kg", [0.1, 20.0], |p| p.vehicle.mass;
    "vehicle.inertia_xx", "VEH_IXX", "kg·m²", [1e-5, 10.0], |p| p.vehicle.inertia_xx;
    "vehicle.inertia_yy", "VEH_IYY", "kg·m²", [1e-5, 10.0], |p| p.vehicle.inertia_yy;
    "vehicle.inertia_zz", "VEH_IZZ", "kg·m²", [1e-6, 10.0], |p| p.vehicle.inertia_zz;
    "vehicle.thrust_arm", "VEH_ARM", "m", [0.001, 2.0], |p| p.vehicle.thrust_arm;
    "vehicle.gravity", "VEH_GRAVITY", "m/s²", [0.0, 30.0], |p| p.vehicle.gravity;
    "vehicle.drag_coeff", "VEH_DRAG", "N/(m/s)²", [0.0, 10.0], |p| p.vehicle.drag_coeff;
    "vehicle.yaw_drag_coeff", "VEH_YAW_DRAG", "N·m/(rad/s)²", [0.0, 1.0], |p| p.vehicle.yaw_drag_coeff;
    "limits.thrust_max", "LIM_THR_MAX", "N", [0.1, 500.0], |p| p.limits.thrust_max;
    "limits.gimbal_max_deg", "LIM_GIMBAL_DEG", "deg", [0.1, 45.0], |p| p.limits.gimbal_max_deg;
    "limits.rotor_rpm_max", "LIM_RPM_MAX", "rpm", [100.0, 50000.0], |p| p.limits.rotor_rpm_max;
    "rotor.air_density", "ROT_RHO", "kg/m³", [0.1, 2.0], |p| p.rotor.air_density;
    "rotor.disc_area", "ROT_AREA", "m²", [1e-4, 10.0], |p| p.rotor.disc_area;
    "rotor.blade_pitch", "ROT_PITCH", "m", [1e-3, 2.0], |p| p.rotor.blade_pitch;
    "rotor.thrust_correction", "ROT_CORR", "1", [0.01, 2.0], |p| p.rotor.thrust_correction;
    "rotor.thrust_linear", "ROT_LIN", "N/rpm", [-0.1, 0.1], |p| p.rotor.thrust_linear;
    "rotor.drag_torque_coeff", "ROT_KQ", "N·m/rpm²", [0.0, 1e-5], |p| p.rotor.drag_torque_coeff;
    "rotor.time_constant", "ROT_TAU", "s", [0.001, 2.0], |p| p.rotor.time_constant;
    "servo.rate_max_deg_s", "SRV_RATE", "deg/s", [1.0, 10000.0], |p| p.servo.rate_max_deg_s;
    "servo.time_constant", "SRV_TAU", "s", [0.0005, 2.0], |p| p.servo.time_constant;
    "battery.cells", "BATT_CELLS", "1", [1.0, 14.0], |p| p.battery.cells, Int8;
    "battery.capacity_mah", "BATT_CAPACITY", "mAh", [10.0, 100000.0], |p| p.battery.capacity_mah, Int32;
    "battery.internal_resistance", "BATT_R_INT", "ohm", [0.0, 1.0], |p| p.battery.internal_resistance;
    "battery.peak_power_w", "BATT_PEAK_W", "W", [1.0, 100000.0], |p| p.battery.peak_power_w;
    "battery.peak_thrust_n", "BATT_PEAK_N", "N", [0.1, 500.0], |p| p.battery.peak_thrust_n;
    "battery.idle_power_w", "BATT_IDLE_W", "W", [0.0, 1000.0], |p| p.battery.idle_power_w;
    "ground.friction", "GND_FRICTION", "1", [0.0, 5.0], |p| p.ground.friction;
    "environment.wind_ned[0]", "ENV_WIND_N", "m/s", [-100.0, 100.0], |p| p.environment.wind_ned[0];
    "environment.wind_ned[1]", "ENV_WIND_E", "m/s", [-100.0, 100.0], |p| p.environment.wind_ned[1];
    "environment.wind_ned[2]", "ENV_WIND_D", "m/s", [-100.0, 100.0], |p| p.environment.wind_ned[2];
    "controller.poles_y[0]", "CTL_POLE_Y1", "1/s", [-50.0, -0.01], |p| p.controller.poles_y[0];
    "controller.poles_y[1]", "CTL_POLE_Y2", "1/s", [-50.0, -0.01], |p| p.controller.poles_y[1];
    "controller.poles_xtheta[0]", "CTL_POLE_X1", "1/s", [-50.0, -0.01], |p| p.controller.poles_xtheta[0];
    "controller.poles_xtheta[1]", "CTL_POLE_X2", "1/s", [-50.0, -0.01], |p| p.controller.poles_xtheta[1];
    "controller.poles_xtheta[2]", "CTL_POLE_X3", "1/s", [-50.0, -0.01], |p| p.controller.poles_xtheta[2];
    "controller.poles_xtheta[3]", "CTL_POLE_X4", "1/s", [-50.0, -0.01], |p| p.controller.poles_xtheta[3];
    "controller.yaw_kp", "CTL_YAW_KP", "N·m/rad", [0.0, 10.0], |p| p.controller.yaw_kp;
    "controller.yaw_kd", "CTL_YAW_KD", "N·m·s/rad", [0.0, 10.0], |p| p.controller.yaw_kd;
    "controller.yaw_torque_max", "CTL_YAW_TQ_MAX", "N·m", [0.0, 10.0], |p| p.controller.yaw_torque_max;
    "controller.lqr_q[0]", "CTL_LQR_Q1", "1", [1e-9, 1e9], |p| p.controller.lqr_q[0];
    "controller.lqr_q[1]", "CTL_LQR_Q2", "1", [1e-9, 1e9], |p| p.controller.lqr_q[1];
    "controller.lqr_q[2]", "CTL_LQR_Q3", "1", [1e-9, 1e9], |p| p.controller.lqr_q[2];
    "controller.lqr_q[3]", "CTL_LQR_Q4", "1", [1e-9, 1e9], |p| p.controller.lqr_q[3];
    "controller.lqr_q[4]", "CTL_LQR_Q5", "1", [1e-9, 1e9], |p| p.controller.lqr_q[4];
    "controller.lqr_q[5]", "CTL_LQR_Q6", "1", [1e-9, 1e9], |p| p.controller.lqr_q[5];
    "controller.lqr_r[0]", "CTL_LQR_R1", "1", [1e-9, 1e9], |p| p.controller.lqr_r[0];
    "controller.lqr_r[1]", "CTL_LQR_R2", "1", [1e-9, 1e9], |p| p.controller.lqr_r[1];
    "simulation.dt", "SIM_DT", "s", [1e-5, 0.02], |p| p.simulation.dt;
    "simulation.home_lat_deg", "SIM_HOME_LAT", "deg", [-90.0, 90.0], |p| p.simulation.home_lat_deg;
    "simulation.home_lon_deg", "SIM_HOME_LON", "deg", [-180.0, 180.0], |p| p.simulation.home_lon_deg;
    "simulation.home_alt_m", "SIM_HOME_ALT", "m", [-500.0, 9000.0], |p| p.simulation.home_alt_m;
    "faults.rotor_upper_efficiency", "FLT_ROT_UP_EFF", "1", [0.0, 1.0], |p| p.faults.rotor_upper_efficiency;
    "faults.rotor_lower_efficiency", "FLT_ROT_LO_EFF", "1", [0.0, 1.0], |p| p.faults.rotor_lower_efficiency;
    "faults.servo_roll_stuck", "FLT_SRV_R_STUCK", "1", [0.0, 1.0], |p| p.faults.servo_roll_stuck, Int8;
    "faults.servo_pitch_stuck", "FLT_SRV_P_STUCK", "1", [0.0, 1.0], |p| p.faults.servo_pitch_stuck, Int8;
    "faults.battery_sag_ohm", "FLT_BATT_SAG", "ohm", [0.0, 5.0], |p| p.faults.battery_sag_ohm;
    "sim.truth", "SIM_TRUTH", "1", [0.0, 1.0], |p| p.sim.truth, Int8;
    "sim.seed", "SIM_SEED", "1", [0.0, 2147483647.0], |p| p.sim.seed, Int32;
    "sim.failure_enable", "SYS_FAILURE_EN", "1", [0.0, 1.0], |p| p.sim.failure_enable, Int8;
    "sim.gps_disable", "SIM_GPS_DISABLE", "1", [0.0, 1.0], |p| p.sim.gps_disable, Int8;
    "sim.gps_glitch[0]", "SIM_GPS_GLITCH_X", "deg", [-1.0, 1.0], |p| p.sim.gps_glitch[0];
    "sim.gps_glitch[1]", "SIM_GPS_GLITCH_Y", "deg", [-1.0, 1.0], |p| p.sim.gps_glitch[1];
    "sim.gps_glitch[2]", "SIM_GPS_GLITCH_Z", "m", [-1000.0, 1000.0], |p| p.sim.gps_glitch[2];
    "sim.gps_numsats", "SIM_GPS_NUMSATS", "1", [0.0, 50.0], |p| p.sim.gps_numsats, Int8;
    "sim.gps_hdop", "SIM_GPS_HDOP", "1/100", [0.0, 10000.0], |p| p.sim.gps_hdop, Int16;
    "sim.gps_noise_m", "SIM_GPS_NOISE", "m", [0.0, 100.0], |p| p.sim.gps_noise_m;
    "sim.gps_lag_ms", "SIM_GPS_LAG_MS", "ms", [0.0, 2000.0], |p| p.sim.gps_lag_ms, Int16;
    "sim.gps_hz", "SIM_GPS_HZ", "Hz", [1.0, 50.0], |p| p.sim.gps_hz, Int8;
    "sim.baro_noise_m", "SIM_BARO_RND", "m", [0.0, 100.0], |p| p.sim.baro_noise_m;
    "sim.baro_drift_m_s", "SIM_BARO_DRIFT", "m/s", [-10.0, 10.0], |p| p.sim.baro_drift_m_s;
    "sim.mag_noise_mgauss", "SIM_MAG_RND", "mGauss", [0.0, 1000.0], |p| p.sim.mag_noise_mgauss;
    "sim.accel_noise", "SIM_ACC_RND", "m/s²", [0.0, 50.0], |p| p.sim.accel_noise;
    "sim.accel_bias[0]", "SIM_ACC1_BIAS_X", "m/s²", [-10.0, 10.0], |p| p.sim.accel_bias[0];
    "sim.accel_bias[1]", "SIM_ACC1_BIAS_Y", "m/s²", [-10.0, 10.0], |p| p.sim.accel_bias[1];
    "sim.accel_bias[2]", "SIM_ACC1_BIAS_Z", "m/s²", [-10.0, 10.0], |p| p.sim.accel_bias[2];
    "sim.gyro_noise_deg_s", "SIM_GYR_RND", "deg/s", [0.0, 100.0], |p| p.sim.gyro_noise_deg_s;
    "sim.fail_gps", "FAIL_GPS", "1", [0.0, 7.0], |p| p.sim.fail_gps, Int8;
    "sim.fail_baro", "FAIL_BARO", "1", [0.0, 7.0], |p| p.sim.fail_baro, Int8;
    "sim.fail_mag", "FAIL_MAG", "1", [0.0, 7.0], |p| p.sim.fail_mag, Int8;
    "sim.fail_gyro", "FAIL_GYRO", "1", [0.0, 7.0], |p| p.sim.fail_gyro, Int8;
    "sim.fail_accel", "FAIL_ACCEL", "1", [0.0, 7.0], |p| p.sim.fail_accel, Int8;
    "sim.fail_batt", "FAIL_BATT", "1", [0.0, 4.0], |p| p.sim.fail_batt, Int8;
    "sim.engine_mul", "SIM_ENGINE_MUL", "1", [0.0, 1.0], |p| p.sim.engine_mul;
    "sim.engine_fail", "SIM_ENGINE_FAIL", "1", [0.0, 3.0], |p| p.sim.engine_fail, Int32;
    "sim.rc_fail", "SIM_RC_FAIL", "1", [0.0, 1.0], |p| p.sim.rc_fail, Int8;
    "sim.batt_voltage", "SIM_BATT_VOLTAGE", "V", [0.0, 100.0], |p| p.sim.batt_voltage;
    "sim.wind_speed", "SIM_WIND_SPD", "m/s", [0.0, 50.0], |p| p.sim.wind_speed;
    "sim.wind_dir_deg", "SIM_WIND_DIR", "deg", [-360.0, 360.0], |p| p.sim.wind_dir_deg;
    "sim.wind_turb", "SIM_WIND_TURB", "m/s", [0.0, 20.0], |p| p.sim.wind_turb;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_parses_and_names_fit_mavlink() {
        let p = Params::default();
        assert_eq!(p.vehicle.inertia_xx, 0.00856);
        assert_eq!(p.simulation.actuators, ActuatorKind::Realistic);
        for s in SPECS {
            assert!(s.mav.len() <= 16, "{} too long", s.mav);
            assert!(SPECS.iter().filter(|o| o.mav == s.mav).count() == 1);
        }
    }

    #[test]
    fn every_key_is_documented_in_the_toml_with_its_range() {
        for s in SPECS {
            let leaf = s.key.split('.').nth(1).unwrap().split('[').next().unwrap();
            let line_idx = DEFAULT_TOML
                .lines()
                .position(|l| l.starts_with(&format!("{leaf} =")))
                .unwrap_or_else(|| panic!("{} missing from the TOML", s.key));
            let doc = DEFAULT_TOML.lines().nth(line_idx - 1).unwrap();
            assert!(
                doc.starts_with('#') && doc.contains("Range"),
                "{} undocumented",
                s.key
            );
        }
    }

    #[test]
    fn out_of_range_names_the_key() {
        let text = DEFAULT_TOML.replace("mass = 0.9", "mass = -1.0");
        let e = Params::from_toml(&text).unwrap_err();
        assert!(e.to_string().contains("vehicle.mass"), "{e}");
        let text = DEFAULT_TOML.replace("dt = 0.001", "dt = nan");
        let e = Params::from_toml(&text).unwrap_err();
        assert!(e.to_string().contains("simulation.dt"), "{e}");
    }

    #[test]
    fn unknown_key_is_refused_with_its_name() {
        let text = DEFAULT_TOML.replace("mass = 0.9", "mass = 0.9\nmasss = 1.0");
        let e = Params::from_toml(&text).unwrap_err();
        assert!(e.to_string().contains("masss"), "{e}");
    }

    #[test]
    fn set_refuses_and_keeps_old_value() {
        let mut p = Params::default();
        assert!(p.set("VEH_MASS", f64::NAN).is_err());
        assert!(p.set("vehicle.mass", 1e9).is_err());
        assert!(p.set("BATT_CELLS", 2.5).is_err());
        assert_eq!(p.vehicle.mass, 0.9);
        p.set("VEH_MASS", 1.0).unwrap();
        assert_eq!(p.get("vehicle.mass").unwrap(), 1.0);
        assert!(matches!(p.set("NOPE", 1.0), Err(ParamError::Unknown(_))));
        // Too heavy to lift with 18 N is refused as inconsistent.
        assert!(matches!(
            p.set("VEH_MASS", 2.0),
            Err(ParamError::Invalid { .. })
        ));
    }
}
