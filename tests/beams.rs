//! A hub carrying several beams (issue 28): the `[[beam]]` format, its equivalences with the
//! one-beam plant, conservation, the torque balance and the Lyapunov identity.

mod common;

use common::max_abs;
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;
use slewlab::sim::RunSummary;

/// One `[[beam]]` entry.
struct B {
    angle: f64,
    l: f64,
    ei: f64,
    rho_a: f64,
    eta: f64,
    elements: usize,
    tip_mass: f64,
}

impl B {
    fn benchmark(angle: f64, elements: usize) -> Self {
        Self {
            angle,
            l: 1.0,
            ei: 0.045,
            rho_a: 0.2,
            eta: 0.005,
            elements,
            tip_mass: 0.0,
        }
    }

    fn toml(&self) -> String {
        format!(
            "[[beam]]\nroot_angle = {:?}\nl0 = 0.1\nl = {:?}\nEI = {:?}\nrhoA = {:?}\neta = {:?}\nelements = {}\ngrading = 0.5\ntip_mass = {:?}\n",
            self.angle, self.l, self.ei, self.rho_a, self.eta, self.elements, self.tip_mass
        )
    }
}

/// A scenario of a hub `ir` with `beams` under `law` (a `[law]` body) with `integrator`.
fn scenario(ir: f64, beams: &[B], law: &str, integrator: &str, t_end: f64) -> String {
    let beams: String = beams.iter().map(B::toml).collect();
    format!(
        "[plant]\nIr = {ir:?}\n{beams}[time]\ndt = 0.002\nt_end = {t_end:?}\nintegrator = \"{integrator}\"\n[initial]\ntheta = -1.0471975511965976\ntheta_dot = 0.0\n[law]\n{law}\n"
    )
}

/// spacecraft_two_arrays' scenario file.
fn two_arrays_text() -> String {
    std::fs::read_to_string(common::scenario("spacecraft_two_arrays.toml")).unwrap()
}

/// spacecraft_two_arrays with `ov`.
fn two_arrays(ov: Overrides) -> Scenario {
    Scenario::parse(&two_arrays_text(), "t", "t", &ov).unwrap()
}

/// The four slowest closed-loop pairs of spacecraft_two_arrays by the independent reference
/// (`data/reference/spacecraft_two_arrays.toml`).
fn reference_poles() -> Vec<nalgebra::Complex<f64>> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/spacecraft_two_arrays.toml"
    ))
    .unwrap();
    let r: toml::Value = toml::from_str(&text).unwrap();
    let col = |k: &str| -> Vec<f64> {
        r["poles"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let (re, im) = (col("re"), col("im"));
    re.iter()
        .zip(&im)
        .map(|(a, b)| nalgebra::Complex::new(*a, *b))
        .collect()
}

/// The one of `poles` nearest `want`.
fn nearest(
    poles: &[nalgebra::Complex<f64>],
    want: nalgebra::Complex<f64>,
) -> nalgebra::Complex<f64> {
    *poles
        .iter()
        .min_by(|p, q| (**p - want).norm().total_cmp(&(**q - want).norm()))
        .expect("poles")
}

/// Twin benchmark beams (8 elements each) at 0 and pi on a hub `ir` under Eq. 71 with `c`
/// and `k`, and the half hub: one of them on `ir / 2` with `c / 2` and `k / 2` (a and b
/// unchanged). Returns the two scenario texts.
fn half_hub(ir: f64, c: f64, k: f64, integrator: &str, t_end: f64) -> (String, String) {
    let two = [B::benchmark(0.0, 8), B::benchmark(std::f64::consts::PI, 8)];
    (
        scenario(ir, &two, &gains(c, k), integrator, t_end),
        one_beam(
            ir / 2.0,
            &two[0],
            &gains(c / 2.0, k / 2.0),
            integrator,
            t_end,
        ),
    )
}

/// A scenario text parsed with no overrides.
fn parse(text: &str) -> Scenario {
    Scenario::parse(text, "t", "t", &Overrides::default()).unwrap()
}

fn run_text(text: &str) -> (RunSummary, Recorder) {
    let s = Scenario::parse(text, "test", "test", &Overrides::default()).expect("valid scenario");
    let mut sim = s.simulation().expect("set-up");
    let mut rec = Recorder::every(1);
    let sum = sim.run(&mut [&mut rec]).expect("run");
    (sum, rec)
}

fn gains(c: f64, k: f64) -> String {
    format!("kind = \"constant_gain\"\na = 1.0\nb = 21.0\nc = {c:?}\nk = {k:?}")
}

/// One beam in the one-beam format, for comparison.
fn one_beam(ir: f64, b: &B, law: &str, integrator: &str, t_end: f64) -> String {
    format!(
        "[plant]\nIr = {ir:?}\nl0 = 0.1\nl = {:?}\nEI = {:?}\nrhoA = {:?}\neta = {:?}\n[mesh]\nelements = {}\ngrading = 0.5\n[time]\ndt = 0.002\nt_end = {t_end:?}\nintegrator = \"{integrator}\"\n[initial]\ntheta = -1.0471975511965976\ntheta_dot = 0.0\n[law]\n{law}\n",
        b.l, b.ei, b.rho_a, b.eta, b.elements
    )
}

// Two identical beams at 0 and pi are one beam on half the hub with half the gains: the
// equations of the two-beam plant are twice the one-beam plant's (the beams move alike), so
// theta is the same and tau, M and T twice. Round-off differs (the sums run over twice the
// DOFs), so the tolerances are a few hundred ulps of the peaks.
#[test]
fn two_identical_beams_are_one_beam_on_half_the_hub() {
    for integrator in ["newmark", "hht", "radau", "gauss"] {
        let (ir, c, k) = (0.25, 0.3, 0.55);
        let (two, half) = half_hub(ir, c, k, integrator, 3.0);
        let (s2, r2) = run_text(&two);
        let (s1, r1) = run_text(&half);
        assert_eq!(r1.len(), r2.len());
        let th = common::max_diff(r1.signal("hub/theta"), r2.signal("hub/theta"));
        assert!(th < 1e-12, "{integrator}: theta differs by {th:e}");
        let twice = |a: &[f64]| a.iter().map(|x| 2.0 * x).collect::<Vec<_>>();
        for path in ["hub/torque", "lyapunov/M"] {
            let (a, b) = (twice(r1.signal(path)), r2.signal(path));
            let d = common::max_diff(&a, b);
            assert!(
                d < 1e-11 * max_abs(&a),
                "{integrator}: {path} differs by {d:e}"
            );
        }
        // Each beam carries the one beam's root forces and tip deflection.
        for i in 1..=2 {
            for (one, path) in [
                ("beam/root_shear", format!("beam/{i}/root_shear")),
                ("beam/root_moment", format!("beam/{i}/root_moment")),
                ("beam/tip_deflection", format!("beam/{i}/tip_deflection")),
            ] {
                let a = r1.signal(one);
                let d = common::max_diff(a, r2.signal(&path));
                assert!(
                    d < 1e-10 * max_abs(a),
                    "{integrator}: {path} differs by {d:e}"
                );
            }
        }
        assert!(s2.max_increase <= s2.tolerance && s1.violations == 0 && s2.violations == 0);
    }
}

// T = T_1 + T_2 = tau - I_r thetaddot at every step, to round-off, with unequal beams and
// under every scheme that several beams run with; and the Newmark and Gauss steps keep the
// discrete Lyapunov identity to round-off.
#[test]
fn the_hub_balances_the_sum_of_the_root_torques() {
    let ir = 0.25;
    let mut b2 = B::benchmark(std::f64::consts::PI, 6);
    (b2.l, b2.ei, b2.rho_a, b2.tip_mass) = (0.6, 0.02, 0.15, 0.01);
    let beams = [B::benchmark(0.0, 10), b2];
    for integrator in ["newmark", "hht", "gauss", "radau"] {
        let (s, r) = run_text(&scenario(ir, &beams, &gains(0.3, 0.55), integrator, 4.0));
        let (tau, thdd) = (r.signal("hub/torque"), r.signal("hub/theta_ddot"));
        let t = |i: usize, k: usize| {
            0.1 * r.signal(&format!("beam/{i}/root_shear"))[k]
                - r.signal(&format!("beam/{i}/root_moment"))[k]
        };
        let worst = (0..r.len())
            .map(|k| (t(1, k) + t(2, k) - (tau[k] - ir * thdd[k])).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-13 * max_abs(tau), "{integrator}: {worst:e}");
        // Beam 1's paths of the one-beam layout are beam 1's.
        assert_eq!(r.signal("beam/root_shear"), r.signal("beam/1/root_shear"));
        // H_beam is the sum of the beams'.
        let hb = r.signal("lyapunov/H_beam");
        let (h1, h2) = (r.signal("beam/1/H_beam"), r.signal("beam/2/H_beam"));
        let d = (0..r.len())
            .map(|k| (hb[k] - h1[k] - h2[k]).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-13 * max_abs(hb), "{integrator}: H_beam {d:e}");
        assert_eq!(s.violations, 0, "{integrator}");
        // Radau IIA and HHT dissipate numerically: no identity to hold.
        if integrator != "radau" && integrator != "hht" {
            assert!(
                s.max_identity_residual <= s.tolerance,
                "{integrator}: {:e}",
                s.max_identity_residual
            );
        }
    }
}

// With no damping and no torque after a pulse, energy and angular momentum stay constant
// (Newmark and Gauss conserve both for a linear plant; Radau dissipates).
#[test]
fn undamped_free_beams_conserve_energy_and_angular_momentum() {
    let ([b1, b2], law) = undamped_pulse();
    for integrator in ["newmark", "gauss"] {
        let (_, r) = run_text(&scenario(
            0.25,
            &[b1.clone(), b2.clone()],
            law,
            integrator,
            6.0,
        ));
        assert_conserved(&r, 1e-12, integrator);
    }
}

// A beam of vanishing mass and stiffness leaves the one-beam run: the difference falls in
// proportion to its size.
#[test]
fn a_negligible_beam_tends_to_the_one_beam_run() {
    let b1 = B::benchmark(0.0, 8);
    let (_, r1) = run_text(&one_beam(0.25, &b1, &gains(0.3, 0.55), "newmark", 3.0));
    let diff = |eps: f64| {
        let mut b2 = B::benchmark(1.0, 4);
        (b2.ei, b2.rho_a) = (0.045 * eps, 0.2 * eps);
        let (_, r2) = run_text(&scenario(
            0.25,
            &[B::benchmark(0.0, 8), b2],
            &gains(0.3, 0.55),
            "newmark",
            3.0,
        ));
        common::max_diff(r1.signal("hub/theta"), r2.signal("hub/theta"))
    };
    let (d1, d2) = (diff(1e-3), diff(1e-5));
    assert!(d1 > 0.0 && d1 < 1e-3, "{d1:e}");
    let ratio = d1 / d2;
    assert!(
        (ratio / 100.0 - 1.0).abs() < 0.05,
        "{d1:e} / {d2:e} = {ratio}"
    );
}

/// Two unequal undamped beams (the second at 2 rad, with a tip mass) and a torque pulse of
/// 0.1 s, after which nothing acts.
fn undamped_pulse() -> ([B; 2], &'static str) {
    let mut b1 = B::benchmark(0.0, 8);
    let mut b2 = B::benchmark(2.0, 5);
    (b1.eta, b2.eta) = (0.0, 0.0);
    (b2.l, b2.ei, b2.rho_a, b2.tip_mass) = (0.5, 0.01, 0.3, 0.02);
    let law =
        "kind = \"open_loop\"\ntable = [[0.0, 0.2], [0.1, 0.2], [0.1000001, 0.0], [10.0, 0.0]]";
    ([b1, b2], law)
}

/// Energy and angular momentum of a run constant after its pulse (t > 0.2 s), to `tol`
/// relative.
fn assert_conserved(r: &Recorder, tol: f64, what_run: &str) {
    let start = r.signal("time").iter().position(|&t| t > 0.2).unwrap();
    let e: Vec<f64> = r
        .signal("lyapunov/H_hub")
        .iter()
        .zip(r.signal("lyapunov/H_beam"))
        .map(|(a, b)| a + b)
        .collect();
    let h = r.signal("diagnostics/angular_momentum");
    for (what, v) in [("energy", &e[start..]), ("angular momentum", &h[start..])] {
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, u), &x| (l.min(x), u.max(x)));
        assert!(
            hi - lo < tol * hi.abs(),
            "{what_run}: {what} drifts by {:e}",
            (hi - lo) / hi.abs()
        );
    }
}

