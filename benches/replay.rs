//! Replay speed: a 60 s 6-DOF scenario at dt = 1 ms (realistic actuators, state feedback,
//! turbulence). Run with `cargo bench --bench replay`; the real-time factor is 60 s / time.

use coaxsim::scenario::bench::SCENARIO_60S;
use coaxsim::scenario::{run, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};

fn replay(c: &mut Criterion) {
    let sc = Scenario::parse(SCENARIO_60S, "bench60.toml", None).unwrap();
    let mut g = c.benchmark_group("replay");
    g.sample_size(10);
    g.bench_function("60s_6dof_dt1ms", |b| {
        b.iter(|| {
            let mut n = 0usize;
            run(&sc, |_| n += 1);
            n
        })
    });
    g.finish();
}

criterion_group!(benches, replay);
criterion_main!(benches);
