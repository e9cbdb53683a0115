//! Telemetry emission: every stream that is due, built from the vehicle's latest status, for
//! the links its schedule is for; how late each emission was (for the report); and, once, a
//! notice when the state stops being finite (after which only streams without vehicle state go
//! out: a non-finite state is never sent).

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::lateness::Lateness;
use super::messages::{self, Context};
use super::streams::{Due, Schedules};
use crate::link::vehicle::outbox::Outbox;
use crate::link::wire::transport::Dest;
use crate::sim::port::Status;

/// Streams that carry no vehicle state and keep going after a numerical fault.
const FAULT_SAFE: &[u32] = &[0, 1, 2, 42, 242, 436];

/// Lateness is measured after this long (start-up is not representative).
const WARM_UP: Duration = Duration::from_secs(1);

/// One vehicle's streams and their emission record.
#[derive(Debug, Clone)]
pub struct Emitter {
    /// The schedules (default and per link).
    pub streams: Schedules,
    /// How late the emissions were relative to their schedule (after the warm-up, default
    /// and per-link schedules); made at the first one measured.
    pub lateness: Option<Box<Lateness>>,
    /// Whether lateness is recorded (the report takes the first vehicle's; in a fleet the
    /// others keep none).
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
            lateness: None,
            measured: true,
            due_now: Vec::new(),
            started: now,
            fault_reported: false,
        }
    }

    /// Stops recording lateness (a vehicle of a fleet whose report is another's).
    pub fn unmeasured(&mut self) {
        self.measured = false;
        self.lateness = None;
    }

    /// Queues every stream due at `now` in `out`; a fault notice goes to `everyone`.
    pub fn tick(
        &mut self,
        now: Instant,
        c: &Context,
        s: &Status,
        out: &mut Outbox,
        everyone: &Dest,
        default_heard: bool,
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
        self.streams.due_into(
            now,
            |id| finite || FAULT_SAFE.contains(&id),
            default_heard,
            &mut due_now,
        );
        for due in due_now.drain(..) {
            if let Some(late) = due.late.filter(|_| warm && self.measured) {
                let us = late.as_micros().min(u32::MAX as u128) as u32;
                self.lateness.get_or_insert_with(Box::default).record(us);
            }
            if let Some(m) = messages::build(due.id, c, s) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::vehicle::modes::{AutopilotKind, Identity};
    use crate::model::Params;
    use crate::sim::craft::Craft;
    use crate::sim::geo::Home;
    use std::sync::Arc;

    #[test]
    fn an_unmeasured_emitter_keeps_no_lateness_and_sends_the_same_streams() {
        let t0 = Instant::now();
        let p = Params::default();
        let craft = Craft::new(p.clone());
        let s = crate::sim::stepper::status_of(&craft, 1.0, 0);
        let (home, id) = (
            Home::of(&p),
            Identity {
                sysid: 1,
                compid: 1,
                autopilot: AutopilotKind::ArduPilot,
            },
        );
        let c = Context {
            id: &id,
            params: &p,
            home: &home,
        };
        let all = Dest::All {
            except: Arc::from(Vec::new()),
        };
        let (mut measured, mut not) = (Emitter::new(t0), Emitter::new(t0));
        not.unmeasured();
        let (mut a, mut b) = (Outbox::new(1, 1), Outbox::new(1, 1));
        for ms in 0..3000 {
            let now = t0 + Duration::from_millis(ms);
            measured.tick(now, &c, &s, &mut a, &all, true);
            not.tick(now, &c, &s, &mut b, &all, true);
        }
        assert!(
            measured
                .lateness
                .as_ref()
                .is_some_and(|l| l.samples() > 100),
            "the first vehicle's are kept"
        );
        assert!(not.lateness.is_none());
        let ids = |o: &mut Outbox| -> Vec<(usize, u8)> {
            o.take_frames()
                .iter()
                .map(|f| (f.frame.len(), f.frame[7]))
                .collect()
        };
        assert_eq!(ids(&mut a), ids(&mut b), "the same frames go out");
    }
}
