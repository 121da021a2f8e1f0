//! A weight per beam in Eq. 71 (issue 28): `b` as a list, `tau = -(1/a) [c theta + k
//! thetadot + sum_i (b_i - a) T_i]` with `M = a H_hub + sum_i b_i H_beam_i + V`. Its
//! equivalences, the law and the discrete Lyapunov identity at every step, and its errors.

mod common;

use common::{max_abs, max_diff};
use proptest::prelude::*;
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;
use slewlab::sim::RunSummary;

/// Two beams on the benchmark hub under Eq. 71 with weights `b` (a TOML value): beam 2
/// (`l2`, `ei2`, `rho2`) at pi, both with 8 elements, graded.
fn two_beams(b: &str, (l2, ei2, rho2): (f64, f64, f64), integrator: &str, t_end: f64) -> String {
    let beam = |angle: f64, l: f64, ei: f64, rho: f64| {
        format!(
            "[[beam]]\nroot_angle = {angle:?}\nl0 = 0.1\nl = {l:?}\nEI = {ei:?}\nrhoA = {rho:?}\neta = 0.005\nelements = 8\ngrading = 0.5\n"
        )
    };
    format!(
        "[plant]\nIr = 0.25\n{}{}[time]\ndt = 0.002\nt_end = {t_end:?}\nintegrator = \"{integrator}\"\n[initial]\ntheta = -1.0471975511965976\ntheta_dot = 0.0\n[law]\nkind = \"constant_gain\"\na = 1.0\nb = {b}\nc = 0.3\nk = 0.55\n",
        beam(0.0, 1.0, 0.045, 0.2),
        beam(std::f64::consts::PI, l2, ei2, rho2),
    )
}

const UNEQUAL: (f64, f64, f64) = (0.6, 0.02, 0.15);
const TWIN: (f64, f64, f64) = (1.0, 0.045, 0.2);

fn run_text(text: &str) -> (RunSummary, Recorder) {
    let s = Scenario::parse(text, "test", "test", &Overrides::default()).expect("valid scenario");
    let mut sim = s.simulation().expect("set-up");
    let mut rec = Recorder::every(1);
    let sum = sim.run(&mut [&mut rec]).expect("run");
    (sum, rec)
}

/// Beam `i`'s `T_i = l0 S0_i - M0_i` as recorded.
fn torque_of(r: &Recorder, i: usize) -> Vec<f64> {
    let (s, m) = (
        r.signal(&format!("beam/{i}/root_shear")),
        r.signal(&format!("beam/{i}/root_moment")),
    );
    s.iter().zip(m).map(|(s, m)| 0.1 * s - m).collect()
}

// A list of equal weights is the one weight: the parser makes it Eq. 71's, so the run is the
// same to the bit.
#[test]
fn equal_weights_are_one_weight_to_the_bit() {
    for integrator in ["newmark", "radau"] {
        let (_, one) = run_text(&two_beams("21.0", UNEQUAL, integrator, 0.5));
        let (_, list) = run_text(&two_beams("[21.0, 21.0]", UNEQUAL, integrator, 0.5));
        for path in [
            "hub/theta",
            "hub/torque",
            "lyapunov/M",
            "beam/2/root_moment",
        ] {
            let bits = |r: &Recorder| {
                r.signal(path)
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&one), bits(&list), "{integrator}: {path}");
        }
    }
}

