//! Crash recovery as a tested guarantee (issue 19): a run killed with SIGKILL at random
//! moments, or stopped by a file-size limit or a full disk, resumes to results bitwise
//! equal to an uninterrupted run; a corrupted checkpoint is refused and nothing is touched.
//! `scripts/kill_resume.sh` runs 50 kills.

mod common;
use common::{scenario, slewlab, succeeded};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// The run every trial repeats: fig4 at 512 elements, about a second here.
fn run_args(out: &str) -> Vec<&str> {
    vec![
        "run",
        "FIG4",
        "--elements",
        "512",
        "--t-end",
        "20",
        "--checkpoint-every",
        "700",
        "--out",
        out,
        "-q",
    ]
}

fn args_with_scenario<'a>(a: &[&'a str], sc: &'a str) -> Vec<&'a str> {
    a.iter()
        .map(|x| if *x == "FIG4" { sc } else { x })
        .collect()
}

/// Every dataset of a run file, as bits, apart from the `checkpoint` group.
fn datasets(path: &Path) -> Vec<(String, Vec<u64>)> {
    fn walk(g: &hdf5::Group, prefix: &str, out: &mut Vec<(String, Vec<u64>)>) {
        for name in g.member_names().unwrap() {
            let path = format!("{prefix}{name}");
            if path == "checkpoint" {
                continue;
            }
            if let Ok(ds) = g.dataset(&name) {
                let v: Vec<f64> = ds.read_raw().unwrap();
                out.push((path, v.iter().map(|x| x.to_bits()).collect()));
            } else if let Ok(sub) = g.group(&name) {
                walk(&sub, &format!("{path}/"), out);
            }
        }
    }
    let f = hdf5::File::open(path).unwrap();
    let mut out = Vec::new();
    walk(&f, "", &mut out);
    out.sort();
    out
}

fn status(path: &Path) -> String {
    let f = hdf5::File::open(path).unwrap();
    let s: hdf5::types::VarLenUnicode = f.attr("status").unwrap().read_scalar().unwrap();
    s.to_string()
}

/// The trials' run of `out` under a file-size limit of 1000 KiB, which it reaches about
/// half way: it must stop with exit status 1.
fn run_limited(dir: &Path, out: &str) -> std::process::Output {
    let sc = scenario("fig4_pd.toml");
    let args = args_with_scenario(&run_args(out), &sc).join(" ");
    let bin = env!("CARGO_BIN_EXE_slewlab");
    let r = Command::new("bash")
        .arg("-c")
        .arg(format!("ulimit -f 1000; exec {bin} {args}"))
        .current_dir(dir)
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    r
}

/// An uninterrupted run of the trials' set-up, with its wall time.
fn reference(dir: &Path) -> (Vec<(String, Vec<u64>)>, Duration) {
    let sc = scenario("fig4_pd.toml");
    let start = Instant::now();
    succeeded(&slewlab(dir, &args_with_scenario(&run_args("ref.h5"), &sc)));
    (datasets(&dir.join("ref.h5")), start.elapsed())
}

/// Kill moments are fractions (5% to 80%) of the uninterrupted run's wall time measured
/// here, so that a fast or a loaded machine kills mid-run alike; trials go on until five
/// were killed mid-run (a trial that finished first still has to be complete and equal).
#[test]
fn sigkill_at_random_moments_resumes_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (want, wall) = reference(dir.path());
    let sc = scenario("fig4_pd.toml");
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let (mut killed, mut resumed) = (0, 0);
    let mut trial = 0;
    while killed < 5 {
        assert!(
            trial < 20,
            "only {killed} of {trial} trials were killed mid-run (uninterrupted: {wall:?})"
        );
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let fraction = 0.05 + 0.75 * ((x >> 33) % 1000) as f64 / 1000.0;
        let after = wall.mul_f64(fraction);
        let out = format!("k{trial}.h5");
        let mut child = Command::new(env!("CARGO_BIN_EXE_slewlab"))
            .args(args_with_scenario(&run_args(&out), &sc))
            .current_dir(dir.path())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while start.elapsed() < after {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            killed += 1;
        }
        child.wait().unwrap();
        let path = dir.path().join(&out);
        if !path.exists() {
            // Killed: resume from the checkpoint, or, before the first one, run again.
            let r = slewlab(dir.path(), &["resume", &out, "-q"]);
            if r.status.success() {
                resumed += 1;
            } else {
                let err = String::from_utf8_lossy(&r.stderr);
                assert!(err.contains("no checkpoint"), "trial {trial}: {err}");
                let _ = std::fs::remove_file(dir.path().join(format!("{out}.partial")));
                succeeded(&slewlab(
                    dir.path(),
                    &args_with_scenario(&run_args(&out), &sc),
                ));
            }
        }
        assert_eq!(status(&path), "complete", "trial {trial}");
        let got = datasets(&path);
        assert_eq!(got.len(), want.len(), "trial {trial}");
        for ((n, a), (m, b)) in got.iter().zip(&want) {
            assert_eq!(n, m);
            if n != "wall_seconds" {
                assert!(
                    a == b,
                    "trial {trial} (killed after {after:?}): {n} differs"
                );
            }
        }
        assert!(!dir.path().join(format!("{out}.checkpoint")).exists());
        trial += 1;
    }
    // The first checkpoint comes 3.5% of the way in: most kills must find one.
    assert!(
        resumed >= 3,
        "only {resumed} of {killed} kills resumed from a checkpoint"
    );
}

