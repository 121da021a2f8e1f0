//! `slewlab design` (issue 27): the pole count against every eigenvalue, a plant whose
//! optimum is known in closed form, the designs of Eq. 71 and Eq. 72 against the
//! independent optima of `data/reference/design_fig4.toml`, the torque at t = 0+, and a
//! proptest that an uncertified point is never returned and that a seed fixes the answer.

use proptest::prelude::*;
use slewlab::analysis::design::certify::poles_right_of;
use slewlab::analysis::design::{
    run_metrics, search, Constraint, Metric, Objective, Optimizer, Options, Outcome, Problem, Var,
};
use slewlab::analysis::modes::{closed_loop_poles_by, Method};
use slewlab::analysis::pencil::LoopT;
use slewlab::control::Verdict;
use slewlab::scenario::{Overrides, Scenario};
use std::sync::atomic::AtomicBool;

fn root() -> String {
    env!("CARGO_MANIFEST_DIR").to_string()
}

fn scenario_text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/data/scenarios/{name}.toml", root())).unwrap()
}

fn parse(text: &str, elements: Option<i64>) -> Scenario {
    let ov = Overrides {
        elements,
        ..Default::default()
    };
    Scenario::parse(text, "test", "test", &ov).unwrap()
}

fn problem(
    text: &str,
    elements: Option<i64>,
    vars: &[(&str, f64, f64)],
    objective: &str,
    constraints: &[&str],
) -> Problem {
    let ov = Overrides {
        elements,
        ..Default::default()
    };
    let sc = Scenario::parse(text, "test", "test", &ov).unwrap();
    Problem::new(
        sc,
        "test",
        vars.iter()
            .map(|&(k, lo, hi)| Var {
                key: k.into(),
                lo,
                hi,
            })
            .collect(),
        Objective::parse(objective).unwrap(),
        constraints
            .iter()
            .map(|c| Constraint::parse(c).unwrap())
            .collect(),
        ov,
    )
    .unwrap()
}

fn run(p: &Problem, budget: usize, multistart: usize, seed: u64, polish: bool) -> Outcome {
    let opts = Options {
        optimizer: Optimizer::NelderMead,
        budget,
        multistart,
        seed,
        polish,
        sd_tolerance: 1e-10,
    };
    search(p, &opts, &AtomicBool::new(false), &|_| {})
}

#[test]
fn the_pole_count_equals_the_count_of_every_eigenvalue() {
    // Every pole by the dense eigensolver, against the argument-principle count, right of
    // lines through the slow poles, the Kelvin-Voigt cluster near -1/eta = -200 and the
    // fast overdamped poles.
    for name in [
        "fig4_pd",
        "fig5_filter",
        "fig6_observer",
        "fig9_integral_force",
        // Two beams (issue 28): Z(s) = T / theta sums the beams', and the clamped count
        // runs over both.
        "spacecraft_two_arrays",
    ] {
        let text = scenario_text(name);
        for n in [4, 16] {
            let sc = parse(&text, Some(n));
            let (plant, law) = (sc.plant(), sc.law.controller().law());
            let all = closed_loop_poles_by(
                &plant,
                &law,
                LoopT::Reaction,
                Method::Dense,
                20,
                &mut |_| {},
            )
            .unwrap();
            for x0 in [
                5.0, 0.0, -0.05, -0.13, -0.5, -0.7, -1.5, -30.0, -199.0, -350.0, -1e4,
            ] {
                if all.iter().any(|s| (s.re - x0).abs() < 1e-6) {
                    continue;
                }
                let want = all.iter().filter(|s| s.re > x0).count();
                let got = poles_right_of(&plant, &law, x0).unwrap();
                assert_eq!(got.right, want, "{name}, N = {n}, x0 = {x0}: {got:?}");
            }
        }
    }
}

