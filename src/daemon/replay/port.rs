//! The physics of a replay, as the protocols reach it ([`ScriptedPort`]): the daemon's own
//! fleet world ([`Crafts`]) stepped only as far as the record says, each request applied at
//! the step the live physics applied it, each status read answered with the state after the
//! step the live protocol read. What departs from the record is noted, not fatal.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};

use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver};

use crate::sim::craft::Craft;
use crate::sim::flight::FlightEvent;
use crate::sim::journal::{Note, ScriptedPort};
use crate::sim::port::{Fleet, Request, Status};
use crate::sim::stepper::{status_of, Crafts};
use crate::sim::stepping::{Measured, World};

/// What the record says the physics did, in order.
#[derive(Debug, Default, Clone)]
pub struct Script {
    /// Each request sent: its vehicle, and the request itself if no frame makes it.
    pub sent: VecDeque<(usize, Option<Note>)>,
    /// The step each request (in the same order) took effect at, and its vehicle.
    pub applied: VecDeque<(usize, u64)>,
    /// The step and the count of requests applied of each status read.
    pub reads: VecDeque<Pos>,
    /// The step each flight event was emitted in, in order.
    pub emitted: VecDeque<u64>,
    /// The step the physics stopped at.
    pub end: Option<u64>,
    /// The furthest the replay steps (the end, or a bound from the record's duration): a
    /// step past it in a damaged record is noted, not flown to.
    pub limit: u64,
}

/// Where the physics is: steps taken, and requests applied (a status of one step may be
/// published before and after a request of that step).
pub type Pos = (u64, u64);

/// Watches the replayed world after every step.
pub type Observer = Box<dyn FnMut(&[Craft]) + Send>;

struct Inner {
    world: Crafts,
    events_rx: UnboundedReceiver<(usize, FlightEvent)>,
    events: VecDeque<(usize, FlightEvent)>,
    script: Script,
    /// Requests the replayed protocols made that have not taken effect yet.
    pending: VecDeque<(usize, Request)>,
    /// Requests made, and of them applied.
    made: u64,
    taken: u64,
    /// The fleet at each position a read still to come asks for, once the world is past it.
    kept: VecDeque<(Pos, Fleet)>,
    observer: Observer,
    /// The first departures from the record.
    problems: Vec<String>,
}

/// The replay's physics.
pub struct ReplayPort {
    inner: Mutex<Inner>,
}

const MAX_PROBLEMS: usize = 20;

impl Inner {
    fn problem(&mut self, p: String) {
        if self.problems.len() < MAX_PROBLEMS {
            self.problems.push(p);
        }
    }

    fn fleet_now(&self) -> Fleet {
        self.world.fleet(&Measured::default())
    }

    fn pos(&self) -> Pos {
        (self.world.steps(), self.world.applied())
    }

    /// Applies the requests due at the current step, in the record's order, as far as they
    /// are available (a protocol's request not made yet waits), until `upto` are applied.
    fn apply_due(&mut self, upto: Option<u64>) {
        let now = self.world.steps();
        while let Some(&(vehicle, step)) = self.script.applied.front() {
            if step > now || upto.is_some_and(|n| self.world.applied() >= n) {
                break;
            }
            let note = self.script.sent.front().and_then(|s| s.1);
            let r = match note {
                Some(n) => n.request(),
                None => match self.pending.front() {
                    Some((v, _)) if *v == vehicle => self.pending.pop_front().map(|p| p.1),
                    Some((v, _)) => {
                        let v = *v;
                        self.problem(format!("step {now}: the record applies a request to vehicle {vehicle}, the replay made one for vehicle {v}"));
                        self.pending.pop_front().map(|p| p.1)
                    }
                    None => break,
                },
            };
            self.script.applied.pop_front();
            self.script.sent.pop_front();
            if note.is_none() {
                self.taken += 1;
            }
            if step < now {
                self.problem(format!("a request the record applies at step {step} was made by the replay only at step {now}"));
            }
            match r {
                Some(r) => self.world.handle(vehicle, r),
                // A request this build cannot make again (a mode it lacks): counted, as the
                // live physics counted it, on no vehicle.
                None => self
                    .world
                    .handle(usize::MAX, Request::Manual(Default::default())),
            }
            self.keep();
        }
    }

    /// One step, keeping the state a later read will ask for.
    fn step(&mut self) {
        self.apply_due(None);
        if let Some(&(_, s)) = self.script.applied.front() {
            if s <= self.world.steps() {
                self.problem(format!(
                    "step {s}: the record applies a request the replay never made"
                ));
                self.script.applied.pop_front();
                self.script.sent.pop_front();
            }
        }
        self.world.step();
        while let Ok(e) = self.events_rx.try_recv() {
            self.events.push_back(e);
        }
        (self.observer)(self.world.crafts());
        self.keep();
    }

    /// Keeps the fleet now if a read still to come asks for this position (reads come in the
    /// order of their positions: the live watch only moves forward).
    fn keep(&mut self) {
        let at = self.pos();
        let mut reads = self.script.reads.iter().take_while(|&&r| r <= at);
        if reads.any(|&r| r == at) && self.kept.back().is_none_or(|k| k.0 != at) {
            let f = self.fleet_now();
            self.kept.push_back((at, f));
        }
    }

