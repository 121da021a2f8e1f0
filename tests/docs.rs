//! The documentation against the program: `docs/hdf5-layout.md` names every group, dataset and
//! attribute that a run writes, for every kind of law, and that `design` and `loop` write; `slewlab figures` and `slewlab plot`
//! write what the README's gallery shows, at a readable size.

use std::path::{Path, PathBuf};

mod common;
use common::slewlab;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

// Every object under `g`, as (path, attribute names).
fn walk(g: &hdf5::Group, prefix: &str, out: &mut Vec<(String, Vec<String>)>) {
    for name in g.member_names().unwrap() {
        let path = format!("{prefix}{name}");
        if let Ok(ds) = g.dataset(&name) {
            out.push((path, ds.attr_names().unwrap()));
        } else {
            let sub = g.group(&name).unwrap();
            out.push((path.clone(), sub.attr_names().unwrap()));
            walk(&sub, &format!("{path}/"), out);
        }
    }
}

/// Adds to `missing` each of the object's attributes the guide does not name.
fn unnamed_attributes(
    named: &dyn Fn(&str) -> bool,
    file: &str,
    path: &str,
    attrs: &[String],
    missing: &mut Vec<String>,
) {
    for a in attrs {
        if !named(a) {
            missing.push(format!("{file}: attribute {a} of /{path}"));
        }
    }
}

#[test]
fn the_hdf5_guide_names_everything_a_run_writes() {
    let guide = std::fs::read_to_string(repo("docs/hdf5-layout.md")).unwrap();
    let named = |s: &str| guide.contains(&format!("`{s}`"));
    let dir = tempfile::tempdir().unwrap();
    // One scenario per kind of law, so every controller signal is written somewhere.
    let scenarios = [
        "fig4_pd",
        "fig5_filter",
        "fig6_observer",
        "fig7_prefilter",
        "fig9_integral_force",
        "multiplier_force",
        "combined_rof",
        "fig4_nonlinear",
        "spinup_kane",
        "fig6_digital",
        "fig4_saturated",
        "spacecraft_two_arrays",
        "spacecraft_two_arrays_nonlinear",
        "spacecraft_free",
    ];
    // A beam's group by its index: `beam/2/root_shear` is the guide's `beam/<i>/root_shear`.
    let per_beam = |path: &str| -> Option<String> {
        let rest = path.strip_prefix("beam/")?;
        let (i, tail) = rest.split_once('/').unwrap_or((rest, ""));
        i.parse::<usize>().ok()?;
        Some(if tail.is_empty() {
            "beam/<i>".into()
        } else {
            format!("beam/<i>/{tail}")
        })
    };
    let mut missing = Vec::new();
    for s in scenarios {
        let out = dir.path().join(format!("{s}.h5"));
        let r = slewlab(
            dir.path(),
            &[
                "run",
                repo(&format!("data/scenarios/{s}.toml")).to_str().unwrap(),
                "--t-end",
                "0.05",
                "--elements",
                "8",
                "--checkpoint-every",
                "10",
                "--out",
                out.to_str().unwrap(),
                "-q",
            ],
        );
        assert!(
            r.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let f = hdf5::File::open(&out).unwrap();
        let mut objects = vec![(String::new(), f.attr_names().unwrap())];
        walk(&f, "", &mut objects);
        for (path, attrs) in objects {
            // Datasets by full path; the law's signals by name in the signals table.
            let ok = path.is_empty()
                || named(&path)
                || per_beam(&path).is_some_and(|p| named(&p))
                || path
                    .strip_prefix("controller/")
                    .is_some_and(|sig| named(sig) || sig == "states")
                || path.strip_prefix("checkpoint/").is_some_and(&named)
                || matches!(
                    path.as_str(),
                    "hub"
                        | "beam"
                        | "lyapunov"
                        | "diagnostics"
                        | "mesh"
                        | "controller"
                        | "checkpoint"
                );
            if !ok {
                missing.push(format!("{s}: dataset or group {path}"));
            }
            unnamed_attributes(&named, s, &path, &attrs, &mut missing);
        }
    }
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "docs/hdf5-layout.md lacks:\n{}",
        missing.join("\n")
    );
}

// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[1..4], b"PNG", "{} is not a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(b[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn figures_writes_the_six_figures_of_the_gallery_and_refuses_to_clobber() {
    let dir = tempfile::tempdir().unwrap();
    let r = slewlab(dir.path(), &["figures", "--out", "figs"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    for n in 4..=9 {
        let pngs: Vec<PathBuf> = std::fs::read_dir(dir.path().join("figs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_str().unwrap();
                name.starts_with(&format!("fig{n}_")) && name.ends_with(".png")
            })
            .collect();
        assert_eq!(
            pngs.len(),
            2,
            "fig{n}: the panels and the Lyapunov figure: {pngs:?}"
        );
        for p in &pngs {
            let (w, h) = png_size(p);
            assert!(w >= 1000 && h >= 700, "{}: {w} x {h}", p.display());
            // The gallery shows the committed copy of each panel figure.
            let name = p.file_name().unwrap().to_str().unwrap();
            if !name.contains("lyapunov") {
                let shown = format!("docs/figures/{name}");
                assert!(readme.contains(&shown), "README gallery lacks {shown}");
                assert!(repo(&shown).exists(), "{shown} is not committed");
            }
        }
    }
    // A second call would overwrite: refused, with the files named, and nothing changed.
    let before = std::fs::metadata(dir.path().join("figs/fig4_pd.png"))
        .unwrap()
        .modified()
        .unwrap();
    let again = slewlab(dir.path(), &["figures", "--out", "figs"]);
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        err.contains("fig4_pd.png") && err.contains("--force"),
        "{err}"
    );
    let after = std::fs::metadata(dir.path().join("figs/fig4_pd.png"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);
}

#[test]
fn plot_draws_runs_studies_and_benches_and_refuses_other_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ok = |args: &[&str]| {
        let r = slewlab(d, args);
        assert!(
            r.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    };
    let sc = repo("data/scenarios/fig6_observer.toml");
    ok(&[
        "run",
        sc.to_str().unwrap(),
        "--t-end",
        "1",
        "--out",
        "obs.h5",
        "-q",
    ]);
    ok(&["plot", "obs.h5", "-q"]);
    for p in ["obs.png", "obs_lyapunov.png"] {
        let (w, h) = png_size(&d.join(p));
        assert!(w >= 1000 && h >= 700, "{p}: {w} x {h}");
    }
    // Existing PNGs are kept without --force.
    let again = slewlab(d, &["plot", "obs.h5"]);
    assert_eq!(again.status.code(), Some(2));
    ok(&["plot", "obs.h5", "--force", "--out", "sub", "-q"]);
    assert!(d.join("sub/obs_lyapunov.png").exists());

    ok(&[
        "study",
        "mesh",
        repo("data/scenarios/fig4_pd.toml").to_str().unwrap(),
        "--elements",
        "4,8,16",
        "--t-end",
        "0.2",
        "--out",
        "mesh.h5",
    ]);
    std::fs::remove_file(d.join("mesh.png")).unwrap();
    ok(&["plot", "mesh.h5", "-q"]);
    assert!(png_size(&d.join("mesh.png")).0 >= 1000);

    ok(&[
        "bench",
        "--elements",
        "16,32",
        "--steps",
        "20",
        "--out",
        "bench.h5",
    ]);
    ok(&["plot", "bench.h5", "-q"]);
    assert!(png_size(&d.join("bench.png")).0 >= 1000);

    // Not HDF5, missing, and HDF5 from elsewhere: input errors that say which.
    std::fs::write(d.join("junk.h5"), b"not hdf5 at all").unwrap();
    let foreign = hdf5::File::create(d.join("foreign.h5")).unwrap();
    drop(foreign);
    for (file, says) in [
        ("junk.h5", "cannot open"),
        ("absent.h5", "no such file"),
        ("foreign.h5", "not a slewlab file"),
    ] {
        let r = slewlab(d, &["plot", file]);
        assert_eq!(r.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(says) && err.contains(file), "{file}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn the_hdf5_guide_names_everything_design_and_loop_write() {
    // Paths with a varied key or a metric in them are named by their pattern
    // (`evaluations/params/<key>`, `evaluations/<metric>`), and each metric by its name.
    let guide = std::fs::read_to_string(repo("docs/hdf5-layout.md")).unwrap();
    let named = |s: &str| guide.contains(&format!("`{s}`"));
    let dir = tempfile::tempdir().unwrap();
    let fig4 = repo("data/scenarios/fig4_pd.toml");
    let fig4 = fig4.to_str().unwrap();
    let runs: [&[&str]; 2] = [
        &[
            "design",
            fig4,
            "--vary",
            "c=0.1..1",
            "--vary",
            "k=0.1..1",
            "--objective",
            "decay_rate",
            "--constraint",
            "peak_torque <= 1",
            "--budget",
            "8",
            "--elements",
            "4",
            "--out",
            "d.toml",
            "-q",
        ],
        &[
            "loop",
            fig4,
            "--elements",
            "4",
            "--points",
            "50",
            "--out",
            "l.h5",
        ],
    ];
    for args in runs {
        let r = slewlab(dir.path(), args);
        assert!(
            r.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    let metrics = [
        "decay_rate",
        "settling_time",
        "peak_torque",
        "ise",
        "tip_ise",
        "phase_margin",
        "modulus_margin",
        "delay_margin",
        "spectral_radius",
    ];
    let mut missing = Vec::new();
    for file in ["d.h5", "l.h5"] {
        let f = hdf5::File::open(dir.path().join(file)).unwrap();
        let mut objects = vec![(String::new(), f.attr_names().unwrap())];
        walk(&f.group("/").unwrap(), "", &mut objects);
        for (path, attrs) in objects {
            let pattern = if let Some(k) = path.strip_prefix("evaluations/params/") {
                assert!(["c", "k"].contains(&k), "{path}");
                "evaluations/params/<key>".to_string()
            } else if let Some(m) = path
                .strip_prefix("evaluations/")
                .filter(|m| metrics.contains(m))
            {
                if !guide.contains(m) {
                    missing.push(format!("{file}: metric {m}"));
                }
                "evaluations/<metric>".to_string()
            } else {
                path.clone()
            };
            if !pattern.is_empty() && !named(&pattern) && !pattern.starts_with("evaluations/params")
            {
                // Groups are named by their datasets' paths.
                let group = [
                    "evaluations",
                    "evaluations/params",
                    "L",
                    "G_theta",
                    "G_T",
                    "margins",
                ];
                if !group.contains(&pattern.as_str()) {
                    missing.push(format!("{file}: /{pattern}"));
                }
            }
            unnamed_attributes(&named, file, &path, &attrs, &mut missing);
        }
    }
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "docs/hdf5-layout.md lacks:\n{}",
        missing.join("\n")
    );
}
