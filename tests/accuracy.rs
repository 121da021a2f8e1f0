//! Each scenario's discretization against a converged reference, over the start-up where
//! the errors live (the README's accuracy table covers the full runs).
//!
//! Reference: Radau IIA, N = 256 graded, dt = dt / 8. The bounds are those that issue 2
//! sets against the exact PDE solution. The reference's own distance from N = 512 is
//! 2.4e-5 (tau) and 1.8e-4 (S0) of peak, well inside the margins asserted here.

mod common;
use common::*;
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;

fn run_scenario(file: &str, elements: usize, dt: f64, t_end: f64) -> Recorder {
    let ov = Overrides {
        elements: Some(elements as i64),
        dt: Some(dt),
        t_end: Some(t_end),
        integrator: None,
    };
    let path = format!("{}/data/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::parse(&text, &path, file, &ov).unwrap();
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every((1e-3 / dt).round() as u64);
    sim.run(&mut [&mut rec]).unwrap();
    rec
}

#[test]
fn every_scenario_at_n64_dt1ms_meets_the_bounds() {
    for file in [
        "fig4_pd.toml",
        "fig5_filter.toml",
        "fig6_observer.toml",
        "fig7_prefilter.toml",
        "fig8_pd_force.toml",
        "fig9_integral_force.toml",
        "combined_rof.toml",
    ] {
        check(file);
    }
}

fn check(file: &str) {
    let t_end = 1.0;
    let reference = run_scenario(file, 256, 1.25e-4, t_end);
    let run = run_scenario(file, 64, 1e-3, t_end);
    let rel = |sig: &str| {
        max_diff(run.signal(sig), reference.signal(sig)) / max_abs(reference.signal(sig))
    };
    let theta = max_diff(run.signal("hub/theta"), reference.signal("hub/theta"));
    let (m0, tau, s0) = (
        rel("beam/root_moment"),
        rel("hub/torque"),
        rel("beam/root_shear"),
    );
    eprintln!("{file}: theta {theta:.2e} rad, M0 {m0:.2e}, tau {tau:.2e}, S0 {s0:.2e} of peak");
    assert!(theta < 1e-6, "{file}: theta error {theta:e}");
    assert!(m0 < 1e-4, "{file}: M0 error {m0:e}");
    assert!(tau < 1e-3, "{file}: tau error {tau:e}");
    assert!(s0 < 5e-3, "{file}: S0 error {s0:e}");
}
