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

use tokio::sync::{mpsc::UnboundedSender, oneshot, watch};

use super::flight::{Flight, FlightEvent, ManualInput, MissionEntry, MissionState, Refusal};
use super::mode::Mode;
use super::plant::{Plant, Snapshot};
use crate::control::gains::resolve;
use crate::control::{Controller6, GainSpec};
use crate::model::{Disturbance, Params, Vehicle};

/// How wall-clock time relates to simulated time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Simulated time runs `factor` times as fast as wall time (1 = real time).
    Speedup(f64),
    /// As fast as possible.
    Fast,
}

/// A request to the physics thread; each carries a reply channel where a result matters.
#[derive(Debug)]
pub enum Request {
    /// Arm (true) or disarm; `force` allows disarming in the air.
    Arm {
        /// Arm or disarm.
        arm: bool,
        /// Force.
        force: bool,
        /// Result.
        reply: oneshot::Sender<Result<(), Refusal>>,
    },
    /// Change mode.
    SetMode(Mode, oneshot::Sender<Result<(), Refusal>>),
    /// Take off to an altitude above home, m.
    Takeoff(f64, oneshot::Sender<Result<(), Refusal>>),
    /// Fly to a NED position (m) with an optional heading (rad).
    Goto([f64; 3], Option<f64>, oneshot::Sender<Result<(), Refusal>>),
    /// Start the mission, optionally at an item.
    MissionStart(Option<u16>, oneshot::Sender<Result<(), Refusal>>),
    /// Make a mission item current.
    SetCurrent(u16, oneshot::Sender<Result<(), Refusal>>),
    /// Replace the mission.
    Mission(Vec<MissionEntry>),
    /// Manual input.
    Manual(ManualInput),
    /// New parameters (validated); the controller is redesigned from them.
    Params(Box<Params>),
    /// New guidance settings: trajectory limits, the return-to-launch altitude (m), the
    /// bounds on position targets, and the crash check and battery failsafe.
    Guidance(
        super::trajectory::Limits,
        f64,
        super::flight::Fence,
        super::safety::Safety,
    ),
}

/// What the physics thread publishes.
#[derive(Debug, Clone, Copy)]
pub struct Status {
    /// The vehicle.
    pub snap: Snapshot,
    /// Mode.
    pub mode: Mode,
    /// Armed.
    pub armed: bool,
    /// Current mission item seq.
    pub mission_seq: u16,
    /// Mission items (excluding home).
    pub mission_len: u16,
    /// Mission progress.
    pub mission_state: MissionState,
    /// Landing in progress.
    pub landing: bool,
    /// Achieved real-time factor over the last report window.
    pub realtime_factor: f64,
    /// Steps taken.
    pub steps: u64,
    /// Times the stepper fell more than 0.5 s behind and had to re-base its deadlines.
    pub overruns: u64,
    /// Whether the state is finite (false stops stepping).
    pub finite: bool,
    /// An external autopilot flies the vehicle (ArduPilot SITL): no mode of ours is in force.
    pub external: bool,
}

/// The statuses of every vehicle, published together.
pub type Fleet = Arc<Vec<Status>>;

/// A request to vehicle `usize` of the fleet.
pub type Addressed = (usize, Request);

/// One simulated vehicle: the airframe and its flight logic.
#[derive(Debug, Clone)]
pub struct Craft {
    /// The airframe.
    pub vehicle: Vehicle,
    /// Its flight logic.
    pub flight: Flight,
}

impl Craft {
    /// A craft at rest at its home.
    pub fn new(params: Params) -> Craft {
        let mut flight = Flight::new(controller_for(&params));
        flight.safety = super::safety::Safety::for_capacity(params.battery.capacity_mah);
        Craft {
            flight,
            vehicle: Vehicle::new(params),
        }
    }

    /// One physics step of the flight logic and the airframe.
    pub fn step(&mut self) {
        self.step_with(&Disturbance::default());
    }

    /// One physics step with a disturbance acting.
    pub fn step_with(&mut self, dist: &Disturbance) {
        let dt = self.vehicle.dt();
        if !self.vehicle.is_finite() {
            return; // a numerical fault freezes this craft; the others fly on
        }
        let cmd = self.flight.step(&self.vehicle, dt);
        self.vehicle.step(&cmd, dist);
    }

    fn handle(&mut self, r: Request) {
        let v = &self.vehicle;
        let f = &mut self.flight;
        match r {
            Request::Arm { arm, force, reply } => {
                let _ = reply.send(f.arm(arm, force, v));
            }
            Request::SetMode(m, reply) => {
                let _ = reply.send(f.set_mode(m, v));
            }
            Request::Takeoff(alt, reply) => {
                let _ = reply.send(f.takeoff(alt, v));
            }
            Request::Goto(p, yaw, reply) => {
                let _ = reply.send(f.goto(p, yaw, v));
            }
            Request::MissionStart(first, reply) => {
                let _ = reply.send(f.mission_start(first, v));
            }
            Request::SetCurrent(seq, reply) => {
                let _ = reply.send(f.set_current(seq));
            }
            Request::Mission(m) => f.set_mission(m),
            Request::Manual(m) => f.set_manual(&m),
            Request::Guidance(limits, rtl_alt_m, fence, safety) => {
                f.limits = limits;
                f.rtl_alt_m = rtl_alt_m;
                f.fence = fence;
                f.safety = safety;
            }
            Request::Params(p) => {
                f.controller = controller_for(&p);
                self.vehicle.set_params(*p);
            }
        }
    }
}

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

/// Builds the 6-DOF controller for `p` from its poles (block design).
pub fn controller_for(p: &Params) -> Controller6 {
    let k =
        resolve(&GainSpec::Computed, p).unwrap_or_else(|_| crate::control::gains::thesis_matlab());
    Controller6::new(k, p)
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
