//! Regression tests for bad input (issue 7): each case gets a specific message that names
//! the key, the value and the rule, exit status 2, no panic, and no output file left behind.

use std::path::Path;
use std::process::Command;

fn scenario_text(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/data/scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// What a case feeds `slewlab run`.
enum Input {
    /// A shipped scenario with (old, new) text replacements.
    Edit(&'static str, &'static [(&'static str, &'static str)]),
    /// Raw bytes.
    Bytes(&'static [u8]),
}

struct Case {
    what: &'static str,
    input: Input,
    extra: &'static [&'static str],
    /// Each must appear in stderr.
    says: &'static [&'static str],
}

const fn edit(
    what: &'static str,
    file: &'static str,
    edits: &'static [(&'static str, &'static str)],
    says: &'static [&'static str],
) -> Case {
    Case {
        what,
        input: Input::Edit(file, edits),
        extra: &[],
        says,
    }
}

const CASES: &[Case] = &[
    edit(
        "negative EI",
        "fig4_pd.toml",
        &[("EI = 0.045", "EI = -0.045")],
        &["`plant.EI` = -0.045: must be > 0"],
    ),
    edit(
        "zero rhoA",
        "fig4_pd.toml",
        &[("rhoA = 0.2", "rhoA = 0")],
        &["`plant.rhoA` = 0: must be > 0"],
    ),
    edit(
        "negative l",
        "fig4_pd.toml",
        &[("l = 1.0 ", "l = -1.0 ")],
        &["`plant.l` = -1: must be > 0"],
    ),
    edit(
        "zero Ir",
        "fig4_pd.toml",
        &[("Ir = 0.25", "Ir = 0.0")],
        &["`plant.Ir` = 0: must be > 0"],
    ),
    edit(
        "zero dt",
        "fig4_pd.toml",
        &[("dt = 0.001", "dt = 0.0")],
        &["`time.dt` = 0: must be > 0"],
    ),
    edit(
        "negative t_end",
        "fig4_pd.toml",
        &[("t_end = 30.0", "t_end = -5.0")],
        &["`time.t_end` = -5: must be > 0"],
    ),
    edit(
        "negative l0",
        "fig4_pd.toml",
        &[("l0 = 0.1", "l0 = -0.1")],
        &["`plant.l0` = -0.1: must be >= 0"],
    ),
    edit(
        "negative eta",
        "fig4_pd.toml",
        &[("eta = 0.005", "eta = -0.005")],
        &["`plant.eta` = -0.005: must be >= 0"],
    ),
    edit(
        "zero elements",
        "fig4_pd.toml",
        &[("elements = 64", "elements = 0")],
        &["`mesh.elements` = 0: must be an integer with 1 <= elements <= 4194304"],
    ),
    edit(
        "fractional elements",
        "fig4_pd.toml",
        &[("elements = 64", "elements = 64.5")],
        &[
            "line 14",
            "invalid type: floating point `64.5`, expected i64",
        ],
    ),
    edit(
        "absurd elements",
        "fig4_pd.toml",
        &[("elements = 64", "elements = 100000000000")],
        &["`mesh.elements` = 100000000000: must be an integer with 1 <= elements <= 4194304"],
    ),
    edit(
        "zero a",
        "fig4_pd.toml",
        &[("a = 1.0", "a = 0.0")],
        &["`law.a` = 0: must be > 0"],
    ),
    edit(
        "negative b",
        "fig4_pd.toml",
        &[("b = 21.0", "b = -21.0")],
        &["`law.b` = -21: must be > 0"],
    ),
    edit(
        "x_f beyond the tip",
        "fig8_pd_force.toml",
        &[("x_f = 0.6 ", "x_f = 1.5 ")],
        &["`force.x_f` = 1.5: must lie on the beam, l0 <= x_f <= l0 + l = [0.1, 1.1]"],
    ),
    edit(
        "grading zero",
        "fig4_pd.toml",
        &[("grading = 0.25", "grading = 0")],
        &["`mesh.grading` = 0: must satisfy 0 < grading <= 1"],
    ),
    edit(
        "unstable preset prefilter",
        "fig7_prefilter.toml",
        &[("zeta = 0.7", "zeta = -0.7")],
        &["`law.zeta` = -0.7: must be > 0"],
    ),
    edit(
        "unstable matrix prefilter",
        "combined_rof.toml",
        &[(
            "zeta = 0.7\nomega = 1.0",
            "A = [[0.5]]\nB = [0.5]\nC = [1.0]\nD = 0.0\n#",
        )],
        &["the prefilter is not stable (max Re eig(A_r) = 0.500000)"],
    ),
    edit(
        "filter not positive real",
        "fig5_filter.toml",
        &[("k1 = 0.55", "k1 = -0.55")],
        &["is not positive real", "k1 = -0.55", "--allow-uncertified"],
    ),
    edit(
        "observer gain unstable",
        "fig6_observer.toml",
        &[("Lo = 1.0 ", "Lo = -1.0 ")],
        &["`law.Lo` = -1: must be > 0"],
    ),
    edit(
        "observer D unstable",
        "combined_rof.toml",
        &[("D = [[-1.0]]", "D = [[1.0]]")],
        &["the observer's D is not stable (max Re eig = 1.000000)"],
    ),
    edit(
        "unknown key",
        "fig4_pd.toml",
        &[("eta = 0.005", "eta = 0.005\nfoo = 1")],
        &[
            "`plant.foo` = (set): is not a key here (line 12)",
            "expected one of `Ir`",
        ],
    ),
    edit(
        "wrong type",
        "fig4_pd.toml",
        &[("EI = 0.045", "EI = \"stiff\"")],
        &["line 9", "invalid type: string \"stiff\", expected f64"],
    ),
    edit(
        "missing field",
        "fig4_pd.toml",
        &[("EI = 0.045 ", "")],
        &["`plant.EI` = (missing): is required"],
    ),
    edit(
        "NaN",
        "fig4_pd.toml",
        &[("EI = 0.045", "EI = nan")],
        &["`plant.EI` = NaN: must be a finite number"],
    ),
    edit(
        "infinity",
        "fig4_pd.toml",
        &[("dt = 0.001", "dt = inf")],
        &["`time.dt` = inf: must be a finite number"],
    ),
    edit(
        "unknown stage solve",
        "fig4_pd.toml",
        &[("[initial]", "[numerics]\nstage_solve = \"qr\"\n\n[initial]")],
        &["`numerics.stage_solve` = \"qr\": must be \"complex\""],
    ),
    edit(
        "stage solve under Newmark",
        "fig4_pd.toml",
        &[
            ("[initial]", "[numerics]\nstage_solve = \"real\"\n\n[initial]"),
            ("integrator = \"radau\"", "integrator = \"newmark\""),
        ],
        &["`numerics.stage_solve` = \"real\": applies only with integrator = \"gauss\" or \"radau\", not \"newmark\""],
    ),
    edit(
        "TOML syntax error",
        "fig4_pd.toml",
        &[("EI = 0.045", "EI = = 0.045")],
        &["TOML parse error at line 9, column 6"],
    ),
    Case {
        what: "empty file",
        input: Input::Bytes(b""),
        extra: &[],
        says: &["is empty"],
    },
    Case {
        what: "whitespace only",
        input: Input::Bytes(b"  \n\t\n"),
        extra: &[],
        says: &["is empty"],
    },
    Case {
        what: "binary junk",
        input: Input::Bytes(&[0, 159, 146, 150, 1, 2, 255]),
        extra: &[],
        says: &["is not UTF-8 text (a TOML file is expected)"],
    },
    Case {
        what: "output path that cannot be written",
        input: Input::Edit("fig4_pd.toml", &[]),
        extra: &["--out", "/nonexistent-dir/x.h5"],
        says: &[
            "cannot create output file /nonexistent-dir/x.h5",
            "No such file",
        ],
    },
    Case {
        what: "bad override",
        input: Input::Edit("fig4_pd.toml", &[]),
        extra: &["--dt=-1"],
        says: &["`--dt` = -1: must be > 0"],
    },
    // Extreme values are shown short, never with hundreds of digits (issue 19).
    Case {
        what: "a tiny step",
        input: Input::Edit("fig4_pd.toml", &[]),
        extra: &["--dt", "1e-300"],
        says: &["`--dt` = 1e-300: gives 1.000e298 steps to t_end = 0.01"],
    },
    edit(
        "a huge end time",
        "fig4_pd.toml",
        &[("t_end = 30.0", "t_end = 1e300")],
        &["`time.dt` = 0.001: gives 1.000e303 steps to t_end = 1e300"],
    ),
    Case {
        what: "a step longer than the run",
        input: Input::Edit("fig4_pd.toml", &[]),
        extra: &["--dt", "1.5e303"],
        says: &["`--dt` = 1.5e303: must not exceed t_end = 0.01"],
    },
];

