//! A scenario's timeline: its events applied as their time comes (setpoints, controller switch,
//! manual commands, wind, parameter changes, force and torque pulses), and the disturbance
//! acting at each step (wind in NED m/s, seeded Gauss–Markov turbulence, pulses in N and N·m).

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

use super::format::Event;
use super::load::Scenario;
use crate::control::Setpoint;
use crate::model::{Command, Disturbance, Params, Throttle};

/// A pulse (or a permanent force/torque when `end` is infinite).
#[derive(Debug, Clone, Copy)]
struct Pulse {
    start: f64,
    end: f64,
    force_n: Vector3<f64>,
    torque_b: Vector3<f64>,
}

/// Gauss–Markov turbulence (1 s correlation time) from a seeded ChaCha8 generator.
#[derive(Debug, Clone)]
pub struct Turbulence {
    rng: ChaCha8Rng,
    sigma: f64,
    a: f64,
    w: Vector3<f64>,
}

impl Turbulence {
    /// Turbulence of `sigma` m/s (per axis, NED) with a 1 s correlation time, sampled every
    /// `dt` s, seeded.
    pub fn new(seed: u64, sigma: f64, dt: f64) -> Self {
        Turbulence {
            rng: ChaCha8Rng::seed_from_u64(seed),
            sigma,
            a: (-dt).exp(),
            w: Vector3::zeros(),
        }
    }

    fn normal(&mut self) -> f64 {
        crate::model::noise::standard_normal(&mut self.rng)
    }

    /// The next wind sample, NED, m/s.
    pub fn step(&mut self) -> Vector3<f64> {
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
pub struct Timeline<'a> {
    events: &'a [Event],
    next: usize,
    /// The setpoint the state feedback flies to.
    pub sp: Setpoint,
    /// Whether the state feedback flies (false: the manual command).
    pub feedback_on: bool,
    /// The manual command.
    pub manual: Command,
    wind: Vector3<f64>,
    pulses: Vec<Pulse>,
    turb: Turbulence,
    params: Params,
    params_changed: bool,
}

impl<'a> Timeline<'a> {
    /// The timeline of `sc`, before its first event.
    pub fn new(sc: &'a Scenario) -> Self {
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
    pub fn changed_params(&mut self) -> Option<Params> {
        std::mem::take(&mut self.params_changed).then(|| self.params.clone())
    }

    /// Applies every event due at `t`.
    pub fn apply_due(&mut self, t: f64) {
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
    pub fn disturbance(&mut self, t: f64) -> Disturbance {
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
