//! The free, undamped, uncontrolled system conserves energy and angular momentum.
//!
//! Average acceleration conserves both exactly for a linear system (the trapezoidal rule
//! preserves quadratic invariants and the hub row is a momentum balance), so the bound is
//! round-off accumulated over 10^4 steps: 1e-12 relative.

mod common;
use common::*;
use slewlab::control::TorqueTable;
use slewlab::plant::PlantParams;
use slewlab::sim::{InitialState, Integrator, SimConfig};

#[test]
fn energy_and_angular_momentum_are_conserved() {
    // Gauss-Legendre also preserves quadratic invariants exactly.
    for integrator in [
        Integrator::average_acceleration(),
        Integrator::GaussLegendre2,
    ] {
        conserved_under(integrator);
    }
}

fn conserved_under(integrator: Integrator) {
    let mut p = PlantParams::benchmark();
    p.eta = 0.0;
    p.tip_mass = 0.05; // a tip mass, so the test covers its terms too
    p.tip_inertia = 1e-4;
    let dt = 1e-3;
    // A torque pulse over the first 100 steps excites the beam; then the system is free.
    let pulse = TorqueTable {
        t: vec![0.0, 0.1 - dt, 0.1],
        tau: vec![0.3, 0.3, 0.0],
    };
    let (s, rec) = run(
        p,
        16,
        open_loop(pulse),
        InitialState {
            theta: 0.2,
            theta_dot: 0.0,
        },
        SimConfig::new(dt, 0.1 + 1e4 * dt),
        1,
    );
    assert_eq!(s.steps, 10_100);
    let h: Vec<f64> = rec
        .signal("lyapunov/H_hub")
        .iter()
        .zip(rec.signal("lyapunov/H_beam"))
        .map(|(a, b)| a + b)
        .collect();
    let l = rec.signal("diagnostics/angular_momentum");
    let (h0, l0) = (h[100], l[100]);
    assert!(
        h0 > 1e-3 && l0.abs() > 1e-2,
        "the pulse must excite the system: H = {h0}, L = {l0}"
    );
    let tip = rec.signal("beam/tip_deflection");
    assert!(max_abs(&tip[100..]) > 1e-3, "the beam must vibrate");
    let dh = max_diff(&h[100..], &vec![h0; h.len() - 100]) / h0;
    let dl = max_diff(&l[100..], &vec![l0; l.len() - 100]) / l0.abs();
    assert!(dh <= 1e-12, "{integrator:?}: energy drift {dh:.3e}");
    assert!(
        dl <= 1e-12,
        "{integrator:?}: angular momentum drift {dl:.3e}"
    );
}
