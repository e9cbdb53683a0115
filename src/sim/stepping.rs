//! The one stepping loop, in stages — drain requests → wait for the clock and step → measure →
//! publish — over a [`World`] (what is stepped: a fleet of crafts, or a vehicle in lock-step
//! with an autopilot) and a [`Pacer`] (when to step: against absolute real-time deadlines, as
//! fast as possible, or when an external clock says so).
//!
//! Simulated time advances only in the world's steps of dt; the pacer decides how many, never
//! how long.

use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use tokio::sync::watch;

use super::port::{Addressed, Fleet, Request};

/// What the loop steps.
pub trait World {
    /// What an external clock hands over with each of its ticks (the autopilot's packet).
    type Input;
    /// Applies a request to vehicle `index` (between steps).
    fn handle(&mut self, index: usize, r: Request);
    /// One step of dt of every vehicle.
    fn step(&mut self);
    /// An external clock's tick: the world steps as the input says.
    fn external(&mut self, input: Self::Input);
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Simulated time, s.
    fn sim_time(&self) -> f64;
    /// The step, s.
    fn dt(&self) -> f64;
    /// Every vehicle's status, with the loop's measurements.
    fn fleet(&self, m: &Measured) -> Fleet;
}

/// What a pacer says to do next.
pub enum Tick<I> {
    /// Take this many steps now.
    Steps(u64),
    /// An external clock ticked: hand this to the world.
    External(I),
    /// A request arrived while waiting: apply it now.
    Request(Addressed),
    /// Nothing happened (a wait timed out).
    Idle,
    /// The requests' senders are gone: stop.
    Closed,
}

/// When to step.
pub trait Pacer<I> {
    /// Waits as the policy says; `done` steps of `dt` have been taken.
    fn tick(&mut self, done: u64, dt: f64, requests: &Receiver<Addressed>) -> Tick<I>;
    /// Times the pacer fell too far behind and forgave the debt.
    fn overruns(&self) -> u64 {
        0
    }
}

/// What the loop measures, published with the status.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measured {
    /// Simulated over wall time (see [`Rate`]).
    pub realtime_factor: f64,
    /// The pacer's overruns.
    pub overruns: u64,
    /// The share of wall time since the first step that the loop's thread was busy (stepping,
    /// handling requests, publishing) rather than waiting for its next tick, 0–1.
    pub busy_share: f64,
}

/// How the real-time factor is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// Over consecutive windows of at least this long (0 until the first one ends).
    Window(Duration),
    /// Since the first step.
    SinceStart,
}

/// When the status is published.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Publish {
    /// Also during a batch, every this many steps (0: only after a batch).
    pub every_steps: u64,
    /// After a batch, at most this often.
    pub min_interval: Duration,
}