#[test]
fn a_nearly_rigid_beam_has_the_closed_form_optimum_a_double_root_at_the_gain_bound() {
    // A light, stiff beam: with T = I_beam thetaddot, Eq. 71 closes as
    // J thetaddot + k thetadot + c theta = 0, J = a I_r + b I_beam. For c <= c_max the fastest
    // decay is the double root at k = 2 sqrt(c_max J), alpha = sqrt(c_max / J). The beam's own
    // poles decay at eta omega^2 / 2 (about 300 1/s here) and its flexibility moves the
    // optimum by about (alpha / omega_1)^2 = 2e-5 relative.
    let text = scenario_text("fig4_pd")
        .replace("EI = 0.045", "EI = 1.0")
        .replace("rhoA = 0.2 ", "rhoA = 1e-4 ");
    let p = problem(
        &text,
        Some(8),
        &[("c", 0.01, 0.5), ("k", 0.01, 3.0)],
        "decay_rate",
        &[],
    );
    let o = run(&p, 120, 2, 7, true);
    let best = o.best.unwrap();
    let pl = p.base.plant();
    let j = 1.0 * pl.params.ir + 21.0 * pl.i_beam;
    let (alpha, k) = ((0.5 / j).sqrt(), 2.0 * (0.5 * j).sqrt());
    let got = best.metrics.get(Metric::DecayRate);
    assert!((got - alpha).abs() < 1e-4 * alpha, "alpha {got} vs {alpha}");
    assert_eq!(best.params[0], 0.5, "c at its bound");
    assert!(
        (best.params[1] - k).abs() < 1e-3 * k,
        "k {} vs {k}",
        best.params[1]
    );
    let pol = o
        .polish
        .unwrap()
        .adopted
        .expect("the polish solves the double root");
    assert_eq!((pol.structure.real, pol.structure.pairs), (2, 0));
    // The eigensolver stalls at a double root (eps^(1/2)); the polish reaches it.
    assert!(best.decay.unwrap().margin.is_some());
}

/// `[table]`'s `key` of the reference file.
fn reference(table: &str, key: &str) -> f64 {
    let text =
        std::fs::read_to_string(format!("{}/data/reference/design_fig4.toml", root())).unwrap();
    let doc: toml::Value = toml::from_str(&text).unwrap();
    doc[table][key].as_float().unwrap()
}

#[test]
fn eq71_and_eq72_designs_match_the_independent_optima() {
    let fig4 = scenario_text("fig4_pd");
    let fig5 = scenario_text("fig5_filter");
    type Case<'a> = (&'a str, &'a str, Vec<(&'a str, f64, f64)>, f64);
    let cases: [Case; 3] = [
        (
            "eq71_ck",
            &fig4,
            vec![("c", 0.01, 3.0), ("k", 0.01, 3.0)],
            1e-3,
        ),
        (
            "eq71_ckb",
            &fig4,
            vec![("c", 0.01, 3.0), ("k", 0.01, 3.0), ("b", 1.0, 60.0)],
            1e-2,
        ),
        (
            "eq72_ck1t",
            &fig5,
            vec![("c", 0.01, 3.0), ("k1", 0.01, 3.0), ("T", 0.01, 5.0)],
            1e-2,
        ),
    ];
    for (table, text, vars, tol) in cases {
        let p = problem(text, None, &vars, "decay_rate", &[]);
        let o = run(&p, 300, 2, 2026, true);
        let best = o.best.expect("a feasible design");
        let got = best.metrics.get(Metric::DecayRate);
        let want = reference(table, "alpha");
        let rel = (got - want).abs() / want;
        assert!(rel < tol, "{table}: alpha {got} vs {want} ({rel:.1e})");
        // The polish reaches the coalescence: well inside the issue's tolerance.
        assert!(
            rel < 1e-6,
            "{table}: alpha {got} vs {want} ({rel:.1e}): the polish missed"
        );
        for (i, (k, _, _)) in vars.iter().enumerate() {
            let w = reference(table, k);
            assert!(
                (best.params[i] - w).abs() < 1e-5 * w.abs(),
                "{table}: {k} = {} vs {w}",
                best.params[i]
            );
        }
        assert!(
            best.decay.as_ref().unwrap().margin.is_some(),
            "{table}: certified"
        );
    }
}

