//! The physics port: what the protocol (or a test, or the SITL server) and the physics say to
//! each other. Requests go in, each with a [`Reply`] where a verdict matters; a [`Status`] per
//! vehicle comes out. Nothing here knows how it is carried (threads, channels, tokio).

use std::sync::Arc;

use super::flight::{Fence, ManualInput, MissionEntry, MissionState, Refusal};
use super::mode::Mode;
use super::plant::Snapshot;
use super::safety::Safety;
use super::trajectory::Limits;
use crate::model::Params;

/// A request's verdict.
pub type Verdict = Result<(), Refusal>;

/// Where the physics puts a request's verdict: any callback (a channel's sender, a test's
/// cell). Dropping it unanswered is allowed (the asker sees the channel closed).
pub struct Reply(Box<dyn FnOnce(Verdict) + Send>);

impl Reply {
    /// A reply that calls `f` with the verdict.
    pub fn new(f: impl FnOnce(Verdict) + Send + 'static) -> Reply {
        Reply(Box::new(f))
    }

    /// A reply nobody waits for.
    pub fn ignored() -> Reply {
        Reply::new(|_| {})
    }

    /// Gives the verdict.
    pub fn send(self, v: Verdict) {
        (self.0)(v)
    }
}

impl std::fmt::Debug for Reply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Reply")
    }
}

/// How wall-clock time relates to simulated time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Simulated time runs `factor` times as fast as wall time (1 = real time).
    Speedup(f64),
    /// As fast as possible.
    Fast,
}

/// A request to the physics; each carries a [`Reply`] where a result matters.
#[derive(Debug)]
pub enum Request {
    /// Arm (true) or disarm; `force` allows disarming in the air.
    Arm {
        /// Arm or disarm.
        arm: bool,
        /// Force.
        force: bool,
        /// Result.
        reply: Reply,
    },
    /// Change mode.
    SetMode(Mode, Reply),
    /// Take off to an altitude above home, m.
    Takeoff(f64, Reply),
    /// Fly to a NED position (m) with an optional heading (rad).
    Goto([f64; 3], Option<f64>, Reply),
    /// Start the mission, optionally at an item.
    MissionStart(Option<u16>, Reply),
    /// Make a mission item current.
    SetCurrent(u16, Reply),
    /// Replace the mission.
    Mission(Vec<MissionEntry>),
    /// Manual input.
    Manual(ManualInput),
    /// New parameters (validated); the controller is redesigned from them.
    Params(Box<Params>),
    /// New guidance settings: trajectory limits, the return-to-launch altitude (m), the
    /// bounds on position targets, and the crash check and battery failsafe.
    Guidance(Limits, f64, Fence, Safety),
    /// The uploaded fence's zones and rally points (north, east, altitude above home, m).
    Plan(
        std::sync::Arc<crate::sim::geofence::Shapes>,
        std::sync::Arc<[[f64; 3]]>,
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
    /// The share of wall time the physics thread has been busy since its first step (0–1; 1
    /// minus this is its headroom).
    pub physics_busy_share: f64,
    /// Whether the state is finite (false stops stepping).
    pub finite: bool,
    /// Requests the physics had applied, to the whole fleet, when this was published (a
    /// status of one step may be published before and after a request of that step).
    pub requests: u64,
    /// Steps the whole fleet had taken when this was published (a vehicle whose state is no
    /// longer finite stops its own `steps`).
    pub world_steps: u64,
    /// An external autopilot flies the vehicle (ArduPilot SITL): no mode of ours is in force.
    pub external: bool,
    /// Where the guidance flies to (the goal), NED from home, m; the vehicle's own position
    /// when nothing of ours flies it.
    pub target_n: [f64; 3],
    /// What the sensors read and the estimate the flight logic flies on (the exact state with
    /// `SIM_TRUTH` 1): what the telemetry reports.
    pub sensed: crate::sim::sensors::readout::Sensed,
}

/// The statuses of every vehicle, published together.
pub type Fleet = Arc<Vec<Status>>;

/// A request to vehicle `usize` of the fleet.
pub type Addressed = (usize, Request);
