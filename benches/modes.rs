//! `slewlab modes` at high N (issue 19): the 20 slowest closed-loop poles of fig4 and its 20
//! lowest vehicle frequencies with their shapes, by shift-invert Arnoldi on the pivoted
//! band, N = 1024 to 65536 elements. Targets: the poles at N = 4096 in under 2 s and at
//! N = 65536 in under 30 s. Throughput is in elements.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use slewlab::analysis::modes::{closed_loop_poles_by, vehicle_modes_by, LoopT, Method};
use slewlab::control::{ConstantGain, Controller};
use slewlab::plant::{Plant, PlantParams};
use slewlab_solvers::hermite::Mesh;
use std::time::Duration;

const SIZES: [usize; 4] = [1024, 4096, 16384, 65536];

/// fig4's plant: the benchmark beam on the scenario's graded mesh.
fn plant(n: usize) -> Plant {
    let p = PlantParams::benchmark();
    let mesh = Mesh::graded(p.l0, p.l, n, 0.25);
    Plant::with_mesh(p, mesh)
}

fn poles(c: &mut Criterion) {
    let law = ConstantGain::paper().law();
    let mut g = c.benchmark_group("modes_poles");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in SIZES {
        let p = plant(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                closed_loop_poles_by(&p, &law, LoopT::Reaction, Method::Band, 20, &mut |_| {})
                    .expect("poles")
            })
        });
    }
    g.finish();
}

fn frequencies(c: &mut Criterion) {
    let mut g = c.benchmark_group("modes_vehicle");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in SIZES {
        let p = plant(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| vehicle_modes_by(&p, Method::Band, 20, &mut |_| {}).expect("modes"))
        });
    }
    g.finish();
}

criterion_group!(benches, poles, frequencies);
criterion_main!(benches);
