#![allow(dead_code)]
//! Helpers shared by the integration tests.

use slewlab::control::{ConstantGain, Controller, OpenLoop, TorqueTable};
use slewlab::plant::{Plant, PlantParams};
use slewlab::sim::record::Recorder;
use slewlab::sim::{InitialState, Integrator, RunSummary, SimConfig, Simulation};
use slewlab::solvers::newmark::NewmarkParams;

pub const THETA0: f64 = -std::f64::consts::FRAC_PI_3;

/// Every integrator, by name: average acceleration, HHT (alpha = -0.1), Gauss-Legendre and
/// Radau IIA.
pub fn integrators() -> [(&'static str, Integrator); 4] {
    [
        ("average acceleration", Integrator::average_acceleration()),
        (
            "HHT",
            Integrator::Newmark(NewmarkParams::hht(-0.1).unwrap()),
        ),
        ("Gauss-Legendre", Integrator::GaussLegendre2),
        ("Radau IIA", Integrator::RadauIIA2),
    ]
}

/// Runs and records every `every`-th step.
pub fn run(
    params: PlantParams,
    n: usize,
    law: Box<dyn Controller>,
    init: InitialState,
    cfg: SimConfig,
    every: u64,
) -> (RunSummary, Recorder) {
    let mut sim =
        Simulation::new(Plant::new(params, n), law, init, cfg).expect("simulation set-up");
    let mut rec = Recorder::every(every);
    let s = sim.run(&mut [&mut rec]).expect("run");
    (s, rec)
}

/// The fig4 set-up at a given mesh, step and end time.
pub fn fig4(n: usize, dt: f64, t_end: f64, every: u64) -> (RunSummary, Recorder) {
    run(
        PlantParams::benchmark(),
        n,
        Box::new(ConstantGain::paper()),
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        SimConfig::new(dt, t_end),
        every,
    )
}

pub fn open_loop(table: TorqueTable) -> Box<dyn Controller> {
    Box::new(OpenLoop { torque: table })
}

pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

use nalgebra::DMatrix;

/// A random positive-real SISO filter `d + sum_i r_i / (s + p_i)` (each term PR, so the sum
/// is) in random well-conditioned coordinates, as `(A, B, C)`. `poles` holds `(gap, r_i)`:
/// the poles are the cumulative sums of the gaps, so they are distinct and the
/// realization is minimal.
pub fn pr_filter_matrices(
    poles: &[(f64, f64)],
    t: &[f64],
) -> Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let n = poles.len();
    let tm = DMatrix::from_row_slice(n, n, t) + DMatrix::identity(n, n) * 2.0;
    let ti = tm.clone().try_inverse()?;
    if tm.clone().svd(false, false).singular_values.min() < 0.3 {
        return None;
    }
    let p: Vec<f64> = poles
        .iter()
        .scan(0.0, |s, x| {
            *s += x.0;
            Some(*s)
        })
        .collect();
    let a0 = DMatrix::from_fn(n, n, |i, j| if i == j { -p[i] } else { 0.0 });
    let b0 = DMatrix::from_element(n, 1, 1.0);
    let c0 = DMatrix::from_fn(1, n, |_, j| poles[j].1);
    Some((&tm * a0 * &ti, &tm * b0, c0 * ti))
}

/// Runs the `slewlab` binary with `args` in `dir`.
pub fn slewlab(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_slewlab"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run slewlab")
}

/// Asserts that a slewlab run succeeded, showing its stderr if not, and returns its stdout.
pub fn succeeded(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The path of a scenario file in `data/scenarios`.
pub fn scenario(name: &str) -> String {
    format!("{}/data/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}
