//! The analyses as a user runs them: `modes`, `study mesh|decay|gains`, `compare-modal`,
//! `bench`, and the progress bar's manners.

mod common;
use common::{scenario, slewlab, succeeded};

#[test]
fn modes_json_has_the_documented_keys_and_exact_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "modes",
            &scenario("fig4_pd.toml"),
            "--elements",
            "16",
            "--json",
            "--exact",
            "--count",
            "4",
        ],
    );
    succeeded(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let poles = j["closed_loop_poles"].as_array().unwrap();
    let mag = |p: &serde_json::Value| p[0].as_f64().unwrap().hypot(p[1].as_f64().unwrap());
    assert!(
        poles
            .windows(2)
            .all(|w| mag(&w[0]) <= mag(&w[1]) * (1.0 + 1e-12)),
        "sorted by |s|"
    );
    assert!(j["open_loop_hz"].as_array().unwrap().len() > 4);
    assert!(j["cantilever_hz"].as_array().unwrap().len() > 4);
    let ex = j["exact_closed_loop_poles"].as_array().unwrap();
    assert_eq!(ex.len(), 4);
    for (fe, e) in poles.iter().zip(ex) {
        assert!((mag(fe) - mag(e)).abs() < 1e-4 * mag(e), "{fe} vs {e}");
    }
}

#[test]
fn mesh_study_shows_fourth_order_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "study",
            "mesh",
            &scenario("fig4_pd.toml"),
            "--elements",
            "8,16,32,64",
            "--t-end",
            "0.5",
            "--out",
            "m.h5",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("m.h5")).unwrap();
    let n: Vec<f64> = f.dataset("levels/elements").unwrap().read_raw().unwrap();
    assert_eq!(n, vec![8.0, 16.0, 32.0, 64.0]);
    let order: Vec<f64> = f
        .dataset("observed_order/theta")
        .unwrap()
        .read_raw()
        .unwrap();
    assert!(
        order[1..].iter().all(|p| *p > 3.5),
        "theta orders {order:?}"
    );
    for sig in ["theta", "theta_dot", "M0", "S0", "tau", "M"] {
        assert!(f.dataset(&format!("errors/{sig}")).is_ok(), "{sig}");
    }
    let png = std::fs::read(dir.path().join("m.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // Levels that do not refine are an input error.
    let bad = slewlab(
        dir.path(),
        &[
            "study",
            "mesh",
            &scenario("fig4_pd.toml"),
            "--elements",
            "8,4",
            "--out",
            "b.h5",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(!dir.path().join("b.h5").exists());
}

#[test]
fn compare_modal_writes_errors_per_mode_count() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "compare-modal",
            &scenario("fig4_pd.toml"),
            "--modes",
            "1,4",
            "--elements",
            "32",
            "--t-end",
            "1",
            "--out",
            "c.h5",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("c.h5")).unwrap();
    let e: Vec<f64> = f.dataset("errors/tau").unwrap().read_raw().unwrap();
    assert_eq!(e.len(), 2);
    assert!(e[1] < e[0], "{e:?}");
    assert!(dir.path().join("c.png").exists());
    let bad = slewlab(
        dir.path(),
        &[
            "compare-modal",
            &scenario("fig4_pd.toml"),
            "--modes",
            "0,20",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn decay_study_matches_the_slowest_pole_and_the_kelvin_voigt_decrement() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "study",
            "decay",
            &scenario("fig4_pd.toml"),
            &scenario("fig6_observer.toml"),
            "--elements",
            "16",
            "--out",
            "d.h5",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("d.h5")).unwrap();
    let fit: Vec<f64> = f.dataset("decay/fitted_rate").unwrap().read_raw().unwrap();
    let pred: Vec<f64> = f
        .dataset("decay/predicted_rate")
        .unwrap()
        .read_raw()
        .unwrap();
    // M oscillates about its envelope exp(2 Re s t); the log fit lands within 10 % of 2|Re s|.
    for (a, b) in fit.iter().zip(&pred) {
        assert!((a / b - 1.0).abs() < 0.1, "fitted {a}, predicted {b}");
    }
    // Open loop, Kelvin-Voigt: s^2 + eta w^2 s + w^2 = 0, delta = pi eta w / sqrt(1 - (eta w / 2)^2).
    let d: Vec<f64> = f
        .dataset("decrement/open_loop")
        .unwrap()
        .read_raw()
        .unwrap();
    let w = 2.0 * std::f64::consts::PI * 0.305_932_457_435_5;
    let eta = 0.005;
    let want = std::f64::consts::PI * eta * w / (1.0 - (eta * w / 2.0).powi(2)).sqrt();
    assert!((d[0] - want).abs() < 1e-5 * want, "{} vs {want}", d[0]);
}

#[test]
fn bench_json_has_the_documented_rows_and_exponent() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &["bench", "--elements", "16,64", "--steps", "20", "--json"],
    );
    succeeded(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for key in [
        "elements",
        "dofs",
        "us_per_step",
        "factor_ms",
        "peak_rss_mb",
    ] {
        assert!(rows[0][key].as_f64().unwrap() > 0.0, "{key}");
    }
    assert_eq!(rows[1]["dofs"].as_u64(), Some(130));
    assert!(j["scaling_exponent"].as_f64().unwrap().is_finite());
    // 20 steps in the default 5 blocks of 4.
    assert_eq!(
        (j["steps"].as_u64(), j["blocks"].as_u64()),
        (Some(20), Some(5))
    );
    let bad = slewlab(dir.path(), &["bench", "--elements", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = slewlab(dir.path(), &["bench", "--steps", "3", "--blocks", "4"]);
    assert_eq!(bad.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(
        msg.contains("--blocks") && msg.contains('4') && msg.contains("--steps"),
        "{msg}"
    );
}

#[test]
fn gain_sweep_reports_each_value_and_validates_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "study",
            "gains",
            &scenario("fig4_pd.toml"),
            "--key",
            "k",
            "--values",
            "-0.05,0.55,1.5",
            "--t-end",
            "5",
            "--elements",
            "8",
            "--out",
            "g.h5",
        ],
    );
    let stdout = succeeded(&out);
    assert!(
        stdout.contains("Eq. 7 FAILS") && stdout.contains("Eq. 7 holds"),
        "{stdout}"
    );
    let f = hdf5::File::open(dir.path().join("g.h5")).unwrap();
    let rate: Vec<f64> = f.dataset("decay_rate").unwrap().read_raw().unwrap();
    // More rate gain drains M faster over this range; a negative gain does not drain it.
    assert!(rate[0] < rate[1], "{rate:?}");
    let bad = slewlab(
        dir.path(),
        &[
            "study",
            "gains",
            &scenario("fig4_pd.toml"),
            "--key",
            "zz",
            "--values",
            "1",
            "--out",
            "b.h5",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no key `zz`"));
    assert!(!dir.path().join("b.h5").exists());
}

// A bar would corrupt piped or logged output: with stdout and stderr not terminals there is
// none, however long the run.
#[test]
fn no_progress_bar_when_output_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "run",
            &scenario("fig4_pd.toml"),
            "--elements",
            "1024",
            // 150,000 steps: 2-4 s, well past the bar's one-second delay (40 s of simulated
            // time took under a second once the stage solve got faster).
            "--t-end",
            "150",
            "--save-every",
            "100",
            "--out",
            "long.h5",
        ],
    );
    let stdout = succeeded(&out);
    // The run lasted over the bar's one-second delay, so a bar would have been drawn.
    let wall: f64 = stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("steps"))
        .and_then(|l| l.split(" in ").nth(1))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("the summary's wall time");
    assert!(
        wall > 1.0,
        "the run took {wall} s, too short to test the bar"
    );
    for text in [stdout.as_str(), &String::from_utf8_lossy(&out.stderr)] {
        assert!(
            !text.contains("steps  eta") && !text.contains("[="),
            "{text}"
        );
    }
}

