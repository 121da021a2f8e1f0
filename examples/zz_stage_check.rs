use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams};
use slewlab::record::Recorder;
use slewlab::sim::{InitialState, Integrator, SimConfig, Simulation, StageSolve};
use slewlab_solvers::hermite::Mesh;
fn rec(n: usize, ss: StageSolve, integ: Integrator) -> Recorder {
    let p = PlantParams::benchmark();
    let plant = Plant::with_mesh(p.clone(), Mesh::graded(p.l0, p.l, n, 0.25));
    let mut cfg = SimConfig::new(1e-3, 0.1);
    cfg.integrator = integ;
    cfg.stage_solve = ss;
    let mut sim = Simulation::new(
        plant,
        Box::new(ConstantGain::paper()),
        InitialState {
            theta: -1.0471975511965976,
            theta_dot: 0.0,
        },
        cfg,
    )
    .unwrap();
    let mut r = Recorder::every(1);
    sim.run(&mut [&mut r]).unwrap();
    r
}
fn main() {
    let integ = if std::env::args().nth(1).as_deref() == Some("gauss") {
        Integrator::GaussLegendre2
    } else {
        Integrator::RadauIIA2
    };
    let base = rec(2048, StageSolve::Real, integ);
    let base_c = rec(2048, StageSolve::Complex, integ);
    for n in [4096usize, 16384, 65536] {
        for (name, ss) in [("complex", StageSolve::Complex), ("real", StageSolve::Real)] {
            let c = rec(n, ss, integ);
            let mut line = format!("N {n} {name}:");
            for path in [
                "hub/theta",
                "hub/torque",
                "beam/root_shear",
                "beam/tip_deflection",
            ] {
                let (a, b) = (c.signal(path), base.signal(path));
                let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let d = a
                    .iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                line += &format!(" {path} {:.2e}", d / scale);
            }
            println!("{line}");
        }
    }
    let d = base_c
        .signal("hub/torque")
        .iter()
        .zip(base.signal("hub/torque"))
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    println!("N 2048 complex vs real torque abs {d:.2e}");
}
