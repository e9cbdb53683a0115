//! A fleet of 5,000 vehicles steps to the same bits whatever the number of threads: each vehicle
//! is independent, stepped as the daemon does (rayon over the fleet).

use coaxsim::model::Params;
use coaxsim::sim::craft::Craft;
use rayon::prelude::*;

/// 5,000 vehicles, each armed in LOITER at 5 m with a different small initial tilt rate so that
/// no two follow the same path; 300 steps on `threads` threads; every state as bits.
fn fly(threads: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let mut fleet: Vec<Craft> = (0..5000)
        .map(|i| {
            let mut c = Craft::hovering(Params::default(), 5.0).expect("hovers");
            c.vehicle.state.w_b.x = 1e-4 * (i % 97) as f64;
            c
        })
        .collect();
    pool.install(|| {
        for _ in 0..300 {
            fleet.par_iter_mut().for_each(Craft::step);
        }
    });
    fleet
        .iter()
        .flat_map(|c| {
            let s = &c.vehicle.state;
            [
                s.p_n.x, s.p_n.y, s.p_n.z, s.v_n.x, s.v_n.y, s.v_n.z, s.w_b.x, s.w_b.y, s.w_b.z,
                s.q_nb.w, s.q_nb.i, s.q_nb.j, s.q_nb.k,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn five_thousand_vehicles_give_the_same_bits_on_one_and_two_threads() {
    let one = fly(1);
    let two = fly(2);
    assert_eq!(one.len(), 5000 * 13);
    let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ, 0,
        "{differ} state words differ between 1 and 2 threads"
    );
    // The vehicles did move apart (the test would be empty if they all sat still).
    assert_ne!(
        one[6],
        one[6 + 13 * 5],
        "different initial rates give different states"
    );
}
