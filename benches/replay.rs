//! Replay speed: a 60 s 6-DOF scenario at dt = 1 ms (realistic actuators, state feedback,
//! turbulence). Run with `cargo bench --bench replay`; the real-time factor is 60 s / time.

use coaxsim::scenario::{run, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};

const SCENARIO: &str = r#"
name = "bench60"
model = "6dof"
actuators = "realistic"
end_time = 60.0
seed = 7
turbulence = 0.5
[[event]]
at = 0.0
setpoint = [0.0, 0.0, -5.0]
[[event]]
at = 20.0
setpoint = [4.0, 3.0, -6.0]
[[event]]
at = 40.0
setpoint = [0.0, 0.0, -5.0]
"#;

fn replay(c: &mut Criterion) {
    let sc = Scenario::parse(SCENARIO, "bench60.toml", None).unwrap();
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
