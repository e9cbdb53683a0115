//! Telemetry schedules: the default one every link gets, and one per link that asked for
//! rates of its own (SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM apply to the link they
//! arrived on, as ArduPilot's per-channel `SRx_*` rates do).

use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::REQUEST_DATA_STREAM_DATA;

use super::messages::{interval_of, STREAMS};
use crate::link::wire::routes::LinkId;
use crate::link::wire::transport::Dest;

/// The shortest interval any stream may be set to (500 Hz; the physics runs at 1 kHz).
pub const MIN_INTERVAL: Duration = Duration::from_millis(2);

/// The shortest interval of HEARTBEAT (10 Hz); it cannot be slower than 1 Hz or off either.
pub const MIN_HEARTBEAT_INTERVAL: Duration = Duration::from_millis(100);

/// The offset between the first emissions of consecutive default streams.
pub const STAGGER: Duration = Duration::from_millis(7);

/// One telemetry stream.
#[derive(Debug, Clone, Copy)]
struct Stream {
    id: u32,
    default: Option<Duration>,
    interval: Option<Duration>,
    next: Instant,
    /// Whether it has been sent since its schedule last changed (lateness is measured after).
    emitted: bool,
}

/// A stream that is due: its message id, who it is for, and (once sent before under its
/// current rate) how late it is.
#[derive(Debug, Clone)]
pub struct Due {
    /// Message id.
    pub id: u32,
    /// Everyone but the links with their own schedule, or one link.
    pub to: Dest,
    /// Lateness relative to its schedule, when it is measured.
    pub late: Option<Duration>,
    /// Its interval (the order within one instant: fastest first).
    pub interval: Duration,
}

/// Every schedule of one vehicle.
#[derive(Debug, Clone)]
pub struct Schedules {
    default: Vec<Stream>,
    links: Vec<(LinkId, Vec<Stream>)>,
    /// The links that have a schedule of their own (they skip the default one).
    custom: Arc<[LinkId]>,
    /// When the next stream of any schedule is due, kept up to date by every change (a fleet
    /// asks it of every vehicle after every event).
    earliest: Option<Instant>,
}

impl Schedules {
    /// The default schedule (the rates of [`STREAMS`]): HEARTBEAT due at `now`, the others
    /// [`STAGGER`] apart in their order (modulo their interval), so that the streams of one
    /// vehicle do not all fall due at the same instant (a client reading a burst of them would
    /// see the message after it late by their parsing time).
    pub fn new(now: Instant) -> Schedules {
        let default = STREAMS
            .iter()
            .enumerate()
            .map(|(i, (id, _, hz))| {
                let interval = interval_of(*hz);
                let phase = interval.map_or(Duration::ZERO, |iv| {
                    Duration::from_nanos(
                        (i as u64 * STAGGER.as_nanos() as u64) % iv.as_nanos().max(1) as u64,
                    )
                });
                Stream {
                    id: *id,
                    default: interval,
                    interval,
                    next: now + phase,
                    emitted: false,
                }
            })
            .collect();
        let mut s = Schedules {
            default,
            links: Vec::new(),
            custom: Arc::from(Vec::new()),
            earliest: None,
        };
        s.recompute();
        s
    }

    /// Recomputes [`Schedules::earliest`].
    fn recompute(&mut self) {
        self.earliest = self
            .default
            .iter()
            .chain(self.links.iter().flat_map(|(_, s)| s.iter()))
            .filter(|s| s.interval.is_some())
            .map(|s| s.next)
            .min();
    }

    /// Links with a schedule of their own.
    pub fn custom(&self) -> Arc<[LinkId]> {
        self.custom.clone()
    }

    /// The streams due at `now` (those `keep` accepts), each rescheduled; the fastest first, so
    /// that a high-rate stream leads any burst it shares and keeps its spacing.
    pub fn due(&mut self, now: Instant, keep: impl Fn(u32) -> bool) -> Vec<Due> {
        let mut out = Vec::new();
        self.due_into(now, keep, true, &mut out);
        out
    }

    /// The links with a schedule of their own (borrowed).
    pub fn custom_links(&self) -> &[LinkId] {
        &self.custom
    }