    fn advance_to(&mut self, step: u64) {
        if step > self.script.limit {
            let limit = self.script.limit;
            self.problem(format!(
                "the record asks for step {step}, past its end ({limit})"
            ));
        }
        while self.world.steps() < step.min(self.script.limit) {
            self.step();
        }
    }

    /// The fleet as the live protocol read it next.
    fn read(&mut self) -> Fleet {
        let Some(r) = self.script.reads.front().copied() else {
            return self.fleet_now(); // the record ended: the state now
        };
        self.advance_to(r.0);
        if self.world.steps() == r.0 && self.world.applied() < r.1 {
            self.apply_due(Some(r.1));
        }
        self.script.reads.pop_front();
        while self.kept.front().is_some_and(|k| k.0 < r) {
            self.kept.pop_front();
        }
        if self.pos() == r {
            return self.fleet_now();
        }
        match self.kept.front() {
            Some((k, f)) if *k == r => f.clone(),
            _ => {
                let now = self.pos();
                self.problem(format!(
                    "the record reads the status at step {} after {} requests; the replay is at step {} after {}",
                    r.0, r.1, now.0, now.1
                ));
                self.fleet_now()
            }
        }
    }
}

impl ReplayPort {
    /// The fleet `crafts` stepped as `script` says, watched by `observer` after every step.
    pub fn new(params: Vec<crate::model::Params>, script: Script, observer: Observer) -> Self {
        let (tx, events_rx) = unbounded_channel();
        let world = Crafts::new(params, tx, None);
        let mut inner = Inner {
            world,
            events_rx,
            events: VecDeque::new(),
            script,
            pending: VecDeque::new(),
            made: 0,
            taken: 0,
            kept: VecDeque::new(),
            observer,
            problems: Vec::new(),
        };
        inner.keep();
        ReplayPort {
            inner: Mutex::new(inner),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Changes the crafts before the first step (another controller's gains).
    pub fn with_crafts(&self, f: impl FnOnce(&mut [Craft])) {
        f(self.lock().world.crafts_mut());
    }

    /// The next flight event, which the record says vehicle `vehicle` reported as `what`
    /// (stepping on to the step the record says it was emitted in).
    pub fn event(&self, vehicle: usize, what: &str) -> Option<FlightEvent> {
        let mut g = self.lock();
        if let Some(s) = g.script.emitted.pop_front() {
            g.advance_to(s);
        }
        let Some((v, e)) = g.events.pop_front() else {
            g.problem(format!("the record hands on a flight event of vehicle {vehicle} ({what}) that the replay did not have"));
            return None;
        };
        let seen = format!("{e:?}");
        if v != vehicle || seen != what {
            g.problem(format!(
                "flight event: recorded {what} (vehicle {vehicle}), replayed {seen} (vehicle {v})"
            ));
        }
        Some(e)
    }

    /// Steps on to where the record ends (its physics' last step, or its last request or
    /// read), applying what is due.
    pub fn finish(&self) {
        let mut g = self.lock();
        let last = g
            .script
            .end
            .or_else(|| {
                let a = g.script.applied.back().map(|a| a.1);
                a.max(g.script.reads.back().map(|r| r.0))
            })
            .unwrap_or(0);
        g.advance_to(last);
        g.apply_due(None);
        if g.script.end.is_none() {
            return; // cut short: what became of the last requests is not known
        }
        if !g.pending.is_empty() || !g.script.applied.is_empty() {
            let (p, a) = (g.pending.len(), g.script.applied.len());
            g.problem(format!(
                "at the end: {p} request(s) the replay made were never applied in the record, {a} applied in the record were never made"
            ));
        }
    }

    /// Steps taken, the departures from the record noted, the requests made.
    pub fn outcome(&self) -> (u64, Vec<String>, u64) {
        let g = self.lock();
        (g.world.steps(), g.problems.clone(), g.made)
    }

    /// The crafts now.
    pub fn crafts<R>(&self, f: impl FnOnce(&[Craft]) -> R) -> R {
        f(self.lock().world.crafts())
    }
}

impl ScriptedPort for ReplayPort {
    fn status(&self, index: usize) -> Status {
        let mut g = self.lock();
        let f = g.read();
        f.get(index)
            .copied()
            .unwrap_or_else(|| status_of(&g.world.crafts()[0], 0.0, 0))
    }

    fn fleet(&self) -> Fleet {
        self.lock().read()
    }

    fn send(&self, index: usize, r: Request, wait: bool) {
        let mut g = self.lock();
        g.pending.push_back((index, r));
        g.made += 1;
        if !wait {
            return;
        }
        let n = g.made;
        loop {
            g.apply_due(None);
            if g.taken >= n {
                return;
            }
            if g.script.applied.is_empty() || g.world.steps() >= g.script.limit {
                g.problem("the replay waits on a request the record never applied".to_string());
                g.pending.pop_back(); // its verdict is dropped: the asker sees FAILED
                g.made -= 1;
                return;
            }
            g.step();
        }
    }
}

/// A shared port, for the protocols and the driver.
pub type Shared = Arc<ReplayPort>;
