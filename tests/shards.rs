//! Studies in shards (issue 20): every study's merged shards equal the study run whole, bit
//! for bit apart from wall-clock times; `merge` refuses shards of another study, a shard
//! given twice and a missing one; an interrupted study re-run skips what it finished.

mod common;
use common::{scenario, slewlab, succeeded};
use std::path::Path;
use std::process::{Command, Stdio};

/// Every dataset and attribute of an HDF5 file, as (path, bits), leaving out `skip`'s
/// subtrees (wall-clock times).
fn contents(path: &Path, skip: &[&str]) -> Vec<(String, Vec<u64>, String)> {
    fn walk(g: &hdf5::Group, at: &str, skip: &[&str], out: &mut Vec<(String, Vec<u64>, String)>) {
        for name in g.member_names().unwrap() {
            let p = format!("{at}/{name}");
            if skip.contains(&p.as_str()) {
                continue;
            }
            if let Ok(ds) = g.dataset(&name) {
                let v: Vec<f64> = ds.read_raw().unwrap();
                out.push((
                    p.clone(),
                    v.iter().map(|x| x.to_bits()).collect(),
                    attrs(&ds),
                ));
            } else {
                let sub = g.group(&name).unwrap();
                out.push((p.clone(), vec![], attrs(&sub)));
                walk(&sub, &p, skip, out);
            }
        }
    }
    fn attrs(l: &hdf5::Location) -> String {
        let mut names = l.attr_names().unwrap();
        names.sort();
        names
            .iter()
            .map(|n| {
                let a = l.attr(n).unwrap();
                let v = a
                    .read_scalar::<hdf5::types::VarLenUnicode>()
                    .map(|s| s.to_string())
                    .or_else(|_| {
                        a.read_scalar::<f64>()
                            .map(|x| format!("{:016x}", x.to_bits()))
                    })
                    .unwrap();
                format!("{n}={v};")
            })
            .collect()
    }
    let f = hdf5::File::open(path).unwrap();
    let root = f.group("/").unwrap();
    let mut out = vec![("/".to_string(), vec![], attrs(&root))];
    walk(&root, "", skip, &mut out);
    out
}

/// Runs `args` whole and in `n` shards, merges the shards (given in reverse order), and
/// checks the merged file (and PNG) against the whole study's.
fn whole_equals_merged(dir: &Path, name: &str, args: &[&str], n: usize, skip: &[&str]) {
    let whole = format!("{name}-whole.h5");
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--out", &whole, "-q"]);
    let whole_out = succeeded(&slewlab(dir, &a));
    let shards: Vec<String> = (0..n).map(|i| format!("{name}-{i}.h5")).collect();
    for (i, s) in shards.iter().enumerate() {
        let spec = format!("{i}/{n}");
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--shard", &spec, "--out", s, "-q"]);
        let o = succeeded(&slewlab(dir, &a));
        assert!(o.contains(&format!("wrote shard {i}/{n}")), "{o}");
    }
    let merged = format!("{name}-merged.h5");
    let mut m = vec!["merge", merged.as_str()];
    m.extend(shards.iter().rev().map(|s| s.as_str()));
    let merged_out = succeeded(&slewlab(dir, &m));
    let a = contents(&dir.join(&whole), skip);
    let b = contents(&dir.join(&merged), skip);
    assert_eq!(a.len(), b.len(), "{name}: the files hold other objects");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y, "{name}: {} differs", x.0);
    }
    // The table printed is the same, apart from the file names and wall times.
    let table = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| !l.starts_with("wrote") && !l.contains("steps/s"))
            .map(|l| l.chars().take(90).collect())
            .collect()
    };
    if skip.is_empty() {
        assert_eq!(table(&whole_out), table(&merged_out), "{name}");
    }
    let png = dir.join(format!("{name}-whole.png"));
    if png.exists() {
        let merged_png = dir.join(format!("{name}-merged.png"));
        if skip.is_empty() {
            assert_eq!(
                std::fs::read(png).unwrap(),
                std::fs::read(merged_png).unwrap()
            );
        } else {
            assert!(merged_png.exists());
        }
    }
}

