//! Fleet step: 1,000 hovering vehicles in LOITER stepped once, in parallel as the daemon does
//! (rayon over the fleet, the loop on a thread of the pool), and 1,000 standing disarmed on the
//! ground. Run with `cargo bench --bench fleet`; ns per vehicle-step is the time / 1,000.

use coaxsim::model::Params;
use coaxsim::sim::craft::Craft;
use coaxsim::sim::pool::on_own_pool;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rayon::prelude::*;
use std::time::{Duration, Instant};

fn fleet(c: &mut Criterion) {
    let mut fleet: Vec<Craft> = (0..1000)
        .map(|_| Craft::hovering(Params::default(), 5.0).expect("hovers"))
        .collect();
    let mut g = c.benchmark_group("fleet");
    g.throughput(Throughput::Elements(fleet.len() as u64));
    g.bench_function("step_1000_vehicles", |b| {
        b.iter_custom(|steps| on_pool(&mut fleet, steps))
    });
    // The same fleet disarmed on the ground: bodies at rest take the exact rest path.
    let mut resting: Vec<Craft> = (0..1000).map(|_| Craft::new(Params::default())).collect();
    g.bench_function("step_1000_vehicles_resting", |b| {
        b.iter_custom(|steps| on_pool(&mut resting, steps))
    });
    g.finish();
}

/// The time of `steps` steps of `fleet` in a loop on a pool thread, as the daemon steps.
fn on_pool(fleet: &mut [Craft], steps: u64) -> Duration {
    on_own_pool("bench", || {
        let t = Instant::now();
        for _ in 0..steps {
            fleet.par_iter_mut().for_each(Craft::step);
        }
        t.elapsed()
    })
}

criterion_group!(benches, fleet);
criterion_main!(benches);
