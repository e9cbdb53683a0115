//! The daemon's crafts stepped by the batched plant against each stepped by itself, bit for
//! bit: sensors and the estimate, ArduPilot's gusts, a failing rotor, crafts hovering, landing
//! onto the ground and standing disarmed, at every lane width and at one and two threads.

use super::craft::Craft;
use super::stepper::step_batched;
use super::Mode;
use crate::model::batch::Width;
use crate::model::Params;

/// Craft `i` of the test fleet.
fn craft(i: usize) -> Craft {
    let mut p = Params::default();
    match i % 5 {
        1 => p.sim.truth = 1,
        2 => p.sim.wind_turb = 2.0,
        3 => p.faults.rotor_lower_efficiency = 0.8,
        4 => p.environment.wind_ned = [2.0, 1.0, 0.0],
        _ => {}
    }
    if i % 7 == 6 {
        return Craft::in_fleet(p, i as u64); // disarmed on the ground all along
    }
    let mut c = Craft::hovering(p, 3.0 + (i % 4) as f64).expect("hovers");
    // Rebuilt as fleet member `i`, so that the seeds differ.
    let hovering = c.clone();
    c = Craft::in_fleet(hovering.vehicle.params.clone(), i as u64);
    c.vehicle = hovering.vehicle;
    c.reset_sensors();
    c.flight.arm(true, false, &c.vehicle).expect("arms");
    c.flight
        .set_mode(Mode::Loiter, &c.vehicle)
        .expect("loiters");
    c
}

/// Every number of a craft's airframe, as bits, and whether it is armed.
fn words(c: &Craft) -> Vec<u64> {
    let mut w = crate::model::vehicle::words(&c.vehicle);
    w.push(u64::from(c.flight.armed));
    w
}

/// The fleet flown 10,000 steps by `step`; half the crafts are told to land after 1 s.
fn flown(n: usize, mut step: impl FnMut(&mut [Craft])) -> Vec<Vec<u64>> {
    let mut fleet: Vec<Craft> = (0..n).map(craft).collect();
    for k in 0..10_000 {
        if k == 1000 {
            for c in fleet.iter_mut().step_by(2) {
                let _ = c.flight.set_mode(Mode::Land, &c.vehicle);
            }
        }
        step(&mut fleet);
    }
    fleet.iter().map(words).collect()
}

#[test]
fn batched_crafts_get_the_bits_of_crafts_stepped_alone() {
    const N: usize = 23; // groups of every size, and a parallel fleet (≥ 16)
    let alone = flown(N, |f| f.iter_mut().for_each(Craft::step));
    let landed = alone.iter().filter(|w| w[w.len() - 3] == 1).count();
    assert!(
        landed >= N / 2,
        "{landed} of {N} crafts on the ground at the end"
    );
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        for width in [Width::One, Width::Two, Width::Four] {
            let batched = pool.install(|| flown(N, |f| step_batched(f, width)));
            for (i, (b, a)) in batched.iter().zip(&alone).enumerate() {
                assert_eq!(b, a, "craft {i}, {width:?}, {threads} threads");
            }
        }
    }
}