#[test]
fn every_study_merged_from_shards_equals_the_study_run_whole() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (pd, mc) = (scenario("fig4_pd.toml"), scenario("fig4_montecarlo.toml"));
    let (filt, sampled) = (scenario("fig5_filter.toml"), scenario("fig4_sampled.toml"));
    let mc_args = [
        "study",
        "montecarlo",
        &mc,
        "--samples",
        "30",
        "--seed",
        "11",
        "--elements",
        "8",
        "--t-end",
        "2",
    ];
    // More shards than fit evenly, and the Monte Carlo's file to the byte.
    whole_equals_merged(d, "mc", &mc_args, 4, &[]);
    assert_eq!(
        std::fs::read(d.join("mc-whole.h5")).unwrap(),
        std::fs::read(d.join("mc-merged.h5")).unwrap()
    );
    let mesh = ["study", "mesh", &pd, "--elements", "4,8,16", "--t-end", "1"];
    whole_equals_merged(d, "mesh", &mesh, 2, &["/cost"]);
    let dt = [
        "study",
        "dt",
        &pd,
        "--dt",
        "0.004,0.002,0.001",
        "--elements",
        "8",
        "--t-end",
        "1",
    ];
    whole_equals_merged(d, "dt", &dt, 3, &["/cost"]);
    let gains = [
        "study",
        "gains",
        &pd,
        "--key",
        "k",
        "--values",
        "0.3,0.55,1",
        "--elements",
        "8",
        "--t-end",
        "2",
    ];
    whole_equals_merged(d, "gains", &gains, 2, &[]);
    let decay = [
        "study",
        "decay",
        &pd,
        &filt,
        "--elements",
        "8",
        "--t-end",
        "2",
    ];
    whole_equals_merged(d, "decay", &decay, 2, &[]);
    let sampling = [
        "study",
        "sampling",
        &sampled,
        "--periods",
        "0.01,0.02",
        "--elements",
        "8",
        "--t-end",
        "2",
    ];
    whole_equals_merged(d, "sampling", &sampling, 3, &[]);
    // A shard with no variants (N above the study's size) still merges.
    whole_equals_merged(d, "gains5", &gains, 5, &[]);
}

fn mc_shard(dir: &Path, seed: &str, spec: &str, out: &str) {
    let mc = scenario("fig4_montecarlo.toml");
    succeeded(&slewlab(
        dir,
        &[
            "study",
            "montecarlo",
            &mc,
            "--samples",
            "6",
            "--seed",
            seed,
            "--elements",
            "4",
            "--t-end",
            "0.5",
            "--shard",
            spec,
            "--out",
            out,
            "-q",
        ],
    ));
}

