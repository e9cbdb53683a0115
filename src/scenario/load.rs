//! Loading and checking a scenario file into a runnable [`Scenario`].

use std::path::Path;

use super::format::{line_of, line_of_key, Event, Initial, ScenarioError, ScenarioFile};
use crate::control::gains::resolve;
use crate::control::{Gain, GainSpec};
use crate::model::{ActuatorKind, Params};
use crate::sim::ModelKind;

/// A checked scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Planar or 6-DOF.
    pub model: ModelKind,
    /// Vehicle parameters after overrides.
    pub params: Params,
    /// Gain label (preset name).
    pub gain_label: String,
    /// Gain.
    pub gain: Gain,
    /// State feedback on at t = 0.
    pub controller: bool,
    /// End time, s.
    pub end_time: f64,
    /// RNG seed.
    pub seed: u64,
    /// Turbulence σ, m/s.
    pub turbulence: f64,
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// When the state feedback is evaluated within a step.
    pub control: super::format::ControlTiming,
    /// End the run at the first ground contact after lift-off.
    pub stop_at_ground_contact: bool,
    /// Initial state.
    pub initial: Initial,
    /// Events sorted by time (stable: file order among equal times).
    pub events: Vec<Event>,
    /// Mission to fly (entries from seq 1), if any.
    pub mission: Option<Vec<crate::sim::MissionEntry>>,
    /// Vehicles flown (one unless the file has a `[swarm]` section).
    pub swarm: crate::model::swarm::Swarm,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::load_with(path, None)
    }

    /// Reads and checks a scenario file; `base`, when given, replaces the scenario's base
    /// parameters (its `params` file or the embedded default) before its `actuators` and `set`
    /// overrides apply (`coaxsim --params FILE replay …`).
    pub fn load_with(path: &Path, base: Option<&Params>) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: file.clone(),
            path: file.clone(),
            reason: e.to_string(),
        })?;
        Scenario::parse_with(&text, &file, path.parent(), base)
    }

    /// Parses and checks scenario text; `base` resolves a relative `params` path.
    pub fn parse(text: &str, file: &str, base: Option<&Path>) -> Result<Scenario, ScenarioError> {
        Scenario::parse_with(text, file, base, None)
    }

    /// [`Scenario::parse`] with base parameters that replace the scenario's own (see
    /// [`Scenario::load_with`]).
    pub fn parse_with(
        text: &str,
        file: &str,
        base: Option<&Path>,
        base_params: Option<&Params>,
    ) -> Result<Scenario, ScenarioError> {
        let f: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: file.into(),
            msg: crate::model::toml_error::describe(text, &e),
        })?;
        let bad = |line: usize, key: &str, reason: String| ScenarioError::Invalid {
            file: file.into(),
            line,
            key: key.into(),
            reason,
        };
        let top = |key: &str, reason: String| bad(line_of_key(text, key), key, reason);
        let mut params = match (&f.params, base_params) {
            (_, Some(p)) => p.clone(),
            (None, None) => Params::default(),
            (Some(rel), None) => {
                let path = base.map(|b| b.join(rel)).unwrap_or_else(|| rel.into());
                let ptext = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Io {
                    file: file.into(),
                    path: path.display().to_string(),
                    reason: e.to_string(),
                })?;
                Params::from_toml(&ptext).map_err(|e| top("params", e.to_string()))?
            }
        };
        if let Some(kind) = f.actuators {
            params.simulation.actuators = kind;
        }
        // Replays fly the exact state (every thesis figure to the same bits) unless the
        // scenario asks for the sensors (`set = { "sim.truth" = 0 }`).
        params.sim.truth = 1;
        for (key, v) in &f.set {
            params
                .set(key, *v)
                .map_err(|e| bad(line_of_key(text, &format!("\"{key}\"")), key, e.to_string()))?;
        }
        if f.model == ModelKind::Planar
            && params.simulation.actuators == ActuatorKind::Realistic
            && f.actuators.is_some()
        {
            return Err(top(
                "actuators",
                "the planar model has ideal actuators only".into(),
            ));
        }
        if f.control == super::format::ControlTiming::Continuous && f.model != ModelKind::Planar {
            return Err(top(
                "control",
                "continuous control is offered for the planar model (the thesis's Simulink set-up)"
                    .into(),
            ));
        }
        if !(f.end_time.is_finite() && f.end_time > 0.0 && f.end_time <= 1e6) {
            return Err(top(
                "end_time",
                format!("{} must be in (0, 1e6] s", f.end_time),
            ));
        }
        let dt = params.simulation.dt;
        if !(f.rate_hz.is_finite() && f.rate_hz > 0.0 && f.rate_hz <= 1.0 / dt + 1e-9) {
            return Err(top(
                "rate_hz",
                format!("{} must be in (0, {}] Hz (1/dt)", f.rate_hz, 1.0 / dt),
            ));
        }
        if !(f.turbulence.is_finite() && (0.0..=50.0).contains(&f.turbulence)) {
            return Err(top(
                "turbulence",
                format!("{} must be in [0, 50] m/s", f.turbulence),
            ));
        }
        if f.turbulence > 0.0 && f.model == ModelKind::Planar {
            return Err(top(
                "turbulence",
                "turbulence needs model = \"6dof\"".into(),
            ));
        }
        let spec = GainSpec::preset(&f.gains).ok_or_else(|| {
            top(
                "gains",
                format!(
                    "unknown preset `{}` (computed, thesis-printed, thesis-matlab)",
                    f.gains
                ),
            )
        })?;
        let gain = resolve(&spec, &params).map_err(|e| top("gains", e.to_string()))?;
        let init = &f.initial;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&init.position)
            || !finite(&init.velocity)
            || !finite(&init.euler_deg)
            || !finite(&init.rates)
        {
            return Err(top("initial", "values must be finite".into()));
        }
        if init.position[2] > 0.0 {
            return Err(top(
                "position",
                "initial down must be ≤ 0 (the ground is at 0)".into(),
            ));
        }
        let mut timed = Vec::with_capacity(f.event.len());
        for sp in &f.event {
            let line = line_of(text, sp.span().start);
            check_event(sp.get_ref(), f.model, &|key, reason| bad(line, key, reason))?;
            timed.push((line, sp.get_ref().clone()));
        }
        timed.sort_by(|a, b| a.1.at.total_cmp(&b.1.at));
        // Parameter changes must stay valid as they accumulate over time.
        let mut running = params.clone();
        for (line, e) in &timed {
            for (key, v) in e.set.iter().flatten() {
                running
                    .set(key, *v)
                    .map_err(|err| bad(*line, key, err.to_string()))?;
            }
        }
        let events: Vec<Event> = timed.into_iter().map(|(_, e)| e).collect();
        let mission = match &f.mission {
            None => None,
            Some(rel) => {
                if f.model != ModelKind::SixDof {
                    return Err(top("mission", "a mission needs model = \"6dof\"".into()));
                }
                if events
                    .iter()
                    .any(|e| e.setpoint.is_some() || e.controller.is_some() || e.manual.is_some())
                {
                    return Err(top(
                        "mission",
                        "a mission flies the vehicle: drop setpoint, controller and manual events"
                            .into(),
                    ));
                }
                let path = base.map(|b| b.join(rel)).unwrap_or_else(|| rel.into());
                let mtext = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Io {
                    file: file.into(),
                    path: path.display().to_string(),
                    reason: e.to_string(),
                })?;
                let home = crate::sim::geo::Home::of(&params);
                let kind = crate::link::vehicle::modes::AutopilotKind::ArduPilot;
                let items = crate::link::mission::mission_file::parse(
                    &mtext,
                    &path.display().to_string(),
                    &home,
                    kind,
                )
                .map_err(|e| top("mission", e.to_string()))?;
                let entries = crate::link::mission::items::to_entries(&items, &home, kind)
                    .map_err(|e| top("mission", e.to_string()))?;
                if entries.is_empty() {
                    return Err(top("mission", "the mission has no items".into()));
                }
                Some(entries)
            }
        };
        let swarm = f.swarm.clone().unwrap_or_default();
        if let Some((key, reason)) = swarm.problem() {
            return Err(top("swarm", format!("`{key}`: {reason}")));
        }
        if swarm.vehicles > 1 {
            if f.model != ModelKind::SixDof {
                return Err(top("swarm", "a swarm needs model = \"6dof\"".into()));
            }
            if mission.is_some() {
                return Err(top(
                    "swarm",
                    "a swarm flies the timeline's setpoints; drop `mission`".into(),
                ));
            }
        }
        Ok(Scenario {
            name: f.name,
            model: f.model,
            params,
            gain_label: f.gains,
            gain,
            controller: f.controller,
            end_time: f.end_time,
            seed: f.seed,
            turbulence: f.turbulence,
            rate_hz: f.rate_hz,
            control: f.control,
            stop_at_ground_contact: f.stop_at_ground_contact,
            initial: f.initial,
            events,
            mission,
            swarm,
        })
    }
}

