//! A fleet of vehicles hovering in LOITER, stepped on one thread, for instruction counting with
//! `valgrind --tool=callgrind target/release/examples/fleet_loop [VEHICLES] [STEPS]`
//! (repeatable, unlike timings on a shared machine). Prints one vehicle's final position so the
//! work cannot be optimised away.

use coaxsim::model::Params;
use coaxsim::sim::craft::Craft;

fn main() {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<usize>().ok());
    let vehicles = args.next().flatten().unwrap_or(100);
    let steps = args.next().flatten().unwrap_or(1000);
    let mut fleet: Vec<Craft> = (0..vehicles)
        .map(|_| Craft::hovering(Params::default(), 5.0).expect("hovers"))
        .collect();
    for _ in 0..steps {
        fleet.iter_mut().for_each(Craft::step);
    }
    println!("{:?}", fleet[0].vehicle.state.p_n);
    println!("size of a craft: {} bytes", std::mem::size_of::<Craft>());
}