#[test]
fn merge_refuses_other_studies_duplicates_and_missing_shards() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mc_shard(d, "1", "0/3", "a0.h5");
    mc_shard(d, "1", "1/3", "a1.h5");
    mc_shard(d, "1", "2/3", "a2.h5");
    mc_shard(d, "2", "2/3", "b2.h5");
    mc_shard(d, "1", "1/2", "c1.h5");
    let refused = |args: &[&str], words: &[&str]| {
        let mut a = vec!["merge", "out.h5"];
        a.extend(args);
        let r = slewlab(d, &a);
        let err = String::from_utf8_lossy(&r.stderr).to_string();
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: the error lacks {w:?}: {err}");
        }
        assert!(!d.join("out.h5").exists());
    };
    refused(&["a0.h5", "a1.h5"], &["missing: 2/3"]);
    refused(
        &["a0.h5", "a1.h5", "a1.h5", "a2.h5"],
        &["1/3 is given twice"],
    );
    refused(
        &["a0.h5", "a1.h5", "b2.h5"],
        &["b2.h5", "a0.h5", "they differ in seed"],
    );
    refused(&["a0.h5", "a1.h5", "c1.h5"], &["share their N"]);
    std::fs::write(d.join("junk.h5"), "not hdf5").unwrap();
    refused(&["a0.h5", "junk.h5"], &["junk.h5"]);
    succeeded(&slewlab(d, &["merge", "out.h5", "a2.h5", "a0.h5", "a1.h5"]));
    // An existing output is not clobbered without --force.
    let r = slewlab(d, &["merge", "out.h5", "a2.h5", "a0.h5", "a1.h5"]);
    assert_eq!(r.status.code(), Some(2));
    succeeded(&slewlab(
        d,
        &["merge", "out.h5", "a2.h5", "a0.h5", "a1.h5", "--force"],
    ));
    // A bad --shard is named before any work.
    let mc = scenario("fig4_montecarlo.toml");
    for bad in ["3/3", "x", "1/0"] {
        let r = slewlab(
            d,
            &[
                "study",
                "montecarlo",
                &mc,
                "--samples",
                "2",
                "--seed",
                "1",
                "--shard",
                bad,
            ],
        );
        let err = String::from_utf8_lossy(&r.stderr).to_string();
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains("`--shard`") && err.contains(bad), "{err}");
        assert!(String::from_utf8_lossy(&r.stdout).is_empty());
    }
}

/// SIGINT, then SIGKILL, once the journal holds a few samples; each re-run skips what its
/// journal holds and its file equals the uninterrupted study's to the byte.
#[test]
fn an_interrupted_study_resumes_from_its_journal_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mc = scenario("fig4_montecarlo.toml");
    let args = |out: &str| -> Vec<String> {
        [
            "study",
            "montecarlo",
            &mc,
            "--samples",
            "200",
            "--seed",
            "3",
            "--elements",
            "16",
            "--t-end",
            "5",
            "--out",
            out,
            "-q",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let run = |out: &str| slewlab(d, &args(out).iter().map(|s| s.as_str()).collect::<Vec<_>>());
    succeeded(&run("whole.h5"));
    let whole = std::fs::read(d.join("whole.h5")).unwrap();
    for sig in ["INT", "KILL"] {
        let out = format!("cut-{sig}.h5");
        let journal = d.join(format!("{out}.journal"));
        let lines = || {
            std::fs::read_to_string(&journal)
                .map(|t| t.lines().count())
                .unwrap_or(0)
        };
        let child = Command::new(env!("CARGO_BIN_EXE_slewlab"))
            .args(args(&out))
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while lines() < 6 && start.elapsed().as_secs() < 60 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let pid = child.id().to_string();
        Command::new("kill")
            .args([&format!("-{sig}"), &pid])
            .status()
            .unwrap();
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        if sig == "INT" {
            // The running samples finish into the journal; the process says where it is.
            assert_eq!(o.status.code(), Some(130), "{err}");
            assert!(err.contains(&format!("{out}.journal")), "{err}");
        }
        assert!(!d.join(&out).exists(), "{sig}: no output from a cut study");
        let held = lines() - 1;
        let again = run(&out);
        let note = String::from_utf8_lossy(&again.stderr).to_string();
        succeeded(&again);
        // After SIGKILL the last line may be torn, and is dropped.
        let kept: usize = note
            .split("resuming: ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|k| k.parse().ok())
            .unwrap_or_else(|| panic!("{sig}: no resume note: {note}"));
        assert!(
            (5..200).contains(&kept) && (held - 1..=held).contains(&kept),
            "{sig}: resumed {kept} of the {held} lines of the journal"
        );
        assert!(
            !journal.exists(),
            "the journal goes once the file is complete"
        );
        assert!(
            std::fs::read(d.join(&out)).unwrap() == whole,
            "{sig}: the resumed file differs"
        );
    }
}
