//! The daemon's physics: a fleet of crafts as a [`World`] of the stepping loop, paced in real
//! time or as fast as possible. Requests arrive through a channel and take effect at the next
//! step; a [`Status`] per vehicle is published through a `watch` channel; flight events go to
//! the protocol through an unbounded channel.

use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::Duration;

use rayon::prelude::*;
use tokio::sync::{mpsc::UnboundedSender, watch};

use super::craft::Craft;
use super::flight::FlightEvent;
use super::journal::PortJournal;
use super::pacing::{AsFast, RealTime};
use super::plant::Plant;
use super::pool::on_own_pool;
use super::port::{Addressed, Fleet, Pacing, Request, Status};
use super::stepping::{self, Measured, Publish, Rate, World};
use crate::model::batch::{self, Width};
use crate::model::Params;

/// Fleets at least this large step their vehicles in parallel (rayon), each vehicle independent,
/// so the result does not depend on the thread count.
pub const PARALLEL_FROM: usize = 16;

/// Steps `fleet` `steps` times as the daemon's physics steps a parallel fleet (its vehicles in
/// parallel, the loop on a pool of its own) and returns the wall time the steps took, without
/// the pool's start (for the benchmarks).
pub fn time_parallel_steps(fleet: &mut [Craft], steps: u64) -> Duration {
    time_parallel_steps_at(fleet, steps, Some(Width::auto()))
}

/// [`time_parallel_steps`] with the airframes stepped `width` at a time by the batched plant,
/// or one by one by the scalar `Vehicle::step` (`None`), for benchmarks side by side.
pub fn time_parallel_steps_at(fleet: &mut [Craft], steps: u64, width: Option<Width>) -> Duration {
    on_own_pool("physics", || {
        let t = std::time::Instant::now();
        for _ in 0..steps {
            match width {
                Some(w) => step_batched(fleet, w),
                None => fleet.par_iter_mut().for_each(Craft::step),
            }
        }
        t.elapsed()
    })
}

/// Crafts a worker steps together in the batched plant (a multiple of every lane width).
const RUN: usize = 32;

/// One step of every craft: the flight logic of each, then the airframes `width` at a time
/// in the batched plant, runs of crafts in parallel. Each craft gets the bits
/// [`Craft::step`] gives it.
pub fn step_batched(crafts: &mut [Craft], width: Width) {
    if crafts.len() >= PARALLEL_FROM {
        crafts
            .par_chunks_mut(RUN)
            .for_each(|run| batch::step_all(run, width, Craft::staged));
    } else {
        batch::step_all(crafts, width, Craft::staged);
    }
}

/// The fleet as the stepping loop sees it.
pub struct Crafts {
    crafts: Vec<Craft>,
    events: UnboundedSender<(usize, FlightEvent)>,
    steps: u64,
    dt: f64,
    /// Where each request's step is written, when the session is recorded.
    journal: Option<Arc<dyn PortJournal>>,
    /// Requests applied.
    applied: u64,
}

impl Crafts {
    /// One craft per parameter set, each from rest at its home, disarmed, in STABILIZE (vehicle
    /// `i` seeded as the `i`-th of a fleet); flight events go to `events`. All share `dt` (the
    /// first vehicle's).
    pub fn new(
        params: Vec<Params>,
        events: UnboundedSender<(usize, FlightEvent)>,
        journal: Option<Arc<dyn PortJournal>>,
    ) -> Crafts {
        let crafts: Vec<Craft> = (0u64..)
            .zip(params)
            .map(|(i, p)| Craft::in_fleet(p, i))
            .collect();
        let dt = crafts.first().map(|c| c.vehicle.dt()).unwrap_or(1e-3);
        Crafts {
            crafts,
            events,
            steps: 0,
            dt,
            journal,
            applied: 0,
        }
    }

    /// Requests applied so far.
    pub fn applied(&self) -> u64 {
        self.applied
    }

    /// The crafts.
    pub fn crafts(&self) -> &[Craft] {
        &self.crafts
    }

    /// The crafts, to change before the first step.
    pub fn crafts_mut(&mut self) -> &mut [Craft] {
        &mut self.crafts
    }
}

impl World for Crafts {
    type Input = ();

    fn handle(&mut self, index: usize, r: Request) {
        if let Some(j) = &self.journal {
            j.applied(index, self.steps);
        }
        self.applied += 1;
        if let Some(c) = self.crafts.get_mut(index) {
            c.handle(r);
        }
    }

    fn step(&mut self) {
        step_batched(&mut self.crafts, Width::auto());
        self.steps += 1;
        for (i, c) in self.crafts.iter_mut().enumerate() {
            for e in c.flight.events.drain(..) {
                if let Some(j) = &self.journal {
                    j.emitted(i, self.steps);
                }
                let _ = self.events.send((i, e));
            }
        }
    }

