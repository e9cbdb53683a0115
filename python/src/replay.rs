//! `coaxsim.replay`: a scenario replayed as `coaxsim replay` does, its CSV's columns returned
//! as numpy arrays and its summary as a dict.

use coaxsim::record::csv::CsvWriter;
use coaxsim::scenario::replay::replay_into;
use coaxsim::scenario::Scenario;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::value_error;

/// Replays a scenario: `path` a scenario file, or `toml_text` its text (the Python wrapper
/// turns a dict into it). Returns `{"columns": {name: array}, "summary": {...}}`: the columns of
/// the CLI's `telemetry.csv` (the `mode` column as a list of str) with the same numbers bit for
/// bit, and its `summary.json` without the wall-clock fields.
#[pyfunction]
#[pyo3(signature = (path=None, toml_text=None))]
pub fn replay<'py>(
    py: Python<'py>,
    path: Option<std::path::PathBuf>,
    toml_text: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = match (&path, &toml_text) {
        (Some(p), None) => Scenario::load(p).map_err(value_error)?,
        (None, Some(t)) => Scenario::parse(t, "<dict>", None).map_err(value_error)?,
        _ => {
            return Err(value_error(
                "replay: give a scenario file or a scenario dict",
            ))
        }
    };
    if sc.swarm.vehicles > 1 {
        return Err(value_error(format!(
            "replay: {} is a swarm of {} vehicles; replay swarms with `coaxsim replay`",
            sc.name, sc.swarm.vehicles
        )));
    }
    let (text, done) = py
        .detach(|| {
            let mut csv = CsvWriter::new(Vec::new()).map_err(|e| e.to_string())?;
            let done = replay_into(&sc, &mut csv, |_| {}).map_err(|e| e.to_string())?;
            let bytes = csv.finish().map_err(|e| e.to_string())?;
            Ok::<_, String>((String::from_utf8(bytes).map_err(|e| e.to_string())?, done))
        })
        .map_err(value_error)?;
    let columns = columns_of(py, &text, done.rows)?;
    let summary = serde_json::json!({
        "name": sc.name,
        "model": sc.model,
        "gains": sc.gain_label,
        "dt_s": sc.params.simulation.dt,
        "sim_time_s": done.plant.time(),
        "rows": done.rows,
        "finite": done.plant.is_finite(),
        "metrics": done.metrics,
    });
    let json = py.import("json")?;
    let summary = json.call_method1("loads", (summary.to_string(),))?;
    let out = PyDict::new(py);
    out.set_item("columns", columns)?;
    out.set_item("summary", summary)?;
    Ok(out)
}

/// The columns of a telemetry CSV `text` of `rows` rows: numpy arrays, `mode` a list of str.
pub fn columns_of<'py>(py: Python<'py>, text: &str, rows: usize) -> PyResult<Bound<'py, PyDict>> {
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); names.len()];
    let mode_at = names.iter().position(|n| *n == "mode");
    let mut modes = Vec::with_capacity(rows);
    for line in lines {
        for (j, v) in line.split(',').enumerate() {
            if Some(j) == mode_at {
                modes.push(v.to_string());
            } else if j < cols.len() {
                cols[j].push(v.parse::<f64>().map_err(|_| {
                    value_error(format!("replay: CSV value {v:?} of {}", names[j]))
                })?);
            }
        }
    }
    let columns = PyDict::new(py);
    for (j, (name, col)) in names.iter().zip(cols).enumerate() {
        if Some(j) == mode_at {
            columns.set_item(*name, modes.clone())?;
        } else {
            columns.set_item(*name, col.into_pyarray(py))?;
        }
    }
    Ok(columns)
}
