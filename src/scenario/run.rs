//! Running a scenario: fixed steps of dt from t = 0 to the end time, events applied at the first
//! step whose time reaches them, output rows at `rate_hz`. Deterministic: the same scenario
//! gives the same bits (the only randomness is the seeded turbulence generator).

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use super::format::{ControlTiming, Event};
use super::load::Scenario;
use crate::control::Setpoint;
use crate::model::{Command, Disturbance, Params, Throttle};
use crate::sim::{Plant, Snapshot};

/// A pulse (or a permanent force/torque when `end` is infinite).
#[derive(Debug, Clone, Copy)]
struct Pulse {
    start: f64,
    end: f64,
    force_n: Vector3<f64>,
    torque_b: Vector3<f64>,
}

/// One output row.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    /// The vehicle.
    pub snap: Snapshot,
    /// Mode label: `feedback` or `manual`, or the flight mode when a mission flies.
    pub mode: &'static str,
}

/// Gauss–Markov turbulence (1 s correlation time) from a seeded ChaCha8 generator.
struct Turbulence {
    rng: ChaCha8Rng,
    sigma: f64,
    a: f64,
    w: Vector3<f64>,
}

impl Turbulence {
    fn new(seed: u64, sigma: f64, dt: f64) -> Self {
        Turbulence {
            rng: ChaCha8Rng::seed_from_u64(seed),
            sigma,
            a: (-dt).exp(),
            w: Vector3::zeros(),
        }
    }