// SIGINT mid-run: the step under way finishes, the file closes under its final name with
// status `interrupted`, and it holds every step saved up to there, in order.

#[test]
fn compare_models_shows_the_cubic_scaling_and_copes_with_a_divergence() {
    let dir = tempfile::tempdir().unwrap();
    let args = |sc: &str, out: &str| {
        vec![
            "compare-models".to_string(),
            scenario(sc),
            "--elements".into(),
            "8".into(),
            "--t-end".into(),
            "3".into(),
            "--out".into(),
            out.into(),
        ]
    };
    let run = |a: &[String]| {
        slewlab(
            dir.path(),
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
        )
    };
    succeeded(&run(&args("fig4_nonlinear.toml", "m.h5")));
    let f = hdf5::File::open(dir.path().join("m.h5")).unwrap();
    let read = |p: &str| -> Vec<f64> { f.dataset(p).unwrap().read_raw().unwrap() };
    // Odd quantities differ at third order in the amplitude, the stretch at second.
    for q in ["theta", "tau", "M0", "tip"] {
        let d = read(&format!("scaling/{q}"));
        for w in d.windows(2) {
            let r = w[0] / w[1];
            assert!((7.5..8.5).contains(&r), "{q}: ratio {r} ({d:?})");
        }
    }
    let u = read("scaling/tip_axial");
    assert!(
        u.windows(2).all(|w| (3.8..4.2).contains(&(w[0] / w[1]))),
        "{u:?}"
    );
    assert!(read("differences/linear/theta")[0] > 0.0);
    assert!(dir.path().join("m.png").exists());
    // Nothing is clobbered without --force.
    let again = run(&args("fig4_nonlinear.toml", "m.h5"));
    assert_eq!(again.status.code(), Some(2));
    // Kane's spin-up: the softening model diverges, and the comparison says so.
    let out = succeeded(&run(&[
        "compare-models".into(),
        scenario("spinup_kane.toml"),
        "--elements".into(),
        "8".into(),
        "--t-end".into(),
        "14".into(),
        "--out".into(),
        "k.h5".into(),
    ]));
    assert!(out.contains("diverged"), "{out}");
    // A linear scenario is refused: it has no EA to define the exact model.
    let bad = run(&args("fig4_pd.toml", "x.h5"));
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("plant.model"));
}

