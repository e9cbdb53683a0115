//! Telemetry emission: every stream that is due, built from the vehicle's latest status, for
//! the links its schedule is for; how late each emission was (for the report); and, once, a
//! notice when the state stops being finite (after which only streams without vehicle state go
//! out: a non-finite state is never sent).

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::outbox::Outbox;
use super::streams::Schedules;
use super::telemetry::{self, Context};
use super::transport::Dest;
use crate::sim::port::Status;

/// Streams that carry no vehicle state and keep going after a numerical fault.
const FAULT_SAFE: &[u32] = &[0, 1, 2, 42, 242, 436];

/// Telemetry lateness samples kept for the report.
const LATENESS_SAMPLES: usize = 1 << 20;

/// Lateness is measured after this long (start-up is not representative).
const WARM_UP: Duration = Duration::from_secs(1);

/// One vehicle's streams and their emission record.
#[derive(Debug, Clone)]
pub struct Emitter {
    /// The schedules (default and per link).
    pub streams: Schedules,
    /// How late each emission was relative to its schedule, µs (after the warm-up, default
    /// schedule only).
    pub lateness_us: Vec<u32>,
    started: Instant,
    fault_reported: bool,
}

impl Emitter {
    /// The default schedule, every stream due at `now`.
    pub fn new(now: Instant) -> Emitter {
        Emitter {
            streams: Schedules::new(now),
            lateness_us: Vec::new(),
            started: now,
            fault_reported: false,
        }
    }

    /// Queues every stream due at `now` in `out`; a fault notice goes to `everyone`.
    pub fn tick(
        &mut self,
        now: Instant,
        c: &Context,
        s: &Status,
        out: &mut Outbox,
        everyone: &Dest,
    ) {
        if !s.finite && !self.fault_reported {
            self.fault_reported = true;
            tracing::error!("system {}: the vehicle state is no longer finite; it is frozen and its state is not sent", c.id.sysid);
            out.statustext(
                everyone.clone(),
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Numerical fault: state not finite, vehicle frozen",
            );
        }
        let warm = now.duration_since(self.started) > WARM_UP;
        let finite = s.finite;
        for due in self
            .streams
            .due(now, |id| finite || FAULT_SAFE.contains(&id))
        {
            if let Some(late) = due.late.filter(|_| warm) {
                if self.lateness_us.len() < LATENESS_SAMPLES {
                    self.lateness_us
                        .push(late.as_micros().min(u32::MAX as u128) as u32);
                }
            }
            for m in telemetry::build(due.id, c, s) {
                out.push(due.to.clone(), m);
            }
        }
    }

    /// When the next stream is due, at most `cap` after `now`.
    pub fn next_due(&self, now: Instant, cap: Duration) -> Instant {
        let cap = now + cap;
        self.streams.next_due().map_or(cap, |t| t.min(cap))
    }
}
