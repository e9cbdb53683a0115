//! Which vehicles the event loop visits: on a telemetry tick, only those with something due
//! (each vehicle's next due time is kept here, so a tick of a 5,000-vehicle fleet neither asks
//! every protocol when it is due nor ticks those with nothing to send); after any event, only
//! those that may have queued frames.
//!
//! The rule that keeps it right: whoever changes a vehicle's protocol tells [`Visits`] its new
//! due time ([`Visits::set_due`]) and that it may have frames ([`Visits::touch`]). A due time
//! kept too early only costs a tick with nothing to do; one kept too late would hold telemetry
//! back, so every change is told.

use std::time::Instant;

/// The vehicles' next due times and those with frames to send.
#[derive(Debug, Clone)]
pub struct Visits {
    /// Each vehicle's next due time.
    due: Vec<Instant>,
    /// No later than the earliest of `due` (equal after a tick; earlier after a due time was
    /// moved later outside one).
    next: Instant,
    /// Vehicles that may have queued frames since the last [`Visits::take_touched`].
    touched: Vec<usize>,
    /// Every vehicle may have queued frames.
    all_touched: bool,
}

impl Visits {
    /// Vehicles first due at `due` (one time per vehicle), every one of them touched (what they
    /// queued before is sent at the first send).
    pub fn new(due: Vec<Instant>, now: Instant) -> Visits {
        let next = due.iter().copied().min().unwrap_or(now);
        Visits {
            due,
            next,
            touched: Vec::new(),
            all_touched: true,
        }
    }

    /// When the next vehicle is due (perhaps a little earlier, never later).
    pub fn next_due(&self) -> Instant {
        self.next
    }

    /// Calls `tick(i)` for every vehicle `i` due at `now`, in order; `tick` returns its next due
    /// time. Those vehicles are touched.
    pub fn tick_due(&mut self, now: Instant, mut tick: impl FnMut(usize) -> Instant) {
        let mut next: Option<Instant> = None;
        for (i, d) in self.due.iter_mut().enumerate() {
            if *d <= now {
                *d = tick(i);
                self.touched.push(i);
            }
            next = Some(next.map_or(*d, |n| n.min(*d)));
        }
        self.next = next.unwrap_or(now);
    }

    /// Vehicle `i` is next due at `at` (after an event changed its schedule).
    pub fn set_due(&mut self, i: usize, at: Instant) {
        if let Some(d) = self.due.get_mut(i) {
            *d = at;
            self.next = self.next.min(at);
        }
    }

    /// Vehicle `i` may have queued frames.
    pub fn touch(&mut self, i: usize) {
        self.touched.push(i);
    }

    /// Every vehicle may have queued frames.
    pub fn touch_all(&mut self) {
        self.all_touched = true;
    }

    /// The vehicles that may have queued frames (in the order touched, a vehicle perhaps more
    /// than once; all of them, in order, after [`Visits::touch_all`]); forgets them.
    pub fn take_touched(&mut self, out: &mut Vec<usize>) {
        out.clear();
        if self.all_touched {
            out.extend(0..self.due.len());
        } else {
            out.append(&mut self.touched);
        }
        self.touched.clear();
        self.all_touched = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_tick_visits_only_the_due_and_the_earliest_due_time_follows() {
        let t0 = Instant::now();
        let ms = |n| t0 + Duration::from_millis(n);
        let mut v = Visits::new(vec![ms(5), ms(1), ms(9)], t0);
        assert_eq!(v.next_due(), ms(1));
        let mut touched = Vec::new();
        v.take_touched(&mut touched);
        assert_eq!(touched, [0, 1, 2], "all touched at first");
        let mut seen = Vec::new();
        v.tick_due(ms(5), |i| {
            seen.push(i);
            ms(20 + i as u64)
        });
        assert_eq!(seen, [0, 1], "vehicle 2 is not due before 9 ms");
        assert_eq!(v.next_due(), ms(9));
        v.take_touched(&mut touched);
        assert_eq!(touched, [0, 1]);
        v.take_touched(&mut touched);
        assert!(touched.is_empty(), "taken once");

        // An event moves vehicle 1 earlier: the next due time follows at once.
        v.set_due(1, ms(7));
        assert_eq!(v.next_due(), ms(7));
        // Moved later: the next due time may stay early (a tick with nothing to do) ...
        v.set_due(1, ms(30));
        assert_eq!(v.next_due(), ms(7));
        let mut seen = Vec::new();
        v.tick_due(ms(7), |i| {
            seen.push(i);
            ms(40)
        });
        assert!(seen.is_empty());
        // ... and is right again after it.
        assert_eq!(v.next_due(), ms(9));

        v.touch(2);
        v.touch_all();
        v.take_touched(&mut touched);
        assert_eq!(touched, [0, 1, 2]);
        v.set_due(7, ms(0)); // no such vehicle: ignored
        assert_eq!(v.next_due(), ms(9));
    }
}