/// Under `ulimit -f` the run stops at once with a message naming the file and exit status
/// 1; its last checkpoint is intact, and once the limit is lifted `resume` finishes it to
/// the bit.
#[test]
fn a_file_size_limit_stops_the_run_and_resume_finishes_it_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (want, _) = reference(dir.path());
    let r = run_limited(dir.path(), "lim.h5");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("lim.h5") && err.contains("write"), "{err}");
    assert!(dir.path().join("lim.h5.checkpoint").exists());
    succeeded(&slewlab(dir.path(), &["resume", "lim.h5", "-q"]));
    let got = datasets(&dir.path().join("lim.h5"));
    assert_eq!(got.len(), want.len());
    for ((n, a), (_, b)) in got.iter().zip(&want) {
        if n != "wall_seconds" {
            assert!(a == b, "{n} differs");
        }
    }
}

/// A tmpfs mounted on a directory for as long as this lives.
struct Tmpfs(std::path::PathBuf);

impl Tmpfs {
    /// `None` where mounting is not permitted (it needs root; CI runs as root).
    fn mount(dir: &Path, kib: u64) -> Option<Self> {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(dir)
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Self(dir.to_path_buf()))
    }

    fn resize(&self, kib: u64) {
        let ok = Command::new("mount")
            .args(["-o", &format!("remount,size={kib}k")])
            .arg(&self.0)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "remounting {} failed", self.0.display());
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// A full disk (ENOSPC, a 1000 KiB tmpfs that the run fills about half way): the run
/// stops with exit status 1 and a message that names the file, the cause and the intact
/// checkpoint; once the disk has room, `resume` finishes it to the bit.
#[test]
fn a_full_disk_stops_the_run_and_resume_finishes_it_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (want, _) = reference(dir.path());
    let small = dir.path().join("small");
    std::fs::create_dir(&small).unwrap();
    let Some(disk) = Tmpfs::mount(&small, 1000) else {
        eprintln!("not run: mounting a tmpfs needs root");
        return;
    };
    let sc = scenario("fig4_pd.toml");
    let r = slewlab(&small, &args_with_scenario(&run_args("disk.h5"), &sc));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    for word in [
        "disk.h5",
        "No space left on device",
        "slewlab resume disk.h5",
    ] {
        assert!(err.contains(word), "the message lacks {word:?}: {err}");
    }
    assert!(small.join("disk.h5.checkpoint").exists());
    assert!(!small.join("disk.h5").exists());
    // Still full: the resume has no room for its copy of the crashed file, and says so
    // without touching either file (a full disk says nothing of the rows).
    let partial = small.join("disk.h5.partial");
    let before = std::fs::read(&partial).unwrap();
    let r = slewlab(&small, &["resume", "disk.h5", "-q"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success(), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("left as they were"),
        "{err}"
    );
    assert_eq!(std::fs::read(&partial).unwrap(), before);
    assert!(small.join("disk.h5.checkpoint").exists());
    assert!(!small.join("disk.h5.partial.salvage").exists());
    disk.resize(8192);
    succeeded(&slewlab(&small, &["resume", "disk.h5", "-q"]));
    assert_eq!(status(&small.join("disk.h5")), "complete");
    let got = datasets(&small.join("disk.h5"));
    assert_eq!(got.len(), want.len());
    for ((n, a), (_, b)) in got.iter().zip(&want) {
        if n != "wall_seconds" {
            assert!(a == b, "{n} differs");
        }
    }
    assert!(!small.join("disk.h5.checkpoint").exists());
}

