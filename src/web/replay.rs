//! Recorded telemetry for the replay view: the CSVs `coaxsim replay` writes (`telemetry.csv`,
//! or a swarm's `vehicle_NNN.csv`), as columns of JSON the page plays back.

use std::path::{Path, PathBuf};

use crate::record::csv::HEADER;

/// Why a recording cannot be shown.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The directory or file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// What.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// No telemetry CSV in the directory.
    #[error("{0}: no telemetry.csv or vehicle_NNN.csv (write one with `coaxsim replay SCENARIO --out DIR`)")]
    Empty(String),
    /// A CSV that is not coaxsim telemetry.
    #[error("{path} line {line}: {reason}")]
    Format {
        /// File.
        path: String,
        /// Line, from 1.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

/// The CSVs to show from `path` (a CSV, or a directory of them), each with its vehicle's id.
pub fn files(path: &Path) -> Result<Vec<(u16, PathBuf)>, ReplayError> {
    let io = |source| ReplayError::Io {
        path: path.display().to_string(),
        source,
    };
    if path.is_file() {
        return Ok(vec![(1, path.to_path_buf())]);
    }
    let single = path.join("telemetry.csv");
    if single.is_file() {
        return Ok(vec![(1, single)]);
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(path).map_err(io)? {
        let p = e.map_err(io)?.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if let Some(k) = name
            .strip_prefix("vehicle_")
            .and_then(|n| n.strip_suffix(".csv"))
            .and_then(|n| n.parse::<u16>().ok())
        {
            out.push((k + 1, p));
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(ReplayError::Empty(path.display().to_string()));
    }
    Ok(out)
}

/// Columns a model may lack (the planar model has no battery): all zero in its CSV, they are
/// sent as `null`, and the page shows them as absent rather than as 0 V.
const MAY_BE_ABSENT: [&str; 3] = ["batt_voltage", "batt_current", "batt_remaining"];

/// One telemetry CSV as the page's JSON object for vehicle `id`: one array per column (`mode`
/// as strings, the rest as numbers, an absent quantity as `null`).
fn vehicle_json(file: &Path, id: u16) -> Result<serde_json::Value, ReplayError> {
    let cols: Vec<&str> = HEADER.split(',').collect();
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|source| ReplayError::Io {
        path: name.clone(),
        source,
    })?;
    let bad = |line: usize, reason: String| ReplayError::Format {
        path: name.clone(),
        line,
        reason,
    };
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(bad(1, "not a coaxsim telemetry header".into()));
    }
    let mut nums: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    let mut modes: Vec<String> = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != cols.len() {
            let reason = format!("{} fields, expected {}", fields.len(), cols.len());
            return Err(bad(k + 2, reason));
        }
        for (j, f) in fields.iter().enumerate() {
            if cols[j] == "mode" {
                modes.push(f.to_string());
            } else {
                let x: f64 = f.parse().map_err(|_| {
                    bad(
                        k + 2,
                        format!("`{f}` in column {} is not a number", cols[j]),
                    )
                })?;
                // JSON has no NaN: a non-finite sample shows as 0.
                nums[j].push(if x.is_finite() { x } else { 0.0 });
            }
        }
    }
    let mut v = serde_json::Map::new();
    v.insert("id".into(), id.into());
    for (j, c) in cols.iter().enumerate() {
        let col = if *c == "mode" {
            serde_json::json!(modes)
        } else if MAY_BE_ABSENT.contains(c) && nums[j].iter().all(|x| *x == 0.0) {
            serde_json::Value::Null
        } else {
            serde_json::json!(nums[j])
        };
        v.insert(c.to_string(), col);
    }
    Ok(serde_json::Value::Object(v))
}

/// The recording at `path` as the page's JSON: `{name, vehicles: [{id, t: [...], north: [...],
/// ...}], compare}`, one array per CSV column; `compare` is the flight as recorded
/// (`recorded.csv`, written beside a changed replay of a recorded flight), or `null`.
pub fn load(path: &Path) -> Result<String, ReplayError> {
    let mut vehicles = Vec::new();
    for (id, file) in files(path)? {
        vehicles.push(vehicle_json(&file, id)?);
    }
    let recorded = path.join("recorded.csv");
    let compare = if path.is_dir() && recorded.is_file() {
        vehicle_json(&recorded, 1)?
    } else {
        serde_json::Value::Null
    };
    let name = path.display().to_string();
    Ok(serde_json::json!({"name": name, "vehicles": vehicles, "compare": compare}).to_string())
}