impl Clone for B {
    fn clone(&self) -> Self {
        Self { ..*self }
    }
}

// Bad input names the beam's key, as written in the file.
#[test]
fn bad_beams_are_refused_with_their_keys() {
    let mut b2 = B::benchmark(3.0, 4);
    b2.ei = -1.0;
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 0), b2],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    ) + "[force]\nf = 0.1\nx_f = 0.5\nbeam = 3\n";
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    for key in [
        "`beam.2.EI` = -1",
        "`beam.1.elements` = 0",
        "`force.beam` = 3",
    ] {
        assert!(e.contains(key), "{key} missing from:\n{e}");
    }
    // [plant]'s beam keys and [mesh] belong to the beams when the file has them.
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4)],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    )
    .replace("Ir = 0.25\n", "Ir = 0.25\nEI = 0.1\n")
        + "[mesh]\nelements = 4\n";
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`plant.EI` = 0.1: belongs to each [[beam]]") && e.contains("`[mesh]`"),
        "{e}"
    );
    // Beam 1's root angle is checked like the others'; beam 2's axial keys belong to the
    // nonlinear model.
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), B::benchmark(3.0, 4)],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    )
    .replacen("root_angle = 0.0", "root_angle = nan", 1)
    .replacen("root_angle = 3.0", "root_angle = 3.0\nEA = 1e4", 1);
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    for key in ["`beam.1.root_angle` = NaN", "`beam.2.EA` = 10000"] {
        assert!(e.contains(key), "{key} missing from:\n{e}");
    }
    // A key no beam has is named by its entry, counted from 1.
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), B::benchmark(3.0, 4)],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    )
    .replacen("root_angle = 3.0", "root_angle = 3.0\nEIx = 2.0", 1);
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`beam.2.EIx` = (set): is not a key here"), "{e}");
    // A beam's element count is not a number to draw.
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), B::benchmark(3.0, 4)],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    )
        + "[uncertainty]\n\"beam.2.elements\" = { dist = \"uniform\", low = 3.0, high = 5.0 }\n";
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`uncertainty.beam.2.elements`"), "{e}");
    // The nonlinear model needs every beam's EA.
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), B::benchmark(3.0, 4)],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    )
    .replace("Ir = 0.25\n", "Ir = 0.25\nmodel = \"nonlinear\"\n")
    .replacen(
        "root_angle = 3.0",
        "root_angle = 3.0\ntip_inertia = 0.01",
        1,
    );
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    for key in ["`beam.1.EA` = (missing)", "`beam.2.EA` = (missing)"] {
        assert!(e.contains(key), "{key} missing from:\n{e}");
    }
    // It carries a tip body; the softening model a point tip mass only.
    assert!(!e.contains("tip_inertia"), "{e}");
    let softening = text.replace("model = \"nonlinear\"", "model = \"linear_softening\"");
    let e = Scenario::parse(&softening, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    let key = "`beam.2.tip_inertia` = 0.01: must be 0 with plant.model = \"linear_softening\"";
    assert!(e.contains(key), "{key} missing from:\n{e}");
}

// A point force names its beam, and acts there: a force on beam 2 at its tip moves beam 2's
// tip in its own frame.
#[test]
fn a_force_acts_on_the_beam_it_names() {
    let beams = [B::benchmark(0.0, 6), B::benchmark(std::f64::consts::PI, 6)];
    let law = "kind = \"open_loop\"\ntorque = 0.0";
    let text = scenario(0.25, &beams, law, "newmark", 1.0)
        .replace("theta = -1.0471975511965976", "theta = 0.0")
        + "[force]\nf = 0.01\nx_f = 1.1\nbeam = 2\n";
    let (_, r) = run_text(&text);
    let w1 = max_abs(r.signal("beam/1/tip_deflection"));
    let w2 = r.signal("beam/2/tip_deflection");
    assert!(
        w2.iter().any(|&w| w > 1e-3),
        "beam 2's tip moves with the force on it"
    );
    assert!(
        w1 < 0.5 * max_abs(w2),
        "beam 1 only follows the hub: {w1:e}"
    );
}

