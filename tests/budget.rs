//! The error budget of a run (issue 29, `run --error-budget`): its numerical estimate against
//! the true error of a coarse run, its model part's cubic scaling, its implementation part's
//! first order in the sample period, and the HDF5 file's `/error_budget`.

mod common;

use common::*;
use slewlab::analysis::budget::{companions, entry, make, run_all, Budget, Part, Trace};
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;

fn load(file: &str, ov: &Overrides) -> Scenario {
    let text = std::fs::read_to_string(scenario(file)).unwrap();
    Scenario::parse(&text, file, file, ov).unwrap()
}

fn main_run(sc: &Scenario) -> Recorder {
    let mut rec = Recorder::every(1);
    sc.simulation().unwrap().run(&mut [&mut rec]).unwrap();
    rec
}

/// The main run's trace of the compared signals.
fn main_trace(sc: &Scenario) -> Trace {
    let mut t = Trace::new();
    sc.simulation().unwrap().run(&mut [&mut t]).unwrap();
    t
}

/// The budget of `sc` (parsed with `ov`) and its main run's trace.
fn budget(sc: &Scenario, ov: &Overrides) -> (Budget, Trace) {
    let main = main_trace(sc);
    let (cs, skipped) = companions(sc, ov, "test").unwrap();
    let runs = run_all(&cs);
    (make(&cs, runs, &main, skipped), main)
}

// Coarse runs of the paper's figures (N = 16, dt = 4 ms, 10 s): the numerical estimate
// (time + space) of the largest theta error is within a factor 2 of the true one, and tau's
// within 3, the true error being the largest difference from a converged run (N = 128,
// dt = 0.25 ms) at every step of the coarse run. tau's largest error is the FE's O(h)
// feedthrough at the first steps, which Richardson at order 4 underestimates by about 2.
// (fig4_saturated's and fig6_digital's sample instants are not multiples of 4 ms.)
#[test]
fn the_numerical_estimate_brackets_the_true_error_of_coarse_runs() {
    let ov = Overrides {
        elements: Some(16),
        dt: Some(0.004),
        t_end: Some(10.0),
        ..Default::default()
    };
    for file in [
        "fig4_pd.toml",
        "fig5_filter.toml",
        "fig6_observer.toml",
        "fig7_prefilter.toml",
        "fig8_pd_force.toml",
        "fig9_integral_force.toml",
        "fig4_sampled.toml",
    ] {
        let sc = load(file, &ov);
        let (b, main) = budget(&sc, &ov);
        let converged = load(
            file,
            &Overrides {
                elements: Some(128),
                dt: Some(0.00025),
                ..ov.clone()
            },
        );
        let truth = main_run(&converged);
        let est = b.numerical().expect("both numerical parts");
        for (k, (path, lo, hi)) in [("hub/theta", 0.5, 2.0), ("hub/torque", 1.0 / 3.0, 3.0)]
            .into_iter()
            .enumerate()
        {
            let (a, t) = (main.signal(path), truth.signal(path));
            let true_err = a
                .iter()
                .enumerate()
                .map(|(i, x)| (x - t[16 * i]).abs())
                .fold(0.0, f64::max);
            let ratio = est[k] / true_err;
            eprintln!(
                "{file} {path}: estimate {:e}, true {true_err:e}, ratio {ratio}",
                est[k]
            );
            assert!(
                (lo..=hi).contains(&ratio),
                "{file} {path}: estimate {:e} against the true {true_err:e}",
                est[k]
            );
        }
        // Asymptotic at N = 16, dt = 4 ms: no warning from the third levels.
        for e in &b.entries {
            assert!(e.warning.is_none(), "{file}: {:?}", e.warning);
        }
        // A continuous law has no implementation part.
        let sampled = sc.implementation.is_some();
        let none: Vec<Part> = b.skipped.iter().map(|s| s.0).collect();
        assert_eq!(none.is_empty(), sampled, "{file}: {none:?}");
    }
}

// The model part is the linear model's distance from the geometrically exact one: cubic in
// the amplitude, so halving theta(0) divides it by 8.
#[test]
fn the_model_part_falls_by_eight_when_the_amplitude_halves() {
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(4.0),
        ..Default::default()
    };
    let model = |scale: f64| {
        let mut sc = load("fig4_nonlinear.toml", &ov);
        sc.initial.theta *= scale;
        let main = main_trace(&sc);
        let (cs, _) = companions(&sc, &ov, "test").unwrap();
        let c = cs.iter().find(|c| c.part == Part::Model).unwrap();
        let (rec, s) = run_all(std::slice::from_ref(c)).pop().unwrap().unwrap();
        entry(c, &main, &rec, s).max_abs[0]
    };
    let ratio = model(1.0) / model(0.5);
    eprintln!("model part of theta: ratio {ratio}");
    assert!(
        (7.5..8.5).contains(&ratio),
        "theta's model part fell by {ratio}"
    );
}

