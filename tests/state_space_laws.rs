//! The general state-space laws of Sec. III (`StateSpaceLaw`): the presets reproduce the
//! example's closed-form laws, Eq. 16's position-only form equals the rate form, and for
//! random PR filters, Luenberger observers, prefilters and their combinations each step
//! keeps the augmented function's discrete identity and never increases it.

mod common;
use common::*;
use nalgebra::DMatrix;
use proptest::prelude::*;
use slewlab::control::{
    CommandPrefilter, Controller, LowPassRate, LuenbergerObserver, MinimalObserver,
    PositiveRealFilter, Prefilter, StateSpaceLaw, StateSpaceSpec,
};
use slewlab::plant::PlantParams;
use slewlab::sim::record::Recorder;
use slewlab::sim::{InitialState, Integrator, RunSummary, SimConfig};

fn base() -> StateSpaceSpec {
    StateSpaceSpec {
        a: 1.0,
        b: 21.0,
        c: 0.3,
        k: 0.55,
        filter: None,
        observer: None,
        prefilter: None,
        ir: PlantParams::benchmark().ir,
        theta0: THETA0,
    }
}

fn go(
    law: Box<dyn Controller>,
    n: usize,
    dt: f64,
    steps: u32,
    integrator: Integrator,
) -> (RunSummary, Recorder) {
    let mut cfg = SimConfig::new(dt, steps as f64 * dt);
    cfg.integrator = integrator;
    run(
        PlantParams::benchmark(),
        n,
        law,
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        cfg,
        1,
    )
}

fn same_run(a: Box<dyn Controller>, b: Box<dyn Controller>, tol: f64) {
    let i = Integrator::average_acceleration();
    let (sa, ra) = go(a, 8, 1e-3, 3000, i);
    let (sb, rb) = go(b, 8, 1e-3, 3000, i);
    assert_eq!(sa.lyapunov_kind, sb.lyapunov_kind);
    for sig in ["hub/theta", "hub/torque", "beam/root_shear", "lyapunov/M"] {
        let (x, y) = (ra.signal(sig), rb.signal(sig));
        let d = max_diff(x, y);
        assert!(
            d <= tol * max_abs(x),
            "{sig}: {d:e} vs peak {:e}",
            max_abs(x)
        );
    }
}

#[test]
fn presets_reproduce_the_example_laws() {
    let (a, b, c, k) = (1.0, 21.0, 0.3, 0.55);
    same_run(
        Box::new(LowPassRate {
            a,
            b,
            c,
            k1: 0.55,
            t: 0.5,
        }),
        Box::new(StateSpaceLaw::new(StateSpaceSpec {
            filter: Some(PositiveRealFilter::low_pass(0.55, 0.5)),
            ..base()
        })),
        1e-11,
    );
    let ir = PlantParams::benchmark().ir;
    same_run(
        Box::new(MinimalObserver {
            a,
            b,
            c,
            k,
            lo: 1.0,
            z0: 0.0,
            ir,
        }),
        Box::new(StateSpaceLaw::new(StateSpaceSpec {
            observer: Some(LuenbergerObserver::minimal(1.0, 0.0)),
            ..base()
        })),
        1e-11,
    );
    same_run(
        Box::new(Prefilter {
            a,
            b,
            c,
            k,
            zeta: 0.7,
            omega: 1.0,
            r: 1.0,
            theta0: THETA0,
        }),
        Box::new(StateSpaceLaw::new(StateSpaceSpec {
            prefilter: Some(CommandPrefilter::second_order(0.7, 1.0, 1.0, THETA0)),
            ..base()
        })),
        1e-11,
    );
}

#[test]
fn position_only_form_equals_the_rate_form() {
    // Eq. 16: a strictly proper filter on thetadot equals (C A, C B) on theta - theta(0).
    let (fa, fb, fc) =
        pr_filter_matrices(&[(0.7, 0.3), (3.0, 0.4)], &[0.2, -0.4, 0.1, 0.3]).unwrap();
    let make = |position_only| {
        Box::new(StateSpaceLaw::new(StateSpaceSpec {
            filter: Some(PositiveRealFilter {
                a: fa.clone(),
                b: fb.clone(),
                c: fc.clone(),
                d: 0.0,
                position_only,
            }),
            ..base()
        })) as Box<dyn Controller>
    };
    assert!(
        make(true).certifies_decrease(),
        "{}",
        make(true).certificate()
    );
    same_run(make(false), make(true), 1e-10);
}

