//! The scenario file format (TOML): a timeline of setpoints, controller switches, wind, gusts,
//! force and torque pulses, over a planar or 6-DOF vehicle. Documented in the README.
//!
//! Errors carry the line and the key: TOML syntax and type errors come from the parser with
//! their position; semantic checks (negative durations, unknown presets, …) name the event's
//! line and the offending key.

use serde::Deserialize;
use toml::Spanned;

use crate::model::ActuatorKind;
use crate::sim::ModelKind;

/// Why a scenario file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// TOML syntax or schema error (the message has line, column and key).
    #[error("{file}: {msg}")]
    Parse {
        /// File name.
        file: String,
        /// Parser message.
        msg: String,
    },
    /// A value is not acceptable.
    #[error("{file}:{line}: `{key}`: {reason}")]
    Invalid {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// Offending key.
        key: String,
        /// Why.
        reason: String,
    },
    /// A referenced file could not be read.
    #[error("{file}: cannot read `{path}`: {reason}")]
    Io {
        /// Scenario file.
        file: String,
        /// Referenced path.
        path: String,
        /// OS error.
        reason: String,
    },
}

/// A gust: a force of `magnitude` N pointing toward azimuth/elevation.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gust {
    /// Force magnitude, N.
    pub magnitude: f64,
    /// Direction the force pushes toward, degrees clockwise from North (180 = South).
    pub azimuth_deg: f64,
    /// Elevation of the push above the horizontal, degrees (+ up, − down).
    pub elevation_deg: f64,
}

impl Gust {
    /// The force vector, NED, N.
    pub fn force_ned(&self) -> [f64; 3] {
        let (sa, ca) = self.azimuth_deg.to_radians().sin_cos();
        let (se, ce) = self.elevation_deg.to_radians().sin_cos();
        [
            self.magnitude * ce * ca,
            self.magnitude * ce * sa,
            -self.magnitude * se,
        ]
    }
}

/// Direct actuator command (used while the controller is off).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manual {
    /// Total thrust, N.
    pub thrust: f64,
    /// Gimbal roll, degrees.
    #[serde(default)]
    pub gimbal_roll_deg: f64,
    /// Gimbal pitch, degrees.
    #[serde(default)]
    pub gimbal_pitch_deg: f64,
    /// Yaw torque, N·m.
    #[serde(default)]
    pub yaw_torque: f64,
}

/// One timeline entry. Any combination of the optional fields may be given.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Event {
    /// Time the event takes effect, s.
    pub at: f64,
    /// For force, torque and gust: how long it lasts, s (absent = until the end).
    pub duration: Option<f64>,
    /// New position setpoint, NED, m.
    pub setpoint: Option<[f64; 3]>,
    /// New heading setpoint, degrees.
    pub yaw_deg: Option<f64>,
    /// Switch the state feedback on or off.
    pub controller: Option<bool>,
    /// Force at the centre of mass, NED, N.
    pub force: Option<[f64; 3]>,
    /// Torque, body FRD, N·m.
    pub torque: Option<[f64; 3]>,
    /// A directional gust force.
    pub gust: Option<Gust>,
    /// Steady wind velocity from now on, NED, m/s (6-DOF only).
    pub wind: Option<[f64; 3]>,
    /// Direct actuator command from now on (used while the controller is off).
    pub manual: Option<Manual>,
    /// Parameter changes from now on by dotted key (6-DOF only; `faults.*`, `vehicle.*`,
    /// `environment.*`, `battery.*`, `ground.*`), e.g. `{ "faults.rotor_lower_efficiency" = 0.0 }`
    /// to stop the lower rotor. The controller's gain stays the one designed at t = 0.
    pub set: Option<std::collections::BTreeMap<String, f64>>,
}

/// Parameter sections a scenario event may change mid-run.
pub const EVENT_SECTIONS: &[&str] = &[
    "faults.",
    "vehicle.",
    "environment.",
    "battery.",
    "ground.",
    "sim.",
];

/// Initial condition.
#[derive(Debug, Clone, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Position, NED, m (down ≤ 0).
    #[serde(default)]
    pub position: [f64; 3],
    /// Velocity, NED, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Roll, pitch, yaw, degrees.
    #[serde(default)]
    pub euler_deg: [f64; 3],
    /// Body rates, rad/s.
    #[serde(default)]
    pub rates: [f64; 3],
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name used in summaries and plot titles.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// `planar` or `6dof`.
    pub model: ModelKind,
    /// `ideal` or `realistic`; default from the parameters.
    pub actuators: Option<ActuatorKind>,
    /// Gain preset: `computed`, `thesis-printed`, `thesis-matlab`.
    #[serde(default = "default_gains")]
    pub gains: String,
    /// Whether state feedback is on at t = 0.
    #[serde(default = "default_true")]
    pub controller: bool,
    /// End time, s.
    pub end_time: f64,
    /// Seed of the scenario's random number generator (turbulence).
    #[serde(default)]
    pub seed: u64,
    /// Standard deviation of turbulence added to the wind, m/s (0 = none).
    #[serde(default)]
    pub turbulence: f64,
    /// CSV output rate, Hz.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// When the state feedback is evaluated: `hold` (default; once per step, held over it, as a
    /// digital controller does and as the daemon flies) or `continuous` (inside every RK4
    /// stage, as the thesis's Simulink model did; planar model only).
    #[serde(default)]
    pub control: ControlTiming,
    /// End the run when the vehicle touches the ground after lifting off (≥ 0.05 m): the
    /// thesis's criterion for a failed recovery. Default false.
    #[serde(default)]
    pub stop_at_ground_contact: bool,
    /// A parameter file to start from, relative to the scenario file.
    pub params: Option<String>,
    /// A mission to fly in AUTO (QGC `.plan` or `QGC WPL 110`), relative to the scenario file;
    /// 6-DOF only. The vehicle arms on the ground and starts it at t = 0.
    pub mission: Option<String>,
    /// Parameter overrides by dotted key, e.g. `"vehicle.mass" = 0.9`.
    #[serde(default)]
    pub set: std::collections::BTreeMap<String, f64>,
    /// Fly several vehicles: each starts at its home (offset from the initial position as the
    /// layout says), flies the same timeline shifted by that offset, with seed `seed + i`.
    pub swarm: Option<crate::model::swarm::Swarm>,
    /// Initial state.
    #[serde(default)]
    pub initial: Initial,
    /// Timeline.
    #[serde(default)]
    pub event: Vec<Spanned<Event>>,
}

/// When the state feedback is evaluated within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlTiming {
    /// Once per step, from the state at its start, held over the step (zero-order hold).
    #[default]
    Hold,
    /// At every RK4 stage, from that stage's state (a continuous-time controller).
    Continuous,
}

fn default_gains() -> String {
    "computed".into()
}
fn default_true() -> bool {
    true
}
fn default_rate() -> f64 {
    100.0
}

/// 1-based line of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// Line of `key = ` at top level, or 1.
pub fn line_of_key(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.starts_with(key) && t[key.len()..].trim_start().starts_with('=')
        })
        .map(|i| i + 1)
        .unwrap_or(1)
}