#[test]
fn eq71_torque_at_the_start_is_c_theta0_over_a_up_to_the_fe_feedthrough() {
    // At t = 0+ the beam is at rest and undeformed: tau = -(c theta0 + (b - a) T(0+)) / a,
    // and T(0+) is the FE model's instantaneous root inertia times thetaddot(0+), O(h).
    // So peak |tau| tends to c |theta0| / a as the mesh is refined, at first order.
    let text = scenario_text("fig4_pd")
        .replace("t_end = 30.0", "t_end = 0.05")
        .replace("grading = 0.25", "grading = 1.0");
    let sc0 = parse(&text, Some(8));
    let want = 0.3 * sc0.initial.theta.abs() / 1.0;
    let err: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| {
            let m = run_metrics(&parse(&text, Some(n))).unwrap();
            (m.get(Metric::PeakTorque) - want).abs() / want
        })
        .collect();
    for w in err.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            order > 0.8 && order < 1.5,
            "{err:?}: observed order {order}"
        );
    }
    assert!(err[2] < 0.05, "{err:?}");
}

#[test]
fn objectives_constraints_and_boxes_parse_or_name_the_rule() {
    let o = Objective::parse("settling_time + 2*peak_torque - 1e-3*ise").unwrap();
    assert_eq!(
        o.terms,
        vec![
            (1.0, Metric::SettlingTime),
            (2.0, Metric::PeakTorque),
            (-1e-3, Metric::Ise)
        ]
    );
    assert!(Objective::parse("decay_rat")
        .unwrap_err()
        .contains("decay_rate"));
    let c = Constraint::parse("peak_torque <= 0.5").unwrap();
    assert!(c.upper && c.bound == 0.5 && c.metric == Metric::PeakTorque);
    assert_eq!(
        Constraint::parse("phase_margin >= 30").unwrap().metric,
        Metric::PhaseMargin
    );
    let c = Constraint::parse("spectral_radius(0.02) <= 0.99").unwrap();
    assert_eq!((c.metric, c.period), (Metric::SpectralRadius, Some(0.02)));
    assert!(Constraint::parse("spectral_radius <= 0.99").is_err());
    assert!(Objective::parse("spectral_radius(0.02)")
        .unwrap_err()
        .contains("constraint"));
    assert!(Var::parse("k=3..1").unwrap_err().contains("not below"));
    assert_eq!(Var::parse("law.filter.D=0.1..2").unwrap().key, "filter.D");
}

#[test]
fn a_torque_limit_is_a_constraint_the_design_keeps() {
    // Peak |tau| is c |theta0| / a at the start: c <= 0.5 / (pi/3) keeps it under 0.5.
    let text = scenario_text("fig4_pd").replace("t_end = 30.0", "t_end = 20.0");
    let p = problem(
        &text,
        Some(8),
        &[("c", 0.01, 3.0), ("k", 0.01, 3.0)],
        "decay_rate",
        &["peak_torque <= 0.5"],
    );
    let o = run(&p, 60, 2, 3, true);
    let best = o.best.unwrap();
    assert!(best.metrics.get(Metric::PeakTorque) <= 0.5);
    assert!(o
        .history
        .iter()
        .any(|e| !e.feasible() && e.why.contains("peak_torque <= 0.5")));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    /// Boxes that cross the certified set's boundary (k < 0 fails Eq. 7; k1 < 0 is no
    /// positive-real filter): the answer is always certified, and a seed repeats it to the bit.
    #[test]
    fn never_an_uncertified_optimum_and_the_seed_fixes_the_answer(
        k_lo in -1.0f64..-0.01, k_hi in 0.05f64..1.5, c_hi in 0.1f64..1.0, seed in 0u64..1000, filter in proptest::bool::ANY,
    ) {
        let (text, key) = if filter { (scenario_text("fig5_filter"), "k1") } else { (scenario_text("fig4_pd"), "k") };
        let p = problem(&text, Some(6), &[("c", 0.01, c_hi), (key, k_lo, k_hi)], "decay_rate", &[]);
        let a = run(&p, 40, 2, seed, false);
        let b = run(&p, 40, 2, seed, false);
        let best = a.best.clone().expect("a feasible point");
        prop_assert!(best.params[1] > 0.0, "{:?}", best.params);
        let sc = p.scenario_at(&best.params).unwrap();
        prop_assert_eq!(sc.law.controller().certificate().verdict, Verdict::Holds);
        prop_assert!(best.decay.as_ref().unwrap().margin.is_some());
        let bb = b.best.unwrap();
        prop_assert_eq!(best.params.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), bb.params.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        prop_assert_eq!(a.history.len(), b.history.len());
    }
}

