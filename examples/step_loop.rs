//! A fixed number of 6-DOF RK4 steps, for instruction counting with
//! `valgrind --tool=callgrind target/release/examples/step_loop` (repeatable, unlike timings on a
//! shared machine). Prints the final state so the work cannot be optimised away.

use coaxsim::model::{AirframeInput, Disturbance, Params, RigidModel, RigidState};
use nalgebra::Vector3;
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let m = RigidModel::new(&Params::default());
    let s0 = RigidState {
        p_n: Vector3::new(1.0, 2.0, -5.0),
        v_n: Vector3::new(0.1, 0.2, -0.1),
        q_nb: RigidState::quat_from_euler(0.02, 0.03, 0.5),
        w_b: Vector3::new(0.01, 0.02, 0.03),
    };
    let u = AirframeInput {
        thrust_n: 8.83,
        gimbal_roll: 0.01,
        gimbal_pitch: -0.02,
        rotor_torque_nm: 1e-3,
    };
    let mut s = s0;
    for k in 0..n {
        // Restart every simulated second, so every step is an ordinary flight step.
        if k % 1000 == 0 {
            s = s0;
        }
        // The input is opaque to the optimiser, as in flight: the gimbal trigonometry is redone.
        s = m.step(&s, black_box(&u), &Disturbance::default(), 1e-3);
    }
    println!("{:?}", s.p_n);
}
