//! The ablations of issue 4 undo two design choices and show, in the Lyapunov monitor and
//! against the exact roots, why they matter.

use slewlab::analysis::exact::{ExactModel, Problem};
use slewlab::analysis::modes::{closed_loop_poles_with, LoopT};
use slewlab::scenario::{Overrides, Scenario, ScenarioError};
use slewlab::sim::record::Recorder;
use slewlab::sim::{RunSummary, Status};

fn load(file: &str, edits: &[(&str, &str)], t_end: f64) -> Scenario {
    let path = format!("{}/data/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{file} has no {a:?}");
        text = text.replace(a, b);
    }
    let ov = Overrides {
        t_end: Some(t_end),
        ..Default::default()
    };
    Scenario::parse(&text, &path, file, &ov).unwrap()
}

fn run(sc: &Scenario) -> (RunSummary, Recorder) {
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec]).unwrap();
    (s, rec)
}

#[test]
fn shape_derivative_root_forces_break_the_identity_and_the_poles() {
    let ab = load("ablation_shape_derivatives.toml", &[], 5.0);
    let method = load(
        "ablation_shape_derivatives.toml",
        &[(
            "root_forces = \"shape_derivatives\"",
            "root_forces = \"reaction\"",
        )],
        5.0,
    );
    let (sa, ra) = run(&ab);
    let (sm, _) = run(&method);
    // The method keeps the identity to round-off; the ablation misses it by orders of magnitude.
    assert!(
        sm.max_identity_residual < 1e-14,
        "{}",
        sm.max_identity_residual
    );
    assert!(
        sa.max_identity_residual > 1e-10,
        "{}",
        sa.max_identity_residual
    );
    // T = l0 S0 - M0 no longer balances the hub: tau - I_r thetaddot differs from it.
    let ir = ab.plant.ir;
    let (tau, thdd, s0, m0) = (
        ra.signal("hub/torque"),
        ra.signal("hub/theta_ddot"),
        ra.signal("beam/root_shear"),
        ra.signal("beam/root_moment"),
    );
    let worst = (1..tau.len())
        .map(|i| (tau[i] - ir * thdd[i] - (ab.plant.l0 * s0[i] - m0[i])).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-6, "T balance {worst:e}");
    // Against the exact roots: within 1e-6 with reactions, far outside with derivatives.
    let plant = ab.plant();
    let law = ab.law.controller().law();
    let exact = ExactModel::new(&ab.plant, Problem::ClosedLoop(law.clone()));
    let sd = LoopT::ShapeDerivatives(plant.derivative_torque_coefficients(), plant.damp_stiff());
    for (lt, ok) in [(LoopT::Reaction, true), (sd, false)] {
        let poles = closed_loop_poles_with(&plant, &law, lt).unwrap();
        let worst = poles
            .iter()
            .take(6)
            .map(|s| {
                let (e, _) = exact.refine(*s).unwrap();
                (s - e).norm() / e.norm()
            })
            .fold(0.0, f64::max);
        assert_eq!(worst < 1e-6, ok, "{lt:?}: {worst:e}");
    }
}

#[test]
fn a_lagged_loop_destabilizes_a_light_hub() {
    let lagged = load("ablation_lagged_loop.toml", &[], 1.0);
    let (s, _) = run(&lagged);
    assert!(
        matches!(s.status, Status::Diverged { .. }),
        "{:?}",
        s.status
    );
    assert!(
        s.violations > 0,
        "the monitor flags the increases before the blow-up"
    );
    let implicit = load(
        "ablation_lagged_loop.toml",
        &[(
            "algebraic_loop = \"lagged\"",
            "algebraic_loop = \"implicit\"",
        )],
        1.0,
    );
    let (s, _) = run(&implicit);
    assert_eq!(s.status, Status::Complete);
    assert_eq!(s.violations, 0);
    assert!(
        s.max_identity_residual < 1e-13,
        "{}",
        s.max_identity_residual
    );
    // With the benchmark's hub the lagged loop is stable but misses the identity.
    let heavy = load(
        "ablation_lagged_loop.toml",
        &[("Ir = 0.001 ", "Ir = 0.25 ")],
        1.0,
    );
    let (s, _) = run(&heavy);
    assert_eq!(s.status, Status::Complete);
    assert!(
        s.max_identity_residual > 1e-9,
        "{}",
        s.max_identity_residual
    );
}

#[test]
fn ablations_need_the_newmark_family() {
    let path = format!(
        "{}/data/scenarios/ablation_lagged_loop.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("integrator = \"newmark\"", "integrator = \"radau\"");
    let e = Scenario::parse(&text, "x", "x", &Overrides::default()).unwrap_err();
    let ScenarioError::Invalid { problems, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(problems[0].key, "[numerics]", "{e}");
}