#[test]
fn modes_spin_json_gives_the_spinning_frequencies_and_refuses_the_linear_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "modes",
            &scenario("spinup_kane.toml"),
            "--spin",
            "4",
            "--elements",
            "16",
            "--count",
            "3",
            "--json",
        ],
    );
    succeeded(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let hz: Vec<f64> = j["spinning_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(hz.len(), 3);
    assert!(hz.windows(2).all(|w| w[0] < w[1]), "{hz:?}");
    // Stiffened above the non-rotating 0.605 Hz (3.80 rad/s), softened in-plane by Omega.
    assert!(hz[0] > 0.61 && hz[0] < 0.70, "{hz:?}");
    assert_eq!(j["model"], "nonlinear");
    assert!(j["tip_axial"].as_f64().unwrap() > 0.0);
    // The linear model has no centrifugal effects to show.
    let bad = slewlab(
        dir.path(),
        &["modes", &scenario("fig4_pd.toml"), "--spin", "1"],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--spin"));
}

/// The digital implementation as a user meets it: `modes --sample-period --json`, `study
/// sampling` and its root attribute, `export-ss`, a sampled run's summary and file, and the
/// input errors (exit 2, nothing written).
#[test]
fn sampled_loop_commands_and_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario("fig4_sampled.toml");
    let out = slewlab(
        dir.path(),
        &[
            "modes",
            &sc,
            "--elements",
            "8",
            "--sample-period",
            "0.1",
            "--json",
        ],
    );
    succeeded(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let z = j["sampled_poles"].as_array().unwrap();
    let mag = |p: &serde_json::Value| p[0].as_f64().unwrap().hypot(p[1].as_f64().unwrap());
    assert!(
        z.windows(2).all(|w| mag(&w[0]) >= mag(&w[1])),
        "largest first"
    );
    let rho = j["sampled_spectral_radius"].as_f64().unwrap();
    assert!((rho - mag(&z[0])).abs() < 1e-15, "{rho}");
    // 0.1 s is past fig4's limit (about 0.08 s).
    assert!(rho > 1.0, "{rho}");

    let out = slewlab(
        dir.path(),
        &[
            "study",
            "sampling",
            &sc,
            "--periods",
            "0.02,0.05",
            "--elements",
            "8",
            "--t-end",
            "20",
            "--out",
            "s.h5",
        ],
    );
    let stdout = succeeded(&out);
    assert!(stdout.contains("max_stable_period"), "{stdout}");
    let f = hdf5::File::open(dir.path().join("s.h5")).unwrap();
    let lim: f64 = f.attr("max_stable_period").unwrap().read_scalar().unwrap();
    assert!((0.07..0.09).contains(&lim), "{lim}");
    assert!(dir.path().join("s.png").exists());

    let out = slewlab(
        dir.path(),
        &[
            "export-ss",
            &scenario("fig4_pd.toml"),
            "--elements",
            "8",
            "--out",
            "ss.h5",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("ss.h5")).unwrap();
    let a = f.dataset("ss/A").unwrap();
    assert_eq!(a.shape(), vec![34, 34]);
    assert_eq!(f.dataset("ss/C").unwrap().shape(), vec![5, 34]);
    assert_eq!(f.dataset("law/D").unwrap().shape(), vec![1, 3]);

    let out = slewlab(
        dir.path(),
        &[
            "run",
            &sc,
            "--elements",
            "8",
            "--t-end",
            "2",
            "--strict-lyapunov",
            "--out",
            "r.h5",
        ],
    );
    let stdout = succeeded(&out);
    assert!(
        stdout.contains("sampled loop") && stdout.contains("does not fail"),
        "{stdout}"
    );
    let f = hdf5::File::open(dir.path().join("r.h5")).unwrap();
    let rose: Vec<f64> = f.dataset("lyapunov/rose").unwrap().read_raw().unwrap();
    assert!(rose.contains(&1.0));
    let g = f.group("lyapunov").unwrap();
    let sum: f64 = g.attr("sum_of_rises").unwrap().read_scalar().unwrap();
    assert!(sum > 0.0);

    // A period that is not a multiple of dt: exit 2, naming both, and no file.
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(&sc).unwrap();
    std::fs::write(
        &bad,
        text.replace("sample_period = 0.02", "sample_period = 0.0205"),
    )
    .unwrap();
    let out = slewlab(
        dir.path(),
        &["run", bad.to_str().unwrap(), "--out", "bad.h5"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("implementation.sample_period") && err.contains("time.dt"),
        "{err}"
    );
    assert!(!dir.path().join("bad.h5").exists());
    let out = slewlab(dir.path(), &["modes", &sc, "--sample-period", "-1"]);
    assert_eq!(out.status.code(), Some(2));
}
