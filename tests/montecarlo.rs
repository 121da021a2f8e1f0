//! Monte Carlo robustness (issue 20, `slewlab study montecarlo`): samples that depend on
//! the seed and their index alone, so that any split of the indices gives the same study;
//! samples that break a rule rejected with the rule; `[uncertainty]` validated.

mod common;
use common::{scenario, slewlab, succeeded};
use slewlab::analysis::montecarlo::{sample_scenario, study, summarize};
use slewlab::scenario::{Overrides, Scenario};

fn load(extra: &str, ov: &Overrides) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(scenario("fig4_montecarlo.toml")).unwrap() + extra;
    Scenario::parse(&text, "fig4_montecarlo.toml", "mc", ov).map_err(|e| e.to_string())
}

fn short() -> Overrides {
    Overrides {
        elements: Some(8),
        t_end: Some(1.0),
        ..Default::default()
    }
}

/// Indices 0-11 in one call equal 0-5 and 6-11 in two: the basis of sharded studies.
/// Each sample's scenario carries the drawn values, and the values lie in their ranges.
#[test]
fn a_split_of_the_indices_gives_the_same_samples_to_the_bit() {
    let ov = short();
    let base = load("", &ov).unwrap();
    let whole = study(&base, 99, 0..12, &ov, &|| {}).unwrap();
    let mut parts = study(&base, 99, 6..12, &ov, &|| {}).unwrap();
    parts.splice(0..0, study(&base, 99, 0..6, &ov, &|| {}).unwrap());
    // Debug prints each f64 exactly (shortest round trip), and NaN (a run too short to
    // settle) as itself.
    assert_eq!(format!("{whole:?}"), format!("{parts:?}"));
    assert!(whole.iter().all(|s| s.outcome.is_ok()));
    let other = study(&base, 100, 0..12, &ov, &|| {}).unwrap();
    assert_ne!(
        whole[3].values, other[3].values,
        "the seed changes the draws"
    );
    let keys: Vec<String> = base.uncertainty.iter().map(|u| u.path()).collect();
    assert_eq!(keys, ["plant.EI", "plant.Ir", "plant.eta"]);
    for s in &whole {
        let sc = sample_scenario(&base, &s.values, s.index, &ov)
            .unwrap()
            .unwrap();
        assert_eq!(
            (sc.plant.ei, sc.plant.ir, sc.plant.eta),
            (s.values[0], s.values[1], s.values[2])
        );
        assert!((0.0405..0.0495).contains(&s.values[0]), "{:?}", s.values);
        assert!((0.2375..0.2625).contains(&s.values[1]), "{:?}", s.values);
    }
}

/// EI ~ normal(0.045, 0.05) is negative about a fifth of the time: those samples are
/// rejected with the rule on plant.EI and not run; the others run, and the summary counts
/// both. The rejected share of 60 samples lies within 4 standard errors of P(EI <= 0).
#[test]
fn samples_that_break_a_rule_are_rejected_with_the_rule() {
    let ov = short();
    let extra = "\n[uncertainty.k]\ndist = \"normal\"\nmean = 0.55\nstd = 0.0\n";
    let base = load(extra, &ov).unwrap();
    let text = base.text.replace(
        "EI = { dist = \"uniform\", low = 0.0405, high = 0.0495 }",
        "EI = { dist = \"normal\", mean = 0.045, std = 0.05 }",
    );
    let base = Scenario::parse(&text, "mc", "mc", &ov).unwrap();
    let samples = study(&base, 7, 0..60, &ov, &|| {}).unwrap();
    let mut rejected = 0;
    for s in &samples {
        match &s.outcome {
            Err(why) => {
                rejected += 1;
                assert!(s.values[0] <= 0.0, "{:?}: {why}", s.values);
                assert!(why.contains("plant.EI") && why.contains("sample"), "{why}");
            }
            Ok(r) => {
                assert!(s.values[0] > 0.0);
                assert!(r.final_abs_theta.is_finite() && r.peak_tau > 0.0);
            }
        }
    }
    // P(EI <= 0) = Phi(-0.9) = 0.184.
    let p = 0.184;
    let se = (p * (1.0 - p) / 60.0f64).sqrt();
    let share = rejected as f64 / 60.0;
    assert!((share - p).abs() < 4.0 * se, "{rejected} of 60 rejected");
    let sum = summarize(&base.uncertainty, &samples);
    assert_eq!((sum.samples, sum.rejected), (60, rejected));
}

