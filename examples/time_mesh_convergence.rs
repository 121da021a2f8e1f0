//! Reproduces the README's accuracy table: fig4 (or fig8 with any argument) at several
//! meshes and steps against a converged N = 256, dt = 1.25e-4 s reference, with the errors
//! split into time windows to show where they sit.
//!
//! ```sh
//! cargo run --release --example time_mesh_convergence          # fig4
//! cargo run --release --example time_mesh_convergence fig8     # fig8
//! ```

use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams, PointForce};
use slewlab::record::Recorder;
use slewlab::sim::*;
fn run(n: usize, dt: f64, force: bool, t_end: f64) -> (f64, Recorder) {
    let mut p = PlantParams::benchmark();
    if force {
        p.force = Some(PointForce { f: -0.01, x_f: 0.6 });
    }
    let plant = Plant::new(p, n);
    let mut sim = Simulation::new(
        plant,
        Box::new(ConstantGain::paper()),
        InitialState {
            theta: -std::f64::consts::FRAC_PI_3,
            theta_dot: 0.0,
        },
        SimConfig::new(dt, t_end),
    )
    .unwrap();
    let every = (1e-3 / dt).round() as u64;
    let mut rec = Recorder::every(every);
    sim.run(&mut [&mut rec]).unwrap();
    (dt, rec)
}
fn main() {
    let force = std::env::args().nth(1).is_some();
    let t_end = if force { 60.0 } else { 30.0 };
    let (_, r) = run(256, 1.25e-4, force, t_end);
    let pk = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for (n, dt) in [
        (64, 1e-3),
        (64, 2.5e-4),
        (128, 1e-3),
        (32, 1e-3),
        (64, 5e-4),
        (128, 2.5e-4),
    ] {
        let (_, c) = run(n, dt, force, t_end);
        let mut line = format!("N={n:4} dt={dt:.2e}:");
        for sig in [
            "hub/theta",
            "beam/root_moment",
            "hub/torque",
            "beam/root_shear",
        ] {
            let a = r.signal(sig);
            let b = c.signal(sig);
            let m = a.len().min(b.len());
            let e = (0..m).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
            let scale = if sig == "hub/theta" { 1.0 } else { pk(a) };
            line += &format!(" {}={:.2e}", sig.split('/').nth(1).unwrap(), e / scale);
        }
        println!("{line}");
    }
    let (_, c) = run(64, 1e-3, force, t_end);
    for sig in ["hub/torque", "beam/root_shear"] {
        let a = r.signal(sig);
        let b = c.signal(sig);
        for w in [0.0, 0.01, 0.05, 0.1, 0.3, 1.0, 3.0, 10.0] {
            let i0 = (w * 1000.0) as usize;
            let i1 = ((w * 3.0 + 0.01) * 1000.0) as usize;
            let e = (i0..i1.min(a.len()))
                .map(|i| (a[i] - b[i]).abs())
                .fold(0.0, f64::max);
            println!(
                "{sig} window [{w}, {:.2}] err {:.2e} (peak {:.2e}) ref value at start {:.4e}",
                w * 3.0 + 0.01,
                e / pk(a),
                pk(a),
                a[i0]
            );
        }
    }
    let th = r.signal("hub/theta");
    println!(
        "final theta {:.8}, expected b f x_f / c = {:.8}",
        th[th.len() - 1],
        21.0 * (-0.01) * 0.6 / 0.3
    );
}