    /// [`Schedules::due`] into `out` (cleared first), so that a caller can reuse one vector;
    /// with `default_heard` false (no open link takes the default schedule) the default
    /// schedule's streams move on in time but none is returned.
    pub fn due_into(
        &mut self,
        now: Instant,
        keep: impl Fn(u32) -> bool,
        default_heard: bool,
        out: &mut Vec<Due>,
    ) {
        out.clear();
        let all = Dest::All {
            except: self.custom.clone(),
        };
        let keep_default = |id| default_heard && keep(id);
        let mut earliest = take_due(&mut self.default, now, &keep_default, &all, out);
        for (link, streams) in self.links.iter_mut() {
            let e = take_due(streams, now, &keep, &Dest::Link(*link), out);
            earliest = match (earliest, e) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        self.earliest = earliest;
        out.sort_by_key(|d| d.interval);
    }

    /// When the next stream of any schedule is due (`None` if all are off).
    pub fn next_due(&self) -> Option<Instant> {
        self.earliest
    }

    /// REQUEST_DATA_STREAM (the legacy way, still sent by MAVProxy and QGroundControl): every
    /// stream of the group at the requested rate for `link`, or off.
    pub fn request_data_stream(
        &mut self,
        link: LinkId,
        r: &REQUEST_DATA_STREAM_DATA,
        now: Instant,
    ) {
        let iv = (r.start_stop != 0 && r.req_message_rate != 0)
            .then(|| Some(Duration::from_secs_f64(1.0 / r.req_message_rate as f64)));
        for id in super::messages::stream_group(r.req_stream_id) {
            self.set(Some(link), *id, iv, now);
        }
    }

    /// Sets the interval of stream `id` for `link` (the default schedule for `None`): `None` =
    /// off, `Some(None)` = its default, `Some(Some(d))` = `d`, no shorter than
    /// [`MIN_INTERVAL`] ([`MIN_HEARTBEAT_INTERVAL`] for HEARTBEAT), first due one interval after
    /// `now`. False if unknown.
    pub fn set(
        &mut self,
        link: Option<LinkId>,
        id: u32,
        iv: Option<Option<Duration>>,
        now: Instant,
    ) -> bool {
        if !self.default.iter().any(|s| s.id == id) {
            return false;
        }
        let streams = match link {
            None => &mut self.default,
            Some(l) => self.link_mut(l),
        };
        let Some(st) = streams.iter_mut().find(|s| s.id == id) else {
            return false;
        };
        let floor = if id == 0 {
            MIN_HEARTBEAT_INTERVAL
        } else {
            MIN_INTERVAL
        };
        st.interval = match iv {
            None => None,
            Some(None) => st.default,
            Some(Some(d)) => Some(d.max(floor)),
        };
        st.next = now
            .checked_add(st.interval.unwrap_or_default())
            .unwrap_or(now);
        st.emitted = false;
        self.recompute();
        true
    }

    /// The interval of stream `id` for `link` in µs (−1 off, 0 unknown).
    pub fn interval_us(&self, link: Option<LinkId>, id: u32) -> i32 {
        let streams = link
            .and_then(|l| self.links.iter().find(|(k, _)| *k == l))
            .map_or(&self.default, |(_, s)| s);
        match streams.iter().find(|s| s.id == id) {
            None => 0,
            Some(s) => s.interval.map(|d| d.as_micros() as i32).unwrap_or(-1),
        }
    }

    /// Drops the schedules of links `open` says are closed.
    pub fn forget_closed(&mut self, open: impl Fn(LinkId) -> bool) {
        let before = self.links.len();
        self.links.retain(|(l, _)| open(*l));
        if self.links.len() != before {
            self.custom = self.links.iter().map(|(l, _)| *l).collect();
            self.recompute();
        }
    }

    /// Link `l`'s schedule, a copy of the default one the first time.
    fn link_mut(&mut self, l: LinkId) -> &mut Vec<Stream> {
        let k = match self.links.iter().position(|(k, _)| *k == l) {
            Some(k) => k,
            None => {
                self.links.push((l, self.default.clone()));
                self.custom = self.links.iter().map(|(l, _)| *l).collect();
                self.links.len() - 1
            }
        };
        &mut self.links[k].1
    }
}

/// Moves the due streams of `streams` to `out`, for `to`, rescheduling them; returns when the
/// next of them is due (`None` if all are off).
fn take_due(
    streams: &mut [Stream],
    now: Instant,
    keep: &impl Fn(u32) -> bool,
    to: &Dest,
    out: &mut Vec<Due>,
) -> Option<Instant> {
    let mut earliest: Option<Instant> = None;
    for st in streams.iter_mut() {
        let Some(iv) = st.interval else { continue };
        if now >= st.next {
            // A stream held back (a frozen vehicle's state) still moves on to its next time,
            // so that the schedule's next due time is never left in the past.
            if keep(st.id) {
                let late = st.emitted.then(|| now.duration_since(st.next));
                out.push(Due {
                    id: st.id,
                    to: to.clone(),
                    late,
                    interval: iv,
                });
            }
            let far = now + Duration::from_secs(3600);
            let mut next = st.next.checked_add(iv).unwrap_or(far);
            if next <= now {
                next = now.checked_add(iv).unwrap_or(far);
            }
            st.next = next;
            st.emitted = true;
        }
        earliest = Some(earliest.map_or(st.next, |e| e.min(st.next)));
    }
    earliest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(due: &[Due], id: u32, to: &Dest) -> usize {
        due.iter().filter(|d| d.id == id && &d.to == to).count()
    }

    #[test]
    fn a_link_s_rates_are_its_own_and_floored() {
        let t0 = Instant::now();
        let mut s = Schedules::new(t0);
        assert!(s.set(Some(7), 30, Some(Some(Duration::from_micros(1))), t0));
        assert_eq!(s.interval_us(Some(7), 30), 2000, "floored at 2 ms");
        assert_eq!(s.interval_us(None, 30), 100_000, "the default is untouched");
        assert_eq!(s.interval_us(Some(8), 30), 100_000, "so is another link's");
        assert!(s.set(Some(7), 0, Some(Some(Duration::from_millis(1))), t0));
        assert_eq!(s.interval_us(Some(7), 0), 100_000, "heartbeat floor");
        assert!(!s.set(Some(7), 9999, None, t0), "unknown stream");
        // Over one second link 7 gets ~500 ATTITUDE and the others the default 10.
        let (mut mine, mut all) = (0, 0);
        let everyone = Dest::All {
            except: Arc::from(vec![7]),
        };
        for ms in 0..1000 {
            let due = s.due(t0 + Duration::from_millis(ms + 10), |_| true);
            mine += count(&due, 30, &Dest::Link(7));
            all += count(&due, 30, &everyone);
        }
        assert!((499..=502).contains(&mine), "link 7: {mine}");
        assert!((10..=11).contains(&all), "everyone else: {all}");
        s.forget_closed(|l| l != 7);
        assert!(s.custom().is_empty());
    }

    #[test]
    fn default_streams_start_staggered_and_the_fastest_leads_a_burst() {
        let t0 = Instant::now();
        let mut s = Schedules::new(t0);
        // At the start only HEARTBEAT is due; the others follow at their offsets.
        let first: Vec<u32> = s.due(t0, |_| true).iter().map(|d| d.id).collect();
        assert_eq!(first, vec![0]);
        let mut firsts = Vec::new();
        for ms in 1..=200 {
            let now = t0 + Duration::from_millis(ms);
            for d in s.due(now, |_| true) {
                if !firsts.iter().any(|(id, _)| *id == d.id) {
                    firsts.push((d.id, ms));
                }
            }
        }
        let mut at: Vec<u64> = firsts.iter().map(|(_, ms)| *ms).collect();
        at.dedup();
        assert!(
            at.len() >= 15,
            "first emissions spread over {} instants",
            at.len()
        );
        // Link 7 at 500 Hz ATTITUDE: whenever its ATTITUDE shares an instant, it comes first.
        let mut s = Schedules::new(t0);
        assert!(s.set(Some(7), 30, Some(Some(Duration::from_millis(2))), t0));
        let mut shared = 0;
        for ms in 1..=2000 {
            let due: Vec<u32> = s
                .due(t0 + Duration::from_millis(ms), |_| true)
                .iter()
                .filter(|d| d.to == Dest::Link(7))
                .map(|d| d.id)
                .collect();
            if due.len() > 1 && due.contains(&30) {
                shared += 1;
                assert_eq!(due[0], 30, "at {ms} ms: {due:?}");
            }
        }
        assert!(shared > 0, "some instants are shared");
    }

    #[test]
    fn streams_held_back_still_move_on() {
        let t0 = Instant::now();
        let mut s = Schedules::new(t0);
        let later = t0 + Duration::from_millis(500);
        // Only HEARTBEAT may go (as for a vehicle whose state is no longer finite).
        let sent: Vec<u32> = s.due(later, |id| id == 0).iter().map(|d| d.id).collect();
        assert_eq!(sent, vec![0]);
        let next = s.next_due().expect("streams on");
        assert!(next > later, "the next due time is not left in the past");
    }

    #[test]
    fn an_unheard_default_schedule_moves_on_and_a_link_s_own_still_goes() {
        let t0 = Instant::now();
        let mut s = Schedules::new(t0);
        assert!(s.set(Some(7), 30, Some(Some(Duration::from_millis(20))), t0));
        let mut out = Vec::new();
        let (mut link, mut default) = (0, 0);
        for ms in 0..1000 {
            let now = t0 + Duration::from_millis(ms);
            s.due_into(now, |_| true, false, &mut out);
            for d in &out {
                match d.to {
                    Dest::Link(7) => link += 1,
                    _ => default += 1,
                }
            }
            assert!(
                s.next_due().is_some_and(|t| t > now),
                "nothing left in the past"
            );
        }
        assert_eq!(default, 0, "nobody takes the default schedule");
        assert!(link >= 90, "link 7's own schedule goes on ({link})");
        // Heard again, the default schedule goes on from where its times are.
        let now = t0 + Duration::from_millis(1000);
        s.due_into(now, |_| true, true, &mut out);
        s.due_into(now + Duration::from_millis(100), |_| true, true, &mut out);
        assert!(out.iter().any(|d| matches!(d.to, Dest::All { .. })));
    }
}
