//! The telemetry clock: a thread that sleeps until the protocol's next emission time with the
//! operating system's high-resolution timer and then wakes the protocol task.
//!
//! The async runtime's own timer works in whole milliseconds, so every emission it schedules is
//! late by up to a millisecond (plus wake-up), and consecutive ATTITUDE messages jitter by as
//! much. Sleeping a dedicated thread to the exact instant keeps them on schedule to the wake-up
//! latency of the machine (tens of microseconds typically).

use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

use tokio::sync::Notify;

/// Shared between the protocol task and the clock thread.
#[derive(Default)]
struct Shared {
    /// The next instant to wake the task at, and whether the clock should stop.
    state: Mutex<(Option<Instant>, bool)>,
    changed: Condvar,
    wake: Notify,
}

/// Handle held by the protocol task; stops the thread when dropped.
pub struct TickClock {
    shared: Arc<Shared>,
    armed: Option<Instant>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl TickClock {
    /// Starts the clock thread.
    pub fn start() -> std::io::Result<Self> {
        let shared = Arc::new(Shared::default());
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("telemetry-clock".into())
            .spawn(move || run(&s))?;
        Ok(TickClock {
            shared,
            armed: None,
            thread: Some(thread),
        })
    }

    /// Asks for a wake-up at `due` (replacing any earlier request).
    pub fn arm(&mut self, due: Instant) {
        if self.armed == Some(due) {
            return;
        }
        self.armed = Some(due);
        if let Ok(mut st) = self.shared.state.lock() {
            st.0 = Some(due);
        }
        self.shared.changed.notify_one();
    }

    /// Resolves when the armed instant has come.
    pub async fn ticked(&self) {
        self.shared.wake.notified().await;
    }

    /// Marks the armed instant as consumed (the task ticked), so the same instant can be armed
    /// again.
    pub fn consumed(&mut self) {
        self.armed = None;
    }
}

impl Drop for TickClock {
    fn drop(&mut self) {
        if let Ok(mut st) = self.shared.state.lock() {
            st.1 = true;
        }
        self.shared.changed.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(s: &Shared) {
    let Ok(mut st) = s.state.lock() else { return };
    loop {
        if st.1 {
            return;
        }
        match st.0 {
            None => match s.changed.wait(st) {
                Ok(g) => st = g,
                Err(_) => return,
            },
            Some(due) => {
                let now = Instant::now();
                if now >= due {
                    st.0 = None;
                    s.wake.notify_one();
                    continue;
                }
                match s.changed.wait_timeout(st, due - now) {
                    Ok((g, _)) => st = g,
                    Err(_) => return,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[tokio::test]
    async fn wakes_at_the_armed_instant_and_not_before() {
        let mut c = TickClock::start().unwrap();
        for _ in 0..5 {
            let due = Instant::now() + Duration::from_millis(5);
            c.arm(due);
            c.ticked().await;
            c.consumed();
            let now = Instant::now();
            assert!(now >= due, "woke early");
            assert!(now - due < Duration::from_millis(200), "woke far too late");
        }
    }
}