    fn external(&mut self, _: ()) {}

    fn steps(&self) -> u64 {
        self.steps
    }

    fn sim_time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn fleet(&self, m: &Measured) -> Fleet {
        let (requests, world_steps) = (self.applied, self.steps);
        let of = |c: &Craft| Status {
            requests,
            world_steps,
            physics_busy_share: m.busy_share,
            ..status_of(c, m.realtime_factor, m.overruns)
        };
        let fleet = if self.crafts.len() >= PARALLEL_FROM {
            self.crafts.par_iter().map(of).collect()
        } else {
            self.crafts.iter().map(of).collect()
        };
        Arc::new(fleet)
    }
}

/// The fleet, its pacing and its channels.
pub struct Stepper {
    world: Crafts,
    pacing: Pacing,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
}

impl Stepper {
    /// A stepper flying one vehicle per parameter set, each from rest at its home, disarmed,
    /// in STABILIZE. All share `dt` (the first vehicle's).
    /// With a `journal`, the step each request takes effect at is written to it.
    pub fn new(
        params: Vec<Params>,
        pacing: Pacing,
        requests: Receiver<Addressed>,
        events: UnboundedSender<(usize, FlightEvent)>,
        journal: Option<Arc<dyn PortJournal>>,
    ) -> (Stepper, watch::Receiver<Fleet>) {
        let world = Crafts::new(params, events, journal);
        let (tx, rx) = watch::channel(world.fleet(&Measured::default()));
        let stepper = Stepper {
            world,
            pacing,
            requests,
            status: tx,
        };
        (stepper, rx)
    }

    /// Runs until `stop` returns true (checked between batches) or every receiver is gone. A
    /// fleet stepped in parallel runs its loop on a pool of its own ([`on_own_pool`]).
    pub fn run(self, stop: impl Fn() -> bool + Send) {
        if self.world.crafts.len() >= PARALLEL_FROM {
            on_own_pool("physics", move || self.run_here(stop));
        } else {
            self.run_here(stop);
        }
    }

    /// [`Stepper::run`] on this thread.
    fn run_here(mut self, stop: impl Fn() -> bool) {
        // Telemetry needs at most a few hundred Hz per vehicle: large fleets publish less often.
        let every_steps = (self.world.crafts.len() as u64 / 8).clamp(1, 5);
        let rate = Rate::Window(Duration::from_secs(1));
        let (w, req, st) = (&mut self.world, &self.requests, &self.status);
        match self.pacing {
            Pacing::Speedup(speed) => {
                let publish = Publish {
                    every_steps,
                    min_interval: Duration::ZERO,
                };
                stepping::run(
                    w,
                    &mut RealTime::new(speed),
                    req,
                    Some(st),
                    publish,
                    rate,
                    stop,
                )
            }
            Pacing::Fast => {
                let publish = Publish {
                    every_steps: 0,
                    min_interval: Duration::ZERO,
                };
                stepping::run(w, &mut AsFast, req, Some(st), publish, rate, stop)
            }
        }
        if let Some(j) = &self.world.journal {
            j.ended(self.world.steps);
        }
    }
}

/// What craft `c` publishes: its state, flight logic and sensors.
pub(crate) fn status_of(c: &Craft, rtf: f64, overruns: u64) -> Status {
    let (v, f) = (&c.vehicle, &c.flight);
    Status {
        snap: Plant::snapshot_of(v),
        mode: f.mode,
        armed: f.armed,
        mission_seq: f.current_seq(),
        mission_len: f.mission.entries.len() as u16,
        mission_state: f.mission.state,
        landing: f.is_landing(),
        realtime_factor: rtf,
        steps: v.steps,
        overruns,
        physics_busy_share: 0.0,
        finite: v.is_finite(),
        external: false,
        requests: 0,
        world_steps: 0,
        target_n: [f.goal.pos_n.x, f.goal.pos_n.y, f.goal.pos_n.z],
        sensed: c.sensed(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_parallel_steps_step_every_craft_as_the_serial_loop_does() {
        let mut parallel: Vec<Craft> = (0..20)
            .map(|_| Craft::hovering(Params::default(), 5.0).expect("hovers"))
            .collect();
        let mut serial = parallel.clone();
        time_parallel_steps(&mut parallel, 50);
        for _ in 0..50 {
            serial.iter_mut().for_each(Craft::step);
        }
        for (p, s) in parallel.iter().zip(&serial) {
            assert_eq!(p.vehicle.steps, 50);
            assert_eq!(p.vehicle.state.p_n, s.vehicle.state.p_n);
            assert_eq!(p.vehicle.state.q_nb, s.vehicle.state.q_nb);
        }
    }
}