// The implementation part of a sampled run (ZOH, T at t_k-) is first order in the sample
// period: halving Ts halves it, within 10%.
#[test]
fn the_implementation_part_halves_with_the_sample_period() {
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(5.0),
        ..Default::default()
    };
    let part_at = |ts: &str| {
        let text = std::fs::read_to_string(scenario("fig4_sampled.toml"))
            .unwrap()
            .replace("sample_period = 0.02", &format!("sample_period = {ts}"));
        let sc = Scenario::parse(&text, "t", "t", &ov).unwrap();
        let main = main_trace(&sc);
        let (cs, _) = companions(&sc, &ov, "test").unwrap();
        let c = cs.iter().find(|c| c.part == Part::Implementation).unwrap();
        let (rec, s) = run_all(std::slice::from_ref(c)).pop().unwrap().unwrap();
        entry(c, &main, &rec, s).max_abs[0]
    };
    let ratio = part_at("0.02") / part_at("0.01");
    eprintln!("implementation part of theta: ratio {ratio}");
    assert!(
        (1.8..2.2).contains(&ratio),
        "the implementation part fell by {ratio}"
    );
}

// `run --error-budget` prints the table and stores each part's signals as scalars with units.
#[test]
fn the_cli_writes_the_budget_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("b.h5");
    let sc = scenario("fig4_sampled.toml");
    let out = succeeded(&slewlab(
        dir.path(),
        &[
            "run",
            &sc,
            "--elements",
            "8",
            "--t-end",
            "1",
            "--error-budget",
            "--out",
            h5.to_str().unwrap(),
        ],
    ));
    assert!(
        out.contains("error budget") && out.contains("implementation"),
        "{out}"
    );
    let f = slewlab::io::H5File::open(&h5).unwrap();
    for part in [
        "numerical_time",
        "numerical_space",
        "model",
        "implementation",
        "numerical",
    ] {
        for (name, units) in [("theta", "rad"), ("tau", "N m"), ("S0", "N"), ("M0", "N m")] {
            let path = format!("error_budget/{part}/{name}");
            let v = f.series(&path).unwrap();
            assert!(
                v.len() == 1 && v[0].is_finite() && v[0] >= 0.0,
                "{path}: {v:?}"
            );
            assert_eq!(f.str_attr(&path, "units").as_deref(), Some(units), "{path}");
        }
    }
}

// The third level warns when the observed order is far from nominal: the lagged algebraic
// loop (the ablation, on a heavy hub that it leaves stable) costs Newmark its second order.
#[test]
fn a_lagged_loop_warns_that_the_time_estimate_is_first_order() {
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(5.0),
        ..Default::default()
    };
    let text = std::fs::read_to_string(scenario("ablation_lagged_loop.toml")).unwrap();
    let text = text
        .lines()
        .map(|l| if l.starts_with("Ir =") { "Ir = 5.0" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let sc = Scenario::parse(&text, "t", "t", &ov).unwrap();
    let (b, _) = budget(&sc, &ov);
    let time = b.entries.iter().find(|e| e.part == Part::Time).unwrap();
    let p = time.observed_order.unwrap();
    assert!((p - 1.0).abs() < 0.1, "observed order {p}");
    assert!(
        time.warning
            .as_deref()
            .unwrap_or("")
            .contains("far from the nominal 2"),
        "{:?}",
        time.warning
    );
}

// The studies' variants state theirs: `study gains` and `study montecarlo` with
// `--error-budget` store each variant's estimates, one entry per variant (NaN where a part
// has no companion: these laws run continuously).
#[test]
fn the_studies_give_each_variant_its_budget() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario("fig4_pd.toml");
    let gains = dir.path().join("g.h5");
    succeeded(&slewlab(
        dir.path(),
        &[
            "study",
            "gains",
            &sc,
            "--key",
            "k",
            "--values",
            "0.3,0.55",
            "--elements",
            "8",
            "--t-end",
            "1",
            "--error-budget",
            "--out",
            gains.to_str().unwrap(),
        ],
    ));
    let mc = dir.path().join("m.h5");
    let mcs = scenario("fig4_montecarlo.toml");
    succeeded(&slewlab(
        dir.path(),
        &[
            "study",
            "montecarlo",
            &mcs,
            "--samples",
            "3",
            "--seed",
            "1",
            "--elements",
            "8",
            "--t-end",
            "1",
            "--error-budget",
            "--out",
            mc.to_str().unwrap(),
        ],
    ));
    for (file, n) in [(&gains, 2), (&mc, 3)] {
        let f = slewlab::io::H5File::open(file).unwrap();
        for part in ["numerical", "model"] {
            for signal in ["theta", "tau"] {
                let v = f.series(&format!("error_budget/{part}/{signal}")).unwrap();
                assert_eq!(v.len(), n, "{}", file.display());
                assert!(
                    v.iter().all(|x| x.is_finite() && *x > 0.0),
                    "{part}/{signal}: {v:?}"
                );
            }
        }
        let v = f.series("error_budget/implementation/theta").unwrap();
        assert!(v.iter().all(|x| x.is_nan()), "{v:?}");
    }
}