// spacecraft_two_arrays against the independent two-beam reference
// (`scripts/beams_reference.py`: a Legendre-curvature Ritz model solved exactly in time).
#[test]
fn two_arrays_match_the_independent_reference() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/spacecraft_two_arrays.toml"
    ))
    .unwrap();
    let r: toml::Value = toml::from_str(&text).unwrap();
    let col = |k: &str| -> Vec<f64> {
        r["history"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let own = r["self_difference"]["theta"].as_float().unwrap();
    let (_, rec) = run_text(&two_arrays_text());
    let every = 50; // the table's 0.05 s in steps of 1 ms
    let at = |path: &str| -> Vec<f64> { rec.signal(path).iter().step_by(every).copied().collect() };
    let t = col("t");
    let start = t.iter().position(|&t| t >= 0.05 - 1e-9).unwrap();
    let th = common::max_diff(&at("hub/theta"), &col("theta"));
    let mut rel = Vec::new();
    for (path, key) in [
        ("hub/torque", "tau"),
        ("beam/1/root_shear", "s0_1"),
        ("beam/1/root_moment", "m0_1"),
        ("beam/2/root_shear", "s0_2"),
        ("beam/2/root_moment", "m0_2"),
    ] {
        let (a, b) = (at(path), col(key));
        rel.push((
            key,
            common::max_diff(&a[start..], &b[start..]) / max_abs(&b),
        ));
    }
    // The bound. The reference's own error is 2.6e-14 rad (16 functions a beam at
    // rtol 1e-11 against 24 at 1e-12); the FE model's at N = 64 + 40 and dt = 1 ms is a few
    // 1e-9 rad (`study mesh`). Measured: 3.4e-9 rad.
    assert!(own < 1e-10, "the reference's own error is {own:e}");
    assert!(
        th < 1e-8,
        "theta differs by {th:e} (the reference's own {own:e})"
    );
    // The root forces and the torque after the start-up layer, to 1e-5 of their peaks
    // (measured: 3.2e-7 to 1.2e-6).
    for (key, d) in rel {
        assert!(d < 1e-5, "{key} differs by {d:e} of its peak");
    }
}

// The four slowest closed-loop pole pairs of spacecraft_two_arrays (`modes` over every
// beam's free DOFs) against the independent reference's, to 1e-6 relative (measured:
// 8.8e-11 to 8.8e-8; the reference's own error is 9e-11).
#[test]
fn two_arrays_poles_match_the_independent_reference() {
    let sc = two_arrays(Overrides::default());
    let poles =
        slewlab::analysis::modes::closed_loop_poles(&sc.plant(), &sc.law.controller().law())
            .unwrap();
    for want in reference_poles() {
        let got = nearest(&poles, want);
        let rel = (got - want).norm() / want.norm();
        assert!(
            rel < 1e-6,
            "pole {want}: nearest FE pole {got}, {rel:e} relative"
        );
    }
}

// A tip body (mass m, inertia J about its centre, the centre e beyond the tip): the FE
// cantilever frequencies against the roots of the closed-form frequency equation of a
// clamped Euler-Bernoulli beam carrying it, w = A (cosh - cos) + B (sinh - sin) of beta s
// with EI w''' + omega^2 m (w + e w') = 0 and EI w'' - omega^2 (m e (w + e w') + J w') = 0
// at the tip. The FE frequencies converge to them at order 4.
#[test]
fn a_tip_body_with_an_offset_has_its_closed_form_frequencies() {
    use slewlab::plant::{Plant, PlantParams};
    let mut p = PlantParams::benchmark();
    (p.tip_mass, p.tip_inertia, p.tip_offset) = (0.1, 2e-3, 0.1);
    let (ei, rho_a, l) = (p.ei, p.rho_a, p.l);
    let (m, j, e) = (p.tip_mass, p.tip_inertia, p.tip_offset);
    let det = |bl: f64| {
        let b = bl / l;
        let w2 = b.powi(4) * ei / rho_a;
        let (ch, sh, c, s) = (bl.cosh(), bl.sinh(), bl.cos(), bl.sin());
        // (w, w', w'', w''') at the tip per unknown (A, B).
        let w = [ch - c, sh - s];
        let w1 = [b * (sh + s), b * (ch - c)];
        let w2d = [b * b * (ch + c), b * b * (sh + s)];
        let w3 = [b.powi(3) * (sh - s), b.powi(3) * (ch + c)];
        let row = |k: usize| {
            let yc = w[k] + e * w1[k];
            [
                ei * w3[k] + w2 * m * yc,
                ei * w2d[k] - w2 * (m * e * yc + j * w1[k]),
            ]
        };
        let (a, bb) = (row(0), row(1));
        (a[0] * bb[1] - a[1] * bb[0]) / ch.powi(2)
    };
    let mut roots = Vec::new();
    let mut x = 0.05;
    while roots.len() < 3 {
        let (lo, hi) = (x, x + 0.01);
        if det(lo).signum() != det(hi).signum() {
            let (mut a, mut b) = (lo, hi);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if det(a).signum() == det(mid).signum() {
                    a = mid
                } else {
                    b = mid
                }
            }
            roots.push(0.5 * (a + b));
        }
        x = hi;
    }
    let hz: Vec<f64> = roots
        .iter()
        .map(|bl| (bl / l).powi(2) * (ei / rho_a).sqrt() / std::f64::consts::TAU)
        .collect();
    let errors = |n: usize| -> Vec<f64> {
        let fe = slewlab::analysis::modes::cantilever_hz(&Plant::new(p.clone(), n)).unwrap();
        fe.iter()
            .zip(&hz)
            .map(|(f, want)| (f / want - 1.0).abs())
            .collect()
    };
    let (e16, e32) = (errors(16), errors(32));
    for k in 0..3 {
        // Order 4 in h: each halving divides the error by about 16.
        let order = (e16[k] / e32[k]).log2();
        assert!(
            e32[k] < 1e-6 && (order - 4.0).abs() < 0.1,
            "mode {}: {:e} at N = 32, order {order}",
            k + 1,
            e32[k]
        );
    }
    // Not a test that cannot fail: without the offset the first frequency moves by far more.
    let mut p0 = p;
    p0.tip_offset = 0.0;
    let f0 = slewlab::analysis::modes::cantilever_hz(&Plant::new(p0, 32)).unwrap()[0];
    assert!((f0 / hz[0] - 1.0).abs() > 1e-2, "{f0} against {}", hz[0]);
}

// `[uncertainty]` reaches a beam's key as "beam.K.KEY": each sample's beam 2 takes its draw;
// a beam the file does not have is refused by name.
#[test]
fn uncertainty_reaches_a_beams_keys() {
    let base = two_arrays_text();
    let text = format!("{base}\n[uncertainty]\n\"beam.2.EI\" = {{ dist = \"normal\", mean = 0.02, std = 0.002 }}\n");
    let sc = Scenario::parse(&text, "t", "t", &Overrides::default()).unwrap();
    assert_eq!(sc.uncertainty[0].path(), "beam.2.EI");
    for i in 0..3 {
        let v = slewlab::scenario::uncertainty::draw(&sc.uncertainty, 7, i);
        let s = slewlab::analysis::montecarlo::sample_scenario(&sc, &v, i, &Overrides::default())
            .unwrap()
            .unwrap();
        assert_eq!(s.more[0].params.ei, v[0], "sample {i}");
        assert_eq!(s.plant.ei, 0.045, "beam 1 keeps its EI");
    }
    let bad = text.replace("beam.2.EI", "beam.3.EI");
    let e = Scenario::parse(&bad, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`uncertainty.beam.3.EI`") && e.contains("beam.K.KEY"),
        "{e}"
    );
}

// Two equal beams at 0 and pi: their antisymmetric modes move no hub angle and no torque on
// the hub, so the closed loop keeps them as the clamped beam's own poles, which `hub_blind`
// names; with eta = 0 they sit on the imaginary axis (stable, not asymptotically stable).
// Unequal beams have none.
#[test]
fn equal_beams_in_antisymmetry_are_hub_blind() {
    use slewlab::analysis::modes::{closed_loop_poles, hub_blind};
    for eta in [0.005, 0.0] {
        let mut beams = [B::benchmark(0.0, 8), B::benchmark(std::f64::consts::PI, 8)];
        for b in &mut beams {
            b.eta = eta;
        }
        let sc = Scenario::parse(
            &scenario(0.25, &beams, &gains(0.3, 0.55), "newmark", 1.0),
            "t",
            "t",
            &Overrides::default(),
        )
        .unwrap();
        let plant = sc.plant();
        let poles = closed_loop_poles(&plant, &sc.law.controller().law()).unwrap();
        let slow: Vec<_> = poles.iter().copied().filter(|p| p.norm() < 40.0).collect();
        let blind = hub_blind(&plant, &slow).unwrap();
        // The slowest pair is the hub's (rigid-body) mode; the antisymmetric pairs alternate
        // with the symmetric ones.
        assert!(
            !blind[0] && !blind[1],
            "eta {eta}: the slowest pair moves the hub"
        );
        let n = blind.iter().filter(|&&b| b).count();
        assert!(n >= 4, "eta {eta}: {n} hub-blind poles of {}", slow.len());
        for (p, _) in slow.iter().zip(&blind).filter(|(_, &b)| b) {
            if eta == 0.0 {
                assert!(p.re.abs() < 1e-9 * p.norm(), "undamped and hub-blind: {p}");
            } else {
                assert!(p.re < 0.0, "{p}");
            }
        }
    }
    let sc = two_arrays(Overrides {
        elements: Some(16),
        ..Default::default()
    });
    let poles = closed_loop_poles(&sc.plant(), &sc.law.controller().law()).unwrap();
    assert!(
        hub_blind(&sc.plant(), &poles).unwrap().iter().all(|&b| !b),
        "unequal beams: none"
    );
}