#[test]
fn full_order_observer_error_follows_eq_26() {
    // D = A - H C, E = H, G = B, N = I, L1 = I, L2 = 0 (Eqs. 21-25); e(t) = L1 e^{Dt} e(0).
    let (h1, h2) = (2.0, 3.0);
    let law = StateSpaceLaw::new(StateSpaceSpec {
        observer: Some(LuenbergerObserver {
            d: DMatrix::from_row_slice(2, 2, &[0.0, -h1, 1.0, -h2]),
            e: DMatrix::from_column_slice(2, 1, &[h1, h2]),
            g: DMatrix::from_column_slice(2, 1, &[1.0, 0.0]),
            l1: DMatrix::identity(2, 2),
            l2: DMatrix::zeros(2, 1),
            z0: vec![0.1, THETA0 + 0.05],
        }),
        ..base()
    });
    assert!(law.certifies_decrease(), "{}", law.certificate());
    assert!((law.n_obs() - DMatrix::<f64>::identity(2, 2)).norm() < 1e-14);
    let (s, rec) = go(
        Box::new(law),
        8,
        1e-3,
        3000,
        Integrator::average_acceleration(),
    );
    assert_eq!(s.violations, 0);
    // L1 = I, L2 = 0: the rate estimate is z_1.
    let (t, rate) = (rec.signal("time"), rec.signal("hub/theta_dot"));
    let est: Vec<f64> = rec.states.iter().map(|x| x[0]).collect();
    // de/dt = D e with e(0) = (0.1, 0.05): closed form through the matrix exponential.
    let d = DMatrix::from_row_slice(2, 2, &[0.0, -h1, 1.0, -h2]);
    let e0 = nalgebra::DVector::from_column_slice(&[0.1, 0.05]);
    let worst = (0..t.len())
        .map(|i| ((d.clone() * t[i]).exp() * &e0)[0] - (est[i] - rate[i]))
        .fold(0.0f64, |m, x| m.max(x.abs()));
    // The trapezoidal rule's error over 3 s with |D| ~ 3: about (3 dt)^2 / 12 * 3 * 3 |e0|.
    assert!(worst < 1e-6, "worst deviation {worst:e}");
}

#[test]
fn a_start_next_to_the_command_is_monitored_to_its_round_off() {
    // Command 1e-5 rad away from a start at rest: M(0) = Q (1e-5)^2 / 2 ~ 1e-11, while
    // theta and the prefilter state are ~1 rad, so every step rounds V by about
    // eps Q 1e-5 ~ 1e-21, a hundred times 1e-12 M(0). A tolerance scaled by M(0) alone
    // (1.9e-23 here) sat 56 times below the identity's residual (1.1e-21), so any step
    // whose dissipation fell below the round-off counted as a violation.
    let law = StateSpaceLaw::new(StateSpaceSpec {
        prefilter: Some(CommandPrefilter::second_order(0.7, 2.0, 1e-5, THETA0)),
        ..base()
    });
    let mut cfg = SimConfig::new(1e-4, 0.2);
    cfg.strict_lyapunov = true;
    let (s, rec) = run(
        PlantParams::benchmark(),
        2,
        Box::new(law),
        InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        },
        cfg,
        1,
    );
    assert_eq!(s.violations, 0, "max increase {:e}", s.max_increase);
    let worst = max_diff(
        &rec.signal("lyapunov/dM")[1..],
        &rec.signal("lyapunov/dM_predicted")[1..],
    );
    assert!(worst <= s.tolerance, "{worst:e} vs {:e}", s.tolerance);
    // Still fine enough to see a relative change of 1e-5 in M: the scale is about
    // sqrt(2 Q M(0)) |theta| per coordinate, 3e5 M(0) in all here (tolerance 2.8e-7 M(0),
    // 5000 times the residual).
    assert!(
        s.tolerance < 1e-5 * s.m0,
        "tolerance {:e} vs M0 {:e}",
        s.tolerance,
        s.m0
    );
}

fn check(law: StateSpaceLaw, n: usize, dt: f64, gauss: bool) -> Result<(), TestCaseError> {
    prop_assert!(law.certifies_decrease(), "{}", law.certificate());
    let integrator = if gauss {
        Integrator::GaussLegendre2
    } else {
        Integrator::average_acceleration()
    };
    let (s, rec) = go(Box::new(law), n, dt, 300, integrator);
    prop_assert_eq!(
        s.violations,
        0,
        "max increase {:e}, M0 {:e}",
        s.max_increase,
        s.m0
    );
    let worst = max_diff(
        &rec.signal("lyapunov/dM")[1..],
        &rec.signal("lyapunov/dM_predicted")[1..],
    );
    // The monitor's tolerance, 1e-12 max(|M(0)|, scale): about 4500 eps times what M's
    // rounding is proportional to, which next to the equilibrium is not M(0) (see the
    // near-equilibrium test).
    prop_assert!(
        worst <= s.tolerance,
        "identity residual {:e} vs tolerance {:e} (M0 {:e})",
        worst,
        s.tolerance,
        s.m0
    );
    Ok(())
}

