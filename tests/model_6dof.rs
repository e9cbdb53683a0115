//! Physics checks of the 6-DOF model: agreement with the planar thesis model, trim, free fall,
//! ground contact, signs of motion, and conservation laws.

use coaxsim::model::rigid::rotation;
use coaxsim::model::{
    AirframeInput, Disturbance, Params, PlanarDisturbance, PlanarModel, RigidModel, RigidState,
};
use nalgebra::Vector3;

const DT: f64 = 1e-3;

fn rigid() -> RigidModel {
    RigidModel::new(&Params::default())
}

fn lift(thrust: f64, pitch: f64) -> AirframeInput {
    AirframeInput {
        thrust_n: thrust,
        gimbal_pitch: pitch,
        ..Default::default()
    }
}

#[test]
fn six_dof_restricted_to_the_north_down_plane_is_the_planar_model() {
    let p = Params::default();
    let planar = PlanarModel::new(&p);
    let rigid = rigid();
    let mut xp = [0.5, 0.3, 20.0, -0.2, 0.05, 0.1];
    let mut s = RigidState {
        p_n: Vector3::new(xp[0], 0.0, -xp[2]),
        v_n: Vector3::new(xp[1], 0.0, -xp[3]),
        q_nb: RigidState::quat_from_euler(0.0, -xp[4], 0.0),
        w_b: Vector3::new(0.0, -xp[5], 0.0),
    };
    let mut worst: f64 = 0.0;
    for k in 0..10_000 {
        let t = k as f64 * DT;
        let ft = p.hover_thrust() + 0.5 + (0.7 * t).sin();
        let psi = 0.005 * (2.0 * t).cos();
        let fx = 0.3 * (1.3 * t).sin();
        xp = planar.step(
            &xp,
            [ft, psi],
            &PlanarDisturbance {
                fx,
                fy: 0.0,
                tau: 0.0,
            },
            DT,
        );
        let dist = Disturbance {
            force_n: Vector3::new(fx, 0.0, 0.0),
            ..Default::default()
        };
        s = rigid.step(&s, &lift(ft, psi), &dist, DT);
        let (roll, pitch, yaw) = s.euler();
        let pairs = [
            (xp[0], s.p_n.x),
            (xp[1], s.v_n.x),
            (xp[2], -s.p_n.z),
            (xp[3], -s.v_n.z),
            (xp[4], -pitch),
            (xp[5], -s.w_b.y),
            (0.0, s.p_n.y),
            (0.0, roll),
            (0.0, yaw),
        ];
        for (a, b) in pairs {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(xp[2] > 1.0, "stayed airborne: y = {}", xp[2]);
    assert!(worst < 1e-9, "worst deviation {worst:e}");
}

#[test]
fn hover_trim_holds_position() {
    let m = rigid();
    let mut s = RigidState {
        p_n: Vector3::new(1.0, 2.0, -5.0),
        ..Default::default()
    };
    for _ in 0..10_000 {
        s = m.step(&s, &lift(m.m * m.g, 0.0), &Disturbance::default(), DT);
    }
    assert!(
        (s.p_n - Vector3::new(1.0, 2.0, -5.0)).norm() < 1e-9,
        "{:?}",
        s.p_n
    );
    assert!(s.v_n.norm() < 1e-9 && s.w_b.norm() < 1e-12);
}

#[test]
fn free_fall_accelerates_at_g() {
    let m = RigidModel { cd: 0.0, ..rigid() };
    let mut s = RigidState {
        p_n: Vector3::new(0.0, 0.0, -100.0),
        ..Default::default()
    };
    for _ in 0..2000 {
        s = m.step(&s, &lift(0.0, 0.0), &Disturbance::default(), DT);
    }
    assert!((s.v_n.z - 2.0 * m.g).abs() < 1e-9, "vd {}", s.v_n.z);
    assert!((s.p_n.z - (-100.0 + 0.5 * m.g * 4.0)).abs() < 1e-9);
    let f = m.specific_force_b(&s, &lift(0.0, 0.0), &Disturbance::default());
    assert!(
        f.norm() < 1e-12,
        "free fall reads zero specific force, got {f:?}"
    );
}

#[test]
fn ground_never_lets_the_vehicle_sink_and_reports_landed() {
    let mut v = coaxsim::model::Vehicle::new(Params::default());
    v.state.p_n.z = -2.0;
    v.landed = false;
    let mut touched = None;
    for k in 0..3000 {
        v.step(&Default::default(), &Disturbance::default());
        assert!(v.state.p_n.z <= 0.0, "sank to {}", v.state.p_n.z);
        if v.landed && touched.is_none() {
            touched = Some(k);
        }
    }
    assert!(touched.is_some() && v.landed);
    assert!(v.state.v_n.norm() < 1e-9);
    // At rest the accelerometer reads −g on body z.
    assert!(
        (v.accel_b() - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-9,
        "{:?}",
        v.accel_b()
    );
}

#[test]
fn tilt_signs_follow_design() {
    let m = rigid();
    let air = RigidState {
        p_n: Vector3::new(0.0, 0.0, -10.0),
        ..Default::default()
    };
    let hover = m.m * m.g;
    let none = Disturbance::default();
    // Positive pitch gimbal (thesis ψ > 0): thrust toward −x body, nose pitches up, and the
    // tilted vehicle then drifts South (thesis: θ = −pitch < 0 moves toward −x).
    let e = m.evaluate(&air, &lift(hover, 0.05), &none).deriv;
    assert!(e.w_b.y > 0.0 && e.v_n.x < 0.0);
    let mut s = air;
    for _ in 0..500 {
        s = m.step(&s, &lift(hover, 0.02), &none, DT);
    }
    assert!(
        s.euler().1 > 0.0 && s.v_n.x < 0.0,
        "pitch {} vn {}",
        s.euler().1,
        s.v_n.x
    );
    // Positive roll gimbal: rolls right and drifts East.
    let roll_in = AirframeInput {
        thrust_n: hover,
        gimbal_roll: 0.02,
        ..Default::default()
    };
    let mut s = air;
    for _ in 0..500 {
        s = m.step(&s, &roll_in, &none, DT);
    }
    assert!(s.euler().0 > 0.0 && s.v_n.y > 0.0);
    // Positive rotor torque (upper CCW rotor faster) yaws right.
    let yaw_in = AirframeInput {
        thrust_n: hover,
        rotor_torque_nm: 0.01,
        ..Default::default()
    };
    let e = m.evaluate(&air, &yaw_in, &none).deriv;
    assert!(e.w_b.z > 0.0);
}

#[test]
fn torque_free_spin_conserves_angular_momentum() {
    let m = RigidModel {
        cd: 0.0,
        cr: 0.0,
        g: 0.0,
        ground: false,
        ..rigid()
    };
    let mut s = RigidState {
        w_b: Vector3::new(1.0, -2.0, 3.0),
        ..Default::default()
    };
    let l = |s: &RigidState| rotation(&s.q_nb) * m.inertia.component_mul(&s.w_b);
    let l0 = l(&s);
    let e0 = s.w_b.dot(&m.inertia.component_mul(&s.w_b));
    for _ in 0..10_000 {
        s = m.step(&s, &AirframeInput::default(), &Disturbance::default(), DT);
    }
    let rel = (l(&s) - l0).norm() / l0.norm();
    let e1 = s.w_b.dot(&m.inertia.component_mul(&s.w_b));
    assert!(rel < 1e-8, "angular momentum drift {rel:e}");
    assert!(((e1 - e0) / e0).abs() < 1e-8);
}

#[test]
fn yaw_drag_bleeds_a_spin_and_only_the_spin() {
    let m = RigidModel {
        g: 0.0,
        ground: false,
        ..rigid()
    };
    assert!(m.cr > 0.0);
    let s = RigidState {
        w_b: Vector3::new(0.0, 0.0, 20.0),
        ..Default::default()
    };
    let d = m
        .evaluate(&s, &AirframeInput::default(), &Disturbance::default())
        .deriv;
    assert!((d.w_b.z + m.cr * 400.0 / m.inertia.z).abs() < 1e-12);
    assert_eq!((d.w_b.x, d.w_b.y), (0.0, 0.0));
}

#[test]
fn thrust_pulse_changes_momentum_by_its_impulse() {
    let m = RigidModel {
        cd: 0.0,
        g: 0.0,
        ground: false,
        ..rigid()
    };
    let mut s = RigidState::default();
    for k in 0..1000 {
        let f = if k < 500 { 5.0 } else { 0.0 };
        s = m.step(&s, &lift(f, 0.0), &Disturbance::default(), DT);
    }
    // 5 N upward (−Down) for 0.5 s: Δp = 2.5 N·s.
    assert!(
        (m.m * s.v_n.z + 2.5).abs() < 1e-9,
        "m·vd = {}",
        m.m * s.v_n.z
    );
    let d = Disturbance {
        force_n: Vector3::new(3.0, -4.0, 0.0),
        ..Default::default()
    };
    let mut s = RigidState::default();
    for _ in 0..200 {
        s = m.step(&s, &AirframeInput::default(), &d, DT);
    }
    assert!((m.m * s.v_n - Vector3::new(0.6, -0.8, 0.0)).norm() < 1e-9);
}

#[test]
fn same_inputs_same_bits() {
    let run = || {
        let mut v = coaxsim::model::Vehicle::new(Params::default());
        let cmd = coaxsim::model::Command {
            throttle: coaxsim::model::Throttle::Thrust {
                thrust_n: 10.0,
                yaw_torque_nm: 0.003,
            },
            gimbal_rad: [0.001, -0.002],
        };
        for _ in 0..3000 {
            v.step(&cmd, &Disturbance::default());
        }
        (v.state, v.act, v.battery)
    };
    let (a, b) = (run(), run());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert!(a.0.p_n.z < -0.1, "it flew: {:?}", a.0.p_n);
}
