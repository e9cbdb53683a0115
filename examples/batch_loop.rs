//! A fleet stepped on one thread by the scalar path or by the batched plant, for instruction
//! counting with `valgrind --tool=callgrind target/release/examples/batch_loop KIND LANES
//! [VEHICLES] [STEPS]` (repeatable, unlike timings on a shared machine): KIND `airframes` (bare
//! `Vehicle`s hovering 50 m up) or `crafts` (the daemon's crafts in LOITER), LANES 0 for the
//! scalar step or 1, 2, 4 for the batched plant. The count of a vehicle-step is the difference
//! between two step counts divided by the vehicle-steps between them. Prints one vehicle's
//! final height so the work cannot be optimised away.

use coaxsim::model::batch::{step_all, Width};
use coaxsim::model::{Command, Disturbance, Params, Throttle, Vehicle};
use coaxsim::sim::craft::Craft;
use coaxsim::sim::stepper::step_batched;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = args.first().map_or("airframes", String::as_str);
    let width = args.get(1).and_then(|a| a.parse().ok()).and_then(Width::of);
    let num = |i: usize, d: usize| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (vehicles, steps) = (num(2, 1000), num(3, 100));
    if kind == "crafts" {
        let mut fleet: Vec<Craft> = (0..vehicles)
            .map(|_| Craft::hovering(Params::default(), 50.0).expect("hovers"))
            .collect();
        for _ in 0..steps {
            match width {
                Some(w) => step_batched(&mut fleet, w),
                None => fleet.iter_mut().for_each(Craft::step),
            }
        }
        println!("{}", fleet[0].vehicle.state.p_n.z);
        return;
    }
    let p = Params::default();
    let mut fleet: Vec<(Vehicle, Command)> = (0..vehicles)
        .map(|i| {
            let mut v = Vehicle::new(p.clone());
            v.state.p_n.z = -50.0;
            v.landed = false;
            let cmd = Command {
                throttle: Throttle::Thrust {
                    thrust_n: 8.83,
                    yaw_torque_nm: 0.0,
                },
                gimbal_rad: [0.001 * (i % 7) as f64, -0.001 * (i % 5) as f64],
            };
            (v, cmd)
        })
        .collect();
    let calm = Disturbance::default();
    for _ in 0..steps {
        match width {
            Some(w) => step_all(&mut fleet, w, |(v, c)| Some((v, *c, calm))),
            None => fleet.iter_mut().for_each(|(v, c)| v.step(c, &calm)),
        }
    }
    println!("{}", fleet[0].0.state.p_n.z);
}