fn ref_loop() -> toml::Value {
    let text =
        std::fs::read_to_string(format!("{}/data/reference/loop_fig4.toml", root())).unwrap();
    toml::from_str(&text).unwrap()
}

fn floats(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect()
}

#[test]
fn fig4_margins_match_the_exact_continuum_loop() {
    use slewlab::analysis::margins::Loop;
    let sc = parse(&scenario_text("fig4_pd"), None);
    let ctrl = sc.law.controller();
    let lp = Loop::new(&sc.plant(), ctrl.law(), ctrl.weights()).unwrap();
    let m = lp.margins(1e-2, 1e3, 2000).unwrap();
    let r = ref_loop();
    let (wc, pm) = (
        floats(&r["gain_crossovers_rad_s"]),
        floats(&r["phase_margins_deg"]),
    );
    assert_eq!(m.crossovers.len(), wc.len(), "{m:?}");
    // Measured at 64 elements: 1e-7 relative (the FE discretization); the issue asks 1e-4.
    let close =
        |a: f64, b: f64, what: &str| assert!((a - b).abs() < 1e-6 * b.abs(), "{what}: {a} vs {b}");
    for (c, (w, p)) in m.crossovers.iter().zip(wc.iter().zip(&pm)) {
        close(c.omega, *w, "crossover");
        close(c.phase_margin_deg, *p, "phase margin");
    }
    close(
        m.modulus_margin,
        r["modulus_margin"].as_float().unwrap(),
        "modulus margin",
    );
    close(
        m.delay_margin,
        r["delay_margin_s"].as_float().unwrap(),
        "delay margin",
    );
    assert!(m.phase_crossovers.is_empty() && m.gain_margin_upper.is_infinite());
}

#[test]
fn the_loops_transfers_equal_a_direct_complex_solve_of_the_fe_equations() {
    // The Taylor-series path (the beam's Schur complement) against a dense complex solve of
    // (s^2 M + s C + K) X = e_0 tau over X = (theta, q), with T = tau - I_r s^2 theta; and
    // both against the continuum at 1 rad/s.
    use nalgebra::{Complex, DMatrix, DVector};
    use slewlab::analysis::margins::Loop;
    use slewlab::analysis::pencil::FeMatrices;
    let sc = parse(&scenario_text("fig4_pd"), Some(32));
    let ctrl = sc.law.controller();
    let plant = sc.plant();
    let lp = Loop::new(&plant, ctrl.law(), ctrl.weights()).unwrap();
    let fe = FeMatrices::new(&plant);
    for w in [0.3, 1.0, 7.0, 60.0] {
        let s = Complex::new(0.0, w);
        let mut d = DMatrix::<Complex<f64>>::zeros(fe.n(), fe.n());
        for (t, f) in [(&fe.m, s * s), (&fe.c, s), (&fe.k, Complex::new(1.0, 0.0))] {
            for &(i, j, v) in t.iter() {
                d[(i, j)] += f * v;
            }
        }
        let mut e0 = DVector::zeros(fe.n());
        e0[0] = Complex::new(1.0, 0.0);
        let x = d.lu().solve(&e0).unwrap();
        let (g, gt) = (x[0], Complex::new(1.0, 0.0) - s * s * fe.ir * x[0]);
        let r = lp.at(s).unwrap();
        assert!(
            (r.g_theta - g).norm() < 1e-10 * g.norm(),
            "{w}: {} vs {g}",
            r.g_theta
        );
        assert!(
            (r.g_t - gt).norm() < 1e-10 * gt.norm(),
            "{w}: {} vs {gt}",
            r.g_t
        );
    }
    let r = lp.at(Complex::new(0.0, 1.0)).unwrap();
    let exact = ref_loop();
    let (g, gt) = (floats(&exact["g_theta_at_1"]), floats(&exact["g_t_at_1"]));
    let g = Complex::new(g[0], g[1]);
    let gt = Complex::new(gt[0], gt[1]);
    assert!(
        (r.g_theta - g).norm() < 1e-7 * g.norm(),
        "{} vs {g}",
        r.g_theta
    );
    assert!((r.g_t - gt).norm() < 1e-7 * gt.norm(), "{} vs {gt}", r.g_t);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// A general filter in port-Hamiltonian form (`--vary filter:ORDER=SCALE`) is positive
    /// real by construction: the law's Eqs. 11-13 certificate holds anywhere in its box
    /// (with `b > 0`: a zero input vector is not a minimal realization), away from the
    /// lossless faces.
    #[test]
    fn every_port_hamiltonian_filter_is_certified(
        order in 1usize..=3, scale in 0.1f64..10.0, u in proptest::collection::vec(0.02f64..1.0, 12),
    ) {
        let vars = slewlab::analysis::design::filter_vars(order, scale);
        let spec: Vec<(String, f64, f64)> = vars.iter().map(|v| (v.key.clone(), v.lo, v.hi)).collect();
        let spec: Vec<(&str, f64, f64)> = spec.iter().map(|(k, a, b)| (k.as_str(), *a, *b)).collect();
        let p = problem(&scenario_text("fig4_pd"), Some(4), &spec, "decay_rate", &[]);
        // Away from the lossless faces (r and d both near 0), where the law's Riccati check
        // cannot resolve what is positive real by construction (min Re G ~ 1e-5): there a
        // point is refused, which keeps the design on the safe side.
        let x: Vec<f64> = vars
            .iter()
            .zip(&u)
            .map(|(v, t)| {
                let lossy = v.key.contains(":r") || v.key.ends_with(":d");
                let t = if lossy { 0.2 + 0.8 * t } else { *t };
                v.lo + t * (v.hi - v.lo)
            })
            .collect();
        let sc = p.scenario_at(&x).unwrap();
        let cert = sc.law.controller().certificate();
        prop_assert_eq!(cert.verdict, Verdict::Holds, "{}", cert.detail);
    }
}