fn check_event(
    e: &Event,
    model: ModelKind,
    bad: &dyn Fn(&str, String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if !(e.at.is_finite() && e.at >= 0.0) {
        return Err(bad("at", format!("{} must be a finite time ≥ 0 s", e.at)));
    }
    for key in e.set.iter().flat_map(|m| m.keys()) {
        if model != ModelKind::SixDof {
            return Err(bad(key, "parameter changes need model = \"6dof\"".into()));
        }
        if !super::format::EVENT_SECTIONS
            .iter()
            .any(|s| key.starts_with(s))
        {
            return Err(bad(
                key,
                format!(
                    "only {} keys may change during a run",
                    super::format::EVENT_SECTIONS.join("*, ")
                ) + "*",
            ));
        }
    }
    if let Some(d) = e.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(bad("duration", format!("{d} must be > 0 s")));
        }
        if e.force.is_none() && e.torque.is_none() && e.gust.is_none() {
            return Err(bad(
                "duration",
                "applies only to force, torque or gust".into(),
            ));
        }
    }
    let vecs = [
        ("setpoint", e.setpoint),
        ("force", e.force),
        ("torque", e.torque),
        ("wind", e.wind),
    ];
    for (key, v) in vecs {
        if let Some(v) = v {
            if !v.iter().all(|x| x.is_finite() && x.abs() <= 1e6) {
                return Err(bad(key, format!("{v:?} must be finite (|x| ≤ 1e6)")));
            }
        }
    }
    if let Some(sp) = e.setpoint {
        if sp[2] > 0.0 {
            return Err(bad("setpoint", "down must be ≤ 0 (below ground)".into()));
        }
        if model == ModelKind::Planar && sp[1] != 0.0 {
            return Err(bad("setpoint", "the planar model has no East axis".into()));
        }
    }
    if model == ModelKind::Planar {
        if e.wind.is_some() {
            return Err(bad(
                "wind",
                "wind velocity needs model = \"6dof\" (use force for the thesis's wind)".into(),
            ));
        }
        if e.force.is_some_and(|f| f[1] != 0.0) {
            return Err(bad("force", "the planar model has no East axis".into()));
        }
    }
    if let Some(g) = e.gust {
        if ![g.magnitude, g.azimuth_deg, g.elevation_deg]
            .iter()
            .all(|x| x.is_finite())
            || g.magnitude < 0.0
        {
            return Err(bad(
                "gust",
                "magnitude ≥ 0 and finite angles required".into(),
            ));
        }
    }
    if let Some(m) = e.manual {
        if ![
            m.thrust,
            m.gimbal_roll_deg,
            m.gimbal_pitch_deg,
            m.yaw_torque,
        ]
        .iter()
        .all(|x| x.is_finite())
        {
            return Err(bad("manual", "values must be finite".into()));
        }
    }
    if e.yaw_deg.is_some_and(|y| !y.is_finite()) {
        return Err(bad("yaw_deg", "must be finite".into()));
    }
    Ok(())
}
