//! The physics thread: steps the 6-DOF vehicle in fixed `dt` against absolute deadlines, catching
//! up in whole steps when it wakes late (as ArduPilot's SITL does with its "sleep debt").
//! Requests arrive through a channel and take effect at the next step; a [`Status`] snapshot is
//! published after every batch of steps through a `watch` channel.
//!
//! Simulated time advances only here, in steps of dt; wall-clock pacing is a policy ([`Pacing`]).

use std::sync::mpsc::{Receiver, TryRecvError};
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
}

/// The vehicle, its flight logic and the pacing.
pub struct Stepper {
    vehicle: Vehicle,
    flight: Flight,
    pacing: Pacing,
    requests: Receiver<Request>,
    status: watch::Sender<Status>,
    events: UnboundedSender<FlightEvent>,
    rtf: f64,
    overruns: u64,
}

/// Builds the 6-DOF controller for `p` from its poles (block design).
pub fn controller_for(p: &Params) -> Controller6 {
    let k =
        resolve(&GainSpec::Computed, p).unwrap_or_else(|_| crate::control::gains::thesis_matlab());
    Controller6::new(k, p)
}

impl Stepper {
    /// A stepper flying `params`' vehicle from rest at home, disarmed, in STABILIZE.
    pub fn new(
        params: Params,
        pacing: Pacing,
        requests: Receiver<Request>,
        events: UnboundedSender<FlightEvent>,
    ) -> (Stepper, watch::Receiver<Status>) {
        let flight = Flight::new(controller_for(&params));
        let vehicle = Vehicle::new(params);
        let status0 = status_of(&vehicle, &flight, 0.0, 0);
        let (tx, rx) = watch::channel(status0);
        (
            Stepper {
                vehicle,
                flight,
                pacing,
                requests,
                status: tx,
                events,
                rtf: 0.0,
                overruns: 0,
            },
            rx,
        )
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
            Request::Params(p) => {
                f.controller = controller_for(&p);
                self.vehicle.set_params(*p);
            }
        }
    }

    fn step_once(&mut self) {
        let dt = self.vehicle.dt();
        let cmd = self.flight.step(&self.vehicle, dt);
        self.vehicle.step(&cmd, &Disturbance::default());
        for e in self.flight.events.drain(..) {
            let _ = self.events.send(e);
        }
    }

    fn publish(&self) {
        let mut s = status_of(&self.vehicle, &self.flight, self.rtf, self.overruns);
        s.finite = self.vehicle.is_finite();
        let _ = self.status.send(s);
    }

    /// Runs until `stop` returns true (checked between batches) or every receiver is gone.
    pub fn run(mut self, stop: impl Fn() -> bool) -> Status {
        let dt = self.vehicle.dt();
        let period = |speed: f64| Duration::from_secs_f64(dt / speed);
        let mut base = Instant::now();
        let mut base_steps = self.vehicle.steps;
        let mut window = (Instant::now(), self.vehicle.time_s);
        while !stop() {
            loop {
                match self.requests.try_recv() {
                    Ok(r) => self.handle(r),
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return *self.status.borrow(),
                }
            }
            if !self.vehicle.is_finite() {
                self.publish();
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            match self.pacing {
                Pacing::Fast => {
                    for _ in 0..1000 {
                        self.step_once();
                    }
                }
                Pacing::Speedup(speed) => {
                    let due = base_steps + (base.elapsed().as_secs_f64() * speed / dt) as u64;
                    let mut n = 0;
                    while self.vehicle.steps < due && n < 500 {
                        self.step_once();
                        n += 1;
                    }
                    let behind = due.saturating_sub(self.vehicle.steps) as f64 * dt / speed;
                    if behind > 0.5 {
                        // Too far behind to catch up: forgive the debt and re-base the deadlines.
                        self.overruns += 1;
                        base = Instant::now();
                        base_steps = self.vehicle.steps;
                    }
                }
            }
            let (t0, s0) = window;
            let wall = t0.elapsed().as_secs_f64();
            if wall >= 1.0 {
                self.rtf = (self.vehicle.time_s - s0) / wall;
                window = (Instant::now(), self.vehicle.time_s);
            }
            self.publish();
            if self.status.is_closed() {
                break;
            }
            if let Pacing::Speedup(speed) = self.pacing {
                let next =
                    base + period(speed).mul_f64((self.vehicle.steps + 1 - base_steps) as f64);
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                }
            }
        }
        *self.status.borrow()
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
    }
}
