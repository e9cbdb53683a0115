//! Running a scenario: fixed steps of dt from t = 0 to the end time, events applied at the first
//! step whose time reaches them, output rows at `rate_hz`, in the stepping loop as fast as
//! possible. Deterministic: the same scenario gives the same bits (the only randomness is the
//! seeded turbulence generator; the wall clock only measures).

use std::cell::Cell;
use std::rc::Rc;
use std::time::Duration;

use nalgebra::Vector3;

use super::load::Scenario;
use super::subject::{Controlled, Subject};
use super::timeline::Timeline;
use crate::model::Disturbance;
use crate::sim::craft::Craft;
use crate::sim::pacing::AsFast;
use crate::sim::port::{Fleet, Request};
use crate::sim::stepping::{self, Measured, Publish, Rate, World};
use crate::sim::{Plant, Sample, Snapshot};

/// One output row.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    /// The vehicle.
    pub snap: Snapshot,
    /// Mode label: `feedback` or `manual`, or the flight mode when a mission flies.
    pub mode: &'static str,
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
    sink: impl FnMut(&Row),
    each: Option<&mut dyn FnMut(&Sample)>,
) -> Plant {
    match &sc.mission {
        Some(_) => fly(sc, craft_for(sc), sink, each),
        None => fly(sc, controlled_for(sc), sink, each),
    }
}

/// The craft of a mission scenario: at its initial position with the mission loaded, armed on
/// the ground at t = 0 and started in AUTO (the daemon's flight logic flies it).
pub(super) fn craft_for(sc: &Scenario) -> Craft {
    let i = &sc.initial;
    let mut craft = Craft::new(sc.params.clone());
    craft.vehicle.state.p_n = Vector3::from(i.position);
    craft.vehicle.state.v_n = Vector3::from(i.velocity);
    craft.reset_sensors();
    craft
        .flight
        .set_mission(sc.mission.as_deref().unwrap_or_default().to_vec());
    let _ = craft.flight.arm(true, false, &craft.vehicle);
    let _ = craft.flight.mission_start(None, &craft.vehicle);
    craft
}

/// The plant of a scenario without a mission, in its initial state, under its state feedback.
pub(super) fn controlled_for(sc: &Scenario) -> Controlled {
    let (p, i) = (&sc.params, &sc.initial);
    let mut plant = Plant::new(sc.model, p.clone());
    let deg = |v: [f64; 3]| v.map(f64::to_radians);
    plant.set_state(i.position, i.velocity, deg(i.euler_deg), i.rates);
    let fb = plant.feedback(sc.gain, p);
    let timing = sc.control;
    Controlled { plant, fb, timing }
}

/// Flies `s` through the scenario in the stepping loop, as fast as possible, until its end
/// (or a numerical fault, or ground contact when the scenario stops there).
fn fly<S: Subject>(
    sc: &Scenario,
    s: S,
    sink: impl FnMut(&Row),
    each: Option<&mut dyn FnMut(&Sample)>,
) -> Plant {
    let mut replay = Replay::new(sc, s, sink, each);
    // Nobody sends a replay requests; the sender is kept so that the loop does not end.
    let (_nobody, requests) = std::sync::mpsc::channel();
    let done = replay.done.clone();
    let publish = Publish {
        every_steps: 0,
        min_interval: Duration::MAX,
    };
    let rate = Rate::SinceStart;
    stepping::run(
        &mut replay,
        &mut AsFast,
        &requests,
        None,
        publish,
        rate,
        || done.get(),
    );
    replay.s.into_plant()
}

/// A replay as a world of the stepping loop: each step is one of the scenario's, from t = 0 to
/// the end; events applied as their time comes, a row every output interval (and at ground
/// contact), the per-step observer fed.
pub(super) struct Replay<'a, 'e, S, F> {
    dt: f64,
    stop_at_ground_contact: bool,
    s: S,
    tl: Timeline<'a>,
    /// Steps taken (the next step is number `k`).
    k: u64,
    /// The last step's number.
    end: u64,
    /// Steps between output rows (≥ 1).
    every: u64,
    /// The number of the next step that gives a row: the multiples of `every`, counted rather
    /// than found by a division in every step.
    next_row: u64,
    contact: GroundContact,
    sink: F,
    each: Option<&'e mut dyn FnMut(&Sample)>,
    done: Rc<Cell<bool>>,
    /// The row's snapshot and the observer's sample of the step in progress.
    snap: Option<Snapshot>,
    sample: Option<Sample>,
}

