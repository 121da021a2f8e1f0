//! Round-off of the two stage solves on fine meshes: fig4's first 0.1 s with Radau IIA (or
//! Gauss-Legendre), N = 4096, 16384 and 65536, each stage solve against N = 2048 solved with
//! the real one. Prints the max difference of each signal relative to its peak: the table
//! in the README's Integrators section.
//!
//! ```sh
//! cargo run --release --example stage_solve_roundoff [-- gauss]
//! ```

use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams};
use slewlab::sim::record::Recorder;
use slewlab::sim::{InitialState, Integrator, SimConfig, Simulation, StageSolve};
use slewlab_solvers::hermite::Mesh;

// fig4 on a mesh graded as in the scenario file (g = 0.25), dt = 1 ms, to t = 0.1 s.
fn run(n: usize, stage_solve: StageSolve, integrator: Integrator) -> Recorder {
    let p = PlantParams::benchmark();
    let plant = Plant::with_mesh(p.clone(), Mesh::graded(p.l0, p.l, n, 0.25));
    let mut cfg = SimConfig::new(1e-3, 0.1);
    cfg.integrator = integrator;
    cfg.stage_solve = stage_solve;
    let init = InitialState {
        theta: -std::f64::consts::FRAC_PI_3,
        theta_dot: 0.0,
    };
    let mut sim =
        Simulation::new(plant, Box::new(ConstantGain::paper()), init, cfg).expect("fig4 sets up");
    let mut rec = Recorder::every(1);
    sim.run(&mut [&mut rec]).expect("fig4 runs");
    rec
}

fn main() {
    let integrator = match std::env::args().nth(1).as_deref() {
        Some("gauss") => Integrator::GaussLegendre2,
        _ => Integrator::RadauIIA2,
    };
    let reference = run(2048, StageSolve::Real, integrator);
    println!("{integrator:?}: max difference from N = 2048 (real solve), relative to the peak");
    for n in [4096, 16384, 65536] {
        for stage_solve in [StageSolve::Complex, StageSolve::Real] {
            let rec = run(n, stage_solve, integrator);
            let mut line = format!("N = {n:5} {:>7}:", stage_solve.word());
            for path in [
                "hub/theta",
                "hub/torque",
                "beam/root_shear",
                "beam/tip_deflection",
            ] {
                let (a, b) = (rec.signal(path), reference.signal(path));
                let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let d = a
                    .iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                line += &format!("  {path} {:.2e}", d / peak);
            }
            println!("{line}");
        }
    }
}
