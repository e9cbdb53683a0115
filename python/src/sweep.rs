//! `coaxsim.sweep`: the disturbance-recovery envelope of `coaxsim sweep`, laid out and solved by
//! the same code, returned as the text of its `envelope.csv`; and the merge of shards.

use coaxsim::sweep::output::{from_csv, to_csv};
use coaxsim::sweep::request::{canonical_order, Request};
use coaxsim::sweep::sweep;
use pyo3::prelude::*;

use crate::convert::{self, value_error};

/// Solves the envelope (or shard `"I/N"` of it) with `coaxsim sweep`'s settings and defaults;
/// returns its `envelope.csv` text. `params` None applies the thesis's sweep settings to the
/// embedded vehicle, as the CLI does without `--params`.
#[pyfunction]
#[pyo3(signature = (kinds=None, durations=None, signs="both", gains=None, vary=None, altitude=7.0, horizon=30.0, tol=0.01, model="planar", params=None, threads=0, shard=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_csv(
    py: Python<'_>,
    kinds: Option<Vec<String>>,
    durations: Option<Vec<f64>>,
    signs: &str,
    gains: Option<Vec<String>>,
    vary: Option<String>,
    altitude: f64,
    horizon: f64,
    tol: f64,
    model: &str,
    params: Option<&Bound<'_, PyAny>>,
    threads: usize,
    shard: Option<String>,
) -> PyResult<String> {
    let defaults = Request::default();
    let request = Request {
        altitude,
        kinds: kinds.unwrap_or(defaults.kinds),
        durations,
        signs: signs.to_string(),
        gains: gains.unwrap_or(defaults.gains),
        vary,
        horizon,
        tol,
        model: model.to_string(),
        shard,
    };
    let given = params.is_some_and(|p| !p.is_none());
    let p = convert::params_as_given(params)?;
    let plan = request.plan(p, given).map_err(value_error)?;
    let rows = py.detach(|| sweep(&plan.series, &plan.cells, &plan.search, threads, &|| {}));
    Ok(to_csv(&rows))
}

/// Joins shards' `envelope.csv` texts in the order of the unsharded grid, as `coaxsim sweep
/// merge` does.
#[pyfunction]
pub fn merge_csv(texts: Vec<String>) -> PyResult<String> {
    let mut rows = Vec::new();
    for (i, t) in texts.iter().enumerate() {
        rows.extend(from_csv(t, &format!("shard {i}")).map_err(value_error)?);
    }
    canonical_order(&mut rows);
    Ok(to_csv(&rows))
}
