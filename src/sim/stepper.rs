//! The physics thread: steps the 6-DOF vehicle in fixed `dt` against absolute deadlines, catching
//! up in whole steps when it wakes late (as ArduPilot's SITL does with its "sleep debt").
//! Requests arrive through a channel and take effect at the next step; a [`Status`] snapshot is
//! published after every batch of steps through a `watch` channel.
//!
//! Simulated time advances only here, in steps of dt; wall-clock pacing is a policy ([`Pacing`]).

use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;

use rayon::prelude::*;
use std::time::{Duration, Instant};

use tokio::sync::{mpsc::UnboundedSender, watch};

use super::craft::Craft;
use super::flight::{Flight, FlightEvent};
use super::plant::Plant;
use super::port::{Addressed, Fleet, Pacing, Status};
use crate::model::{Params, Vehicle};

/// The fleet, its pacing and its channels.
pub struct Stepper {
    crafts: Vec<Craft>,
    pacing: Pacing,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
    events: UnboundedSender<(usize, FlightEvent)>,
    rtf: f64,
    overruns: u64,
    steps: u64,
    publish_every: u64,
}

/// Fleets at least this large step their vehicles in parallel (rayon), each vehicle independent,
/// so the result does not depend on the thread count.
pub const PARALLEL_FROM: usize = 16;

impl Stepper {
    /// A stepper flying one vehicle per parameter set, each from rest at its home, disarmed,
    /// in STABILIZE. All share `dt` (the first vehicle's).
    pub fn new(
        params: Vec<Params>,
        pacing: Pacing,
        requests: Receiver<Addressed>,
        events: UnboundedSender<(usize, FlightEvent)>,
    ) -> (Stepper, watch::Receiver<Fleet>) {
        let crafts: Vec<Craft> = params.into_iter().map(Craft::new).collect();
        let fleet: Vec<Status> = crafts
            .iter()
            .map(|c| status_of(&c.vehicle, &c.flight, 0.0, 0))
            .collect();
        let (tx, rx) = watch::channel(Arc::new(fleet));
        // Telemetry needs at most a few hundred Hz per vehicle: large fleets publish less often.
        let publish_every = (crafts.len() as u64 / 8).clamp(1, 5);
        (
            Stepper {
                crafts,
                pacing,
                requests,
                status: tx,
                events,
                rtf: 0.0,
                overruns: 0,
                steps: 0,
                publish_every,
            },
            rx,
        )
    }

    fn step_once(&mut self) {
        if self.crafts.len() >= PARALLEL_FROM {
            self.crafts.par_iter_mut().for_each(Craft::step);
        } else {
            self.crafts.iter_mut().for_each(Craft::step);
        }
        self.steps += 1;
        for (i, c) in self.crafts.iter_mut().enumerate() {
            for e in c.flight.events.drain(..) {
                let _ = self.events.send((i, e));
            }
        }
    }

    fn publish(&self) {
        let fleet: Vec<Status> = self
            .crafts
            .iter()
            .map(|c| {
                let mut s = status_of(&c.vehicle, &c.flight, self.rtf, self.overruns);
                s.finite = c.vehicle.is_finite();
                s
            })
            .collect();
        let _ = self.status.send(Arc::new(fleet));
    }

    /// Runs until `stop` returns true (checked between batches) or every receiver is gone.
    pub fn run(mut self, stop: impl Fn() -> bool) {
        let dt = self.crafts.first().map(|c| c.vehicle.dt()).unwrap_or(1e-3);
        let period = |speed: f64| Duration::from_secs_f64(dt / speed);
        let mut base = Instant::now();
        let mut base_steps = self.steps;
        let mut window = (Instant::now(), self.steps);
        while !stop() {
            loop {
                match self.requests.try_recv() {
                    Ok((i, r)) => {
                        if let Some(c) = self.crafts.get_mut(i) {
                            c.handle(r);
                        }
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return,
                }
            }
            let mut published = false;
            match self.pacing {
                Pacing::Fast => {
                    for _ in 0..1000 {
                        self.step_once();
                    }
                }
                Pacing::Speedup(speed) => {
                    let due = base_steps + (base.elapsed().as_secs_f64() * speed / dt) as u64;
                    let mut n = 0;
                    while self.steps < due && n < 500 {
                        self.step_once();
                        n += 1;
                        if self.steps.is_multiple_of(self.publish_every) {
                            self.publish();
                            published = true;
                        }
                    }
                    let behind = due.saturating_sub(self.steps) as f64 * dt / speed;
                    if behind > 0.5 {
                        // Too far behind to catch up: forgive the debt and re-base the deadlines.
                        self.overruns += 1;
                        base = Instant::now();
                        base_steps = self.steps;
                    }
                }
            }
            let (t0, s0) = window;
            let wall = t0.elapsed().as_secs_f64();
            if wall >= 1.0 {
                self.rtf = (self.steps - s0) as f64 * dt / wall;
                window = (Instant::now(), self.steps);
            }
            if !published || self.pacing == Pacing::Fast {
                self.publish();
            }
            if self.status.is_closed() {
                break;
            }
            if let Pacing::Speedup(speed) = self.pacing {
                // Wait for the next step's deadline, but wake at once for a request (so a
                // command is answered without waiting for the next step).
                let next = base + period(speed).mul_f64((self.steps + 1 - base_steps) as f64);
                let now = Instant::now();
                if next > now {
                    match self.requests.recv_timeout(next - now) {
                        Ok((i, r)) => {
                            if let Some(c) = self.crafts.get_mut(i) {
                                c.handle(r);
                            }
                            self.publish();
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => return,
                    }
                }
            }
        }
        self.publish();
    }
}

fn status_of(v: &Vehicle, f: &Flight, rtf: f64, overruns: u64) -> Status {
    Status {
        snap: Plant::snapshot_of(v),
        mode: f.mode,
        armed: f.armed,
        mission_seq: f.current_seq(),
        mission_len: f.mission.len() as u16,
        mission_state: f.mission_state,
        landing: f.is_landing(),
        realtime_factor: rtf,
        steps: v.steps,
        overruns,
        finite: true,
        external: false,
    }
}
