//! Whole fig4 runs (N = 64, dt = 1 ms, 30,000 steps) without file output, set-up and both
//! factorizations included, as a user's run pays them. One run is the embedded scenario
//! (Radau IIA on the graded mesh); the other is the same with Newmark average acceleration.
//! Throughput is in DOF-steps.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::Integrator;

fn fig4_run(c: &mut Criterion) {
    let sc = Scenario::default_fig4(&Overrides::default()).expect("the embedded scenario");
    let mut g = c.benchmark_group("fig4");
    g.sample_size(20);
    let dofs = 2 * sc.elements as u64 + 1;
    g.throughput(Throughput::Elements(dofs * sc.config.steps()));
    for (name, integrator) in [
        ("radau_graded_scenario", sc.config.integrator),
        ("newmark_graded", Integrator::average_acceleration()),
    ] {
        let mut cfg = sc.config;
        cfg.integrator = integrator;
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut run = sc.clone();
                run.config = cfg;
                let mut sim = run.simulation().unwrap();
                sim.run(&mut []).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, fig4_run);
criterion_main!(benches);
