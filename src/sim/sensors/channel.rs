//! One sensor's output through its failure (MAVLink's `FAILURE_TYPE`): off, stuck, garbage,
//! wrong, slow, delayed by a second, intermittent.

use rand_core::RngCore;

use crate::model::sim_params::FailureKind;

/// A uniform sample in [−1, 1).
pub fn uniform<R: RngCore>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// How a failure acts on one sensor: the size of its garbage and of its wrong offset.
#[derive(Debug, Clone, Copy)]
pub struct Ranges {
    /// Garbage is uniform within ± this, per axis.
    pub garbage: f64,
    /// A wrong reading is off by this, added to every axis.
    pub wrong: [f64; 3],
}

/// A sensor's memory for its failures: the value it is stuck at, the samples it holds back.
#[derive(Debug, Clone, Default)]
pub struct Channel {
    stuck: Option<[f64; 3]>,
    last: Option<[f64; 3]>,
    count: u64,
    delayed: std::collections::VecDeque<(f64, [f64; 3])>,
}

impl Channel {
    /// The reading a sample `x` taken at `t` s gives under `kind`, or `None` when the sensor
    /// delivers nothing this time (off, a slow or intermittent gap, a delayed sample not yet
    /// due).
    pub fn pass<R: RngCore>(
        &mut self,
        kind: FailureKind,
        t: f64,
        x: [f64; 3],
        r: &Ranges,
        rng: &mut R,
    ) -> Option<[f64; 3]> {
        self.count += 1;
        if kind != FailureKind::Stuck {
            self.stuck = None;
        }
        if kind != FailureKind::Delayed {
            self.delayed.clear();
        }
        let out = match kind {
            FailureKind::Ok => Some(x),
            FailureKind::Off => None,
            FailureKind::Stuck => Some(*self.stuck.get_or_insert(self.last.unwrap_or(x))),
            FailureKind::Garbage => Some([0, 1, 2].map(|_| r.garbage * uniform(rng))),
            FailureKind::Wrong => Some([x[0] + r.wrong[0], x[1] + r.wrong[1], x[2] + r.wrong[2]]),
            FailureKind::Slow => self.count.is_multiple_of(5).then_some(x),
            FailureKind::Delayed => {
                self.delayed.push_back((t + 1.0, x));
                match self.delayed.front() {
                    Some((due, _)) if *due <= t => self.delayed.pop_front().map(|(_, v)| v),
                    _ => None,
                }
            }
            FailureKind::Intermittent => (uniform(rng) >= 0.0).then_some(x),
        };
        if out.is_some() {
            self.last = out;
        }
        out
    }
}
