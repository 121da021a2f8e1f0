#![allow(dead_code)]
//! Helpers shared by the integration tests.

use slewlab::control::{ConstantGain, Controller, OpenLoop, TorqueTable};
use slewlab::plant::{Plant, PlantParams};
use slewlab::record::Recorder;
use slewlab::sim::{InitialState, RunSummary, SimConfig, Simulation};

pub const THETA0: f64 = -std::f64::consts::FRAC_PI_3;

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
