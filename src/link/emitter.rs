//! Telemetry emission: every stream that is due, built from the vehicle's latest status, for
//! the links its schedule is for; how late each emission was (for the report); and, once, a
//! notice when the state stops being finite (after which only streams without vehicle state go
//! out: a non-finite state is never sent).

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::outbox::Outbox;
use super::streams::{Due, Schedules};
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
    /// Whether lateness is recorded (the report takes the first vehicle's; in a fleet the
    /// others do not keep samples, which would grow by several MB a minute at 5,000 vehicles).
    measured: bool,
    /// The streams due now (kept to reuse its allocation).
    due_now: Vec<Due>,
    started: Instant,
    fault_reported: bool,
}

impl Emitter {
    /// The default schedule, every stream due at `now`.
    pub fn new(now: Instant) -> Emitter {
        Emitter {
            streams: Schedules::new(now),
            lateness_us: Vec::new(),
            measured: true,
            due_now: Vec::new(),
            started: now,
            fault_reported: false,
        }
    }

    /// Stops recording lateness (a vehicle of a fleet whose report is another's).
    pub fn unmeasured(&mut self) {
        self.measured = false;
        self.lateness_us = Vec::new();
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
        if self.streams.next_due().is_none_or(|t| t > now) {
            return; // nothing due: no scan of the schedules
        }
        let warm = now.duration_since(self.started) > WARM_UP;
        let finite = s.finite;
        let mut due_now = std::mem::take(&mut self.due_now);
        self.streams
            .due_into(now, |id| finite || FAULT_SAFE.contains(&id), &mut due_now);
        for due in due_now.drain(..) {
            if let Some(late) = due.late.filter(|_| warm && self.measured) {
                if self.lateness_us.len() < LATENESS_SAMPLES {
                    self.lateness_us
                        .push(late.as_micros().min(u32::MAX as u128) as u32);
                }
            }
            if let Some(m) = telemetry::build(due.id, c, s) {
                out.push(due.to, m);
            }
        }
        self.due_now = due_now;
    }

    /// When the next stream is due, at most `cap` after `now`.
    pub fn next_due(&self, now: Instant, cap: Duration) -> Instant {
        let cap = now + cap;
        self.streams.next_due().map_or(cap, |t| t.min(cap))
    }
}
