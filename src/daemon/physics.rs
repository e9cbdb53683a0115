//! The physics thread: the internal stepper for the fleet, or the lock-step server when
//! ArduPilot SITL drives the vehicle.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use tokio::sync::{mpsc, watch};

use super::{DaemonError, SitlSetup};
use crate::model::{Params, Vehicle};
use crate::sim::flight::FlightEvent;
use crate::sim::journal::PortJournal;
use crate::sim::port::{Addressed, Fleet, Pacing};
use crate::sim::stepper::Stepper;
use crate::sitl::{server, Lockstep, LockstepStats};

/// The running physics thread: join it for the lock-step counters (SITL only).
pub type PhysicsThread = JoinHandle<Option<LockstepStats>>;

/// Starts the physics thread for `params` (one vehicle each; only the first with `sitl`),
/// taking requests from `requests` and sending flight events to `events`, until `stop`; with a
/// `journal`, the step each request took effect at is written to it.
pub fn spawn(
    params: Vec<Params>,
    pacing: Pacing,
    sitl: Option<SitlSetup>,
    requests: Receiver<Addressed>,
    events: mpsc::UnboundedSender<(usize, FlightEvent)>,
    stop: Arc<AtomicBool>,
    journal: Option<Arc<dyn PortJournal>>,
) -> Result<(PhysicsThread, watch::Receiver<Fleet>), DaemonError> {
    let builder = std::thread::Builder::new().name("physics".into());
    let stopped = move || stop.load(Ordering::Relaxed);
    let (h, status) = match sitl {
        None => {
            let (stepper, status) = Stepper::new(params, pacing, requests, events, journal);
            let h = builder.spawn(move || {
                stepper.run(stopped);
                None
            });
            (h, status)
        }
        Some(setup) => {
            drop(events);
            let vehicle = Vehicle::new(params[0].clone());
            let ls = Lockstep::new(vehicle, setup.map, setup.step, setup.no_time_sync);
            let (tx, status) = watch::channel(server::initial_status(&ls));
            // As fast as the autopilot goes: busy-poll for its next packet. At a set pace the
            // packets are far apart, and blocking costs nothing.
            let waiting = server::Waiting {
                busy_poll: if setup.no_time_sync {
                    server::BUSY_POLL
                } else {
                    Duration::ZERO
                },
            };
            let sock = setup.socket;
            let h = builder
                .spawn(move || Some(server::serve_with(sock, ls, requests, tx, stopped, waiting)));
            (h, status)
        }
    };
    Ok((h.map_err(DaemonError::Thread)?, status))
}