/// Each bad `[uncertainty]` entry is reported with its key, its value and the rule.
#[test]
fn bad_uncertainty_entries_name_the_key_and_the_rule() {
    let ov = Overrides::default();
    for (entry, words) in [
        (
            "foo = { dist = \"normal\", mean = 1.0, std = 0.1 }",
            vec!["uncertainty.foo", "[plant] or [law]"],
        ),
        (
            "l = { dist = \"uniform\", low = 2.0, high = 1.0 }",
            vec!["uncertainty.l.high", "must exceed low = 2"],
        ),
        (
            "l = { dist = \"normal\", mean = 1.0 }",
            vec!["uncertainty.l.std", "required"],
        ),
        (
            "l = { dist = \"normal\", mean = 1.0, std = -1.0 }",
            vec!["uncertainty.l.std", ">= 0"],
        ),
        (
            "l = { dist = \"lognormal\", median = -1.0, sigma = 0.1 }",
            vec!["uncertainty.l.median", "> 0"],
        ),
        (
            "l = { dist = \"normal\", mean = 1.0, std = 0.1, low = 0.5 }",
            vec!["uncertainty.l.low", "does not apply"],
        ),
        (
            "l = { dist = \"gamma\", mean = 1.0 }",
            vec![
                "uncertainty.l.dist",
                "\"normal\", \"uniform\" or \"lognormal\"",
            ],
        ),
        (
            "l = { dist = \"normal\", mean = 1.0, std = 0.1, skew = 1.0 }",
            vec!["skew", "is not a key here (line"],
        ),
    ] {
        let text = std::fs::read_to_string(scenario("fig4_pd.toml")).unwrap()
            + "\n[uncertainty]\n"
            + entry
            + "\n";
        let err = Scenario::parse(&text, "f.toml", "f", &ov)
            .unwrap_err()
            .to_string();
        for w in &words {
            assert!(err.contains(w), "{entry}: the error lacks {w:?}: {err}");
        }
    }
}

/// The command end to end: the summary, an HDF5 row per sample, the PNG, no clobbering,
/// and exit status 2 for a scenario without `[uncertainty]`.
#[test]
fn the_command_writes_its_table_and_figure_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario("fig4_montecarlo.toml");
    let args = [
        "study",
        "montecarlo",
        &sc,
        "--samples",
        "8",
        "--seed",
        "5",
        "--elements",
        "8",
        "--t-end",
        "1",
        "--out",
        "mc.h5",
    ];
    let out = succeeded(&slewlab(dir.path(), &args));
    assert!(
        out.contains("ran 8 of 8") && out.contains("most sensitive"),
        "{out}"
    );
    let f = hdf5::File::open(dir.path().join("mc.h5")).unwrap();
    for name in [
        "index",
        "values/plant.EI",
        "rejected",
        "certified",
        "final_abs_theta",
        "settling_time",
        "spectral_abscissa",
    ] {
        let v: Vec<f64> = f.dataset(name).unwrap().read_raw().unwrap();
        assert_eq!(v.len(), 8, "{name}");
    }
    assert!(dir.path().join("mc.png").exists());
    let again = slewlab(dir.path(), &args);
    assert_eq!(again.status.code(), Some(2));
    let plain = scenario("fig4_pd.toml");
    let r = slewlab(
        dir.path(),
        &[
            "study",
            "montecarlo",
            &plain,
            "--samples",
            "2",
            "--seed",
            "1",
            "--out",
            "x.h5",
        ],
    );
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("[uncertainty]"));
    assert!(!dir.path().join("x.h5").exists());
}
