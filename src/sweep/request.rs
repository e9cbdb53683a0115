//! What a sweep is asked for — kinds, durations, signs, controllers, a parameter varied, the
//! model, a shard — checked and laid out as its series and grid of cells. `coaxsim sweep` and
//! the Python package's `sweep` (and its Ray version) both start here, so they solve the same
//! cells.

use crate::control::gains::resolve;
use crate::control::GainSpec;
use crate::model::{ActuatorKind, Params};
use crate::sim::ModelKind;

use super::{grid, log_durations, Cell, CellResult, Kind, Search, Series, Setup};

/// A sweep's settings, as `coaxsim sweep`'s flags give them.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Hover altitude, m.
    pub altitude: f64,
    /// Disturbance kinds: force-x, force-y, torque.
    pub kinds: Vec<String>,
    /// Durations, s (None: 12 log-spaced from 0.05 to 3).
    pub durations: Option<Vec<f64>>,
    /// both, plus or minus.
    pub signs: String,
    /// Controller definitions: a preset, `knv:P1/…/P6` or `lqr:Q1/…/Q6/R1/R2`.
    pub gains: Vec<String>,
    /// `KEY=V1,V2,…`: one series per value.
    pub vary: Option<String>,
    /// Simulated time per run, s.
    pub horizon: f64,
    /// Relative bisection tolerance.
    pub tol: f64,
    /// planar or 6dof.
    pub model: String,
    /// `I/N`: only the cells k with k mod N = I.
    pub shard: Option<String>,
}

impl Default for Request {
    /// `coaxsim sweep`'s defaults.
    fn default() -> Self {
        Request {
            altitude: 7.0,
            kinds: vec!["force-x".into(), "torque".into()],
            durations: None,
            signs: "both".into(),
            gains: vec!["thesis-matlab".into()],
            vary: None,
            horizon: 30.0,
            tol: 0.01,
            model: "planar".into(),
            shard: None,
        }
    }
}

/// A sweep laid out: what to solve and how.
#[derive(Debug, Clone)]
pub struct Plan {
    /// One per controller and varied value.
    pub series: Vec<Series>,
    /// The cells to solve (this shard's).
    pub cells: Vec<Cell>,
    /// The bisection settings.
    pub search: Search,
    /// The parameters the series start from.
    pub base: Params,
}

/// The thesis's sweep settings on top of `p`: m = 0.9, ideal actuators, 18 N / 14°.
pub fn thesis_settings(mut p: Params) -> Params {
    p.vehicle.mass = 0.9;
    p.limits.thrust_max = 18.0;
    p.limits.gimbal_max_deg = 14.0;
    p.simulation.actuators = ActuatorKind::Ideal;
    p
}

/// A controller definition: a preset, `knv:P1/…/P6` or `lqr:Q1/…/Q6/R1/R2`.
pub fn gain_spec(s: &str) -> Result<GainSpec, String> {
    if let Some(g) = GainSpec::preset(s) {
        return Ok(g);
    }
    let nums = |t: &str| -> Result<Vec<f64>, String> {
        t.split('/')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|e| format!("`{x}` in `{s}`: {e}"))
            })
            .collect()
    };
    if let Some(rest) = s.strip_prefix("knv:") {
        let p = nums(rest)?;
        if p.len() != 6 {
            return Err(format!("`{s}`: knv needs 6 poles separated by /"));
        }
        return Ok(GainSpec::Knv(p));
    }
    if let Some(rest) = s.strip_prefix("lqr:") {
        let w = nums(rest)?;
        if w.len() != 8 || w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(format!(
                "`{s}`: lqr needs 8 positive weights (Q 6, R 2) separated by /"
            ));
        }
        let (q, r) = (&w[..6], &w[6..]);
        return Ok(GainSpec::Lqr(
            [q[0], q[1], q[2], q[3], q[4], q[5]],
            [r[0], r[1]],
        ));
    }
    Err(format!(
        "unknown controller `{s}` (thesis-matlab, thesis-printed, computed, knv:…, lqr:…)"
    ))
}

/// Rows in the order of the unsharded grid (series by first appearance, then kind, sign from
/// plus to minus, duration): how shards are merged back.
pub fn canonical_order(rows: &mut [CellResult]) {
    let mut order: Vec<String> = Vec::new();
    for r in rows.iter() {
        if !order.contains(&r.controller) {
            order.push(r.controller.clone());
        }
    }
    rows.sort_by(|a, b| {
        let ia = order.iter().position(|c| *c == a.controller);
        let ib = order.iter().position(|c| *c == b.controller);
        ia.cmp(&ib)
            .then(a.kind.cmp(&b.kind))
            .then(b.sign.cmp(&a.sign))
            .then(a.duration_s.total_cmp(&b.duration_s))
    });
}