/// One flipped byte in the checkpoint: `resume` refuses it with exit status 2, and both
/// files are left exactly as they were.
#[test]
fn a_corrupted_checkpoint_is_refused_and_nothing_is_touched() {
    let dir = tempfile::tempdir().unwrap();
    run_limited(dir.path(), "c.h5");
    let side = dir.path().join("c.h5.checkpoint");
    let partial = dir.path().join("c.h5.partial");
    let mut bytes = std::fs::read(&side).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x01;
    std::fs::write(&side, &bytes).unwrap();
    let before = std::fs::read(&partial).unwrap();
    let r = slewlab(dir.path(), &["resume", "c.h5"]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("checksum") && err.contains("c.h5.checkpoint"),
        "{err}"
    );
    assert_eq!(std::fs::read(&side).unwrap(), bytes);
    assert_eq!(std::fs::read(&partial).unwrap(), before);
    assert!(!dir.path().join("c.h5").exists());
}

/// A file that a crash left unreadable is rebuilt from its checkpoint on: the message and
/// the file say how many rows were lost, the file never claims `complete`, and the rows
/// after the checkpoint equal the uninterrupted run's, to the bit.
#[test]
fn an_unreadable_file_is_rebuilt_from_its_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let (want, _) = reference(dir.path());
    run_limited(dir.path(), "u.h5");
    // Past repair: the superblock is gone.
    std::fs::write(dir.path().join("u.h5.partial"), b"not an HDF5 file").unwrap();
    let r = slewlab(dir.path(), &["resume", "u.h5", "-q"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("rebuilding") && err.contains("lost"), "{err}");
    let path = dir.path().join("u.h5");
    assert_eq!(status(&path), "rebuilt");
    let f = hdf5::File::open(&path).unwrap();
    let lost: u64 = f.attr("rows_lost").unwrap().read_scalar().unwrap();
    assert!(lost > 0);
    let got = datasets(&path);
    for ((n, a), (m, b)) in got.iter().zip(&want) {
        assert_eq!(n, m);
        // Its first row is the restored state, as a resumed run's first record is: dM
        // starts at 0 there and the energies come from separate passes. Every row after it
        // is the uninterrupted run's.
        if a.len() + lost as usize == b.len() {
            assert!(
                a[1..] == b[lost as usize + 1..],
                "{n}: the rows kept differ"
            );
        }
    }
    let theta = got.iter().find(|(n, _)| n == "hub/theta").unwrap();
    assert_eq!(
        theta.1.len() + lost as usize,
        want.iter().find(|(n, _)| n == "hub/theta").unwrap().1.len()
    );
}

/// A new run in the place of a crashed one clears the old run's checkpoint, so that a crash
/// of the new run before its first checkpoint cannot resume the old one.
#[test]
fn a_new_run_clears_a_stale_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    run_limited(dir.path(), "s.h5");
    assert!(dir.path().join("s.h5.checkpoint").exists());
    let sc = scenario("fig4_pd.toml");
    succeeded(&slewlab(
        dir.path(),
        &[
            "run",
            &sc,
            "--elements",
            "8",
            "--t-end",
            "0.01",
            "--out",
            "s.h5",
            "-q",
        ],
    ));
    assert!(!dir.path().join("s.h5.checkpoint").exists());
}

/// A value changed on disk before the checkpoint, in a crashed file that still opens and
/// reads well: the rows do not hash to what the checkpoint recorded, so `resume` keeps
/// none of them (status rebuilt, rows lost) rather than finishing a file that claims
/// `complete` with a wrong value in it.
#[test]
fn rows_changed_on_disk_are_not_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (want, _) = reference(dir.path());
    run_limited(dir.path(), "h.h5");
    let partial = dir.path().join("h.h5.partial");
    let mut bytes = std::fs::read(&partial).unwrap();
    let theta = &want.iter().find(|(n, _)| n == "hub/theta").unwrap().1;
    // A row of hub/theta whose bit pattern occurs once in the file: its stored value.
    let at = (10..400)
        .find_map(|row| {
            let pat = theta[row].to_le_bytes();
            let mut hits = bytes.windows(8).enumerate().filter(|(_, w)| *w == pat);
            match (hits.next(), hits.next()) {
                (Some((i, _)), None) => Some(i),
                _ => None,
            }
        })
        .expect("a row of hub/theta stored once");
    bytes[at] ^= 0x01;
    std::fs::write(&partial, &bytes).unwrap();
    let r = slewlab(dir.path(), &["resume", "h.h5", "-q"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(
        err.contains("not the run's") && err.contains("rebuilding"),
        "{err}"
    );
    let path = dir.path().join("h.h5");
    assert_eq!(status(&path), "rebuilt");
    let f = hdf5::File::open(&path).unwrap();
    assert!(f.attr("rows_lost").unwrap().read_scalar::<u64>().unwrap() > 0);
}