    fn normal(&mut self) -> f64 {
        // Box–Muller from two uniforms in (0, 1].
        let u1 = ((self.rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let u2 = (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn step(&mut self) -> Vector3<f64> {
        if self.sigma == 0.0 {
            return self.w;
        }
        let k = self.sigma * (1.0 - self.a * self.a).sqrt();
        let n = Vector3::new(self.normal(), self.normal(), self.normal());
        self.w = self.w * self.a + n * k;
        self.w
    }
}

/// The scenario's timeline state: events applied as their time comes, the setpoint, controller
/// switch and manual command they set, and the disturbance (wind, turbulence, pulses) at a step.
struct Timeline<'a> {
    events: &'a [Event],
    next: usize,
    sp: Setpoint,
    feedback_on: bool,
    manual: Command,
    wind: Vector3<f64>,
    pulses: Vec<Pulse>,
    turb: Turbulence,
    params: Params,
    params_changed: bool,
}

impl<'a> Timeline<'a> {
    fn new(sc: &'a Scenario) -> Self {
        let i = &sc.initial;
        Timeline {
            events: &sc.events,
            next: 0,
            sp: Setpoint::hold(Vector3::from(i.position), i.euler_deg[2].to_radians()),
            feedback_on: sc.controller,
            manual: Command::default(),
            wind: Vector3::zeros(),
            pulses: Vec::new(),
            turb: Turbulence::new(sc.seed, sc.turbulence, sc.params.simulation.dt),
            params: sc.params.clone(),
            params_changed: false,
        }
    }

    /// The parameters, if an event changed them since the last call.
    fn changed_params(&mut self) -> Option<Params> {
        std::mem::take(&mut self.params_changed).then(|| self.params.clone())
    }

    /// Applies every event due at `t`.
    fn apply_due(&mut self, t: f64) {
        while self.next < self.events.len() && self.events[self.next].at <= t + 1e-12 {
            self.apply(t);
            self.next += 1;
        }
    }

    fn apply(&mut self, t: f64) {
        let e = &self.events[self.next];
        if let Some(s) = e.setpoint {
            self.sp.pos_n = Vector3::from(s);
        }
        if let Some(y) = e.yaw_deg {
            self.sp.yaw = y.to_radians();
        }
        if let Some(c) = e.controller {
            self.feedback_on = c;
        }
        if let Some(m) = e.manual {
            self.manual = Command {
                throttle: Throttle::Thrust {
                    thrust_n: m.thrust,
                    yaw_torque_nm: m.yaw_torque,
                },
                gimbal_rad: [
                    m.gimbal_roll_deg.to_radians(),
                    m.gimbal_pitch_deg.to_radians(),
                ],
            };
        }
        if let Some(w) = e.wind {
            self.wind = Vector3::from(w);
        }
        if let Some(set) = &e.set {
            for (key, v) in set {
                // Checked when the scenario was loaded.
                let _ = self.params.set(key, *v);
            }
            self.params_changed = true;
        }
        let end = e.duration.map(|d| t + d).unwrap_or(f64::INFINITY);
        let mut force = Vector3::zeros();
        if let Some(f) = e.force {
            force += Vector3::from(f);
        }
        if let Some(g) = e.gust {
            force += Vector3::from(g.force_ned());
        }
        let torque = e.torque.map(Vector3::from).unwrap_or_else(Vector3::zeros);
        if force != Vector3::zeros() || torque != Vector3::zeros() {
            self.pulses.push(Pulse {
                start: t,
                end,
                force_n: force,
                torque_b: torque,
            });
        }
    }

    /// The disturbance acting during the step that starts at `t`.
    fn disturbance(&mut self, t: f64) -> Disturbance {
        let mut dist = Disturbance {
            wind_n: self.wind + self.turb.step(),
            ..Default::default()
        };
        for pl in &self.pulses {
            if t + 1e-12 >= pl.start && t + 1e-12 < pl.end {
                dist.force_n += pl.force_n;
                dist.torque_b += pl.torque_b;
            }
        }
        dist
    }
}

/// Steps and output interval (in steps) of a scenario.
fn schedule(sc: &Scenario) -> (u64, u64) {
    let dt = sc.params.simulation.dt;
    (
        (sc.end_time / dt).round() as u64,
        ((1.0 / (sc.rate_hz * dt)).round() as u64).max(1),
    )
}

/// Runs `sc`, calling `sink` with each output row; returns the final plant.
///
/// Each row holds the state at its time and the input applied from that time on (the
/// controller's output for that state, after the actuators), so the row at t = 0 shows the
/// first command rather than the rest state's zero.
pub fn run(sc: &Scenario, sink: impl FnMut(&Row)) -> Plant {
    run_observed(sc, sink, None)
}

/// [`run`], also calling `each` with the snapshot of every step (not only the output rows),
/// for figures of merit that should not depend on the output rate.
pub fn run_observed(
    sc: &Scenario,
    mut sink: impl FnMut(&Row),
    mut each: Option<&mut dyn FnMut(&Snapshot)>,
) -> Plant {
    if let Some(mission) = &sc.mission {
        return run_mission(sc, mission, sink, each);
    }
    let p = &sc.params;
    let dt = p.simulation.dt;
    let mut plant = Plant::new(sc.model, p.clone());
    let i = &sc.initial;
    let deg = |v: [f64; 3]| v.map(f64::to_radians);
    plant.set_state(i.position, i.velocity, deg(i.euler_deg), i.rates);
    let fb = plant.feedback(sc.gain, p);
    let mut tl = Timeline::new(sc);
    let (steps, every) = schedule(sc);
    let mut contact = GroundContact::default();
    for k in 0..=steps {
        let t = k as f64 * dt;
        tl.apply_due(t);
        if let Some(p) = tl.changed_params() {
            plant.set_params(p);
        }
        let crashed = sc.stop_at_ground_contact && contact.touched(plant.altitude());
        let row = k % every == 0 || crashed;
        if !row && each.is_none() {
            if k == steps || !plant.is_finite() {
                break;
            }
            let dist = tl.disturbance(t);
            advance(&mut plant, &fb, &tl, sc.control, &dist);
            continue;
        }
        let mut snap = plant.snapshot();
        let last = k == steps || !plant.is_finite() || crashed;
        let dist = tl.disturbance(t);
        if last {
            // The input that would act from here: the same step taken on a copy.
            let mut next = plant.clone();
            advance(&mut next, &fb, &tl, sc.control, &dist);
            next.inputs().apply_to(&mut snap);
        } else {
            advance(&mut plant, &fb, &tl, sc.control, &dist);
            plant.inputs().apply_to(&mut snap);
        }
        if let Some(f) = each.as_mut() {
            f(&snap);
        }
        if row {
            sink(&Row {
                snap,
                mode: if tl.feedback_on { "feedback" } else { "manual" },
            });
        }
        if last {
            break;
        }
    }
    plant
}

/// Ground contact after lift-off: [`GroundContact::touched`] is true from the first sample at
/// or below the ground after one at 0.05 m or more.
#[derive(Debug, Default)]
struct GroundContact {
    lifted: bool,
}

impl GroundContact {
    fn touched(&mut self, altitude: f64) -> bool {
        if altitude >= 0.05 {
            self.lifted = true;
        }
        self.lifted && altitude <= 1e-9
    }
}

/// One step: state feedback toward the setpoint (held over the step, or re-evaluated in every
/// stage), or the manual input.
fn advance(
    plant: &mut Plant,
    fb: &crate::sim::Feedback,
    tl: &Timeline,
    timing: ControlTiming,
    dist: &Disturbance,
) {
    if !tl.feedback_on {
        plant.step(&tl.manual, dist);
    } else if timing == ControlTiming::Continuous {
        plant.step_continuous(fb, &tl.sp, dist);
    } else {
        let cmd = plant.feedback_command(fb, &tl.sp);
        plant.step(&cmd, dist);
    }
}

/// Flies a mission in AUTO with the daemon's flight logic (arming on the ground at t = 0);
/// disturbance events apply as in any scenario.
fn run_mission(
    sc: &Scenario,
    mission: &[crate::sim::MissionEntry],
    mut sink: impl FnMut(&Row),
    mut each: Option<&mut dyn FnMut(&Snapshot)>,
) -> Plant {
    let p = &sc.params;
    let dt = p.simulation.dt;
    let mut craft = crate::sim::craft::Craft::new(p.clone());
    let i = &sc.initial;
    craft.vehicle.state.p_n = Vector3::from(i.position);
    craft.vehicle.state.v_n = Vector3::from(i.velocity);
    craft.flight.set_mission(mission.to_vec());
    let _ = craft.flight.arm(true, false, &craft.vehicle);
    let _ = craft.flight.mission_start(None, &craft.vehicle);
    let mut tl = Timeline::new(sc);
    let (steps, every) = schedule(sc);
    let mut contact = GroundContact::default();
    for k in 0..=steps {
        let t = k as f64 * dt;
        tl.apply_due(t);
        if let Some(p) = tl.changed_params() {
            craft.vehicle.set_params(p);
        }
        let mode = if craft.flight.armed {
            craft.flight.mode.name()
        } else {
            "DISARMED"
        };
        let crashed = sc.stop_at_ground_contact && contact.touched(-craft.vehicle.state.p_n.z);
        let last = k == steps || !craft.vehicle.is_finite() || crashed;
        let row = k % every == 0 || crashed;
        // A snapshot only for a row or the per-step observer, as in `run_observed`.
        let mut snap = (row || each.is_some()).then(|| Plant::snapshot_of(&craft.vehicle));
        let dist = tl.disturbance(t);
        if last {
            let mut next = craft.clone();
            next.step_with(&dist);
            if let Some(s) = snap.as_mut() {
                Plant::inputs_of(&next.vehicle).apply_to(s);
            }
        } else {
            craft.step_with(&dist);
            craft.flight.events.clear();
            if let Some(s) = snap.as_mut() {
                Plant::inputs_of(&craft.vehicle).apply_to(s);
            }
        }
        if let Some(snap) = snap {
            if let Some(f) = each.as_mut() {
                f(&snap);
            }
            if row {
                sink(&Row { snap, mode });
            }
        }
        if last {
            break;
        }
    }
    Plant::SixDof(Box::new(craft.vehicle))
}
