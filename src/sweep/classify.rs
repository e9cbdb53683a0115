//! One disturbance-recovery run and its verdict (thesis section 3.2 / Figs 4.5–4.10).
//!
//! The vehicle hovers at the setpoint under state feedback; a disturbance of magnitude F acts
//! from t = 1 s for T s. **Recovered**: it never touches the ground and returns to within 0.1 m of
//! the setpoint (checked early once it is within 5 cm, nearly still and level after the
//! disturbance; otherwise at the horizon). **Survived**: never touched the ground, not back by the
//! horizon. **Crashed**: touched the ground (or the state diverged).

use nalgebra::Vector3;
use serde::Serialize;

use crate::control::{Gain, Setpoint};
use crate::model::batch::{self, Width};
use crate::model::{Disturbance, Params};
use crate::sim::{ModelKind, Plant};

/// What pushes the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
pub enum Kind {
    /// Horizontal force (+ toward +x = North), N.
    #[serde(rename = "force-x")]
    ForceX,
    /// Vertical force (+ up), N.
    #[serde(rename = "force-y")]
    ForceY,
    /// Pitch-plane torque (+ toward +θ, tilting the top toward +x), N·m.
    #[serde(rename = "torque")]
    Torque,
}

impl Kind {
    /// Parses `force-x`, `force-y`, `torque`.
    pub fn parse(s: &str) -> Option<Kind> {
        match s {
            "force-x" => Some(Kind::ForceX),
            "force-y" => Some(Kind::ForceY),
            "torque" => Some(Kind::Torque),
            _ => None,
        }
    }

    /// Name as written in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Kind::ForceX => "force-x",
            Kind::ForceY => "force-y",
            Kind::Torque => "torque",
        }
    }

    /// Unit of the magnitude.
    pub fn unit(self) -> &'static str {
        if self == Kind::Torque {
            "N·m"
        } else {
            "N"
        }
    }

    /// The disturbance of signed magnitude `f`.
    pub fn disturbance(self, f: f64) -> Disturbance {
        let mut d = Disturbance::default();
        match self {
            Kind::ForceX => d.force_n.x = f,
            Kind::ForceY => d.force_n.z = -f,
            Kind::Torque => d.torque_b.y = -f,
        }
        d
    }
}

/// The verdict of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Outcome {
    /// Back within 0.1 m without touching the ground.
    #[serde(rename = "recovered")]
    Recovered,
    /// Never touched the ground, not back by the horizon.
    #[serde(rename = "survived")]
    Survived,
    /// Touched the ground.
    #[serde(rename = "crashed")]
    Crashed,
}

impl Outcome {
    /// Name as written in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Recovered => "recovered",
            Outcome::Survived => "survived",
            Outcome::Crashed => "crashed",
        }
    }
}

/// A sweep's fixed settings.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Vehicle.
    pub params: Params,
    /// Planar or 6-DOF.
    pub model: ModelKind,
    /// Gain.
    pub gain: Gain,
    /// Hover altitude, m.
    pub altitude: f64,
    /// Simulated time per run, s.
    pub horizon: f64,
}

/// When the disturbance starts, s.
pub const ONSET: f64 = 1.0;

/// Runs one case: disturbance `kind` of signed magnitude `f` for `duration` s.
pub fn classify(s: &Setup, kind: Kind, f: f64, duration: f64) -> Outcome {
    classify_counted(s, kind, f, duration).0
}

/// [`classify`], with the number of steps simulated (a run ends early once its outcome is
/// certain).
pub fn classify_counted(s: &Setup, kind: Kind, f: f64, duration: f64) -> (Outcome, u64) {
    let [one] = classify_many(s, kind, [f], duration);
    one
}

/// [`classify_counted`] for `N` signed magnitudes at once: the runs step side by side through
/// the batched plant ([`crate::model::batch`], four 6-DOF airframes per instruction), each
/// dropping out when its outcome is certain. Each run's verdict and step count are the ones it
/// gets alone.
pub fn classify_many<const N: usize>(
    s: &Setup,
    kind: Kind,
    fs: [f64; N],
    duration: f64,
) -> [(Outcome, u64); N] {
    let p = &s.params;
    let dt = p.simulation.dt;
    let mut plant = Plant::new(s.model, p.clone());
    let sp = Setpoint::hold(Vector3::new(0.0, 0.0, -s.altitude), 0.0);
    plant.set_state([0.0, 0.0, -s.altitude], [0.0; 3], [0.0; 3], [0.0; 3]);
    let fb = plant.feedback(s.gain, p);
    let steps = (s.horizon / dt).round() as u64;
    let (start, end) = (
        (ONSET / dt).round() as u64,
        ((ONSET + duration) / dt).round() as u64,
    );
    let mut runs = fs.map(|f| Run {
        plant: plant.clone(),
        push: kind.disturbance(f),
        verdict: None,
    });
    for k in 0..steps {
        let on = k >= start && k < end;
        batch::step_all(&mut runs, Width::auto(), |r| {
            if r.verdict.is_some() {
                return None;
            }
            let d = if on { r.push } else { Disturbance::default() };
            let cmd = r.plant.feedback_command(&fb, &sp);
            if let Plant::Planar(_) = r.plant {
                r.plant.step(&cmd, &d);
                return None;
            }
            match &mut r.plant {
                Plant::SixDof(v) => Some((&mut **v, cmd, d)),
                Plant::Planar(_) => None,
            }
        });
        for r in runs.iter_mut().filter(|r| r.verdict.is_none()) {
            r.verdict = verdict_at(&r.plant, &sp, k, end);
        }
        if runs.iter().all(|r| r.verdict.is_some()) {
            break;
        }
    }
    runs.map(|r| {
        r.verdict.unwrap_or_else(|| {
            let snap = r.plant.snapshot();
            let outcome = if (Vector3::from(snap.pos_n) - sp.pos_n).norm() < 0.1 {
                Outcome::Recovered
            } else {
                Outcome::Survived
            };
            (outcome, steps)
        })
    })
}

/// One run of [`classify_many`]: its plant, its push, and its verdict once certain.
struct Run {
    plant: Plant,
    push: Disturbance,
    verdict: Option<(Outcome, u64)>,
}

/// The verdict after step `k` if it is certain now: crashed (touched the ground, or the state
/// is no longer finite), or recovered early (after the push, every 100 steps: within 5 cm,
/// nearly still and level).
fn verdict_at(plant: &Plant, sp: &Setpoint, k: u64, end: u64) -> Option<(Outcome, u64)> {
    let alt = plant.altitude();
    if alt.is_nan() || alt <= 0.0 {
        return Some((Outcome::Crashed, k + 1));
    }
    if k > end && k.is_multiple_of(100) {
        let snap = plant.snapshot();
        let err = (Vector3::from(snap.pos_n) - sp.pos_n).norm();
        let speed = Vector3::from(snap.vel_n).norm();
        let tilt = snap.euler[0].abs().max(snap.euler[1].abs());
        let rate = Vector3::from(snap.rates_b).norm();
        if err < 0.05 && speed < 0.05 && tilt < 0.01 && rate < 0.05 {
            return Some((Outcome::Recovered, k + 1));
        }
    }
    None
}
