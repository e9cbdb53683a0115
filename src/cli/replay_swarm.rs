//! `coaxsim replay` of a swarm scenario: `DIR/vehicle_NNN.csv` per vehicle (the single-vehicle
//! columns, positions NED from vehicle 0's home) and `DIR/summary.json` with each vehicle's
//! final error, the closest approach between any two vehicles and the real-time factors.

use super::out::outln;
use std::fs::File;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use coaxsim::record::csv::CsvWriter;
use coaxsim::scenario::swarm::{member, min_separation, run_swarm};
use coaxsim::scenario::{Row, Scenario};
use serde_json::json;

/// One vehicle's outputs while the swarm runs.
struct Member {
    csv: CsvWriter<File>,
    times: Vec<f64>,
    track: Vec<[f64; 3]>,
    err: Option<std::io::Error>,
}

impl Member {
    fn push(&mut self, r: &Row) {
        if self.err.is_none() {
            if let Err(e) = self.csv.row(&r.snap, r.mode) {
                self.err = Some(e);
            }
        }
        self.times.push(r.snap.t);
        self.track.push(r.snap.pos_n);
    }
}

/// Runs the swarm; returns the process exit code (3 if any vehicle's state became non-finite).
pub fn run_swarm_replay(
    sc: &Scenario,
    out: &std::path::Path,
    plot: bool,
    json: bool,
) -> Result<u8> {
    if plot {
        bail!("--plot draws one vehicle; for a swarm, plot the vehicle_NNN.csv files");
    }
    let n = sc.swarm.vehicles;
    let path = |i: usize| out.join(format!("vehicle_{i:03}.csv"));
    let mut members = (0..n)
        .map(|i| {
            let p = path(i);
            let f = File::create(&p).with_context(|| format!("creating {}", p.display()))?;
            Ok(Member {
                csv: CsvWriter::new(f)?,
                times: Vec::new(),
                track: Vec::new(),
                err: None,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let start = Instant::now();
    let plants = {
        let mut sinks: Vec<_> = members
            .iter_mut()
            .map(|m| move |r: &Row| m.push(r))
            .collect();
        run_swarm(sc, &mut sinks)
    };
    let wall = start.elapsed().as_secs_f64();
    let mut vehicles = Vec::with_capacity(n);
    let mut tracks = Vec::with_capacity(n);
    let mut times = Vec::new();
    for (i, (m, plant)) in members.into_iter().zip(&plants).enumerate() {
        if let Some(e) = m.err {
            bail!("writing {}: {e}", path(i).display());
        }
        m.csv.finish()?;
        let sci = member(sc, i);
        let target = sci
            .events
            .iter()
            .filter_map(|e| e.setpoint)
            .next_back()
            .unwrap_or(sci.initial.position);
        let last = m.track.last().copied().unwrap_or(sci.initial.position);
        let err = ((last[0] - target[0]).powi(2)
            + (last[1] - target[1]).powi(2)
            + (last[2] - target[2]).powi(2))
        .sqrt();
        vehicles.push(json!({
                "vehicle": i,
                "csv": path(i).display().to_string(),
                "home_ned_m": sc.swarm.offset(i),
                "final_ned_m": last,
                "target_ned_m": target,
                "final_error_m": err,
                "finite": plant.is_finite(),
        }));
        if i == 0 {
            times = m.times;
        }
        tracks.push(m.track);
    }
    let closest = min_separation(&times, &tracks);
    let sim_time = plants.iter().map(|p| p.time()).fold(0.0, f64::max);
    let finite = plants.iter().all(|p| p.is_finite());
    let worst = vehicles
        .iter()
        .filter_map(|v| v["final_error_m"].as_f64())
        .fold(0.0, f64::max);
    let summary = json!({
        "name": sc.name,
        "model": sc.model,
        "gains": sc.gain_label,
        "dt_s": sc.params.simulation.dt,
        "vehicles": n,
        "layout": sc.swarm.layout,
        "spacing_m": sc.swarm.spacing_m,
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "realtime_factor": if wall > 0.0 { sim_time / wall } else { f64::INFINITY },
        "vehicle_realtime_factor": if wall > 0.0 { n as f64 * sim_time / wall } else { f64::INFINITY },
        "finite": finite,
        "worst_final_error_m": worst,
        "min_separation_m": closest.map(|c| c.0),
        "min_separation_at_s": closest.map(|c| c.1),
        "min_separation_pair": closest.map(|c| [c.2, c.3]),
        "per_vehicle": vehicles,
    });
    std::fs::write(out.join("summary.json"), format!("{summary}\n"))?;
    if json {
        outln!("{summary}");
    } else {
        outln!(
            "{}: {n} vehicles, {:.1} s simulated in {:.3} s ({:.0}x real time, {:.0} vehicle-seconds per second); worst final error {:.3} m; closest approach {} -> {}",
            sc.name,
            sim_time,
            wall,
            sim_time / wall.max(1e-9),
            n as f64 * sim_time / wall.max(1e-9),
            worst,
            closest.map_or("n/a".into(), |c| format!("{:.2} m at {:.2} s (vehicles {} and {})", c.0, c.1, c.2, c.3)),
            out.display()
        );
    }
    if !finite {
        eprintln!("error: a vehicle's state became non-finite; its run was stopped there");
        return Ok(3);
    }
    Ok(0)
}