fn run_case(dir: &Path, c: &Case) -> std::process::Output {
    let path = dir.join("s.toml");
    match &c.input {
        Input::Edit(file, edits) => {
            let mut text = scenario_text(file);
            for (old, new) in *edits {
                assert!(text.contains(old), "{}: {file} has no {old:?}", c.what);
                text = text.replace(old, new);
            }
            std::fs::write(&path, text).unwrap();
        }
        Input::Bytes(b) => std::fs::write(&path, b).unwrap(),
    }
    let mut args = vec!["run", path.to_str().unwrap(), "--t-end", "0.01"];
    if matches!(c.what, "negative t_end" | "a huge end time") {
        args.truncate(2);
    }
    args.extend_from_slice(c.extra);
    Command::new(env!("CARGO_BIN_EXE_slewlab"))
        .args(&args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn every_bad_input_gets_its_own_message_exit_2_and_no_file() {
    assert!(CASES.len() >= 20);
    let mut failures = Vec::new();
    for c in CASES {
        let dir = tempfile::tempdir().unwrap();
        let out = run_case(dir.path(), c);
        let err = String::from_utf8_lossy(&out.stderr);
        if out.status.code() != Some(2) {
            failures.push(format!("{}: exit {:?}: {err}", c.what, out.status.code()));
        }
        if err.contains("panicked") {
            failures.push(format!("{}: panicked: {err}", c.what));
        }
        for s in c.says {
            if !err.contains(s) {
                failures.push(format!("{}: stderr lacks {s:?}: {err}", c.what));
            }
        }
        // No number in hundreds of digits: the longest run of digits stays below 20.
        let run = err
            .split(|ch: char| !ch.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        if run >= 20 {
            failures.push(format!("{}: a number in full decimals: {err}", c.what));
        }
        let left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "s.toml")
            .collect();
        if !left.is_empty() {
            failures.push(format!("{}: left {left:?}", c.what));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// Several rule violations in one file are all reported, in one message.
#[test]
fn every_problem_in_a_file_is_reported_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let c = edit(
        "four problems",
        "fig4_pd.toml",
        &[
            ("EI = 0.045", "EI = -0.045"),
            ("dt = 0.001", "dt = nan"),
            ("elements = 64", "elements = 0"),
            ("k = 0.55", "k = inf"),
        ],
        &[],
    );
    let out = run_case(dir.path(), &c);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("4 problem(s)"), "{err}");
    for key in ["plant.EI", "time.dt", "mesh.elements", "law.k"] {
        assert!(err.contains(key), "{key} missing: {err}");
    }
}

// An existing output is never clobbered without --force, and stays as it was.
#[test]
fn an_existing_output_is_refused_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("keep.h5");
    std::fs::write(&out_path, b"precious").unwrap();
    let c = Case {
        what: "existing output",
        input: Input::Edit("fig4_pd.toml", &[]),
        extra: &["--out", "keep.h5"],
        says: &[],
    };
    let out = run_case(dir.path(), &c);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("keep.h5 exists") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(&out_path).unwrap(), b"precious");
}

// A misspelt key no longer hides the rest: unknown keys in several tables and a bad value
// come in one message, each with its table, its line and the keys that table takes.
#[test]
fn unknown_keys_and_bad_values_are_reported_together() {
    let dir = tempfile::tempdir().unwrap();
    let c = edit(
        "two unknown keys and a bad value",
        "fig4_pd.toml",
        &[
            ("eta = 0.005", "eta = 0.005\nEl = 0.05"),
            ("dt = 0.001", "dt = 0.001\nsteps = 10"),
            ("a = 1.0", "a = 0.0"),
        ],
        &[],
    );
    let out = run_case(dir.path(), &c);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for want in [
        "3 problem(s)",
        "`plant.El` = (set): is not a key here (line 12), expected one of `Ir`",
        "`time.steps` = (set): is not a key here (line 21)",
        "`law.a` = 0: must be > 0",
    ] {
        assert!(err.contains(want), "missing {want:?} in {err}");
    }
    // After an unknown key, an error that stops the reading is reported with it.
    let c = edit(
        "an unknown key, then a wrong type",
        "fig4_pd.toml",
        &[
            ("eta = 0.005", "eta = 0.005\nfoo = 1"),
            ("dt = 0.001", "dt = \"fast\""),
        ],
        &[],
    );
    let out = run_case(dir.path(), &c);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("2 problem(s)")
            && err.contains("`plant.foo`")
            && err.contains("invalid type: string \"fast\""),
        "{err}"
    );
}
