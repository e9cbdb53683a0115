//! A fixed number of planar RK4 steps, for instruction counting with
//! `valgrind --tool=callgrind target/release/examples/planar_loop` (as `step_loop` for 6-DOF).

use coaxsim::model::{Params, PlanarDisturbance, PlanarModel};
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let m = PlanarModel::new(&Params::default());
    let x0 = [0.1, 0.2, 5.0, 0.1, 0.02, 0.01];
    let mut x = x0;
    for k in 0..n {
        // Restart every simulated second, so every step is an ordinary flight step.
        if k % 1000 == 0 {
            x = x0;
        }
        x = m.step(
            &x,
            black_box([8.829, 0.01]),
            &PlanarDisturbance::default(),
            1e-3,
        );
    }
    println!("{x:?}");
}
