//! The batched plant against the scalar vehicle, bit for bit: mixed fleets (healthy and faulty,
//! realistic and ideal actuators, wind) flown through rest, lift-off, tilted flight, a fall,
//! ground contact with sliding and spinning, and rest again, with a turbulent disturbance that
//! differs per vehicle and per step.

use nalgebra::Vector3;
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{step_vehicles, Width};
use crate::model::vehicle::words;
use crate::model::{ActuatorKind, Command, Disturbance, Params, Throttle, Vehicle};

/// Vehicle `i` of the test fleet: each a little different.
fn params(i: usize) -> Params {
    let mut p = Params::default();
    match i % 6 {
        1 => p.faults.rotor_lower_efficiency = 0.7,
        2 => p.simulation.actuators = ActuatorKind::Ideal,
        3 => p.faults.servo_roll_stuck = 1,
        4 => p.environment.wind_ned = [3.0, -2.0, 0.5],
        5 => p.faults.battery_sag_ohm = 0.15,
        _ => {}
    }
    p.vehicle.mass *= 1.0 + 0.01 * i as f64;
    p
}

/// Vehicle `i`'s command at step `k`: rest, a spin-up below lift-off, a climb with the gimbal
/// swinging and a yaw torque, a cut (a fall onto the ground, sliding), rest; each vehicle
/// shifted in time so that lanes of one group are in different phases.
fn command(i: usize, k: usize) -> Command {
    let t = (k + 700 * i) % 10_000;
    let swing = 0.1 * ((t as f64) * 0.003).sin();
    let (thrust, yaw, gimbal) = match t {
        0..=999 => (0.0, 0.0, [0.0, 0.0]),
        1000..=1999 => (4.0, 0.02, [0.02, -0.01]),
        2000..=4999 => (12.5, 0.05, [swing, -swing]),
        5000..=6499 => (9.5, -0.03, [0.05, 0.08]),
        _ => (0.0, 0.0, [0.0, 0.0]),
    };
    let throttle = if i % 5 == 4 && (2000..5000).contains(&t) {
        Throttle::Rotors {
            rpm: [3300.0 + 400.0 * swing, 3300.0 - 400.0 * swing],
        }
    } else {
        Throttle::Thrust {
            thrust_n: thrust,
            yaw_torque_nm: yaw,
        }
    };
    Command {
        throttle,
        gimbal_rad: gimbal,
    }
}

/// A turbulent disturbance: a random walk of wind, force and torque per vehicle.
struct Weather {
    rng: Xoshiro256PlusPlus,
    d: Disturbance,
}

impl Weather {
    fn new(i: usize) -> Weather {
        Weather {
            rng: Xoshiro256PlusPlus::seed_from_u64(i as u64),
            d: Disturbance::default(),
        }
    }

