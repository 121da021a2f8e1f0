//! The `slewlab` binary as a user runs it: output layout, refusal to clobber, exit codes.

use std::path::Path;
use std::process::Command;

mod common;
use common::{scenario, slewlab, succeeded};

// Writes `dir/name`: the scenario file `from` with each (old, new) text replaced; returns its path.
fn variant(dir: &Path, name: &str, from: &str, edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(scenario(from)).unwrap();
    for (old, new) in edits {
        assert!(text.contains(old), "{from} has no {old:?}");
        text = text.replace(old, new);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

// A root string attribute of a run file.
fn text_attr(f: &hdf5::File, name: &str) -> String {
    f.attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .to_string()
}

// Starts `slewlab args` in `dir`, sends SIGINT `after` the partial file `out.partial`
// appears (just before the handler is installed and the set-up, a few milliseconds), and
// waits.
fn interrupted(
    dir: &Path,
    args: &[&str],
    out: &str,
    after: std::time::Duration,
) -> std::process::Output {
    let child = Command::new(env!("CARGO_BIN_EXE_slewlab"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.join(format!("{out}.partial"));
    for _ in 0..400 {
        if partial.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(after);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait_with_output().unwrap()
}

#[test]
fn default_run_writes_the_documented_layout_and_refuses_to_clobber() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(dir.path(), &["--t-end", "0.5", "--elements", "8"]);
    let stdout = succeeded(&out);
    for word in [
        "final theta",
        "peak |tau|",
        "M(0)",
        "Lyapunov increases",
        "steps/s",
    ] {
        assert!(stdout.contains(word), "summary lacks {word}: {stdout}");
    }
    let path = dir.path().join("slewlab-fig4_pd.h5");
    let f = hdf5::File::open(&path).unwrap();
    let attr = |loc: &hdf5::Location, name: &str| {
        loc.attr(name)
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(attr(&f, "software"), "slewlab");
    assert_eq!(attr(&f, "status"), "complete");
    assert!(attr(&f, "scenario").contains("kind = \"constant_gain\""));
    assert_eq!(attr(&f.group("lyapunov").unwrap(), "kind"), "M");
    let names = [
        "time",
        "hub/theta",
        "hub/theta_dot",
        "hub/torque",
        "beam/root_shear",
        "beam/root_moment",
        "beam/tip_deflection",
        "lyapunov/M",
        "lyapunov/H_hub",
        "lyapunov/H_beam",
        "mesh/x",
    ];
    for name in names {
        let ds = f.dataset(name).unwrap_or_else(|_| panic!("missing {name}"));
        assert!(!attr(&ds, "units").is_empty(), "{name} has no units");
    }
    assert_eq!(f.dataset("time").unwrap().shape(), vec![501]);
    assert_eq!(f.dataset("mesh/x").unwrap().shape(), vec![9]);
    let g = f.group("lyapunov").unwrap();
    assert_eq!(
        g.attr("violations").unwrap().read_scalar::<u64>().unwrap(),
        0
    );
    assert!(
        g.attr("max_increase")
            .unwrap()
            .read_scalar::<f64>()
            .unwrap()
            >= 0.0
    );
    drop(f);

    let before = std::fs::read(&path).unwrap();
    let again = slewlab(dir.path(), &["--t-end", "0.5", "--elements", "8"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(
        std::fs::read(&path).unwrap(),
        before,
        "an existing file must not change"
    );
    let forced = slewlab(
        dir.path(),
        &["--t-end", "0.2", "--elements", "8", "--force"],
    );
    assert!(forced.status.success());
    assert!(!dir.path().join("slewlab-fig4_pd.h5.partial").exists());
}

#[test]
fn run_with_save_every_and_force_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "run",
            &scenario("fig8_pd_force.toml"),
            "--t-end",
            "1",
            "--save-every",
            "10",
            "--out",
            "f8.h5",
            "--elements",
            "8",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("f8.h5")).unwrap();
    assert_eq!(f.dataset("hub/theta").unwrap().shape(), vec![101]);
    let t: Vec<f64> = f.dataset("time").unwrap().read_raw().unwrap();
    assert!((t[100] - 1.0).abs() < 1e-12 && (t[1] - 0.01).abs() < 1e-15);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = variant(
        dir.path(),
        "bad.toml",
        "fig4_pd.toml",
        &[("EI = 0.045", "EI = -0.045"), ("dt = 0.001", "dt = 0.0")],
    );
    let out = slewlab(dir.path(), &["run", &bad]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("plant.EI") && err.contains("-0.045") && err.contains("must be > 0"),
        "{err}"
    );
    assert!(err.contains("time.dt"), "every problem is reported: {err}");
    let junk = dir.path().join("junk.toml");
    std::fs::write(&junk, [0u8, 159, 146, 150]).unwrap();
    assert_eq!(
        slewlab(dir.path(), &["run", junk.to_str().unwrap()])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        slewlab(dir.path(), &["--elements", "0"]).status.code(),
        Some(2)
    );
    assert_eq!(
        slewlab(
            dir.path(),
            &["--out", "/nonexistent-dir/x.h5", "--t-end", "0.1"]
        )
        .status
        .code(),
        Some(2)
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "no output may be left behind: {left:?}");
}

#[test]
fn hht_reports_but_does_not_fail_strict_mode() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "--integrator",
            "hht",
            "--t-end",
            "1",
            "--elements",
            "8",
            "--strict-lyapunov",
        ],
    );
    succeeded(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("HHT"));
}

#[test]
fn the_dynamic_law_scenarios_run_and_name_their_functions() {
    let dir = tempfile::tempdir().unwrap();
    for (file, kind, states) in [
        ("fig5_filter.toml", "M_f", 1),
        ("fig6_observer.toml", "M_o", 1),
        ("fig7_prefilter.toml", "M_r", 2),
        ("fig9_integral_force.toml", "M", 1),
        ("combined_rof.toml", "M_rof", 4),
    ] {
        let out = slewlab(
            dir.path(),
            &[
                "run",
                &scenario(file),
                "--t-end",
                "0.5",
                "--elements",
                "8",
                "--out",
                "x.h5",
                "--force",
                "--strict-lyapunov",
            ],
        );
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let f = hdf5::File::open(dir.path().join("x.h5")).unwrap();
        let k = f
            .group("lyapunov")
            .unwrap()
            .attr("kind")
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap();
        assert_eq!(k.as_str(), kind, "{file}");
        assert_eq!(
            f.dataset("controller/states").unwrap().shape(),
            vec![501, states],
            "{file}"
        );
        assert!(f.dataset("lyapunov/dV_dt").is_ok());
    }
}

#[test]
fn law_keys_are_checked_per_kind() {
    let dir = tempfile::tempdir().unwrap();
    let bad = variant(
        dir.path(),
        "bad.toml",
        "fig6_observer.toml",
        &[
            ("Lo = 1.0", "Lo = -1.0"),
            ("z0 = 0.0", "z0 = 0.0\nc2 = 0.1"),
        ],
    );
    let out = slewlab(dir.path(), &["run", &bad]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`law.Lo` = -1: must be > 0"), "{err}");
    assert!(
        err.contains("`law.c2` = (set): is not a parameter of kind \"observer\""),
        "{err}"
    );
}

#[test]
fn a_failing_certificate_needs_allow_uncertified() {
    let dir = tempfile::tempdir().unwrap();
    let bad = variant(
        dir.path(),
        "negk.toml",
        "fig4_pd.toml",
        &[("k = 0.55", "k = -0.05")],
    );
    let refused = slewlab(
        dir.path(),
        &["run", &bad, "--t-end", "1", "--elements", "8"],
    );
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("Eq. 7 FAILS") && err.contains("--allow-uncertified"),
        "{err}"
    );
    assert!(!dir.path().join("slewlab-fig4_pd.h5").exists());
    let ran = slewlab(
        dir.path(),
        &[
            "run",
            &bad,
            "--t-end",
            "1",
            "--elements",
            "8",
            "--allow-uncertified",
        ],
    );
    assert!(
        ran.status.success(),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
    let f = hdf5::File::open(dir.path().join("slewlab-fig4_pd.h5")).unwrap();
    let certified = f
        .attr("certified")
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap();
    assert_eq!(certified.as_str(), "no");
}

#[test]
fn a_filter_that_is_not_positive_real_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = variant(
        dir.path(),
        "npr.toml",
        "fig5_filter.toml",
        &[("k1 = 0.55", "k1 = -0.55")],
    );
    let out = slewlab(
        dir.path(),
        &["run", &bad, "--t-end", "0.1", "--elements", "4"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not positive real") && err.contains("Re G(jw)"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no output may be written"
    );
}

#[test]
fn the_multiplier_scenario_runs_strictly() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "run",
            &scenario("multiplier_force.toml"),
            "--t-end",
            "2",
            "--elements",
            "8",
            "--strict-lyapunov",
        ],
    );
    succeeded(&out);
    let f = hdf5::File::open(dir.path().join("slewlab-multiplier_force.h5")).unwrap();
    assert!(f.dataset("controller/multiplier").is_ok());
}

