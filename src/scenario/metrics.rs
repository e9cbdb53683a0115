//! Figures of merit of a run: step-response rise and settling times, overshoot, tilt, input
//! ranges and ground contact after lift-off.

use std::f64::consts::FRAC_PI_2;

use serde::Serialize;

use super::run::Row;
pub use crate::sim::Sample;

/// Step response of one axis.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct StepResponse {
    /// Start value, m.
    pub from: f64,
    /// Target, m.
    pub to: f64,
    /// Final value, m.
    pub final_value: f64,
    /// 10 → 90 % rise time, s (None if never reached).
    pub rise_time_s: Option<f64>,
    /// Time after the step until the value stays within 2 % of the step of the target, s.
    pub settling_time_s: Option<f64>,
    /// Largest excursion beyond the target, % of the step.
    pub overshoot_pct: f64,
}

/// Summary figures of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    /// Largest tilt from vertical, degrees.
    pub max_tilt_deg: f64,
    /// Smallest and largest thrust applied, N.
    pub thrust_range_n: [f64; 2],
    /// Largest gimbal deflection, degrees.
    pub max_gimbal_deg: f64,
    /// Touched the ground again after first lifting off (altitude ≥ 0.05 m).
    pub touched_ground_after_liftoff: bool,
    /// Lowest altitude after lift-off, m.
    pub min_altitude_after_liftoff_m: Option<f64>,
    /// When it first touched the ground again after lift-off, s.
    pub ground_contact_s: Option<f64>,
    /// Largest distance from the target from `t0` on, m.
    pub max_distance_from_target_m: f64,
    /// Distance from the target at the end, m.
    pub final_error_m: f64,
    /// Final position, NED, m.
    pub final_position_ned: [f64; 3],
    /// North step response (when the setpoint moved North).
    pub north: Option<StepResponse>,
    /// Up step response (when the setpoint moved vertically).
    pub up: Option<StepResponse>,
}

/// One axis's step response, accumulated sample by sample. The overshoot is taken from the
/// extreme value at the end (the fraction of the step is monotone in the value, and so is its
/// rounding: the same bits as the largest of the per-sample figures, without a division each).
#[derive(Debug, Clone, Copy)]
struct AxisRecorder {
    from: f64,
    to: f64,
    last: f64,
    t10: Option<f64>,
    t90: Option<f64>,
    /// Time after the step from which the value has stayed in the band (None: out now).
    settle: Option<f64>,
    /// The value farthest in the step's direction (NaN: none yet).
    extreme: f64,
}

impl AxisRecorder {
    fn new(from: f64, to: f64) -> Self {
        AxisRecorder {
            from,
            to,
            last: from,
            t10: None,
            t90: None,
            settle: Some(0.0),
            extreme: f64::NAN,
        }
    }

    /// The fraction of the step `v` has covered.
    fn frac(&self, v: f64) -> f64 {
        (v - self.from) / (self.to - self.from)
    }

    fn push(&mut self, t: f64, t0: f64, v: f64) {
        let step = self.to - self.from;
        if self.t90.is_none() {
            let frac = self.frac(v);
            if self.t10.is_none() && frac >= 0.1 {
                self.t10 = Some(t);
            }
            if frac >= 0.9 {
                self.t90 = Some(t);
            }
        }
        if (v - self.to).abs() > 0.02 * step.abs() {
            self.settle = None;
        } else if self.settle.is_none() {
            self.settle = Some(t - t0);
        }
        self.extreme = if step >= 0.0 {
            self.extreme.max(v)
        } else {
            self.extreme.min(v)
        };
        self.last = v;
    }

    /// Largest excursion beyond the target, % of the step (0 if none).
    fn overshoot(&self) -> f64 {
        0.0f64.max((self.frac(self.extreme) - 1.0) * 100.0)
    }

    fn finish(&self) -> Option<StepResponse> {
        ((self.to - self.from).abs() >= 1e-6).then_some(StepResponse {
            from: self.from,
            to: self.to,
            final_value: self.last,
            rise_time_s: self.t10.zip(self.t90).map(|(a, b)| b - a),
            settling_time_s: self.settle,
            overshoot_pct: self.overshoot(),
        })
    }
}

