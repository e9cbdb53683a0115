//! Swarm scenarios: every vehicle flies the same timeline from its own home (the `[swarm]`
//! layout's offset added to the initial position and to every setpoint), with its own seed
//! (`seed + i`, so turbulence differs). The vehicles do not interact: they fly in groups of the
//! batched plant's width, side by side within a group ([`super::lockstep`]), the groups in
//! parallel on all cores; the result depends neither on the number of threads nor on the
//! grouping (each vehicle gets the bits it gets flown alone).

use rayon::prelude::*;

use super::load::Scenario;
use super::lockstep::fly_together;
use super::run::{controlled_for, craft_for, Row};
use crate::model::batch::Width;
use crate::sim::Plant;

/// The scenario vehicle `i` of `sc`'s swarm flies (positions NED from vehicle 0's home).
pub fn member(sc: &Scenario, i: usize) -> Scenario {
    let off = sc.swarm.offset(i);
    let mut m = sc.clone();
    let shift = |p: &mut [f64; 3]| p.iter_mut().zip(off).for_each(|(x, o)| *x += o);
    shift(&mut m.initial.position);
    for e in &mut m.events {
        if let Some(sp) = e.setpoint.as_mut() {
            shift(sp);
        }
    }
    m.seed = sc.seed.wrapping_add(i as u64);
    m.swarm.vehicles = 1;
    m
}

/// Runs every vehicle of the swarm, vehicle `i` feeding `sinks[i]` (one per vehicle); returns
/// the final plants in vehicle order.
pub fn run_swarm<S: FnMut(&Row) + Send>(sc: &Scenario, sinks: &mut [S]) -> Vec<Plant> {
    let lanes = Width::auto().lanes();
    let groups: Vec<Vec<Plant>> = sinks
        .par_chunks_mut(lanes)
        .enumerate()
        .map(|(g, chunk)| {
            let scs: Vec<Scenario> = (0..chunk.len())
                .map(|j| member(sc, g * lanes + j))
                .collect();
            // (A swarm scenario with a mission is refused on load; a craft would fly as well.)
            match sc.mission {
                Some(_) => fly_together(&scs, craft_for, chunk.iter_mut()),
                None => fly_together(&scs, controlled_for, chunk.iter_mut()),
            }
        })
        .collect();
    groups.into_iter().flatten().collect()
}

/// The closest approach between any two vehicles over time: (distance m, time s, i, j), from
/// position tracks sampled at the same times (`tracks[i][k]` = vehicle i at sample k, with time
/// `times[k]`). `None` for fewer than two vehicles.
pub fn min_separation(times: &[f64], tracks: &[Vec<[f64; 3]>]) -> Option<(f64, f64, usize, usize)> {
    let mut best: Option<(f64, f64, usize, usize)> = None;
    for (k, t) in times.iter().enumerate() {
        for i in 0..tracks.len() {
            for j in i + 1..tracks.len() {
                let (Some(a), Some(b)) = (tracks[i].get(k), tracks[j].get(k)) else {
                    continue;
                };
                let d =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, *t, i, j));
                }
            }
        }
    }
    best
}