fn pr_filter(d_zero: bool) -> impl Strategy<Value = PositiveRealFilter> {
    (1usize..=3)
        .prop_flat_map(move |n| {
            (
                proptest::collection::vec((0.1f64..5.0, 0.05f64..2.0), n),
                proptest::collection::vec(-0.5f64..0.5, n * n),
                if d_zero {
                    Just(0.0).boxed()
                } else {
                    (0.05f64..1.0).boxed()
                },
            )
        })
        .prop_filter_map("conditioning", |(poles, t, d)| {
            let (a, b, c) = pr_filter_matrices(&poles, &t)?;
            Some(PositiveRealFilter {
                a,
                b,
                c,
                d,
                position_only: false,
            })
        })
}

fn luenberger() -> impl Strategy<Value = LuenbergerObserver> {
    prop_oneof![
        (0.2f64..5.0, -1.0f64..1.0).prop_map(|(lo, z0)| LuenbergerObserver::minimal(lo, z0)),
        (0.2f64..6.0, 0.2f64..6.0, -0.5f64..0.5, -0.5f64..0.5).prop_map(|(h1, h2, z1, z2)| {
            LuenbergerObserver {
                d: DMatrix::from_row_slice(2, 2, &[0.0, -h1, 1.0, -h2]),
                e: DMatrix::from_column_slice(2, 1, &[h1, h2]),
                g: DMatrix::from_column_slice(2, 1, &[1.0, 0.0]),
                l1: DMatrix::identity(2, 2),
                l2: DMatrix::zeros(2, 1),
                z0: vec![z1, z2],
            }
        }),
    ]
}

fn prefilter() -> impl Strategy<Value = CommandPrefilter> {
    prop_oneof![
        (0.2f64..2.0, 0.2f64..5.0, -2.0f64..2.0)
            .prop_map(|(z, w, r)| CommandPrefilter::second_order(z, w, r, THETA0)),
        (
            proptest::collection::vec((0.2f64..4.0, -1.0f64..1.0), 3),
            proptest::collection::vec(-0.5f64..0.5, 9),
            -0.5f64..0.5,
            -2.0f64..2.0
        )
            .prop_filter_map("conditioning", |(poles, t, d, r)| {
                let (a, b, c) = pr_filter_matrices(&poles, &t)?;
                Some(CommandPrefilter {
                    a,
                    b,
                    c,
                    d,
                    r,
                    x0: None,
                })
            }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_pr_filters_m_f(f in prop_oneof![pr_filter(true), pr_filter(false)], c in 0.01f64..1.0,
                             n in 1usize..8, dt in 1e-4f64..5e-3, gauss in any::<bool>()) {
        check(StateSpaceLaw::new(StateSpaceSpec { c, filter: Some(f), ..base() }), n, dt, gauss)?;
    }

    #[test]
    fn random_luenberger_observers_m_o(o in luenberger(), k in 0.05f64..2.0, n in 1usize..8,
                                       dt in 1e-4f64..5e-3, gauss in any::<bool>()) {
        check(StateSpaceLaw::new(StateSpaceSpec { k, observer: Some(o), ..base() }), n, dt, gauss)?;
    }

    #[test]
    fn random_prefilters_m_r(p in prefilter(), k in 0.05f64..2.0, c in 0.01f64..1.0, n in 1usize..8,
                             dt in 1e-4f64..5e-3, gauss in any::<bool>()) {
        check(StateSpaceLaw::new(StateSpaceSpec { k, c, prefilter: Some(p), ..base() }), n, dt, gauss)?;
    }

    #[test]
    fn random_combinations_m_rof(f in pr_filter(false), o in luenberger(), p in prefilter(), c in 0.01f64..1.0,
                                 n in 1usize..8, dt in 1e-4f64..5e-3, gauss in any::<bool>()) {
        check(StateSpaceLaw::new(StateSpaceSpec { c, filter: Some(f), observer: Some(o), prefilter: Some(p), ..base() }),
              n, dt, gauss)?;
    }
}
