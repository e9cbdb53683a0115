//! Figures of merit of a run: step-response rise and settling times, overshoot, tilt, input
//! ranges and ground contact after lift-off.

use serde::Serialize;

use super::run::Row;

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
    /// Smallest and largest thrust after t = 0, N.
    pub thrust_range_n: [f64; 2],
    /// Largest gimbal deflection, degrees.
    pub max_gimbal_deg: f64,
    /// Touched the ground again after first lifting off (altitude ≥ 0.05 m).
    pub touched_ground_after_liftoff: bool,
    /// Lowest altitude after lift-off, m.
    pub min_altitude_after_liftoff_m: Option<f64>,
    /// Final position, NED, m.
    pub final_position_ned: [f64; 3],
    /// North step response (when the setpoint moved North).
    pub north: Option<StepResponse>,
    /// Up step response (when the setpoint moved vertically).
    pub up: Option<StepResponse>,
}

/// Step response of `series` (time, value) toward `to` from `from`, with the step at `t0`.
pub fn step_response(series: &[(f64, f64)], t0: f64, from: f64, to: f64) -> Option<StepResponse> {
    let step = to - from;
    if step.abs() < 1e-6 {
        return None;
    }
    let frac = |v: f64| (v - from) / step;
    let after: Vec<&(f64, f64)> = series.iter().filter(|(t, _)| *t >= t0).collect();
    let t10 = after.iter().find(|(_, v)| frac(*v) >= 0.1).map(|(t, _)| *t);
    let t90 = after.iter().find(|(_, v)| frac(*v) >= 0.9).map(|(t, _)| *t);
    let band = 0.02 * step.abs();
    let last_out = after.iter().rposition(|(_, v)| (v - to).abs() > band);
    let settling = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].0 - t0),
        Some(_) => None,
    };
    let overshoot = after
        .iter()
        .map(|(_, v)| (frac(*v) - 1.0) * 100.0)
        .fold(0.0, f64::max);
    Some(StepResponse {
        from,
        to,
        final_value: after.last().map(|x| x.1).unwrap_or(from),
        rise_time_s: t10.zip(t90).map(|(a, b)| b - a),
        settling_time_s: settling,
        overshoot_pct: overshoot,
    })
}

/// Computes the metrics of `rows`; `target` is the last setpoint (NED) set at `t0`.
pub fn metrics(rows: &[Row], t0: f64, target: [f64; 3]) -> Metrics {
    let mut max_tilt: f64 = 0.0;
    let mut thr = [f64::INFINITY, f64::NEG_INFINITY];
    let mut gim: f64 = 0.0;
    let mut lifted = false;
    let mut touched = false;
    let mut min_alt: Option<f64> = None;
    for r in rows {
        let s = &r.snap;
        let tilt = (s.euler[0].cos() * s.euler[1].cos())
            .clamp(-1.0, 1.0)
            .acos();
        max_tilt = max_tilt.max(tilt.to_degrees());
        if s.t > 0.0 {
            // The row at t = 0 precedes the first command, so it says nothing about the inputs.
            thr = [thr[0].min(s.thrust), thr[1].max(s.thrust)];
            gim = gim.max(s.gimbal[0].abs().max(s.gimbal[1].abs()).to_degrees());
        }
        let alt = -s.pos_n[2];
        if alt >= 0.05 {
            lifted = true;
        }
        if lifted {
            min_alt = Some(min_alt.map_or(alt, |m: f64| m.min(alt)));
            if alt <= 1e-9 {
                touched = true;
            }
        }
    }
    let first = rows.first().map(|r| r.snap).unwrap_or_default();
    let last = rows.last().map(|r| r.snap).unwrap_or_default();
    let at_t0 = rows
        .iter()
        .find(|r| r.snap.t >= t0)
        .map(|r| r.snap)
        .unwrap_or(first);
    let north: Vec<(f64, f64)> = rows.iter().map(|r| (r.snap.t, r.snap.pos_n[0])).collect();
    let up: Vec<(f64, f64)> = rows.iter().map(|r| (r.snap.t, -r.snap.pos_n[2])).collect();
    Metrics {
        max_tilt_deg: max_tilt,
        thrust_range_n: thr,
        max_gimbal_deg: gim,
        touched_ground_after_liftoff: touched,
        min_altitude_after_liftoff_m: min_alt,
        final_position_ned: last.pos_n,
        north: step_response(&north, t0, at_t0.pos_n[0], target[0]),
        up: step_response(&up, t0, -at_t0.pos_n[2], -target[2]),
    }
}
