//! Pacing policies of the stepping loop: real time (absolute deadlines, catching up in whole
//! steps when woken late, as ArduPilot's SITL does with its "sleep debt"), and as fast as
//! possible. Lock-step to an external clock lives with its protocol (`sitl::server`).

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use super::port::Addressed;
use super::stepping::{Pacer, Tick};

/// Steps per batch at most when catching up (then the status is published and requests drained).
pub const CATCH_UP_BATCH: u64 = 500;

/// Steps per batch as fast as possible.
pub const FAST_BATCH: u64 = 1000;

/// Behind by more than this (wall time), the debt is forgiven and deadlines re-based.
pub const MAX_DEBT: Duration = Duration::from_millis(500);

/// Simulated time runs `speed` times as fast as wall time, against absolute deadlines.
#[derive(Debug, Clone)]
pub struct RealTime {
    speed: f64,
    base: Instant,
    base_steps: u64,
    overruns: u64,
}

impl RealTime {
    /// Deadlines from now, `speed` × real time (1 = real time).
    pub fn new(speed: f64) -> RealTime {
        RealTime {
            speed,
            base: Instant::now(),
            base_steps: 0,
            overruns: 0,
        }
    }
}

impl<I> Pacer<I> for RealTime {
    fn tick(&mut self, done: u64, dt: f64, requests: &Receiver<Addressed>) -> Tick<I> {
        let due = self.base_steps + (self.base.elapsed().as_secs_f64() * self.speed / dt) as u64;
        if due > done {
            let behind = (due - done) as f64 * dt / self.speed;
            if behind > MAX_DEBT.as_secs_f64() + CATCH_UP_BATCH as f64 * dt / self.speed {
                // Too far behind to catch up: forgive the debt and re-base the deadlines.
                self.overruns += 1;
                self.base = Instant::now();
                self.base_steps = done + CATCH_UP_BATCH.min(due - done);
            }
            return Tick::Steps((due - done).min(CATCH_UP_BATCH));
        }
        // Wait for the next step's deadline, but wake at once for a request (so a command is
        // answered without waiting for the next step).
        let period = Duration::from_secs_f64(dt / self.speed);
        let next = self.base + period.mul_f64((done + 1 - self.base_steps) as f64);
        let now = Instant::now();
        if next <= now {
            return Tick::Idle;
        }
        match requests.recv_timeout(next - now) {
            Ok(r) => Tick::Request(r),
            Err(RecvTimeoutError::Timeout) => Tick::Idle,
            Err(RecvTimeoutError::Disconnected) => Tick::Closed,
        }
    }

    fn overruns(&self) -> u64 {
        self.overruns
    }
}

/// As fast as possible: batches of [`FAST_BATCH`] steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct AsFast;

impl<I> Pacer<I> for AsFast {
    fn tick(&mut self, _: u64, _: f64, _: &Receiver<Addressed>) -> Tick<I> {
        Tick::Steps(FAST_BATCH)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn behind_by(secs: f64) -> RealTime {
        let now = Instant::now();
        RealTime {
            speed: 1.0,
            base: now.checked_sub(Duration::from_secs_f64(secs)).unwrap(),
            base_steps: 0,
            overruns: 0,
        }
    }

    #[test]
    fn real_time_catches_up_in_batches_and_forgives_a_large_debt() {
        let (_tx, rx) = std::sync::mpsc::channel::<Addressed>();
        let dt = 1e-3;
        // 0.3 s behind at 1 kHz: 300 steps due, taken in one batch, no overrun.
        let mut p = behind_by(0.3);
        assert!(
            matches!(Pacer::<()>::tick(&mut p, 0, dt, &rx), Tick::Steps(n) if (300..=310).contains(&n))
        );
        assert_eq!(Pacer::<()>::overruns(&p), 0);
        // 2 s behind: one batch of 500, the rest forgiven and the deadlines re-based.
        let mut p = behind_by(2.0);
        assert!(matches!(
            Pacer::<()>::tick(&mut p, 0, dt, &rx),
            Tick::Steps(500)
        ));
        assert_eq!(Pacer::<()>::overruns(&p), 1);
        assert_eq!(p.base_steps, 500);
        // On time after the re-base: nothing due now; a request wakes the wait at once.
        let (tx, rx) = std::sync::mpsc::channel::<Addressed>();
        tx.send((0, crate::sim::port::Request::Manual(Default::default())))
            .unwrap();
        assert!(matches!(
            Pacer::<()>::tick(&mut p, 500, dt, &rx),
            Tick::Request((0, _))
        ));
        drop(tx);
        assert!(matches!(
            Pacer::<()>::tick(&mut p, 501, dt, &rx),
            Tick::Closed
        ));
    }
}
