//! When an upload asks again for an item, and when it gives up, as ArduPilot's
//! `MissionItemProtocol::update` does: the request is sent again when its item has not come
//! within the re-request time, and the upload is cancelled (MISSION_ACK
//! OPERATION_CANCELLED) only when no item at all has come for [`UPLOAD_TIMEOUT`] — however
//! many requests that took. ArduPilot waits 1 s (plus its stream slowdown) before asking
//! again; here the wait starts at that 1 s and follows the link: the round trips of answered
//! requests are smoothed as TCP smooths its own (RFC 6298, answers to repeated requests not
//! counted), and the wait is their mean plus [`DEVIATIONS`] mean deviations, kept between
//! [`MIN_REQUEST_TIMEOUT`] and [`MAX_REQUEST_TIMEOUT`]. Over a radio that loses a quarter of
//! the frames each way with 150 ± 50 ms of delay, a lost item then costs about 0.4 s, not 1 s.
//!
//! Two deviations, not TCP's four: a request sent again too early costs one duplicate item,
//! which is ignored; one sent too late costs a client more — MAVSDK gives each item five
//! events, each item it sends again and each 0.5 s it hears no request counting one, so a
//! re-request slower than 0.5 s spends two of them per lost exchange.

use std::time::{Duration, Instant};

/// The re-request time before any round trip is measured, and its upper bound (ArduPilot's
/// `wp_recv_timeout_ms`).
pub const MAX_REQUEST_TIMEOUT: Duration = Duration::from_millis(1000);
/// The shortest re-request time (a fast link still gets a quarter of a second).
pub const MIN_REQUEST_TIMEOUT: Duration = Duration::from_millis(250);
/// Mean deviations of the round trip added to its mean for the re-request time.
pub const DEVIATIONS: f64 = 2.0;
/// No item for this long cancels the upload (ArduPilot's `upload_timeout_ms`).
pub const UPLOAD_TIMEOUT: Duration = Duration::from_secs(8);

/// An upload's clock.
#[derive(Debug, Clone, Copy)]
pub struct Retry {
    /// When the current item was last asked for.
    asked: Instant,
    /// When the upload last heard an item (or began).
    heard: Instant,
    /// Whether the current item has been asked for more than once (its round trip is then
    /// ambiguous, and not measured).
    repeated: bool,
    /// Smoothed round trip and its mean deviation, s (none measured yet: `None`).
    rtt: Option<(f64, f64)>,
}

impl Retry {
    /// An upload that asked for its first item at `now`.
    pub fn new(now: Instant) -> Retry {
        Retry {
            asked: now,
            heard: now,
            repeated: false,
            rtt: None,
        }
    }

    /// The item asked for came at `now`; the next one is asked for at once.
    pub fn answered(&mut self, now: Instant) {
        if !self.repeated {
            let sample = now.saturating_duration_since(self.asked).as_secs_f64();
            self.rtt = Some(match self.rtt {
                None => (sample, sample / 2.0),
                Some((s, v)) => (
                    0.875 * s + 0.125 * sample,
                    0.75 * v + 0.25 * (s - sample).abs(),
                ),
            });
        }
        self.asked = now;
        self.heard = now;
        self.repeated = false;
    }

    /// An item came at `now` that was not the one asked for (a late or repeated one): the
    /// sender is alive (the upload is not cancelled), the request stands.
    pub fn heard_other(&mut self, now: Instant) {
        self.heard = now;
    }

    /// The current item was asked for again at `now`.
    pub fn asked_again(&mut self, now: Instant) {
        self.asked = now;
        self.repeated = true;
    }

    /// How long a request waits for its item before it is sent again.
    pub fn request_timeout(&self) -> Duration {
        match self.rtt {
            None => MAX_REQUEST_TIMEOUT,
            Some((s, v)) => Duration::from_secs_f64(s + DEVIATIONS * v)
                .clamp(MIN_REQUEST_TIMEOUT, MAX_REQUEST_TIMEOUT),
        }
    }

    /// When to ask again.
    pub fn ask_at(&self) -> Instant {
        self.asked + self.request_timeout()
    }

    /// When the upload is cancelled if nothing comes.
    pub fn cancel_at(&self) -> Instant {
        self.heard + UPLOAD_TIMEOUT
    }

    /// The next instant something is due: a request again, or the cancel.
    pub fn due(&self) -> Instant {
        self.ask_at().min(self.cancel_at())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_request_time_follows_measured_round_trips_within_its_bounds() {
        let t0 = Instant::now();
        let mut r = Retry::new(t0);
        assert_eq!(
            r.request_timeout(),
            MAX_REQUEST_TIMEOUT,
            "1 s before any round trip"
        );
        let mut t = t0;
        for _ in 0..20 {
            t += Duration::from_millis(300);
            r.answered(t);
        }
        let rto = r.request_timeout().as_secs_f64();
        assert!((0.3..0.4).contains(&rto), "a steady 300 ms link: {rto}");
        // A round trip measured on a repeated request is not counted.
        r.asked_again(t + Duration::from_millis(400));
        r.answered(t + Duration::from_secs(5));
        assert!((r.request_timeout().as_secs_f64() - rto).abs() < 1e-12);
        // A loopback link: the floor.
        for _ in 0..50 {
            t += Duration::from_millis(1);
            r.answered(t);
        }
        assert_eq!(r.request_timeout(), MIN_REQUEST_TIMEOUT);
    }
}
