//! Fleet step: 1,000 hovering vehicles in LOITER stepped once, in parallel as the daemon does
//! (rayon over the fleet, the loop on a thread of the pool), and 1,000 standing disarmed on the
//! ground. Run with `cargo bench --bench fleet`; ns per vehicle-step is the time / 1,000.

use coaxsim::model::Params;
use coaxsim::sim::craft::Craft;
use coaxsim::sim::stepper::time_parallel_steps;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn fleet(c: &mut Criterion) {
    let mut fleet: Vec<Craft> = (0..1000)
        .map(|_| Craft::hovering(Params::default(), 5.0).expect("hovers"))
        .collect();
    let mut g = c.benchmark_group("fleet");
    g.throughput(Throughput::Elements(fleet.len() as u64));
    g.bench_function("step_1000_vehicles", |b| {
        b.iter_custom(|steps| time_parallel_steps(&mut fleet, steps))
    });
    // The same fleet disarmed on the ground: bodies at rest take the exact rest path.
    let mut resting: Vec<Craft> = (0..1000).map(|_| Craft::new(Params::default())).collect();
    g.bench_function("step_1000_vehicles_resting", |b| {
        b.iter_custom(|steps| time_parallel_steps(&mut resting, steps))
    });
    g.finish();
}

criterion_group!(benches, fleet);
criterion_main!(benches);