impl Request {
    /// Checks the settings and lays out the series and this shard's cells on `params` (with
    /// the thesis's sweep settings on top unless `params_given`).
    pub fn plan(&self, params: Params, params_given: bool) -> Result<Plan, String> {
        if !(self.altitude.is_finite() && self.altitude > 0.1) {
            return Err("--altitude must be > 0.1 m".into());
        }
        if !(self.horizon.is_finite() && self.horizon > 2.0 && self.horizon <= 3600.0) {
            return Err("--horizon must be in (2, 3600] s".into());
        }
        if !(self.tol.is_finite() && self.tol > 1e-6 && self.tol < 0.5) {
            return Err("--tol must be in (1e-6, 0.5)".into());
        }
        let base = if params_given {
            params
        } else {
            thesis_settings(params)
        };
        let kinds: Vec<Kind> = self
            .kinds
            .iter()
            .map(|k| {
                Kind::parse(k).ok_or_else(|| format!("--kinds `{k}`: force-x, force-y or torque"))
            })
            .collect::<Result<_, _>>()?;
        let signs: Vec<f64> = match self.signs.as_str() {
            "both" => vec![1.0, -1.0],
            "plus" => vec![1.0],
            "minus" => vec![-1.0],
            s => return Err(format!("--signs `{s}`: both, plus or minus")),
        };
        let durations = self
            .durations
            .clone()
            .unwrap_or_else(|| log_durations(0.05, 3.0, 12));
        if durations
            .iter()
            .any(|d| !(d.is_finite() && *d > 0.0 && *d < self.horizon - 1.5))
        {
            return Err(
                "--durations must be > 0 and leave time to recover within the horizon".into(),
            );
        }
        let series = self.series(&base)?;
        let mut cells = grid(series.len(), &kinds, &signs, &durations);
        if let Some(sh) = &self.shard {
            let (i, n) = shard(sh)?;
            cells = cells
                .into_iter()
                .enumerate()
                .filter(|(k, _)| k % n == i)
                .map(|(_, c)| c)
                .collect();
        }
        Ok(Plan {
            series,
            cells,
            search: Search {
                rel_tol: self.tol,
                ..Search::default()
            },
            base,
        })
    }

    fn series(&self, base: &Params) -> Result<Vec<Series>, String> {
        let model = match self.model.as_str() {
            "planar" => ModelKind::Planar,
            "6dof" => ModelKind::SixDof,
            m => return Err(format!("--model `{m}`: planar or 6dof")),
        };
        let variants: Vec<(String, Params)> = match &self.vary {
            None => vec![(String::new(), base.clone())],
            Some(v) => {
                let (key, vals) = v
                    .split_once('=')
                    .ok_or_else(|| "--vary KEY=V1,V2,…".to_string())?;
                let mut out = Vec::new();
                for x in vals.split(',') {
                    let val: f64 = x
                        .trim()
                        .parse()
                        .map_err(|e| format!("--vary value `{x}`: {e}"))?;
                    let mut p = base.clone();
                    p.set(key, val)
                        .map_err(|e| format!("--vary {key}={val}: {e}"))?;
                    out.push((format!(" {key}={val}"), p));
                }
                out
            }
        };
        let mut out = Vec::new();
        for g in &self.gains {
            let spec = gain_spec(g)?;
            for (suffix, p) in &variants {
                let gain = resolve(&spec, p).map_err(|e| format!("designing `{g}`: {e}"))?;
                out.push(Series {
                    label: format!("{g}{suffix}"),
                    setup: Setup {
                        params: p.clone(),
                        model,
                        gain,
                        altitude: self.altitude,
                        horizon: self.horizon,
                    },
                });
            }
        }
        Ok(out)
    }
}

/// Parses `I/N` with 0 ≤ I < N.
pub fn shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s.split_once('/').ok_or_else(|| "--shard I/N".to_string())?;
    let i: usize = i.parse().map_err(|e| format!("--shard I: {e}"))?;
    let n: usize = n.parse().map_err(|e| format!("--shard N: {e}"))?;
    if n == 0 || i >= n {
        return Err(format!("--shard {i}/{n}: need 0 <= I < N"));
    }
    Ok((i, n))
}
