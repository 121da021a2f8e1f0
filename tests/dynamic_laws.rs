//! The dynamic laws of the example (Eqs. 72, 77-78, 79-80, 83): each step matches the
//! augmented function's discrete identity to round-off, and the certified functions never
//! increase, for random parameters, meshes, steps and both identity-keeping integrators.

mod common;
use common::*;
use proptest::prelude::*;
use slewlab::control::{Controller, IntegralAction, LowPassRate, MinimalObserver, Prefilter};
use slewlab::plant::PlantParams;
use slewlab::sim::{InitialState, Integrator, SimConfig};

fn check(
    law: Box<dyn Controller>,
    n: usize,
    dt: f64,
    theta: f64,
    gauss: bool,
) -> Result<(), TestCaseError> {
    let certified = law.certifies_decrease();
    let mut cfg = SimConfig::new(dt, 300.0 * dt);
    if gauss {
        cfg.integrator = Integrator::GaussLegendre2;
    }
    let (s, rec) = run(
        PlantParams::benchmark(),
        n,
        law,
        InitialState {
            theta,
            theta_dot: 0.0,
        },
        cfg,
        1,
    );
    if certified {
        prop_assert_eq!(
            s.violations,
            0,
            "max increase {:e}, M0 {:e}",
            s.max_increase,
            s.m0
        );
    }
    let worst = max_diff(
        &rec.signal("lyapunov/dM")[1..],
        &rec.signal("lyapunov/dM_predicted")[1..],
    );
    // The monitor's tolerance: 1e-12 |M(0)|, or more when r starts next to theta (see
    // tests/state_space_laws.rs, the near-equilibrium test).
    prop_assert!(
        worst <= s.tolerance,
        "identity residual {:e} vs tolerance {:e} (M0 {:e})",
        worst,
        s.tolerance,
        s.m0
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn low_pass_filter_m_f(a in 0.3f64..3.0, b in 0.3f64..30.0, c in 0.01f64..1.0, k1 in 0.05f64..2.0, t in 0.05f64..2.0,
                           n in 1usize..10, dt in 1e-4f64..1e-2, theta in -2.0f64..2.0, gauss in any::<bool>()) {
        check(Box::new(LowPassRate { a, b, c, k1, t }), n, dt, theta, gauss)?;
    }

    #[test]
    fn minimal_observer_m_o(a in 0.3f64..3.0, b in 0.3f64..30.0, c in 0.01f64..1.0, k in 0.05f64..2.0, lo in 0.1f64..5.0,
                            z0 in -1.0f64..1.0, n in 1usize..10, dt in 1e-4f64..1e-2, theta in -2.0f64..2.0, gauss in any::<bool>()) {
        let ir = PlantParams::benchmark().ir;
        check(Box::new(MinimalObserver { a, b, c, k, lo, z0, ir }), n, dt, theta, gauss)?;
    }

    #[test]
    fn prefilter_m_r(a in 0.3f64..3.0, b in 0.3f64..30.0, c in 0.01f64..1.0, k in 0.05f64..2.0, zeta in 0.2f64..2.0,
                     omega in 0.2f64..5.0, r in -2.0f64..2.0, n in 1usize..10, dt in 1e-4f64..1e-2, theta in -2.0f64..2.0,
                     gauss in any::<bool>()) {
        check(Box::new(Prefilter { a, b, c, k, zeta, omega, r, theta0: theta }), n, dt, theta, gauss)?;
    }

    #[test]
    fn integral_action_identity(a in 0.3f64..3.0, b in 0.3f64..30.0, c1 in 0.05f64..1.0, c2 in 0.0f64..0.2, k in 0.05f64..2.0,
                                n in 1usize..10, dt in 1e-4f64..1e-2, theta in -2.0f64..2.0, gauss in any::<bool>()) {
        check(Box::new(IntegralAction { a, b, c1, c2, k }), n, dt, theta, gauss)?;
    }
}

#[test]
fn observer_error_decays_as_exp_minus_lo_t() {
    // Eq. 26 with D = -L_o: e(t) = e(0) exp(-L_o t), whatever the beam does (separation).
    let ir = PlantParams::benchmark().ir;
    let law = MinimalObserver {
        a: 1.0,
        b: 21.0,
        c: 0.3,
        k: 0.55,
        lo: 1.0,
        z0: 0.0,
        ir,
    };
    let (_, rec) = run(
        PlantParams::benchmark(),
        16,
        Box::new(law),
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        SimConfig::new(1e-3, 3.0),
        1,
    );
    let (t, th, rate) = (
        rec.signal("time"),
        rec.signal("hub/theta"),
        rec.signal("hub/theta_dot"),
    );
    let e0 = law.error(th[0], rate[0], rec.states[0][0]);
    let worst = (0..t.len())
        .map(|i| (law.error(th[i], rate[i], rec.states[i][0]) - e0 * (-law.lo * t[i]).exp()).abs())
        .fold(0.0, f64::max);
    // The trapezoidal rule's error for de/dt = -L_o e over 3 s: about (L_o dt)^2 / 12 * L_o t |e0|.
    assert!(
        worst < 1e-6 * e0.abs(),
        "worst deviation {worst:e}, e0 = {e0}"
    );
}

#[test]
fn discrete_multiplier_finds_lambda_and_m_never_rises_between_updates() {
    // Eqs. 57-58 with the force of fig8: the equilibrium with theta = 0 needs
    // lambda* = b f x_f (the hub balance b tau + lambda = 0 with tau = -f x_f).
    use slewlab::control::DiscreteMultiplier;
    use slewlab::plant::PointForce;
    let mut p = PlantParams::benchmark();
    let (f, x_f) = (-0.01, 0.6);
    p.force = Some(PointForce { f, x_f });
    let law = DiscreteMultiplier {
        a: 1.0,
        b: 21.0,
        c1: 0.3,
        k: 0.55,
        lambda: 0.0,
        settle_rate: 1e-4,
        settle_time: 2.0,
        settled_for: 0.0,
        updates: 0,
    };
    let mut cfg = SimConfig::new(2e-3, 250.0);
    cfg.strict_lyapunov = true;
    let (s, rec) = run(
        p,
        16,
        Box::new(law),
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        cfg,
        50,
    );
    assert!(s.law_updates >= 2, "updates: {}", s.law_updates);
    assert_eq!(s.violations, 0);
    let theta_end = *rec.signal("hub/theta").last().unwrap();
    // Without the multiplier (fig8) theta settles at b f x_f / c = -0.42; each update contracts
    // the remaining offset, and two or more cut it more than 400-fold.
    assert!(theta_end.abs() < 1e-3, "theta {theta_end}");
    // Between updates the trapezoidal identity holds step by step (the strict run did not fail).
    let worst = max_diff(
        &rec.signal("lyapunov/dM")[1..],
        &rec.signal("lyapunov/dM_predicted")[1..],
    );
    assert!(worst <= 1e-12 * s.m0.abs(), "identity residual {worst:e}");
}

// The collocation steps solve their stages as one complex system (the tableau's complex
// eigenvalues); the real system of both stages is the reference. Both are exact solves of
// the same equations, so they agree to round-off: a wrong map of the pairs, of the border
// or of the law's states would show at O(1).
#[test]
fn complex_stage_solve_equals_the_real_one() {
    use slewlab::sim::StageSolve;
    // The benchmark plant, and one with mass-proportional damping (drag) and a tip mass.
    let mut dragged = PlantParams::benchmark();
    (
        dragged.rayleigh_alpha,
        dragged.tip_mass,
        dragged.tip_inertia,
    ) = (0.4, 0.05, 1e-4);
    let plants = [PlantParams::benchmark(), dragged];
    for (integrator, params) in [Integrator::RadauIIA2, Integrator::GaussLegendre2]
        .into_iter()
        .flat_map(|i| plants.clone().map(|p| (i, p)))
    {
        let rec = |stage_solve| {
            let mut cfg = SimConfig::new(2e-3, 0.6);
            cfg.integrator = integrator;
            cfg.stage_solve = stage_solve;
            let law = IntegralAction {
                a: 1.0,
                b: 3.0,
                c1: 0.4,
                c2: 0.1,
                k: 0.7,
            };
            let init = InitialState {
                theta: THETA0,
                theta_dot: 0.0,
            };
            run(params.clone(), 12, Box::new(law), init, cfg, 1).1
        };
        let (c, r) = (rec(StageSolve::Complex), rec(StageSolve::Real));
        for path in [
            "hub/theta",
            "hub/torque",
            "beam/root_shear",
            "beam/root_moment",
            "lyapunov/M",
        ] {
            let scale = max_abs(r.signal(path));
            let d = max_diff(c.signal(path), r.signal(path));
            assert!(
                d <= 1e-11 * scale,
                "{integrator:?} {path}: {d:e} of {scale:e}"
            );
        }
        let states = |r: &slewlab::sim::record::Recorder| r.states.concat();
        let (sc, sr) = (states(&c), states(&r));
        assert!(!sr.is_empty());
        assert!(
            max_diff(&sc, &sr) <= 1e-11 * max_abs(&sr),
            "{integrator:?} law states"
        );
    }
}