/// Metrics accumulated sample by sample (every step of a run, or its output rows), toward
/// `target` (NED) set at `t0`.
#[derive(Debug, Clone)]
pub struct MetricsRecorder {
    t0: f64,
    target: [f64; 3],
    /// Smallest cos(roll)·cos(pitch) seen (the largest tilt's cosine).
    min_cos_tilt: f64,
    /// |roll| and |pitch| (rad) of the sample that set `min_cos_tilt`, both below 90°.
    tilt_bound: [f64; 2],
    thr: [f64; 2],
    gim: f64,
    lifted: bool,
    touched: bool,
    min_alt: Option<f64>,
    contact: Option<f64>,
    /// Largest squared distance from the target, m².
    max_dist2: f64,
    last: Option<[f64; 3]>,
    axes: Option<[AxisRecorder; 2]>,
}

impl MetricsRecorder {
    /// A recorder for a step to `target` at `t0`.
    pub fn new(t0: f64, target: [f64; 3]) -> Self {
        MetricsRecorder {
            t0,
            target,
            min_cos_tilt: 1.0,
            tilt_bound: [-1.0; 2],
            thr: [f64::INFINITY, f64::NEG_INFINITY],
            gim: 0.0,
            lifted: false,
            touched: false,
            min_alt: None,
            contact: None,
            max_dist2: 0.0,
            last: None,
            axes: None,
        }
    }

    /// Takes one sample.
    pub fn push(&mut self, s: &Sample) {
        // The tilt is acos of this, which falls as it grows: the largest tilt is taken from the
        // smallest value at the end (the same bits as the largest of the tilts).
        // Within ±90° the cosines fall as |roll| and |pitch| grow (the library's `cos` as well:
        // no pair of neighbouring doubles of 25 million sampled there breaks the order), and
        // rounding the product keeps it: a sample tilted no more than the one that set the
        // smallest value, in either axis, cannot set a smaller one. The proptest below checks
        // the bits against every sample's.
        let (r, p) = (s.euler[0].abs(), s.euler[1].abs());
        let bound = self.tilt_bound;
        if !(r <= bound[0] && p <= bound[1]) {
            let cos_tilt = (s.euler[0].cos() * s.euler[1].cos()).clamp(-1.0, 1.0);
            if cos_tilt < self.min_cos_tilt {
                self.min_cos_tilt = cos_tilt;
                self.tilt_bound = if r < FRAC_PI_2 && p < FRAC_PI_2 {
                    [r, p]
                } else {
                    [-1.0; 2] // no bound: every sample is evaluated
                };
            }
        }
        self.thr = [self.thr[0].min(s.thrust), self.thr[1].max(s.thrust)];
        let gim = s.gimbal[0].abs().max(s.gimbal[1].abs()).to_degrees();
        self.gim = self.gim.max(gim);
        let alt = -s.pos_n[2];
        if alt >= 0.05 {
            self.lifted = true;
        }
        if self.lifted {
            self.min_alt = Some(self.min_alt.map_or(alt, |m: f64| m.min(alt)));
            if alt <= 1e-9 {
                self.touched = true;
                self.contact = self.contact.or(Some(s.t));
            }
        }
        if self.axes.is_none() && s.t >= self.t0 {
            self.axes = Some([
                AxisRecorder::new(s.pos_n[0], self.target[0]),
                AxisRecorder::new(-s.pos_n[2], -self.target[2]),
            ]);
        }
        if s.t >= self.t0 {
            self.max_dist2 = self.max_dist2.max(self.distance2(&s.pos_n));
        }
        if let Some([north, up]) = self.axes.as_mut() {
            north.push(s.t, self.t0, s.pos_n[0]);
            up.push(s.t, self.t0, -s.pos_n[2]);
        }
        self.last = Some(s.pos_n);
    }

    /// Squared distance from the target, m² (the square root is monotone and correctly rounded:
    /// the root of the largest square is the largest distance, bit for bit).
    fn distance2(&self, p: &[f64; 3]) -> f64 {
        (0..3).map(|i| (p[i] - self.target[i]).powi(2)).sum::<f64>()
    }

