//! The Lyapunov function of Eq. 67 under Eq. 71, and the root-force identities.

mod common;
use common::*;
use proptest::prelude::*;
use slewlab::control::ConstantGain;
use slewlab::plant::{PlantParams, PointForce};
use slewlab::sim::{InitialState, Integrator, SimConfig};

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// M never increases, for random gains, meshes, steps, initial angles and integrators.
    /// Average acceleration and Gauss-Legendre match the discrete identity
    /// dM = dt * rate (at the midpoint, or the Gauss points) to round-off; Radau IIA may only
    /// fall further below it, by its non-negative numerical dissipation.
    #[test]
    fn m_never_increases_under_eq71(a in 0.2f64..5.0, b in 0.2f64..40.0, c in 0.01f64..2.0, k in 0.01f64..2.0,
                                    n in 1usize..12, dt in 1e-4f64..2e-2, theta in -2.0f64..2.0,
                                    with_force in any::<bool>(), scheme in 0usize..3) {
        let mut p = PlantParams::benchmark();
        if with_force { p.force = Some(PointForce { f: -0.02, x_f: 0.35 }); }
        let law = Box::new(ConstantGain { a, b, c, k });
        let mut cfg = SimConfig::new(dt, 400.0 * dt);
        cfg.integrator = [Integrator::average_acceleration(), Integrator::GaussLegendre2, Integrator::RadauIIA2][scheme];
        let (s, rec) = run(p, n, law, InitialState { theta, theta_dot: 0.0 }, cfg, 1);
        prop_assert_eq!(s.violations, 0, "max increase {:e}, M0 {:e}", s.max_increase, s.m0);
        // The monitor's tolerance: 1e-12 |M(0)|, or 1e-12 times the size of M's terms when
        // they cancel (the point force's potential is negative).
        let tol = s.tolerance;
        prop_assert!(s.max_increase <= tol);
        let dm = rec.signal("lyapunov/dM");
        let pred = rec.signal("lyapunov/dM_predicted");
        if scheme < 2 {
            let worst = max_diff(&dm[1..], &pred[1..]);
            prop_assert!(worst <= tol, "identity residual {worst:e}");
        } else {
            let worst = dm[1..].iter().zip(&pred[1..]).map(|(d, p)| d - p).fold(f64::MIN, f64::max);
            prop_assert!(worst <= tol, "Radau IIA rose above the identity by {worst:e}");
        }
    }
}

#[test]
fn root_forces_balance_the_hub_to_round_off() {
    // T = l0 S0 - M0 from the root reactions against the hub equation tau - I_r thetaddot.
    let (summary, rec) = fig4(64, 1e-3, 3.0, 1);
    // One factorization for the initial accelerations, one for every step after it.
    assert_eq!(summary.factorizations, 2);
    let p = PlantParams::benchmark();
    let t_react: Vec<f64> = rec
        .signal("beam/root_shear")
        .iter()
        .zip(rec.signal("beam/root_moment"))
        .map(|(s, m)| p.l0 * s - m)
        .collect();
    let t_hub: Vec<f64> = rec
        .signal("hub/torque")
        .iter()
        .zip(rec.signal("hub/theta_ddot"))
        .map(|(t, a)| t - p.ir * a)
        .collect();
    let resid = max_diff(&t_react, &t_hub);
    // Round-off of the reaction rows: eps times the stiffness force scale, about
    // (12 EI / h^3) * h^2 * |w''| at the root, times a modest safety factor.
    let h = p.l / 64.0;
    let scale = 12.0 * p.ei / h * 1.0; // |w''| <= 1 /m here
    assert!(
        resid < 100.0 * f64::EPSILON * scale,
        "residual {resid:e} vs bound {:e}",
        100.0 * f64::EPSILON * scale
    );
    assert!(max_abs(&t_react) > 1e-3, "T must not vanish trivially");
}

#[test]
fn fig8_settles_where_m_is_least() {
    // Eq. 71 with the constant force: theta -> b f x_f / c and tau -> -f x_f (BENCHMARK.md).
    let mut p = PlantParams::benchmark();
    let (f, x_f) = (-0.01, 0.6);
    p.force = Some(PointForce { f, x_f });
    let law = ConstantGain::paper();
    let (_, rec) = run(
        p,
        16,
        Box::new(law),
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        SimConfig::new(2e-3, 200.0),
        100,
    );
    let th = *rec.signal("hub/theta").last().unwrap();
    let tau = *rec.signal("hub/torque").last().unwrap();
    let th_star = law.b * f * x_f / law.c;
    assert!((th - th_star).abs() < 1e-4, "theta {th} vs {th_star}");
    assert!((tau + f * x_f).abs() < 1e-6, "tau {tau} vs {}", -f * x_f);
}
