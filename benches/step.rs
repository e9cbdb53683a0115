//! One RK4 step of each model (target: the 6-DOF step under 120 ns in release).
//!
//! Run with `cargo bench --bench step`.

use coaxsim::model::{
    AirframeInput, Disturbance, Params, PlanarDisturbance, PlanarModel, RigidModel, RigidState,
    Vehicle,
};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;

fn steps(c: &mut Criterion) {
    let p = Params::default();
    let planar = PlanarModel::new(&p);
    let x = [0.1, 0.2, 5.0, 0.1, 0.02, 0.01];
    c.bench_function("planar_rk4_step", |b| {
        b.iter(|| {
            planar.step(
                black_box(&x),
                black_box([9.0, 0.01]),
                &PlanarDisturbance::default(),
                1e-3,
            )
        })
    });
    let rigid = RigidModel::new(&p);
    let s = RigidState {
        p_n: Vector3::new(1.0, 2.0, -5.0),
        v_n: Vector3::new(0.1, 0.2, -0.1),
        q_nb: RigidState::quat_from_euler(0.02, 0.03, 0.5),
        w_b: Vector3::new(0.01, 0.02, 0.03),
    };
    let u = AirframeInput {
        thrust_n: 9.0,
        gimbal_roll: 0.01,
        gimbal_pitch: -0.02,
        rotor_torque_nm: 1e-3,
    };
    c.bench_function("6dof_rk4_step", |b| {
        b.iter(|| rigid.step(black_box(&s), black_box(&u), &Disturbance::default(), 1e-3))
    });
    let mut v = Vehicle::new(p);
    v.state = s;
    let cmd = coaxsim::model::Command {
        throttle: coaxsim::model::Throttle::Thrust {
            thrust_n: 8.83,
            yaw_torque_nm: 0.0,
        },
        gimbal_rad: [0.0, 0.0],
    };
    c.bench_function("vehicle_step_realistic", |b| {
        b.iter(|| {
            v.step(black_box(&cmd), &Disturbance::default());
            if v.state.p_n.z > -1.0 {
                v.state = s;
            }
        })
    });
}

criterion_group!(benches, steps);
criterion_main!(benches);