#[test]
fn the_combination_writes_each_blocks_signals() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "run",
            &scenario("combined_rof.toml"),
            "--t-end",
            "0.2",
            "--elements",
            "8",
            "--out",
            "c.h5",
        ],
    );
    let stdout = succeeded(&out);
    assert!(stdout.contains("Eq. 54/55 holds"), "{stdout}");
    let f = hdf5::File::open(dir.path().join("c.h5")).unwrap();
    for name in ["filter_output", "theta_dot_estimate", "theta_ref"] {
        let d = f.dataset(&format!("controller/{name}")).unwrap();
        assert_eq!(d.shape(), vec![201], "{name}");
    }
    // The prefilter starts at rest at theta(0).
    let r: Vec<f64> = f
        .dataset("controller/theta_ref")
        .unwrap()
        .read_raw()
        .unwrap();
    assert!(
        (r[0] + std::f64::consts::FRAC_PI_3).abs() < 1e-15,
        "{}",
        r[0]
    );
}

#[test]
fn general_blocks_are_refused_with_what_failed() {
    let dir = tempfile::tempdir().unwrap();
    // A matrix filter that is not positive real: 0.3 - 1.5 / (s + 2) has G(0) = -0.45.
    let npr = variant(
        dir.path(),
        "npr.toml",
        "combined_rof.toml",
        &[("C = [1.0]", "C = [-3.0]")],
    );
    let out = slewlab(
        dir.path(),
        &["run", &npr, "--t-end", "0.1", "--elements", "4"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("the filter is not positive real"), "{err}");
    // A strictly proper filter with a prefilter: condition 54 fails (Sec. III.D).
    let sp = variant(
        dir.path(),
        "sp.toml",
        "combined_rof.toml",
        &[("D = 0.3 ", "D = 0.0 ")],
    );
    let out = slewlab(
        dir.path(),
        &["run", &sp, "--t-end", "0.1", "--elements", "4"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("condition 54 fails") && err.contains("D_f = 0"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        2,
        "no output may be written"
    );
}

#[test]
fn general_block_shapes_and_forms_are_validated() {
    let dir = tempfile::tempdir().unwrap();
    let bad = variant(
        dir.path(),
        "shape.toml",
        "combined_rof.toml",
        &[
            ("B = [0.5]", "B = [0.5, 1.0]"),
            ("c = 0.3 ", "c = 0.3\nk = 0.55 "),
            ("L1 = [[1.0], [0.0]]", "L1 = [[1.0]]"),
            ("zeta = 0.7", "zeta = 0.7\nA = [[-1.0]]"),
        ],
    );
    let out = slewlab(dir.path(), &["run", &bad]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for want in [
        "`law.filter.B` = 2 numbers: must have 1 entries, one per state",
        "`law.k` = 0.55: is not used with [law.filter]",
        "`law.observer.L1` = 1 rows of lengths [1]: must be 2 x 1",
        "`law.prefilter.A` = (set): is not a key of the second-order preset",
    ] {
        assert!(err.contains(want), "missing {want:?} in {err}");
    }
}

#[test]
fn sigint_leaves_a_valid_interrupted_file_with_every_saved_step() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario("fig4_pd.toml");
    let args = [
        "run",
        &sc,
        "--elements",
        "1024",
        "--t-end",
        "200",
        "--out",
        "int.h5",
    ];
    // A 200 s run at N = 1024 takes minutes: half a second in is far from its end.
    let out = interrupted(
        dir.path(),
        &args,
        "int.h5",
        std::time::Duration::from_millis(500),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after step"), "{err}");
    assert!(!dir.path().join("int.h5.partial").exists());
    let f = hdf5::File::open(dir.path().join("int.h5")).unwrap();
    assert_eq!(text_attr(&f, "status"), "interrupted");
    assert!(text_attr(&f, "status_reason").contains("signal"));
    let steps: u64 = f.attr("steps").unwrap().read_scalar().unwrap();
    assert!(steps > 0 && steps < 200_000, "{steps}");
    let t: Vec<f64> = f.dataset("time").unwrap().read_raw().unwrap();
    let theta: Vec<f64> = f.dataset("hub/theta").unwrap().read_raw().unwrap();
    assert_eq!(t.len() as u64, steps + 1, "t = 0 plus every step");
    assert_eq!(theta.len(), t.len());
    assert!((t[t.len() - 1] - steps as f64 * 1e-3).abs() < 1e-9);
    assert!(t.windows(2).all(|w| (w[1] - w[0] - 1e-3).abs() < 1e-9));
    assert!(theta.iter().all(|v| v.is_finite()));
}

// `open` once the file's lock is free. HDF5 locks the files it opens, and a `slewlab` that
// another test spawns while this process holds a file inherits the descriptor and its lock,
// until it ends.
fn unlocked(open: impl Fn() -> hdf5::Result<hdf5::File>) -> hdf5::File {
    for _ in 0..600 {
        match open() {
            Ok(f) => return f,
            Err(e) if e.to_string().contains("lock") => {
                std::thread::sleep(std::time::Duration::from_millis(50))
            }
            Err(e) => panic!("{e}"),
        }
    }
    panic!("the file is still locked after 30 s")
}

// Every dataset of a run file outside `checkpoint/`, by path.
fn datasets(f: &hdf5::File) -> Vec<(String, Vec<f64>)> {
    fn walk(g: &hdf5::Group, prefix: &str, out: &mut Vec<(String, Vec<f64>)>) {
        for name in g.member_names().unwrap() {
            let path = format!("{prefix}{name}");
            if let Ok(ds) = g.dataset(&name) {
                out.push((path, ds.read_raw::<f64>().unwrap()));
            } else if name != "checkpoint" {
                walk(&g.group(&name).unwrap(), &format!("{path}/"), out);
            }
        }
    }
    let mut out = Vec::new();
    walk(f, "", &mut out);
    out
}

// Interrupted by SIGINT, then resumed: the file equals that of an uninterrupted run, to the
// bit, over every dataset and the monitor's record, and reads `complete`. The discrete
// multiplier law changes its own parameters mid-run, so its state must be in the checkpoint.
#[test]
fn resume_reproduces_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scenario("multiplier_force.toml");
    // N = 512: the run takes about 1.5 s here. The interrupt comes at 40% of the
    // uninterrupted run's wall time measured below, so it lands mid-run on any machine.
    let args = |out: &'static str| -> Vec<String> {
        [
            "run",
            &sc,
            "--elements",
            "512",
            "--save-every",
            "3",
            "--out",
            out,
            "-q",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let start = std::time::Instant::now();
    let full = Command::new(env!("CARGO_BIN_EXE_slewlab"))
        .args(args("full.h5"))
        .current_dir(d)
        .output()
        .unwrap();
    let wall = start.elapsed();
    assert!(
        full.status.success(),
        "{}",
        String::from_utf8_lossy(&full.stderr)
    );
    let cut_args = args("cut.h5");
    let cut_args: Vec<&str> = cut_args.iter().map(String::as_str).collect();
    let cut = interrupted(d, &cut_args, "cut.h5", wall.mul_f64(0.4));
    assert_eq!(
        cut.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&cut.stderr)
    );
    assert!(String::from_utf8_lossy(&cut.stderr).contains("slewlab resume cut.h5"));
    // Resuming a complete file is refused; resuming the interrupted one completes it.
    assert_eq!(slewlab(d, &["resume", "full.h5"]).status.code(), Some(2));
    let r = slewlab(d, &["resume", "cut.h5"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("resumed            from step"));
    let (a, b) = (
        hdf5::File::open(d.join("full.h5")).unwrap(),
        hdf5::File::open(d.join("cut.h5")).unwrap(),
    );
    assert_eq!(text_attr(&b, "status"), "complete");
    let (da, db) = (datasets(&a), datasets(&b));
    assert_eq!(da.len(), db.len());
    for ((pa, va), (pb, vb)) in da.iter().zip(&db) {
        assert_eq!(pa, pb);
        assert_eq!(va.len(), vb.len(), "{pa}");
        let same = va.iter().zip(vb).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{pa} differs after the resume");
    }
    for name in ["max_increase", "max_identity_residual", "M0"] {
        let x: f64 = a
            .group("lyapunov")
            .unwrap()
            .attr(name)
            .unwrap()
            .read_scalar()
            .unwrap();
        let y: f64 = b
            .group("lyapunov")
            .unwrap()
            .attr(name)
            .unwrap()
            .read_scalar()
            .unwrap();
        assert_eq!(x.to_bits(), y.to_bits(), "lyapunov.{name}");
    }
}

// --checkpoint-every writes the state at the last multiple of K, with the rows saved so far,
// and a file without one is refused by `resume` with the reason.
#[test]
fn checkpoint_every_stores_the_state_and_resume_needs_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sc = scenario("fig6_observer.toml");
    let base = ["run", &sc, "--t-end", "1.05", "--elements", "8", "-q"];
    let mut with = base.to_vec();
    with.extend(["--checkpoint-every", "200", "--out", "cp.h5"]);
    assert!(slewlab(d, &with).status.success());
    let f = hdf5::File::open(d.join("cp.h5")).unwrap();
    let g = f.group("checkpoint").unwrap();
    let step: u64 = g.attr("step").unwrap().read_scalar().unwrap();
    let rows: u64 = g.attr("rows").unwrap().read_scalar().unwrap();
    assert_eq!((step, rows), (1000, 1001));
    let q: Vec<f64> = g.dataset("q").unwrap().read_raw().unwrap();
    assert_eq!(q.len(), 18, "2 (N + 1) beam DOFs");
    let xi: Vec<f64> = g.dataset("xi").unwrap().read_raw().unwrap();
    let z: Vec<f64> = f.dataset("controller/z").unwrap().read_raw().unwrap();
    assert_eq!(xi[0], z[1000], "the observer state at step 1000");
    drop((g, f));
    let mut without = base.to_vec();
    without.extend(["--out", "plain.h5"]);
    assert!(slewlab(d, &without).status.success());
    // A complete file is refused as complete; the check for a checkpoint comes with it.
    let r = slewlab(d, &["resume", "plain.h5"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("nothing to resume"));
    let r = slewlab(d, &["resume", "missing.h5"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no such file"));
    // A checkpoint that moves the clamped root is refused by name, as bad input, before the
    // file is moved or changed.
    {
        let f = unlocked(|| hdf5::File::open_rw(d.join("cp.h5")));
        let ds = f.dataset("checkpoint/qdd").unwrap();
        let mut x: Vec<f64> = ds.read_raw().unwrap();
        x[0] = 0.5;
        ds.write_raw(&x).unwrap();
        let status: hdf5::types::VarLenUnicode = "interrupted".parse().unwrap();
        f.attr("status").unwrap().write_scalar(&status).unwrap();
    }
    // Without locks, for the same reason: this process's handle may live on in a sibling's.
    let r = Command::new(env!("CARGO_BIN_EXE_slewlab"))
        .args(["resume", "cp.h5"])
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .current_dir(d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("`qdd` has 0.5 at clamped DOF 0"), "{err}");
    assert!(!d.join("cp.h5.partial").exists(), "{err}");
    let f = unlocked(|| hdf5::File::open(d.join("cp.h5")));
    assert_eq!(text_attr(&f, "status"), "interrupted");
}

// A run that blows up stops in the step where it happens, says when and why, exits 1, and its
// file keeps every step before that one, with status `diverged`.
#[test]
fn divergence_is_reported_with_its_step_and_the_file_keeps_what_came_before() {
    let dir = tempfile::tempdir().unwrap();
    let out = slewlab(
        dir.path(),
        &[
            "run",
            &scenario("ablation_lagged_loop.toml"),
            "--out",
            "div.h5",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("run diverged at step") && err.contains("t = "),
        "{err}"
    );
    let f = hdf5::File::open(dir.path().join("div.h5")).unwrap();
    assert_eq!(text_attr(&f, "status"), "diverged");
    assert!(text_attr(&f, "status_reason").contains("1e8 times its initial size"));
    let steps: u64 = f.attr("steps").unwrap().read_scalar().unwrap();
    let theta: Vec<f64> = f.dataset("hub/theta").unwrap().read_raw().unwrap();
    // t = 0 and every step before the one that diverged, all finite.
    assert_eq!(theta.len() as u64, steps);
    assert!(theta.iter().all(|v| v.is_finite()));
}

// The default build links Debian's static HDF5 (.cargo/config.toml), so a run does not load
// libhdf5's shared library and, through its libcurl, 30 more: 5-7 ms of every run.
#[test]
fn default_build_links_hdf5_statically() {
    let dir = option_env!("HDF5_DIR").unwrap_or("");
    if !dir.ends_with(".cargo/hdf5-debian") {
        eprintln!("skipped: HDF5_DIR = {dir:?} is the user's own HDF5");
        return;
    }
    let Ok(out) = Command::new("ldd")
        .arg(env!("CARGO_BIN_EXE_slewlab"))
        .output()
    else {
        eprintln!("skipped: no ldd on this machine");
        return;
    };
    let libs = succeeded(&out);
    for lib in ["libhdf5", "libcurl"] {
        assert!(!libs.contains(lib), "the binary loads {lib}:\n{libs}");
    }
}

// A collocation run records how it solved its stages; `[numerics] stage_solve` picks the
// real solve, and the Newmark family writes no such attribute.
#[test]
fn the_stage_solve_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let real = variant(
        dir.path(),
        "real.toml",
        "fig4_pd.toml",
        &[(
            "[initial]",
            "[numerics]\nstage_solve = \"real\"\n\n[initial]",
        )],
    );
    let fig4 = scenario("fig4_pd.toml");
    for (file, extra, want) in [
        (fig4.as_str(), None, Some("complex")),
        (real.as_str(), None, Some("real")),
        (fig4.as_str(), Some("newmark"), None),
    ] {
        let mut args = vec![
            "run", file, "--t-end", "0.01", "--out", "s.h5", "--force", "-q",
        ];
        if let Some(i) = extra {
            args.extend(["--integrator", i]);
        }
        succeeded(&slewlab(dir.path(), &args));
        let f = hdf5::File::open(dir.path().join("s.h5")).unwrap();
        let has = f.attr_names().unwrap().contains(&"stage_solve".to_string());
        match want {
            Some(w) => assert_eq!(text_attr(&f, "stage_solve"), w, "{file}"),
            None => assert!(!has, "{file} with {extra:?}"),
        }
    }
}