impl<S: Subject, F: FnMut(&Row)> World for Replay<'_, '_, S, F> {
    type Input = ();

    fn handle(&mut self, _: usize, _: Request) {}

    fn step(&mut self) {
        if self.done.get() {
            return;
        }
        let last = self.step_once();
        self.done.set(last);
    }

    fn external(&mut self, _: ()) {}

    fn steps(&self) -> u64 {
        self.k
    }

    fn sim_time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn fleet(&self, _: &Measured) -> Fleet {
        Fleet::default()
    }
}

/// What step `k` of a replay does around the vehicle's move, found before it moves
/// ([`Replay::before`]) and used after ([`Replay::after`]).
pub(super) struct Due {
    /// Whether this is the replay's last step (taken on a copy, to show its input).
    pub last: bool,
    /// The disturbance acting during the step.
    pub dist: Disturbance,
    mode: &'static str,
}

impl<'a, 'e, S: Subject, F: FnMut(&Row)> Replay<'a, 'e, S, F> {
    /// `s` at the start of `sc`'s timeline, its rows to `sink`, every step to `each`.
    pub(super) fn new(
        sc: &'a Scenario,
        s: S,
        sink: F,
        each: Option<&'e mut dyn FnMut(&Sample)>,
    ) -> Self {
        let (steps, every) = schedule(sc);
        Replay {
            dt: sc.params.simulation.dt,
            stop_at_ground_contact: sc.stop_at_ground_contact,
            s,
            tl: Timeline::new(sc),
            k: 0,
            end: steps,
            every,
            next_row: 0,
            contact: GroundContact::default(),
            sink,
            each,
            done: Rc::new(Cell::new(false)),
            snap: None,
            sample: None,
        }
    }

    /// The subject and its timeline (to stage the subject's step for the batched plant).
    pub(super) fn subject(&mut self) -> (&mut S, &Timeline<'a>) {
        (&mut self.s, &self.tl)
    }

    /// The subject, ending the replay.
    pub(super) fn into_subject(self) -> S {
        self.s
    }

    /// The next step; true if it was the last.
    fn step_once(&mut self) -> bool {
        let Some(due) = self.before() else {
            self.k += 1;
            return true;
        };
        if !due.last {
            self.s.advance(&self.tl, &due.dist);
        }
        self.after(&due)
    }

    /// The first half of the next step (number `k`, at t = k·dt): events applied, the row's
    /// snapshot and the observer's sample taken, the disturbance drawn. `None`: the replay ends here with nothing more to
    /// show. Unless the step is the last, the subject then advances under `dist` (by itself
    /// or in a batch), and [`Replay::after`] ends the step.
    pub(super) fn before(&mut self) -> Option<Due> {
        let k = self.k;
        let t = k as f64 * self.dt;
        let (s, tl) = (&mut self.s, &mut self.tl);
        tl.apply_due(t);
        if let Some(p) = tl.changed_params() {
            s.set_params(p);
        }
        let mode = s.mode(tl);
        let crashed = self.stop_at_ground_contact && self.contact.touched(s.altitude());
        let last = k == self.end || !s.is_finite() || crashed;
        let on_rate = k == self.next_row;
        if on_rate {
            self.next_row += self.every;
        }
        let row = on_rate || crashed;
        if last && !row && self.each.is_none() {
            return None; // nothing more to show
        }
        // A snapshot only for a row, a sample only for the per-step observer (kept here, not
        // in the small `Due` that moves between the halves).
        self.snap = row.then(|| s.snapshot());
        self.sample = self.each.is_some().then(|| s.sample());
        let dist = tl.disturbance(t);
        Some(Due { last, dist, mode })
    }

    /// The second half of a step whose subject has moved (the last step moves a copy here):
    /// the row and the observer fed with the inputs that acted. True if it was the last.
    pub(super) fn after(&mut self, due: &Due) -> bool {
        self.k += 1;
        let next;
        let after = if due.last {
            // The input that would act from here: the same step taken on a copy.
            let mut copy = self.s.clone();
            copy.advance(&self.tl, &due.dist);
            next = copy;
            &next
        } else {
            &self.s
        };
        if let Some(mut sa) = self.sample.take() {
            if let Some(f) = self.each.as_mut() {
                after.sample_inputs(&mut sa);
                f(&sa);
            }
        }
        if let Some(mut snap) = self.snap.take() {
            after.inputs_to(&mut snap);
            (self.sink)(&Row {
                snap,
                mode: due.mode,
            });
        }
        due.last
    }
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