// The loop broken at the torque input with two beams: Z(s) = T / theta sums the beams', and
// 1 + L vanishes at the closed-loop poles that `modes` finds (to 1e-8; measured 8e-10 at
// N = 64 + 40 by `slewlab loop`).
#[test]
fn the_two_beam_loop_closes_at_the_modes_poles() {
    let text = two_arrays_text();
    let sc = Scenario::parse(
        &text,
        "t",
        "t",
        &Overrides {
            elements: Some(16),
            ..Default::default()
        },
    )
    .unwrap();
    let (plant, ctrl) = (sc.plant(), sc.law.controller());
    let lp = slewlab::analysis::margins::Loop::new(&plant, ctrl.law(), ctrl.weights()).unwrap();
    let poles = slewlab::analysis::modes::closed_loop_poles(&plant, &ctrl.law()).unwrap();
    for p in poles.iter().take(6) {
        let l = lp.at(*p).unwrap().l;
        assert!(
            (l + 1.0).norm() < 1e-8,
            "|1 + L({p})| = {:e}",
            (l + 1.0).norm()
        );
    }
    // Not a test that cannot fail: away from a pole 1 + L does not vanish.
    let off = poles[0] + nalgebra::Complex::new(0.05, 0.0);
    assert!((lp.at(off).unwrap().l + 1.0).norm() > 1e-3);
}

// `loop` and `design` count the clamped poles with one Kelvin-Voigt time: beams that differ
// in it are refused by name, exit status 2.
#[test]
fn loop_refuses_beams_of_different_damping() {
    let dir = tempfile::tempdir().unwrap();
    let mut b2 = B::benchmark(3.0, 4);
    b2.eta = 0.01;
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), b2],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let out = common::slewlab(dir.path(), &["loop", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`beam.2.eta` + `beam.2.rayleigh_beta` = 0.01"),
        "{err}"
    );
}

