//! `coaxsim bench --batch`: the batched plant against the scalar one, side by side in one
//! run, on one thread: ns per vehicle-step of the bare airframes (`Vehicle`: actuators,
//! thrust, rigid body, battery) and of the daemon's crafts (flight logic, sensors and the
//! airframe), at 1, 100, 1,000 and 5,000 vehicles hovering; five rounds, the paths taken in
//! turn within each round so that the host's noise falls on all of them alike; the median and
//! the range of the five.

use std::hint::black_box;
use std::time::Instant;

use anyhow::Result;
use serde_json::{json, Value};

use coaxsim::model::batch::{step_vehicles, Width};
use coaxsim::model::{Command, Disturbance, Params, Throttle, Vehicle};
use coaxsim::sim::craft::Craft;
use coaxsim::sim::stepper::time_parallel_steps_at;

use super::stats::median;

/// Fleet sizes measured.
const SIZES: [usize; 4] = [1, 100, 1000, 5000];

/// The paths: the scalar step, then the batched plant at each width.
const PATHS: [(&str, Option<Width>); 4] = [
    ("scalar", None),
    ("batched_1", Some(Width::One)),
    ("batched_2", Some(Width::Two)),
    ("batched_4", Some(Width::Four)),
];

/// Vehicle-steps a round takes at least (about 50 ms of stepping).
const ROUND_VEHICLE_STEPS: usize = 400_000;

fn airframes(n: usize) -> (Vec<Vehicle>, Vec<Command>, Vec<Disturbance>) {
    let vehicles = (0..n)
        .map(|_| {
            let mut v = Vehicle::new(Params::default());
            v.state.p_n.z = -50.0;
            v.landed = false;
            v
        })
        .collect();
    let cmds = (0..n)
        .map(|i| Command {
            throttle: Throttle::Thrust {
                thrust_n: 8.83,
                yaw_torque_nm: 0.0,
            },
            gimbal_rad: [0.001 * (i % 7) as f64, -0.001 * (i % 5) as f64],
        })
        .collect();
    (vehicles, cmds, vec![Disturbance::default(); n])
}

/// ns per vehicle-step of one round of the airframes on `path`.
fn airframe_round(
    fleet: &mut (Vec<Vehicle>, Vec<Command>, Vec<Disturbance>),
    path: Option<Width>,
) -> f64 {
    let (vs, cmds, dists) = fleet;
    let steps = (ROUND_VEHICLE_STEPS / vs.len()).max(1);
    let t = Instant::now();
    for _ in 0..steps {
        match path {
            None => {
                for ((v, c), d) in vs.iter_mut().zip(cmds.iter()).zip(dists.iter()) {
                    v.step(c, d);
                }
            }
            Some(w) => step_vehicles(vs, cmds, dists, w),
        }
    }
    black_box(&vs);
    t.elapsed().as_nanos() as f64 / (steps * vs.len()) as f64
}

/// ns per vehicle-step of one round of the crafts on `path`.
fn craft_round(fleet: &mut [Craft], path: Option<Width>) -> f64 {
    let steps = (ROUND_VEHICLE_STEPS / 4 / fleet.len()).max(1) as u64;
    let t = time_parallel_steps_at(fleet, steps, path);
    black_box(&fleet);
    t.as_nanos() as f64 / (steps as usize * fleet.len()) as f64
}

/// Median and range of each path's rounds.
fn summary(rounds: &[Vec<f64>]) -> Value {
    let mut out = json!({});
    for (k, (name, _)) in PATHS.iter().enumerate() {
        let xs: Vec<f64> = rounds.iter().map(|r| r[k]).collect();
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(0.0, f64::max);
        out[*name] = json!({ "median_ns": median(xs), "min_ns": lo, "max_ns": hi });
    }
    out
}

/// The figures, as one JSON object: `{"airframes": {"1": {...}, ...}, "crafts": {...}}`.
pub fn batch_figures(rounds: usize) -> Result<Value> {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    one.install(|| {
        let mut out = json!({ "threads": 1, "rounds": rounds, "airframes": {}, "crafts": {} });
        for n in SIZES {
            let mut fleets: Vec<_> = PATHS.iter().map(|_| airframes(n)).collect();
            let r: Vec<Vec<f64>> = (0..rounds)
                .map(|_| {
                    (0..PATHS.len())
                        .map(|k| airframe_round(&mut fleets[k], PATHS[k].1))
                        .collect()
                })
                .collect();
            out["airframes"][n.to_string()] = summary(&r);
            let mut crafts: Vec<Vec<Craft>> = PATHS
                .iter()
                .map(|_| {
                    (0..n)
                        .map(|_| Craft::hovering(Params::default(), 50.0))
                        .collect()
                })
                .collect::<Result<_, _>>()
                .map_err(|e| anyhow::anyhow!("the benchmark's fleet does not take off: {e}"))?;
            let r: Vec<Vec<f64>> = (0..rounds)
                .map(|_| {
                    (0..PATHS.len())
                        .map(|k| craft_round(&mut crafts[k], PATHS[k].1))
                        .collect()
                })
                .collect();
            out["crafts"][n.to_string()] = summary(&r);
        }
        Ok(out)
    })
}