#[test]
fn a_general_filter_design_is_certified_and_runs_as_written() {
    let text = scenario_text("fig4_pd");
    let mut vars: Vec<(String, f64, f64)> = vec![("c".into(), 0.01, 3.0)];
    vars.extend(
        slewlab::analysis::design::filter_vars(1, 3.0)
            .into_iter()
            .map(|v| (v.key, v.lo, v.hi)),
    );
    let spec: Vec<(&str, f64, f64)> = vars.iter().map(|(k, a, b)| (k.as_str(), *a, *b)).collect();
    let p = problem(&text, Some(16), &spec, "decay_rate", &[]);
    let o = run(&p, 200, 2, 11, true);
    let best = o.best.unwrap();
    // Better than where it started (the box's middle), and certified. (A local search in
    // four gains: 0.88 1/s here, 1.18 at N = 64 with the CLI's seed.)
    assert!(o.initial.feasible());
    assert!(
        best.metrics.get(Metric::DecayRate) > 2.0 * o.initial.metrics.get(Metric::DecayRate),
        "{:?} from {:?}",
        best.metrics,
        o.initial.metrics
    );
    assert!(best.decay.as_ref().unwrap().margin.is_some());
    let sc = p.scenario_at(&best.params).unwrap();
    assert!(sc.text.contains("[law.filter]"), "{}", sc.text);
    assert_eq!(sc.law.controller().certificate().verdict, Verdict::Holds);
}

