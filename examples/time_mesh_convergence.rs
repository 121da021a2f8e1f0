//! Reproduces the README's accuracy table. fig4 (or fig8 with the argument `fig8`) runs
//! with each integrator at several meshes and steps. Each run is compared with a converged
//! reference: Radau IIA (L-stable, so stiff Kelvin-Voigt components decay as in the PDE),
//! N = 256 graded to the root (grading 0.25), dt = 1.25e-4 s. The first rows check that
//! reference against a finer mesh and step.
//!
//! ```sh
//! cargo run --release --example time_mesh_convergence          # fig4
//! cargo run --release --example time_mesh_convergence fig8     # fig8
//! ```

use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams, PointForce};
use slewlab::sim::record::Recorder;
use slewlab::sim::*;

const SIGNALS: [&str; 4] = [
    "hub/theta",
    "beam/root_moment",
    "hub/torque",
    "beam/root_shear",
];

fn run(n: usize, g: f64, dt: f64, integ: Integrator, force: bool, t_end: f64) -> Recorder {
    let mut p = PlantParams::benchmark();
    if force {
        p.force = Some(PointForce { f: -0.01, x_f: 0.6 });
    }
    let mut cfg = SimConfig::new(dt, t_end);
    cfg.integrator = integ;
    let init = InitialState {
        theta: -std::f64::consts::FRAC_PI_3,
        theta_dot: 0.0,
    };
    let mesh = slewlab::solvers::hermite::Mesh::graded(p.l0, p.l, n, g);
    let plant = Plant::with_mesh(p, mesh);
    let mut sim = Simulation::new(plant, Box::new(ConstantGain::paper()), init, cfg).unwrap();
    // Records at multiples of 1 ms, so that every run shares the reference's times.
    let mut rec = Recorder::every((1e-3 / dt).round() as u64);
    sim.run(&mut [&mut rec]).unwrap();
    rec
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, b| a.max(b.abs()))
}

fn main() {
    let force = std::env::args().nth(1).is_some_and(|a| a == "fig8");
    let t_end = if force { 60.0 } else { 30.0 };
    let gauss = Integrator::GaussLegendre2;
    let newmark = Integrator::average_acceleration();
    let reference = run(256, 0.25, 1.25e-4, Integrator::RadauIIA2, force, t_end);
    println!("max error over t relative to the signal's peak (theta: absolute, rad)");
    let radau = Integrator::RadauIIA2;
    let cases = [
        (256, 1.0, 1.25e-4, radau),
        (512, 0.25, 1.25e-4, radau),
        (256, 0.25, 6.25e-5, radau),
        (64, 1.0, 1e-3, newmark),
        (64, 1.0, 5e-4, newmark),
        (64, 1.0, 2.5e-4, newmark),
        (64, 1.0, 1e-3, gauss),
        (64, 1.0, 5e-4, gauss),
        (32, 1.0, 1e-3, radau),
        (64, 1.0, 1e-3, radau),
        (128, 1.0, 1e-3, radau),
        (32, 0.25, 1e-3, radau),
        (64, 0.25, 1e-3, radau),
        (128, 0.25, 1e-3, radau),
        (64, 0.25, 5e-4, radau),
    ];
    for (n, g, dt, integ) in cases {
        let c = run(n, g, dt, integ, force, t_end);
        let name = match integ {
            Integrator::GaussLegendre2 => "gauss  ",
            Integrator::RadauIIA2 => "radau  ",
            Integrator::Newmark(p) if p.alpha != 0.0 => "hht    ",
            _ => "newmark",
        };
        let mut line = format!("{name} N={n:4} g={g:.2} dt={dt:.2e}:");
        for sig in SIGNALS {
            let (a, b) = (reference.signal(sig), c.signal(sig));
            let e = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let scale = if sig == "hub/theta" { 1.0 } else { peak(a) };
            line += &format!(" {}={:.2e}", sig.split('/').nth(1).unwrap(), e / scale);
        }
        println!("{line}");
    }
    // Where the remaining error of the recommended setting sits.
    let c = run(64, 0.25, 1e-3, Integrator::RadauIIA2, force, t_end);
    for sig in ["hub/torque", "beam/root_shear"] {
        let (a, b) = (reference.signal(sig), c.signal(sig));
        let pk = peak(a);
        let at = |i: usize| (a[i] - b[i]).abs() / pk;
        let after = |t0: f64| {
            (((t0 * 1000.0) as usize)..a.len())
                .map(at)
                .fold(0.0, f64::max)
        };
        println!(
            "radau N=64 g=0.25 dt=1e-3 {sig}: error at t=0 {:.2e}; max after 1 ms {:.2e}, after 10 ms {:.2e}, after 0.1 s {:.2e}",
            at(0), after(0.001), after(0.01), after(0.1)
        );
    }
    let th = reference.signal("hub/theta");
    println!(
        "reference final theta {:.8} at t = {t_end} s",
        th[th.len() - 1]
    );
}
