//! Whole fig4 runs (N = 64, dt = 1 ms, 30,000 steps), without file output: set-up and
//! factorization included, as a user's run pays them. Throughput is in DOF-steps.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams};
use slewlab::sim::{InitialState, SimConfig, Simulation};

fn fig4_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("fig4");
    g.sample_size(20);
    let n = 64;
    let cfg = SimConfig::new(1e-3, 30.0);
    let dofs = Plant::new(PlantParams::benchmark(), n).free_dofs() + 1;
    g.throughput(Throughput::Elements(dofs as u64 * cfg.steps()));
    g.bench_function("whole_run_N64_30000_steps", |b| {
        b.iter(|| {
            let plant = Plant::new(PlantParams::benchmark(), n);
            let init = InitialState {
                theta: -std::f64::consts::FRAC_PI_3,
                theta_dot: 0.0,
            };
            let mut sim =
                Simulation::new(plant, Box::new(ConstantGain::paper()), init, cfg).unwrap();
            sim.run(&mut []).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, fig4_run);
criterion_main!(benches);