#[test]
fn the_cli_refuses_bad_input_with_status_2_and_writes_nothing() {
    use std::process::Command;
    let dir = tempfile::tempdir().unwrap();
    let fig4 = format!("{}/data/scenarios/fig4_pd.toml", root());
    let out = dir.path().join("d.toml");
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (
            &[
                "design",
                &fig4,
                "--vary",
                "k=3..1",
                "--objective",
                "decay_rate",
                "--out",
                o,
            ],
            "not below",
        ),
        (
            &[
                "design",
                &fig4,
                "--vary",
                "q=0..1",
                "--objective",
                "decay_rate",
                "--out",
                o,
            ],
            "no key `q`",
        ),
        (
            &[
                "design",
                &fig4,
                "--vary",
                "k=0..1",
                "--objective",
                "speed",
                "--out",
                o,
            ],
            "no metric",
        ),
        (
            &[
                "design",
                &fig4,
                "--vary",
                "k=0..1",
                "--objective",
                "decay_rate",
                "--constraint",
                "peak_torque < 1",
                "--out",
                o,
            ],
            "no `<=` or `>=`",
        ),
        (
            &[
                "design",
                &fig4,
                "--vary",
                "filter:9=1",
                "--objective",
                "decay_rate",
                "--out",
                o,
            ],
            "not 1-4",
        ),
        (
            &[
                "design",
                &fig4,
                "--vary",
                "k=0..1",
                "--objective",
                "decay_rate",
                "--robust",
                "worst",
                "--out",
                o,
            ],
            "no [uncertainty]",
        ),
        (
            &["loop", &fig4, "--omega", "10..1", "--out", o],
            "LOW..HIGH",
        ),
    ];
    for (args, want) in cases {
        let r = Command::new(env!("CARGO_BIN_EXE_slewlab"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} left a file"
        );
    }
    // An existing designed file is not clobbered without --force.
    let own_gains = |extra: &[&str]| {
        let base = [
            "design",
            &fig4,
            "--vary",
            "k=0.1..1",
            "--objective",
            "decay_rate",
            "--budget",
            "0",
            "--elements",
            "4",
            "--out",
            o,
        ];
        Command::new(env!("CARGO_BIN_EXE_slewlab"))
            .args(base.iter().chain(extra))
            .output()
            .unwrap()
    };
    std::fs::write(&out, "keep").unwrap();
    let r = own_gains(&[]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    // With --force, --budget 0 evaluates the scenario's own gains, and the file reads back.
    let r = own_gains(&["--force", "-q"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("# Designed by slewlab") && text.contains("k = 0.55"),
        "{text}"
    );
    parse(&text, None);
}

// `--vary beam.2.EI` (issue 28): a point sets a beam's key, so each point is measured on its
// own plant: the designed stiffness moves the decay rate, the initial point reads the file's
// value, and the polish, which solves for law keys on one plant, says it was skipped.
#[test]
fn a_design_varies_a_beams_key_on_its_own_plant() {
    let text = scenario_text("spacecraft_two_arrays");
    let p = problem(
        &text,
        Some(16),
        &[("k", 0.1, 3.0), ("beam.2.EI", 0.01, 0.05)],
        "decay_rate",
        &[],
    );
    assert_eq!(p.initial(), vec![0.55, 0.02]);
    let sc = p.scenario_at(&[0.55, 0.04]).unwrap();
    assert_eq!(sc.more[0].params.ei, 0.04);
    let rate = |ei: f64| {
        let e = p.evaluate_raw(&[0.55, ei]);
        assert!(e.feasible(), "{}", e.why);
        e.metrics.get(Metric::DecayRate)
    };
    let (soft, stiff) = (rate(0.02), rate(0.04));
    assert!(
        (soft - stiff).abs() > 1e-4 * soft,
        "EI_2 left the decay rate at {soft} and {stiff}"
    );
    let out = run(&p, 30, 1, 1, true);
    let best = out.best.expect("a feasible point");
    assert!(best.metrics.get(Metric::DecayRate) > out.initial.metrics.get(Metric::DecayRate));
    let note = out.polish.expect("polished").note;
    assert!(note.contains("skipped: beam.2.EI is a plant key"), "{note}");
}

// A point that gives one beam a damping of its own is not certified: the certificate counts
// every beam's clamped poles with one Kelvin-Voigt time.
#[test]
fn a_design_refuses_points_with_unequal_beam_damping() {
    let text = scenario_text("spacecraft_two_arrays");
    let p = problem(
        &text,
        Some(16),
        &[("beam.2.eta", 0.001, 0.01)],
        "decay_rate",
        &[],
    );
    assert!(p.scenario_at(&[0.005]).is_ok());
    let e = p.scenario_at(&[0.002]).unwrap_err();
    assert!(
        e.contains("beam.2's eta + rayleigh_beta differs from beam 1's"),
        "{e}"
    );
    assert!(!p.evaluate_raw(&[0.002]).feasible());
}