// What takes one beam only, as a user meets it: the sampled analysis and compare-modal with
// beams of different Kelvin-Voigt times (their damping would not stay modal), and
// `modes --spin` and `compare-models` with several beams, each refused by name with exit 2.
#[test]
fn analyses_built_on_one_damping_refuse_beams_of_different_damping() {
    let dir = tempfile::tempdir().unwrap();
    let mut b2 = B::benchmark(3.0, 4);
    b2.eta = 0.01;
    let text = scenario(
        0.25,
        &[B::benchmark(0.0, 4), b2],
        &gains(0.3, 0.55),
        "newmark",
        1.0,
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let sc = path.to_str().unwrap();
    for (args, says) in [
        (
            vec!["modes", sc, "--sample-period", "0.02"],
            "`beam.2.eta` + `beam.2.rayleigh_beta` = 0.01",
        ),
        (
            vec!["compare-modal", sc, "--modes", "2"],
            "`beam.2.eta` + `beam.2.rayleigh_beta` = 0.01",
        ),
    ] {
        let out = common::slewlab(dir.path(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

// The exact characteristic roots of the two-beam hybrid PDE (`modes --exact`: each beam adds
// two unknowns and two tip rows, and the T_i sum in the hub row), refined from a coarse
// FE mesh (N = 16 + 10): the four slowest closed-loop pairs of spacecraft_two_arrays against
// the independent Ritz reference, to 1e-9 relative (measured 7.9e-11 at most; the reference's
// own error is 9e-11).
#[test]
fn two_arrays_exact_roots_match_the_reference() {
    use slewlab::analysis::exact::{refine_hz, ExactModel, Problem};
    use slewlab::analysis::modes::spectrum;
    let sc = two_arrays(Overrides {
        elements: Some(16),
        ..Default::default()
    });
    let sp = spectrum(&sc, 8, true, &mut |_, _, _| {}).unwrap();
    let exact: Vec<_> = sp.exact_poles.iter().flatten().copied().collect();
    for want in reference_poles() {
        let got = nearest(&exact, want);
        let rel = (got - want).norm() / want.norm();
        assert!(
            rel < 1e-9,
            "pole {want}: exact root {got}, {rel:e} relative"
        );
    }
    // Clamped, the beams decouple: the FE cantilever frequencies of the two-beam plant are
    // the union of the beams' exact roots (each refined on its own beam), within the coarse
    // mesh's error (measured 8.3e-7 at the first, 1.1e-3 at the eighth; order 4 in h).
    let beam_2_first = {
        let mut p = sc.more[0].params.clone();
        (p.eta, p.rayleigh_alpha, p.rayleigh_beta) = (0.0, 0.0, 0.0);
        refine_hz(&ExactModel::new(&p, Problem::Clamped), sp.cantilever_hz[1]).unwrap()
    };
    assert_eq!(
        sp.exact_cantilever_hz[1],
        Some(beam_2_first),
        "beam 2's first root second"
    );
    for (fe, ex) in sp.cantilever_hz.iter().zip(&sp.exact_cantilever_hz) {
        let ex = ex.expect("converges");
        assert!(
            (fe - ex).abs() < 2e-3 * ex,
            "FE {fe} Hz against exact {ex} Hz"
        );
    }
}

// The half hub in the exact roots: two identical beams at 0 and pi on I_r, with c and k, have
// the roots of one beam on I_r / 2 with c / 2 and k / 2 (the symmetric motions) and the
// beam's clamped roots (the antisymmetric, hub-blind ones). Each one-beam root refined on the
// two-beam determinant stays where it is, to 1e-10 relative.
#[test]
fn the_half_hub_has_the_two_beam_exact_roots() {
    use slewlab::analysis::exact::{ExactModel, Problem};
    use slewlab::analysis::modes::spectrum;
    let (ir, c, k) = (0.25, 0.3, 0.55);
    let (two, half) = half_hub(ir, c, k, "newmark", 1.0);
    let s2 = parse(&two);
    let s1 = parse(&half);
    let law2 = s2.law.controller().law();
    let more: Vec<_> = s2.more.iter().map(|b| b.params.clone()).collect();
    let twin = ExactModel::with_beams(&s2.plant, &more, Problem::ClosedLoop(law2));
    let sp1 = spectrum(&s1, 6, true, &mut |_, _, _| {}).unwrap();
    let mut roots: Vec<_> = sp1
        .exact_poles
        .iter()
        .map(|p| p.expect("converges"))
        .collect();
    // The antisymmetric pairs: the clamped beam's damped roots.
    let clamped = ExactModel::new(&s1.plant, Problem::Clamped);
    let n1 = roots.len();
    for f in sp1.cantilever_hz.iter().take(3) {
        let s0 = nalgebra::Complex::new(0.0, std::f64::consts::TAU * f);
        roots.extend(clamped.refine(s0).map(|(r, _)| r));
    }
    assert_eq!(roots.len(), n1 + 3, "the clamped roots converge");
    for want in roots {
        let (got, _) = twin.refine(want).expect("converges");
        let rel = (got - want).norm() / want.norm();
        assert!(
            rel < 1e-10,
            "{want}: refined on two beams to {got} ({rel:e})"
        );
    }
}

// export-ss with two beams: X holds both beams' free DOFs, C and D gain beam 2's S0, M0 and
// tip rows, and the law's T sums l0_k S0_k - M0_k. Closed with Eq. 71, the exported model has
// `modes`' closed-loop poles, to 1e-9 relative at 8 + 5 elements (the one-beam export's
// tolerance: the dense eigensolver's accuracy on A's N^4 spread).
#[test]
fn the_two_beam_export_closes_at_the_modes_poles() {
    use slewlab::analysis::export::{close, law_blocks, open_loop, output_names};
    use slewlab::analysis::modes::closed_loop_poles;
    let sc = two_arrays(Overrides {
        elements: Some(8),
        ..Default::default()
    });
    let plant = sc.plant();
    let ss = open_loop(&plant).unwrap();
    assert_eq!(ss.c.nrows(), output_names(2).len());
    assert_eq!(output_names(2)[5].0, "S0_2");
    assert_eq!(ss.a.nrows(), 2 * (1 + 2 * plant.elements()));
    let ctrl = sc.law.controller();
    let f = close(&ss, &law_blocks(ctrl.as_ref()));
    let dense = slewlab::solvers::eigen::eigenvalues(&f).unwrap();
    let mut poles = closed_loop_poles(&plant, &ctrl.law()).unwrap();
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    for s in poles.iter().take(10) {
        let near = dense
            .iter()
            .map(|p| (p - s).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(near / s.norm() < 1e-9, "{s}: {:.2e}", near / s.norm());
    }
    // Beam 2's tip row reads its own tip DOF, w at its last node, and nothing else.
    let tip2 = output_names(2)
        .iter()
        .position(|o| o.0 == "tip_deflection_2")
        .unwrap();
    let tip_dof = plant.parts().nth(1).map(|b| b.offset + b.dofs - 2).unwrap();
    let col = 1 + plant.compact(tip_dof).unwrap();
    assert_eq!(ss.c[(tip2, col)], 1.0);
    assert_eq!(ss.c.row(tip2).iter().filter(|v| **v != 0.0).count(), 1);
    // The export's one input is the torque: a point force on beam 2 is refused, as on beam 1.
    let text = two_arrays_text() + "[force]\nf = 0.1\nx_f = 0.3\nbeam = 2\n";
    let sc = Scenario::parse(
        &text,
        "t",
        "t",
        &Overrides {
            elements: Some(8),
            ..Default::default()
        },
    )
    .unwrap();
    let e = open_loop(&sc.plant()).unwrap_err().to_string();
    assert!(e.contains("[force]"), "{e}");
}

// The sampled loop with several beams (`modes --sample-period`, `study sampling`): the FE
// modes over every beam's free DOFs, T = tau - I_r thetaddot the sum of the root torques.
// Twin beams on I_r sampled at 0.02 s have every sampled pole of one beam on I_r / 2 with c / 2
// and k / 2, and the rest are the clamped beam's own, e^{s Ts} of s^2 + c w^2 s + w^2 = 0
// (hub-blind: no sample reaches them), each to 1e-9 (round-off of the dense eigenvalues).
#[test]
fn twin_beams_sampled_have_the_half_hub_poles_and_their_own() {
    use slewlab::analysis::modes::cantilever_hz;
    use slewlab::analysis::sampled::sampled_loop;
    let (ir, c, k, ts) = (0.25, 0.3, 0.55, 0.02);
    let (two, half) = half_hub(ir, c, k, "radau", 1.0);
    let s2 = parse(&two);
    let s1 = parse(&half);
    let z2 = sampled_loop(&s2, ts).unwrap().poles;
    let z1 = sampled_loop(&s1, ts).unwrap().poles;
    let mut unmatched: Vec<bool> = vec![true; z2.len()];
    let mut take = |want: nalgebra::Complex<f64>, what: &str| {
        let (i, d) = z2
            .iter()
            .enumerate()
            .filter(|(i, _)| unmatched[*i])
            .map(|(i, z)| (i, (z - want).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a pole left");
        assert!(d < 1e-9, "{what} {want}: nearest twin pole {:.2e} away", d);
        unmatched[i] = false;
    };
    for z in &z1 {
        take(*z, "half-hub pole");
    }
    let one = s1.plant();
    let cw = B::benchmark(0.0, 8).eta;
    for f in cantilever_hz(&one).unwrap() {
        let w2 = (std::f64::consts::TAU * f).powi(2);
        let disc = nalgebra::Complex::new(cw * cw * w2 * w2 - 4.0 * w2, 0.0).sqrt();
        for s in [(-cw * w2 + disc) / 2.0, (-cw * w2 - disc) / 2.0] {
            take((s * ts).exp(), "clamped pole");
        }
    }
    assert!(
        unmatched.iter().all(|u| !u),
        "every twin pole accounted for"
    );
}

// A sampled two-array run (Ts = 0.02 s, Radau, N = 16 + 10) decays at the analysis's rate,
// -2 ln(rho) / Ts, fitted over 100-200 s where the slowest pair dominates: within 5%, as the
// one-beam test (its oscillation, 19 s a period, over five periods; measured 1.1e-4).
#[test]
fn a_sampled_two_array_run_decays_at_the_analysis_rate() {
    use slewlab::analysis::decay::log_slope;
    use slewlab::analysis::sampled::sampled_loop;
    let text = two_arrays_text()
        + "\n[implementation]\nsample_period = 0.02\ndelay = 0.0\ndiscretization = \"zoh\"\n";
    let sc = Scenario::parse(
        &text,
        "t",
        "t",
        &Overrides {
            elements: Some(16),
            t_end: Some(200.0),
            ..Default::default()
        },
    )
    .unwrap();
    let rho = sampled_loop(&sc, 0.02).unwrap().spectral_radius;
    let predicted = -2.0 * rho.ln() / 0.02;
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(100);
    sim.run(&mut [&mut rec]).unwrap();
    let (t, m) = (rec.signal("time"), rec.signal("lyapunov/M"));
    let i = t.partition_point(|&x| x < 100.0);
    let fitted = -log_slope(&t[i..], &m[i..]);
    assert!(
        (fitted / predicted - 1.0).abs() < 0.05,
        "fitted {fitted}, predicted {predicted}"
    );
}

// The paper's truncated exact-modes model with several beams (`compare-modal`): each mode has
// every beam's shape, from a null vector of the several-beam characteristic matrix.
// n equal beams at 2 pi j / n: the vehicle modes come in groups of n - 1 hub-blind ones
// (Theta = 0, a repeated frequency for n = 3, whose repeats take orthogonal null vectors) and
// one symmetric, the 1/n hub's (one beam on I_r / n with c / n and k / n); the modal run with
// n m modes is the 1/n hub's with m, theta equal, tau n times, the beams' root forces alike.
// The tolerances are the closed-form shapes' precision, which cancel terms of size e^(beta l)
// (see `compare::MAX_MODES`; these come from null vectors, the one beam's from a cross
// product): 1e-11, 1e-10 and 1e-6 of the peaks (measured for twins 6.7e-13, 2.0e-11, 7.1e-8).
#[test]
fn equal_beams_modal_model_is_the_shared_hubs() {
    use slewlab::analysis::modal::{vehicle_modes_exact, vehicle_modes_exact_beams, ModalModel};
    use slewlab::analysis::modes::vehicle_modes;
    let (ir, c, k) = (0.25, 0.3, 0.55);
    let hz = |sc: &Scenario| -> Vec<f64> {
        vehicle_modes(&sc.plant())
            .unwrap()
            .iter()
            .map(|m| m.hz)
            .collect()
    };
    for n in [2usize, 3] {
        let beams: Vec<B> = (0..n)
            .map(|j| B::benchmark(std::f64::consts::TAU * j as f64 / n as f64, 16))
            .collect();
        let nf = n as f64;
        let sn = parse(&scenario(ir, &beams, &gains(c, k), "radau", 3.0));
        let s1 = parse(&one_beam(
            ir / nf,
            &beams[0],
            &gains(c / nf, k / nf),
            "radau",
            3.0,
        ));
        let more: Vec<_> = sn.more.iter().map(|b| b.params.clone()).collect();
        let mn = vehicle_modes_exact_beams(&sn.plant, &more, &hz(&sn), 4 * n).unwrap();
        let m1 = vehicle_modes_exact(&s1.plant, &hz(&s1), 4).unwrap();
        for (i, m) in mn.iter().enumerate().skip(1) {
            let blind = m.theta.abs() < 1e-9;
            assert_eq!(
                blind,
                i % n != 0,
                "{n} beams, mode {i}: Theta = {:e}",
                m.theta
            );
        }
        let run = |model: &ModalModel, sc: &Scenario| {
            let mut law = sc.law.controller();
            model.run(law.as_mut(), sc.initial.theta, 0.0, 0.002, 1500, 1)
        };
        let tn = run(&ModalModel::with_beams(&sn.plant, &more, mn).unwrap(), &sn);
        let t1 = run(&ModalModel::new(&s1.plant, m1).unwrap(), &s1);
        let th = common::max_diff(&t1.theta, &tn.theta);
        assert!(
            th < 1e-11 * max_abs(&t1.theta),
            "{n} beams: theta differs by {th:e}"
        );
        let times: Vec<f64> = t1.tau.iter().map(|x| nf * x).collect();
        let d = common::max_diff(&times, &tn.tau);
        assert!(
            d < 1e-10 * max_abs(&times),
            "{n} beams: tau differs by {d:e}"
        );
        for (s0, m0) in &tn.more_roots {
            let ds = common::max_diff(s0, &tn.root_shear);
            let dm = common::max_diff(m0, &tn.root_moment);
            assert!(
                ds < 1e-6 * max_abs(s0) && dm < 1e-6 * max_abs(m0),
                "{n} beams: {ds:e} {dm:e}"
            );
        }
    }
}

// Without the root-force loop (b = a), a few exact modes of the two arrays reproduce the FE
// response, as for one beam: the theta error falls with every doubling of the modes, to
// below 1e-6 rad at 8 (measured 4.9e-3, 1.8e-4, 5.9e-6, 6.6e-8 rad at 1, 2, 4, 8 modes). A wrong
// shape or modal mass of either beam would stall it.
#[test]
fn a_few_two_beam_modes_reproduce_the_fe_response() {
    use slewlab::analysis::compare::compare_modal;
    let text = std::fs::read_to_string(common::scenario("spacecraft_two_arrays.toml"))
        .unwrap()
        .replace("b = 21.0", "b = 1.0");
    let sc = Scenario::parse(
        &text,
        "t",
        "t",
        &Overrides {
            elements: Some(128),
            t_end: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let cmp = compare_modal(&sc, &[1, 2, 4, 8]).unwrap();
    let e: Vec<f64> = cmp.truncations.iter().map(|t| t.theta_abs).collect();
    for w in e.windows(2) {
        assert!(w[1] < w[0], "theta errors must fall with modes: {e:?}");
    }
    assert!(e[3] < 1e-6, "8 modes: theta error {:e} rad", e[3]);
    // Beam 2's root forces, from its own modal sums with its own EI and shapes, converge to
    // the FE's too, more slowly as modal sums of shear do (measured M0_2 1.1, 7.4e-2, 1.4e-2,
    // 5.3e-3 and S0_2 1.2, 0.30, 0.11, 6.5e-2 of their peaks).
    for k in 0..2 {
        let f: Vec<f64> = cmp
            .truncations
            .iter()
            .map(|t| t.more_errors[0][k])
            .collect();
        for w in f.windows(2) {
            assert!(w[1] < w[0], "beam 2's errors must fall with modes: {f:?}");
        }
        assert!(f[3] < 0.1 * f[0], "{f:?}");
    }
    // With the root-force loop (b = 21), T from the modal sums of both beams (each with its
    // l0 and EI): the theta error still falls with the modes (measured 1.2e-1, 3.0e-2,
    // 8.9e-3, 2.6e-3 rad at N = 32 + 20 over 10 s; one beam's at 4 modes is 2.2e-3).
    let sc = two_arrays(Overrides {
        elements: Some(32),
        t_end: Some(10.0),
        ..Default::default()
    });
    let cmp = compare_modal(&sc, &[1, 2, 4, 8]).unwrap();
    let e: Vec<f64> = cmp.truncations.iter().map(|t| t.theta_abs).collect();
    for w in e.windows(2) {
        assert!(
            w[1] < w[0],
            "b = 21: theta errors must fall with modes: {e:?}"
        );
    }
    // The loop through the modal sums keeps it far above the a = b model's (the paper's error).
    assert!(e[3] < 1e-2 && e[3] > 1e-4, "b = 21, 8 modes: {e:?}");
}

// Mass-proportional (Rayleigh alpha) damping, one value for all beams: the half hub still
// holds under every scheme (drag acts on each beam's absolute velocity, so the twins' drag is
// twice the one beam's), and the torque balance T_1 + T_2 = tau - I_r thetaddot to round-off.
#[test]
fn rayleigh_alpha_on_every_beam_keeps_the_half_hub() {
    let drag = |t: String| t.replace("eta = 0.005\n", "eta = 0.005\nrayleigh_alpha = 0.05\n");
    for integrator in ["newmark", "hht", "radau", "gauss"] {
        let (ir, c, k) = (0.25, 0.3, 0.55);
        let (two, half) = half_hub(ir, c, k, integrator, 3.0);
        let (s2, r2) = run_text(&drag(two.clone()));
        let (_, r1) = run_text(&drag(half));
        let th = common::max_diff(r1.signal("hub/theta"), r2.signal("hub/theta"));
        assert!(th < 1e-12, "{integrator}: theta differs by {th:e}");
        let twice = |a: &[f64]| a.iter().map(|x| 2.0 * x).collect::<Vec<_>>();
        for path in ["hub/torque", "lyapunov/M"] {
            let (a, b) = (twice(r1.signal(path)), r2.signal(path));
            let d = common::max_diff(&a, b);
            assert!(
                d < 1e-11 * max_abs(&a),
                "{integrator}: {path} differs by {d:e}"
            );
        }
        let a = r1.signal("beam/root_shear");
        let d = common::max_diff(a, r2.signal("beam/2/root_shear"));
        assert!(
            d < 1e-10 * max_abs(a),
            "{integrator}: beam 2's S0 differs by {d:e}"
        );
        let (tau, thdd) = (r2.signal("hub/torque"), r2.signal("hub/theta_ddot"));
        let t = |i: usize, n: usize| {
            0.1 * r2.signal(&format!("beam/{i}/root_shear"))[n]
                - r2.signal(&format!("beam/{i}/root_moment"))[n]
        };
        let worst = (0..r2.len())
            .map(|n| (t(1, n) + t(2, n) - (tau[n] - ir * thdd[n])).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-13 * max_abs(tau),
            "{integrator}: balance {worst:e}"
        );
        assert_eq!(s2.violations, 0, "{integrator}");
        // The drag's dissipation 2 alpha T_beam is in the identity: exact under Newmark and
        // Gauss.
        if integrator == "newmark" || integrator == "gauss" {
            assert!(
                s2.max_identity_residual <= s2.tolerance,
                "{integrator}: identity residual {:e}",
                s2.max_identity_residual
            );
        }
        // The drag is there: without it the hub moves otherwise.
        let (_, r0) = run_text(&two);
        let dd = common::max_diff(r0.signal("hub/theta"), r2.signal("hub/theta"));
        assert!(dd > 1e-4, "{integrator}: drag changes theta by {dd:e}");
    }
    // One value for all: a beam with another is refused, by its key.
    let two = [B::benchmark(0.0, 4), B::benchmark(std::f64::consts::PI, 4)];
    let text = drag(scenario(0.25, &two, &gains(0.3, 0.55), "radau", 1.0))
        .replacen("rayleigh_alpha = 0.05", "rayleigh_alpha = 0.1", 2)
        .replacen("rayleigh_alpha = 0.1", "rayleigh_alpha = 0.05", 1);
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`beam.2.rayleigh_alpha` = 0.1: must equal beam 1's (0.05)"),
        "{e}"
    );
    // The closed-loop poles (`modes`) of the twins with drag have the half hub's, to 1e-9.
    use slewlab::analysis::modes::closed_loop_poles;
    let (ir, c, k) = (0.25, 0.3, 0.55);
    let (two, half) = half_hub(ir, c, k, "radau", 1.0);
    let s2 = parse(&drag(two));
    let s1 = parse(&drag(half));
    let p2 = closed_loop_poles(&s2.plant(), &s2.law.controller().law()).unwrap();
    let p1 = closed_loop_poles(&s1.plant(), &s1.law.controller().law()).unwrap();
    for want in p1.iter().filter(|p| p.norm() < 100.0) {
        let near = p2
            .iter()
            .map(|p| (p - want).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 1e-9 * want.norm(),
            "{want}: nearest twin pole {near:e} away"
        );
    }
}

/// `text` (a scenario of `scenario` or `one_beam`) under the geometrically exact model
/// (`model` "nonlinear", with EA = 1e4 N on every beam, or "linear_softening").
fn exact_model(text: &str, model: &str) -> String {
    let ea = if model == "nonlinear" {
        "EA = 10000.0\n"
    } else {
        ""
    };
    let plant_keys = if text.contains("[[beam]]") { "" } else { ea };
    text.replacen(
        "[plant]\n",
        &format!("[plant]\nmodel = \"{model}\"\n{plant_keys}"),
        1,
    )
    .replace("[[beam]]\n", &format!("[[beam]]\n{ea}"))
    .replace("integrator = \"radau\"", "integrator = \"newmark\"")
}

// The geometrically exact models with two identical beams at 0 and pi are the one-beam
// model on half the hub with half the gains, as the linear one is. Both runs solve the same
// equations to Newton's tolerance (1e-14 of the step's motion) from different round-off.
#[test]
fn exact_twin_beams_are_one_beam_on_half_the_hub() {
    for model in ["nonlinear", "linear_softening"] {
        let (two, half) = half_hub(0.25, 0.3, 0.55, "newmark", 3.0);
        let (s2, r2) = run_text(&exact_model(&two, model));
        let (s1, r1) = run_text(&exact_model(&half, model));
        let th = common::max_diff(r1.signal("hub/theta"), r2.signal("hub/theta"));
        assert!(th < 1e-11, "{model}: theta differs by {th:e}");
        let twice = |a: &[f64]| a.iter().map(|x| 2.0 * x).collect::<Vec<_>>();
        for path in ["hub/torque", "lyapunov/M"] {
            let (a, b) = (twice(r1.signal(path)), r2.signal(path));
            let d = common::max_diff(&a, b);
            assert!(d < 1e-10 * max_abs(&a), "{model}: {path} differs by {d:e}");
        }
        let mut pairs = vec![
            ("beam/root_shear", "root_shear"),
            ("beam/root_moment", "root_moment"),
            ("beam/tip_deflection", "tip_deflection"),
            ("lyapunov/H_beam", "H_beam"),
        ];
        if model == "nonlinear" {
            pairs.extend([
                ("beam/tip_axial", "tip_axial"),
                ("beam/root_axial_force", "root_axial_force"),
            ]);
        }
        for i in 1..=2 {
            for (one, name) in &pairs {
                let path = format!("beam/{i}/{name}");
                // beam 1's axial signals are the one-beam paths.
                let path = if i == 1 && name.contains("axial") {
                    one.to_string()
                } else {
                    path
                };
                let a = r1.signal(one);
                let b: Vec<f64> = if *name == "H_beam" {
                    r2.signal(&path).iter().map(|x| 2.0 * x).collect()
                } else {
                    r2.signal(&path).to_vec()
                };
                let a = if *name == "H_beam" {
                    twice(a)
                } else {
                    a.to_vec()
                };
                let d = common::max_diff(&a, &b);
                assert!(d < 1e-9 * max_abs(&a), "{model}: {path} differs by {d:e}");
            }
        }
        assert_eq!((s1.violations, s2.violations), (0, 0), "{model}");
        assert!(s2.max_identity_residual <= s2.tolerance, "{model}");
    }
}

// Unequal exact beams: the hub balances T_1 + T_2 (mid-step values) to Newton's tolerance,
// each beam's H_beam adds up to lyapunov/H_beam, and with no damping and no torque after a
// pulse the discrete-gradient midpoint step conserves energy and angular momentum.
#[test]
fn exact_unequal_beams_balance_the_hub_and_conserve() {
    let ir = 0.25;
    let mut b1 = B::benchmark(0.0, 8);
    let mut b2 = B::benchmark(2.0, 5);
    (b2.l, b2.ei, b2.rho_a, b2.tip_mass) = (0.5, 0.01, 0.3, 0.02);
    let (_, r) = run_text(&exact_model(
        &scenario(
            ir,
            &[b1.clone(), b2.clone()],
            &gains(0.3, 0.55),
            "newmark",
            3.0,
        ),
        "nonlinear",
    ));
    let (tau, thdd) = (r.signal("hub/torque"), r.signal("hub/theta_ddot"));
    let t = |i: usize, k: usize| {
        0.1 * r.signal(&format!("beam/{i}/root_shear"))[k]
            - r.signal(&format!("beam/{i}/root_moment"))[k]
    };
    // Row 0 holds the instantaneous values, rows after it a step's mid-step ones.
    let worst = (0..r.len())
        .map(|k| (t(1, k) + t(2, k) - (tau[k] - ir * thdd[k])).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9 * max_abs(tau),
        "{worst:e} of {:e}",
        max_abs(tau)
    );
    let hb = r.signal("lyapunov/H_beam");
    let (h1, h2) = (r.signal("beam/1/H_beam"), r.signal("beam/2/H_beam"));
    let d = (0..r.len())
        .map(|k| (hb[k] - h1[k] - h2[k]).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-13 * max_abs(hb), "H_beam {d:e}");
    assert!(max_abs(r.signal("beam/2/tip_axial")) > 0.0);

    (b1.eta, b2.eta) = (0.0, 0.0);
    let law =
        "kind = \"open_loop\"\ntable = [[0.0, 0.2], [0.1, 0.2], [0.1000001, 0.0], [10.0, 0.0]]";
    let (_, r) = run_text(&exact_model(
        &scenario(ir, &[b1, b2], law, "newmark", 6.0),
        "nonlinear",
    ));
    assert_conserved(&r, 1e-11, "midpoint");
}

// A negligible exact beam leaves the one-beam exact run, in proportion to its size.
#[test]
fn a_negligible_exact_beam_tends_to_the_one_beam_run() {
    let b1 = B::benchmark(0.0, 8);
    let (_, r1) = run_text(&exact_model(
        &one_beam(0.25, &b1, &gains(0.3, 0.55), "newmark", 3.0),
        "nonlinear",
    ));
    let diff = |eps: f64| {
        let mut b2 = B::benchmark(1.0, 4);
        (b2.ei, b2.rho_a) = (0.045 * eps, 0.2 * eps);
        // Its axial stiffness goes with the rest, so that its axial modes stay where they are.
        let text = exact_model(
            &scenario(
                0.25,
                &[B::benchmark(0.0, 8), b2],
                &gains(0.3, 0.55),
                "newmark",
                3.0,
            ),
            "nonlinear",
        );
        let at = text.rfind("EA = 10000.0").unwrap();
        let text = format!("{}EA = {:?}{}", &text[..at], 1e4 * eps, &text[at + 12..]);
        let (_, r2) = run_text(&text);
        common::max_diff(r1.signal("hub/theta"), r2.signal("hub/theta"))
    };
    let (d1, d2) = (diff(1e-3), diff(1e-5));
    assert!(d1 > 0.0 && d1 < 1e-3, "{d1:e}");
    let ratio = d1 / d2;
    assert!(
        (ratio / 100.0 - 1.0).abs() < 0.05,
        "{d1:e} / {d2:e} = {ratio}"
    );
}

/// A scenario of data/scenarios run whole in strict mode, and its reference table's rows
/// against it: the largest difference of each `(column, path)`.
fn against_reference(scenario: &str, reference: &str, columns: &[(&str, &str)]) -> Vec<f64> {
    let text = std::fs::read_to_string(common::scenario(scenario)).unwrap();
    let mut s = parse(&text);
    s.config.strict_lyapunov = true;
    let mut sim = s.simulation().unwrap();
    let mut rec = Recorder::every(1);
    let sum = sim.run(&mut [&mut rec]).unwrap();
    assert_eq!(sum.violations, 0, "{scenario}");
    let table: toml::Value = toml::from_str(
        &std::fs::read_to_string(format!(
            "{}/data/reference/{reference}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    let t = rec.signal("time");
    let dt = s.config.dt;
    columns
        .iter()
        .map(|(col, path)| {
            let v = rec.signal(path);
            let mut worst: f64 = 0.0;
            for row in table["row"].as_array().unwrap() {
                let tr = row["t"].as_float().unwrap();
                let k = (tr / dt).round() as usize;
                assert!((t[k] - tr).abs() < 1e-9);
                worst = worst.max((v[k] - row[*col].as_float().unwrap()).abs());
            }
            worst
        })
        .collect()
}

// spacecraft_free against the independent Ritz model that keeps the hub's translation as two
// degrees of freedom (data/reference/spacecraft_free.toml), where slewlab eliminates it
// through the fixed centre of mass: theta within the 1e-5 rad (measured 3.0e-7; the
// pinned hub is 1.9e-2 away) and the hub centre within 1e-7 m (measured 4.8e-9 of its 4.6 cm).
#[test]
fn the_free_hub_matches_the_independent_reference() {
    let d = against_reference(
        "spacecraft_free.toml",
        "spacecraft_free.toml",
        &[
            ("theta", "hub/theta"),
            ("hub_x", "hub/x"),
            ("hub_y", "hub/y"),
        ],
    );
    assert!(d[0] < 1e-5, "theta is {:e} rad from the reference", d[0]);
    assert!(
        d[1] < 1e-7 && d[2] < 1e-7,
        "the hub is ({:e}, {:e}) m off",
        d[1],
        d[2]
    );
}

// spacecraft_two_arrays_nonlinear (N = 64 + 40, dt = 1 ms, 30 s) against the independent
// two-beam strain-coordinate Ritz model (data/reference/spacecraft_two_arrays_nonlinear.toml):
// theta within the 1e-5 rad (measured 3.2e-7; the linear model is 2.7e-4 away), and
// the strict monitor passes.
#[test]
fn two_exact_arrays_match_the_independent_reference() {
    let d = against_reference(
        "spacecraft_two_arrays_nonlinear.toml",
        "spacecraft_two_arrays_nonlinear.toml",
        &[("theta", "hub/theta")],
    );
    assert!(d[0] < 1e-5, "theta is {:e} rad from the reference", d[0]);
}

/// `text` on a free hub of `mass` kg.
fn on_free_hub(text: &str, mass: f64) -> String {
    format!("{text}[hub]\nfree = true\nmass = {mass:?}\n")
}

// Two identical beams at 0 and pi from a symmetric start: the hub has nothing to push it
// off its centre, so it stays at the origin and the run is the pinned one, to round-off.
#[test]
fn a_free_hub_with_twin_beams_stays_put_and_is_the_pinned_run() {
    let (two, _) = half_hub(0.25, 0.3, 0.55, "newmark", 3.0);
    let pinned = exact_model(&two, "nonlinear");
    let (_, rp) = run_text(&pinned);
    let (s, rf) = run_text(&on_free_hub(&pinned, 2.0));
    let th = common::max_diff(rp.signal("hub/theta"), rf.signal("hub/theta"));
    assert!(th < 1e-12, "theta differs by {th:e}");
    for path in ["hub/x", "hub/y", "lyapunov/H_translation"] {
        let m = max_abs(rf.signal(path));
        assert!(m < 1e-14, "{path} reaches {m:e}");
    }
    assert_eq!(s.violations, 0);
}

// Unequal beams on a free hub, undamped, after a torque pulse: energy and angular momentum
// (about the fixed centre of mass) stay constant; the hub, pushed around, moves. Its
// position comes from the configuration and its velocity from the momenta: the positions'
// differences match the mean velocities to second order in dt.
#[test]
fn a_free_hub_conserves_and_its_position_follows_its_velocity() {
    let ([b1, b2], law) = undamped_pulse();
    let text = on_free_hub(
        &exact_model(&scenario(0.25, &[b1, b2], law, "newmark", 6.0), "nonlinear"),
        1.5,
    );
    let (_, r) = run_text(&text);
    assert_conserved(&r, 1e-11, "free hub");
    assert!(max_abs(r.signal("hub/x")) > 1e-3 && max_abs(r.signal("hub/y")) > 1e-3);
    // The kinematic mismatch (x_{n+1} - x_n)/dt - (v_n + v_{n+1})/2, at dt and dt/2.
    let mismatch = |dt: f64| {
        let mut s = parse(&text);
        s.config = slewlab::sim::SimConfig { dt, ..s.config };
        let mut sim = s.simulation().unwrap();
        let mut rec = Recorder::every(1);
        sim.run(&mut [&mut rec]).unwrap();
        let mut worst: f64 = 0.0;
        for (x, v) in [("hub/x", "hub/vx"), ("hub/y", "hub/vy")] {
            let (x, v) = (rec.signal(x), rec.signal(v));
            for k in 0..x.len() - 1 {
                worst = worst.max(((x[k + 1] - x[k]) / dt - 0.5 * (v[k] + v[k + 1])).abs());
            }
        }
        (worst, max_abs(rec.signal("hub/vx")))
    };
    let (m1, vmax) = mismatch(0.002);
    let (m2, _) = mismatch(0.001);
    assert!(m1 < 1e-5 * vmax, "{m1:e} against a speed of {vmax:e}");
    let order = (m1 / m2).log2();
    eprintln!(
        "kinematic mismatch {m1:e} (dt = 2 ms), {m2:e} (1 ms), order {order:.2}, speed {vmax:e}"
    );
    assert!((order - 2.0).abs() < 0.3, "{m1:e} -> {m2:e}: order {order}");
}

// A free hub belongs to the geometrically exact model, needs its mass, and takes no external
// force: each refused by its key.
#[test]
fn a_free_hub_is_refused_where_it_does_not_apply() {
    let (two, _) = half_hub(0.25, 0.3, 0.55, "newmark", 1.0);
    let e = Scenario::parse(&on_free_hub(&two, 2.0), "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`hub.free` = true: a free hub belongs to the geometrically exact model"),
        "{e}"
    );
    let text = exact_model(&two, "nonlinear") + "[hub]\nfree = true\n";
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`hub.mass` = (missing)"), "{e}");
    let text = on_free_hub(&exact_model(&two, "nonlinear"), 2.0) + "[force]\nx_f = 1.0\nf = 0.1\n";
    let e = Scenario::parse(&text, "t", "t", &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("a free hub takes no point force"), "{e}");
}

// `modes --spin` with several beams: on a pinned hub at a fixed rate the beams do not
// interact, so two identical beams have the one beam's spinning spectrum with every
// frequency twice. And compare-models runs the three models on a two-beam scenario;
// neither analysis takes a free hub.
#[test]
fn spin_and_compare_models_take_several_beams() {
    let dir = tempfile::tempdir().unwrap();
    let (two, one) = half_hub(0.25, 0.3, 0.55, "newmark", 0.2);
    let hz = |text: &str, name: &str| -> Vec<f64> {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = common::slewlab(
            dir.path(),
            &[
                "modes",
                path.to_str().unwrap(),
                "--spin",
                "2",
                "--count",
                "8",
                "--json",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        j["spinning_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let one = hz(&exact_model(&one, "nonlinear"), "one.toml");
    let two_text = exact_model(&two, "nonlinear");
    let two = hz(&two_text, "two.toml");
    assert_eq!(two.len(), 8);
    for (k, f) in two.iter().enumerate() {
        let want = one[k / 2];
        assert!(
            (f - want).abs() < 1e-9 * want,
            "frequency {k}: {f} against {want}"
        );
    }
    let path = dir.path().join("two.toml");
    let out = common::slewlab(
        dir.path(),
        &[
            "compare-models",
            path.to_str().unwrap(),
            "--levels",
            "0",
            "--out",
            "cmp.h5",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let free = dir.path().join("free.toml");
    std::fs::write(&free, on_free_hub(&two_text, 2.0)).unwrap();
    for args in [
        vec!["compare-models", free.to_str().unwrap()],
        vec!["modes", free.to_str().unwrap(), "--spin", "2"],
    ] {
        let out = common::slewlab(dir.path(), &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("free"),
            "{args:?}"
        );
    }
}

// `study gains` sweeps a beam's key too (`beam.2.EI`): the variant at the file's own value
// is the scenario's run to the bit, and a stiffer or softer beam 2 changes the answer. A beam
// the file does not have is named in the error.
#[test]
fn a_sweep_reaches_a_beams_key() {
    let dir = tempfile::tempdir().unwrap();
    let sc = common::scenario("spacecraft_two_arrays.toml");
    let out = common::slewlab(
        dir.path(),
        &[
            "study",
            "gains",
            &sc,
            "--key",
            "beam.2.EI",
            "--values",
            "0.01,0.02,0.04",
            "--t-end",
            "2",
            "--elements",
            "8",
            "--out",
            "g.h5",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f = hdf5::File::open(dir.path().join("g.h5")).unwrap();
    let key: hdf5::types::VarLenUnicode = f.attr("key").unwrap().read_scalar().unwrap();
    assert_eq!(key.as_str(), "beam.2.EI");
    let theta: Vec<f64> = f.dataset("final_theta").unwrap().read_raw().unwrap();
    let ov = Overrides {
        elements: Some(8),
        t_end: Some(2.0),
        ..Default::default()
    };
    let s = two_arrays(ov);
    let mut sim = s.simulation().unwrap();
    let sum = sim.run(&mut []).unwrap();
    assert_eq!(theta[1].to_bits(), sum.final_theta.to_bits(), "{theta:?}");
    assert!(theta[0] != theta[1] && theta[2] != theta[1], "{theta:?}");
    let bad = common::slewlab(
        dir.path(),
        &[
            "study",
            "gains",
            &sc,
            "--key",
            "beam.3.EI",
            "--values",
            "1",
            "--out",
            "b.h5",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("has no entry 3 (it has 2)"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