/// Runs the loop until `stop` returns true (checked before each stage round), the requests'
/// senders are gone, or nobody reads the status any more. Without a `status` channel (a
/// replay), nothing is published.
pub fn run<W: World, P: Pacer<W::Input>>(
    world: &mut W,
    pacer: &mut P,
    requests: &Receiver<Addressed>,
    status: Option<&watch::Sender<Fleet>>,
    publish: Publish,
    rate: Rate,
    stop: impl Fn() -> bool,
) {
    let send = |f: Fleet| {
        if let Some(s) = status {
            let _ = s.send(f);
        }
    };
    let mut meter = Meter::new(rate);
    let mut published_at: Option<Instant> = None;
    while !stop() {
        // Drain: requests take effect before the next step.
        loop {
            match requests.try_recv() {
                Ok((i, r)) => world.handle(i, r),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        // Wait and step.
        let mut published = false;
        let tick = pacer.tick(world.steps(), world.dt(), requests);
        let woke = Instant::now();
        match tick {
            Tick::Steps(n) => {
                for _ in 0..n {
                    world.step();
                    let every = publish.every_steps;
                    if every > 0 && status.is_some() && world.steps().is_multiple_of(every) {
                        send(world.fleet(&meter.measured(pacer.overruns())));
                        published = true;
                    }
                }
            }
            Tick::External(input) => world.external(input),
            Tick::Request((i, r)) => world.handle(i, r),
            Tick::Idle => {}
            Tick::Closed => return,
        }
        // Measure.
        let now = Instant::now();
        meter.update(now, world.sim_time(), world.steps());
        // Publish.
        let due = published_at.is_none_or(|t| now.duration_since(t) >= publish.min_interval);
        if !published && due && status.is_some() {
            published_at = Some(now);
            send(world.fleet(&meter.measured(pacer.overruns())));
        }
        meter.busy(woke.elapsed());
        if status.is_some_and(|s| s.is_closed()) {
            break;
        }
    }
    if status.is_some() {
        send(world.fleet(&meter.measured(pacer.overruns())));
    }
}

/// The real-time factor's measurement.
struct Meter {
    rate: Rate,
    /// Start of the window (or of the run): wall and simulated time.
    from: Option<(Instant, f64)>,
    rtf: f64,
    /// Time busy since the first step, and that step's time.
    busy: Duration,
    first: Option<Instant>,
}

impl Meter {
    fn new(rate: Rate) -> Meter {
        Meter {
            rate,
            from: None,
            rtf: 0.0,
            busy: Duration::ZERO,
            first: None,
        }
    }

    /// Counts `d` of work (from the first step on).
    fn busy(&mut self, d: Duration) {
        if self.first.is_some() {
            self.busy += d;
        }
    }

    /// Measures at `now`, simulated time `sim`; the clock starts at the first step.
    fn update(&mut self, now: Instant, sim: f64, steps: u64) {
        if steps == 0 {
            return;
        }
        self.first.get_or_insert(now);
        let (t0, s0) = *self.from.get_or_insert((now, sim));
        let wall = now.duration_since(t0).as_secs_f64();
        match self.rate {
            Rate::Window(w) if wall >= w.as_secs_f64() => {
                self.rtf = (sim - s0) / wall;
                self.from = Some((now, sim));
            }
            Rate::Window(_) => {}
            Rate::SinceStart if wall > 0.0 => self.rtf = (sim - s0) / wall,
            Rate::SinceStart => {}
        }
    }

    fn measured(&self, overruns: u64) -> Measured {
        let wall = self.first.map_or(0.0, |t| t.elapsed().as_secs_f64());
        Measured {
            realtime_factor: self.rtf,
            overruns,
            busy_share: if wall > 0.0 {
                (self.busy.as_secs_f64() / wall).min(1.0)
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pacing::AsFast;

    /// A world that records what the loop did to it.
    #[derive(Default)]
    struct Log {
        steps: u64,
        handled_at: Vec<u64>,
    }

    impl World for Log {
        type Input = ();
        fn handle(&mut self, _: usize, _: Request) {
            self.handled_at.push(self.steps);
        }
        fn step(&mut self) {
            self.steps += 1;
        }
        fn external(&mut self, _: ()) {}
        fn steps(&self) -> u64 {
            self.steps
        }
        fn sim_time(&self) -> f64 {
            self.steps as f64 * 1e-3
        }
        fn dt(&self) -> f64 {
            1e-3
        }
        fn fleet(&self, m: &Measured) -> Fleet {
            let mut s = crate::sim::port::Status {
                snap: Default::default(),
                mode: crate::sim::Mode::Stabilize,
                armed: false,
                mission_seq: 0,
                mission_len: 0,
                mission_state: crate::sim::MissionState::NoMission,
                landing: false,
                realtime_factor: m.realtime_factor,
                steps: self.steps,
                overruns: m.overruns,
                physics_busy_share: m.busy_share,
                finite: true,
                external: false,
                requests: 0,
                world_steps: 0,
                target_n: [0.0; 3],
                sensed: Default::default(),
            };
            s.snap.t = self.sim_time();
            std::sync::Arc::new(vec![s])
        }
    }

    #[test]
    fn requests_take_effect_before_the_next_batch_and_the_last_state_is_published() {
        let (tx, rx) = std::sync::mpsc::channel();
        tx.send((0, Request::Manual(Default::default()))).unwrap();
        let (status, seen) = watch::channel(Log::default().fleet(&Measured::default()));
        let mut w = Log::default();
        let publish = Publish {
            every_steps: 0,
            min_interval: Duration::ZERO,
        };
        let rate = Rate::SinceStart;
        let batches = std::cell::Cell::new(0);
        let stop = || {
            batches.set(batches.get() + 1);
            batches.get() > 3
        };
        run(&mut w, &mut AsFast, &rx, Some(&status), publish, rate, stop);
        assert_eq!(w.handled_at, [0], "drained before the first step");
        assert_eq!(w.steps, 3 * crate::sim::pacing::FAST_BATCH);
        assert_eq!(
            seen.borrow()[0].steps,
            w.steps,
            "the final state is published"
        );
        assert!(seen.borrow()[0].realtime_factor > 0.0);
        // As fast as possible: the loop never waits for a tick.
        let busy = seen.borrow()[0].physics_busy_share;
        assert!(busy > 0.5 && busy <= 1.0, "busy {busy}");
    }
}