    /// The metrics of the samples taken.
    pub fn finish(&self) -> Metrics {
        Metrics {
            max_tilt_deg: self.min_cos_tilt.acos().to_degrees(),
            thrust_range_n: self.thr,
            max_gimbal_deg: self.gim,
            touched_ground_after_liftoff: self.touched,
            min_altitude_after_liftoff_m: self.min_alt,
            ground_contact_s: self.contact,
            max_distance_from_target_m: self.max_dist2.sqrt(),
            final_error_m: self.last.map_or(0.0, |p| self.distance2(&p).sqrt()),
            final_position_ned: self.last.unwrap_or_default(),
            north: self.axes.and_then(|a| a[0].finish()),
            up: self.axes.and_then(|a| a[1].finish()),
        }
    }
}

/// Computes the metrics of `rows`; `target` is the last setpoint (NED) set at `t0`.
pub fn metrics(rows: &[Row], t0: f64, target: [f64; 3]) -> Metrics {
    let mut m = MetricsRecorder::new(t0, target);
    for r in rows {
        m.push(&Sample::from(&r.snap));
    }
    m.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The figures that skip work, computed the plain way: every sample's tilt cosine, fraction
    /// of the step and distance.
    fn plain(samples: &[Sample], t0: f64, target: [f64; 3]) -> (f64, [f64; 2], f64, f64) {
        let min_cos = samples
            .iter()
            .map(|s| (s.euler[0].cos() * s.euler[1].cos()).clamp(-1.0, 1.0))
            .fold(1.0f64, f64::min);
        let dist = |p: &[f64; 3]| {
            (0..3)
                .map(|i| (p[i] - target[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let after: Vec<&Sample> = samples.iter().filter(|s| s.t >= t0).collect();
        let overshoot = |from: f64, to: f64, v: &dyn Fn(&Sample) -> f64| {
            after.iter().fold(0.0f64, |o, s| {
                o.max(((v(s) - from) / (to - from) - 1.0) * 100.0)
            })
        };
        let first = after[0];
        let north = overshoot(first.pos_n[0], target[0], &|s| s.pos_n[0]);
        let up = overshoot(-first.pos_n[2], -target[2], &|s| -s.pos_n[2]);
        let max_dist = after.iter().map(|s| dist(&s.pos_n)).fold(0.0, f64::max);
        let last = samples.last().map_or(0.0, |s| dist(&s.pos_n));
        (min_cos.acos().to_degrees(), [north, up], max_dist, last)
    }

    fn sample(t: f64, v: [f64; 5]) -> Sample {
        Sample {
            t,
            pos_n: [v[0], 0.1 * v[0], v[1]],
            euler: [v[2], v[3], 0.0],
            thrust: v[4],
            gimbal: [0.1 * v[2], 0.1 * v[3]],
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2_000))]
        #[test]
        fn shortcuts_give_the_bits_of_the_plain_figures(
            raw in prop::collection::vec(
                (-12.0f64..12.0, -12.0f64..2.0, -2.0f64..2.0, -3.5f64..3.5, 0.0f64..18.0),
                2..200,
            ),
            t0 in 0.0f64..0.5,
            north in -10.0f64..10.0,
            up in 1.0f64..10.0,
        ) {
            let samples: Vec<Sample> = raw
                .iter()
                .enumerate()
                .map(|(k, &(a, b, c, d, e))| sample(0.5 + 0.01 * k as f64, [a, b, c, d, e]))
                .collect();
            let target = [north, 0.0, -up];
            let mut rec = MetricsRecorder::new(t0, target);
            samples.iter().for_each(|s| rec.push(s));
            let m = rec.finish();
            let (tilt, overshoot, max_dist, last) = plain(&samples, t0, target);
            prop_assert_eq!(m.max_tilt_deg.to_bits(), tilt.to_bits());
            let got = [m.north.map_or(0.0, |a| a.overshoot_pct), m.up.map_or(0.0, |a| a.overshoot_pct)];
            if m.north.is_some() {
                prop_assert_eq!(got[0].to_bits(), overshoot[0].to_bits());
            }
            if m.up.is_some() {
                prop_assert_eq!(got[1].to_bits(), overshoot[1].to_bits());
            }
            prop_assert_eq!(m.max_distance_from_target_m.to_bits(), max_dist.to_bits());
            prop_assert_eq!(m.final_error_m.to_bits(), last.to_bits());
        }
    }
}