// Twin beams started alike move alike whatever the law, so T_1 = T_2 = T/2 and the weights
// (b_1, b_2) feed back ((b_1 + b_2)/2 - a) T: the run is the one-weight run with the mean,
// theta, tau and M alike, to round-off. It checks the per-beam rows of every scheme against
// the total T's, an independent path.
#[test]
fn twin_beams_with_two_weights_are_one_beam_with_their_mean() {
    for integrator in ["newmark", "hht", "gauss", "radau"] {
        let (_, mean) = run_text(&two_beams("13.0", TWIN, integrator, 3.0));
        let (s, w) = run_text(&two_beams("[21.0, 5.0]", TWIN, integrator, 3.0));
        assert_eq!(s.violations, 0, "{integrator}");
        for path in ["hub/theta", "hub/torque", "lyapunov/M"] {
            let (a, b) = (mean.signal(path), w.signal(path));
            let d = max_diff(a, b);
            // A few hundred ulps of the peaks: the two runs sum their rows differently.
            assert!(
                d < 1e-11 * max_abs(a),
                "{integrator}: {path} differs by {d:e}"
            );
        }
    }
}

// Unequal beams under unequal weights: at every step the torque is Eq. 71 with each beam's
// own recorded T_i (the loop is solved, not lagged), M is a H_hub + sum_i b_i H_beam_i + V,
// and the weights change the motion (the test above cannot tell a law that ignores them
// from one that does not when the beams are twins).
#[test]
fn unequal_beams_feed_back_each_torque_with_its_weight() {
    let (b1, b2) = (21.0, 5.0);
    for integrator in ["newmark", "radau"] {
        let (s, r) = run_text(&two_beams("[21.0, 5.0]", UNEQUAL, integrator, 3.0));
        let (th, w, tau) = (
            r.signal("hub/theta"),
            r.signal("hub/theta_dot"),
            r.signal("hub/torque"),
        );
        let (t1, t2) = (torque_of(&r, 1), torque_of(&r, 2));
        let law = |k: usize| -(0.3 * th[k] + 0.55 * w[k] + (b1 - 1.0) * t1[k] + (b2 - 1.0) * t2[k]);
        let worst = (0..r.len())
            .map(|k| (tau[k] - law(k)).abs())
            .fold(0.0, f64::max);
        // T_i's round-off is that of the root moment, about 1e-13 of the peak torque times
        // the gain b - a = 20.
        assert!(
            worst < 1e-12 * max_abs(tau),
            "{integrator}: law off by {worst:e}"
        );
        let (m, hh) = (r.signal("lyapunov/M"), r.signal("lyapunov/H_hub"));
        let (h1, h2) = (r.signal("beam/1/H_beam"), r.signal("beam/2/H_beam"));
        let d = (0..r.len())
            .map(|k| (m[k] - (hh[k] + b1 * h1[k] + b2 * h2[k] + 0.15 * th[k] * th[k])).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-14 * m[0] * 10.0, "{integrator}: M {d:e}");
        assert_eq!(s.violations, 0, "{integrator}");
        let (_, one) = run_text(&two_beams("21.0", UNEQUAL, integrator, 3.0));
        let moved = max_diff(one.signal("hub/theta"), th);
        assert!(
            moved > 1e-3,
            "{integrator}: the weights changed theta by {moved:e} only"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    // Over random weights, Newmark and Gauss keep the discrete identity M(n+1) - M(n) =
    // dt rate at every step to round-off (the monitor's tolerance, 1e-12 of M's size), and
    // M never rises.
    #[test]
    fn any_weights_keep_the_discrete_lyapunov_identity(
        b1 in 0.2f64..60.0,
        b2 in 0.2f64..60.0,
        gauss in any::<bool>(),
    ) {
        let integrator = if gauss { "gauss" } else { "newmark" };
        let (s, _) = run_text(&two_beams(&format!("[{b1:?}, {b2:?}]"), UNEQUAL, integrator, 1.0));
        prop_assert_eq!(s.violations, 0);
        prop_assert!(s.max_identity_residual <= s.tolerance,
            "{}: identity residual {:e} above {:e}", integrator, s.max_identity_residual, s.tolerance);
    }
}

fn problems(text: &str) -> String {
    match Scenario::parse(text, "t", "t", &Overrides::default()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

// Each misuse names law.b (or the key it clashes with), its value and the rule.
#[test]
fn bad_weights_are_refused_with_their_keys() {
    let e = problems(&two_beams("[21.0, 5.0, 3.0]", UNEQUAL, "radau", 1.0));
    assert!(
        e.contains("`law.b` = [21, 5, 3]: must have one weight per beam: 2 entries"),
        "{e}"
    );
    let e = problems(&two_beams("[21.0, -5.0]", UNEQUAL, "radau", 1.0));
    assert!(
        e.contains("entry 2 = -5: every weight must be a finite number > 0"),
        "{e}"
    );
    let e = problems(&two_beams("[21.0, 5.0]", UNEQUAL, "radau", 1.0).replace(
        "kind = \"constant_gain\"",
        "kind = \"pr_filter\"\nk1 = 0.5\nT = 0.2",
    ));
    assert!(e.contains("is taken by kind \"constant_gain\" only"), "{e}");
    // A law with state blocks (here a filter on the rate) refuses it too, not only a preset.
    let e = problems(
        &two_beams("[21.0, 5.0]", UNEQUAL, "radau", 1.0)
            .replace("kind = \"constant_gain\"", "kind = \"combined\"")
            .replace("k = 0.55\n", "[law.filter]\nk1 = 0.5\nT = 0.2\n"),
    );
    assert!(e.contains("`law.b` = [21, 5]: a list (one weight per beam) is taken by kind \"constant_gain\" only"), "{e}");
    let exact = two_beams("[21.0, 5.0]", UNEQUAL, "newmark", 1.0)
        .replace("[plant]\n", "[plant]\nmodel = \"nonlinear\"\n")
        .replace("eta = 0.005\n", "eta = 0.005\nEA = 10000.0\n");
    let e = problems(&exact);
    assert!(
        e.contains("`plant.model` = \"nonlinear\": a weight per beam"),
        "{e}"
    );
    let sampled = format!(
        "{}[implementation]\nsample_period = 0.01\n",
        two_beams("[21.0, 5.0]", UNEQUAL, "radau", 1.0)
    );
    let e = problems(&sampled);
    assert!(
        e.contains("`[implementation]` = (set): a weight per beam"),
        "{e}"
    );
}

// The analyses of the closed loop's algebra take one weight: they refuse a list with exit
// status 2 and say what runs it.
#[test]
fn analyses_refuse_a_weight_per_beam() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.toml");
    std::fs::write(&path, two_beams("[21.0, 5.0]", UNEQUAL, "radau", 1.0)).unwrap();
    for cmd in [&["modes"][..], &["export-ss", "--out", "ss.h5"], &["loop"]] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_slewlab"))
            .args(cmd)
            .arg(&path)
            .current_dir(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd:?}: {err}");
        assert!(
            err.contains("`law.b` = [21, 5]") && err.contains("one weight b for every beam"),
            "{cmd:?}: {err}"
        );
    }
}

// A sweep takes a list's entry (`b.2`), not the list as one number; and no entry of a number.
#[test]
fn a_sweep_names_a_lists_entry() {
    use slewlab::analysis::gains::with_gain;
    let text = two_beams("[21.0, 5.0]", UNEQUAL, "radau", 1.0);
    let one = with_gain(&text, "b.2", 7.0).unwrap();
    let sc = Scenario::parse(&one, "t", "t", &Overrides::default()).unwrap();
    assert_eq!(
        slewlab::control::Controller::beam_weights(sc.law.controller().as_ref()),
        Some(&[21.0, 7.0][..])
    );
    let e = with_gain(&text, "b", 7.0).unwrap_err().to_string();
    assert!(
        e.contains("`b` is a list here (one entry per beam): sweep an entry, `b.K`"),
        "{e}"
    );
    let scalar = two_beams("21.0", UNEQUAL, "radau", 1.0);
    let e = with_gain(&scalar, "b.2", 7.0).unwrap_err().to_string();
    assert!(e.contains("`b` is one number, not a list"), "{e}");
}