    fn next(&mut self) -> Disturbance {
        let mut u = || (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let kick = Vector3::new(u(), u(), u());
        let f = Vector3::new(u(), u(), u());
        let tq = Vector3::new(u(), u(), u());
        self.d.wind_n = self.d.wind_n * 0.999 + kick * 0.05;
        self.d.force_n = f * 0.2;
        self.d.torque_b = tq * 0.002;
        self.d
    }
}

/// The fleet flown `steps` steps by `fly`, its words every 500 steps.
fn flown(
    n: usize,
    steps: usize,
    mut fly: impl FnMut(&mut [Vehicle], &[Command], &[Disturbance]),
) -> Vec<Vec<u64>> {
    let mut fleet: Vec<Vehicle> = (0..n).map(|i| Vehicle::new(params(i))).collect();
    let mut weather: Vec<Weather> = (0..n).map(Weather::new).collect();
    let mut seen = Vec::new();
    for k in 0..steps {
        let cmds: Vec<Command> = (0..n).map(|i| command(i, k)).collect();
        let dists: Vec<Disturbance> = weather.iter_mut().map(Weather::next).collect();
        fly(&mut fleet, &cmds, &dists);
        if k % 500 == 499 {
            seen.extend(fleet.iter().map(words));
        }
    }
    seen
}

#[test]
fn every_width_gives_each_vehicle_the_bits_it_gets_alone() {
    const N: usize = 11; // not a multiple of any width: every group size is met
    let alone = flown(N, 10_000, |fleet, cmds, dists| {
        for ((v, c), d) in fleet.iter_mut().zip(cmds).zip(dists) {
            v.step(c, d);
        }
    });
    for width in [Width::One, Width::Two, Width::Four] {
        let batched = flown(N, 10_000, |fleet, cmds, dists| {
            step_vehicles(fleet, cmds, dists, width)
        });
        assert_eq!(batched.len(), alone.len());
        for (k, (b, a)) in batched.iter().zip(&alone).enumerate() {
            assert_eq!(b, a, "{width:?}: vehicle {} at sample {}", k % N, k / N);
        }
    }
}

#[test]
fn the_flights_meet_the_ground_the_air_and_rest() {
    // What the test above relies on: vehicles that rest, fly, fall and slide, in one group.
    let mut fleet: Vec<Vehicle> = (0..4).map(|i| Vehicle::new(params(i))).collect();
    let mut weather: Vec<Weather> = (0..4).map(Weather::new).collect();
    let (mut landed, mut flying, mut sliding, mut mixed) = (0, 0, 0, 0);
    for k in 0..10_000 {
        let cmds: Vec<Command> = (0..4).map(|i| command(i, k)).collect();
        let dists: Vec<Disturbance> = weather.iter_mut().map(Weather::next).collect();
        step_vehicles(&mut fleet, &cmds, &dists, Width::Four);
        let on_ground = fleet.iter().filter(|v| v.state.p_n.z >= 0.0).count();
        landed += fleet.iter().filter(|v| v.landed).count();
        flying += fleet.iter().filter(|v| v.state.p_n.z < -1.0).count();
        sliding += fleet
            .iter()
            .filter(|v| v.state.p_n.z >= 0.0 && v.state.v_n.xy().norm() > 1e-3)
            .count();
        mixed += usize::from(on_ground > 0 && on_ground < 4);
    }
    assert!(
        landed > 1000 && flying > 1000,
        "landed {landed}, flying {flying}"
    );
    assert!(sliding > 10, "sliding {sliding}");
    assert!(
        mixed > 1000,
        "groups with lanes on and off the ground: {mixed}"
    );
}

#[test]
fn a_gimbal_beyond_the_sine_kernels_sends_its_group_to_the_scalar_loads() {
    // A limit past 45° (outside the parameters' checked range, set by hand): vehicle 2's gimbal
    // swings beyond π/4, where the sines leave the inlined kernels for `libm`.
    let fleet = || -> Vec<Vehicle> {
        (0..5)
            .map(|i| {
                let mut p = params(i);
                if i == 2 {
                    p.limits.gimbal_max_deg = 60.0;
                }
                Vehicle::new(p)
            })
            .collect()
    };
    let command = |i: usize, k: usize| {
        let mut c = command(i, k + 2000);
        if i == 2 {
            c.gimbal_rad = [0.95 * ((k as f64) * 0.004).sin(), -0.9];
        }
        c
    };
    let fly = |width: Option<Width>| {
        let mut f = fleet();
        let mut weather: Vec<Weather> = (0..5).map(Weather::new).collect();
        let mut beyond = 0;
        let mut seen = Vec::new();
        for k in 0..3000 {
            let cmds: Vec<Command> = (0..5).map(|i| command(i, k)).collect();
            let dists: Vec<Disturbance> = weather.iter_mut().map(Weather::next).collect();
            match width {
                Some(w) => step_vehicles(&mut f, &cmds, &dists, w),
                None => f
                    .iter_mut()
                    .zip(&cmds)
                    .zip(&dists)
                    .for_each(|((v, c), d)| v.step(c, d)),
            }
            beyond += usize::from(f[2].act.out.gimbal_roll.abs() > std::f64::consts::FRAC_PI_4);
            if k % 100 == 99 {
                seen.extend(f.iter().map(words));
            }
        }
        (seen, beyond)
    };
    let (alone, beyond) = fly(None);
    assert!(beyond > 100, "steps with the gimbal past π/4: {beyond}");
    for width in [Width::One, Width::Two, Width::Four] {
        assert_eq!(fly(Some(width)).0, alone, "{width:?}");
    }
}
