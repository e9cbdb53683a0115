//! `coaxsim.replay("FLIGHT.tlog", ...)`: a recorded live flight flown again as `coaxsim replay
//! FLIGHT.tlog` does, checked against its record, and flown again changed when asked.

use coaxsim::control::GainSpec;
use coaxsim::daemon::replay::{self, Change, Row};
use coaxsim::record::csv::CsvWriter;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::value_error;
use crate::replay::columns_of;

fn csv_text(rows: &[Row]) -> Result<String, String> {
    let mut csv = CsvWriter::new(Vec::new()).map_err(|e| e.to_string())?;
    for r in rows {
        csv.row(&r.snap, r.mode).map_err(|e| e.to_string())?;
    }
    String::from_utf8(csv.finish().map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

/// Replays the flight recorded in `path` (its journal beside it). `params_path`: another
/// parameter file; `set`: parameters changed by name; `gains`: another controller's preset.
/// Returns `{"columns", "summary"}` and, when something was changed, `"recorded"`: the columns
/// of the flight as recorded (`columns` are then the changed flight's).
#[pyfunction]
#[pyo3(signature = (path, params_path=None, set=None, gains=None))]
pub fn replay_flight<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    params_path: Option<std::path::PathBuf>,
    set: Option<Vec<(String, f64)>>,
    gains: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let params = match &params_path {
        None => None,
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| value_error(format!("reading {}: {e}", p.display())))?;
            let params = coaxsim::model::Params::from_toml(&text)
                .map_err(|e| value_error(format!("{}: {e}", p.display())))?;
            Some(params)
        }
    };
    let gains = match &gains {
        None => None,
        Some(g) => Some(GainSpec::preset(g).ok_or_else(|| {
            value_error(format!(
                "gains {g:?}: expected computed, thesis-printed or thesis-matlab"
            ))
        })?),
    };
    let change = Change {
        params,
        set: set.unwrap_or_default(),
        gains,
    };
    let with = {
        let mut w: Vec<String> = params_path
            .iter()
            .map(|p| format!("params {}", p.display()))
            .collect();
        w.extend(change.set.iter().map(|(k, v)| format!("{k}={v}")));
        w.extend(change.gains.iter().map(|g| format!("gains {}", g.label())));
        w.join(", ")
    };
    let (r, text, recorded) = py
        .detach(|| {
            let r = replay::replay(&path, &change).map_err(|e| e.to_string())?;
            let shown = r.changed.as_ref().unwrap_or(&r.recorded);
            let text = csv_text(&shown.rows)?;
            let recorded = match &r.changed {
                Some(_) => Some(csv_text(&r.recorded.rows)?),
                None => None,
            };
            Ok::<_, String>((r, text, recorded))
        })
        .map_err(value_error)?;
    let shown = r.changed.as_ref().unwrap_or(&r.recorded);
    let out = PyDict::new(py);
    out.set_item("columns", columns_of(py, &text, shown.rows.len())?)?;
    if let Some(t) = recorded {
        out.set_item("recorded", columns_of(py, &t, r.recorded.rows.len())?)?;
    }
    let json = py.import("json")?;
    let summary = json.call_method1("loads", (r.summary(&with).to_string(),))?;
    out.set_item("summary", summary)?;
    Ok(out)
}
