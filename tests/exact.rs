//! The geometrically exact hub-beam (issue 17): conservation, the linear limit, the steady
//! stretch of a spinning beam, Kane's spin-up, the strict monitor and bit-exact resumes.

mod common;

use common::{max_abs, max_diff, scenario};
use slewlab::control::{ConstantGain, OpenLoop, TorqueTable};
use slewlab::plant::{ExactPlant, Mechanics, Plant, PlantParams};
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;
use slewlab::sim::{Checkpoint, InitialState, ObserverError, SimConfig, Simulation, Status};
use slewlab::solvers::hermite::Mesh;

fn exact(params: PlantParams, ea: f64, eta_axial: f64, n: usize) -> (Plant, ExactPlant) {
    let mesh = Mesh::uniform(params.l0, params.l, n);
    (
        Plant::new(params.clone(), n),
        ExactPlant::new(params, ea, eta_axial, mesh),
    )
}

// A scenario file of data/scenarios, parsed as it is.
fn load(file: &str) -> Scenario {
    let text = std::fs::read_to_string(scenario(file)).unwrap();
    Scenario::parse(&text, file, file, &Overrides::default()).unwrap()
}

fn free() -> Box<OpenLoop> {
    Box::new(OpenLoop {
        torque: TorqueTable {
            t: vec![],
            tau: vec![],
        },
    })
}

#[test]
fn a_free_spinning_beam_conserves_energy_and_angular_momentum() {
    // No damping, no torque, spinning at 2 rad/s from the undeformed shape: the beam
    // stretches and, through Coriolis, bends.
    let mut p = PlantParams::benchmark();
    p.eta = 0.0;
    let (plant, ex) = exact(p, 50.0, 0.0, 8);
    let init = InitialState {
        theta: 0.0,
        theta_dot: 2.0,
    };
    let mut sim =
        Simulation::with_model(plant, Some(ex), free(), init, SimConfig::new(1e-3, 10.0)).unwrap();
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec]).unwrap();
    assert_eq!(s.status, Status::Complete);
    assert_eq!(s.steps, 10_000);
    let h: Vec<f64> = rec.signal("lyapunov/M").to_vec();
    let l = rec.signal("diagnostics/angular_momentum");
    let (h0, l0) = (h[0], l[0]);
    // Each step to the Newton tolerance: well below the strict monitor's 1e-12 M(0).
    let step = h.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs()));
    assert!(
        step < 1e-13 * h0,
        "largest step change {step:e} of H = {h0:e}"
    );
    let drift = max_abs(&h.iter().map(|v| v - h0).collect::<Vec<_>>()) / h0;
    let ldrift = max_abs(&l.iter().map(|v| v - l0).collect::<Vec<_>>()) / l0.abs();
    eprintln!(
        "largest step change {:e} H(0), drift {drift:e}, angular momentum {ldrift:e}",
        step / h0
    );
    assert!(drift < 1e-10, "energy drift {drift:e}");
    assert!(ldrift < 1e-10, "angular momentum drift {ldrift:e}");
    // Not a trivial motion: the beam bent and stretched.
    assert!(max_abs(rec.signal("beam/tip_deflection")) > 1e-4);
    assert!(max_abs(rec.signal("beam/tip_axial")) > 1e-4);
}

// theta(t) of fig4 with the initial angle scaled by `s`, on both models.
fn fig4_pair(s: f64) -> (Vec<f64>, Vec<f64>) {
    let p = PlantParams::benchmark();
    let init = InitialState {
        theta: s * common::THETA0,
        theta_dot: 0.0,
    };
    let cfg = SimConfig::new(1e-3, 4.0);
    let law = || Box::new(ConstantGain::paper());
    let (plant, ex) = exact(p.clone(), 1e4, 0.0, 16);
    let mut nl = Simulation::with_model(plant, Some(ex), law(), init, cfg).unwrap();
    let mut lin = Simulation::new(Plant::new(p, 16), law(), init, cfg).unwrap();
    let (mut a, mut b) = (Recorder::every(1), Recorder::every(1));
    nl.run(&mut [&mut a]).unwrap();
    lin.run(&mut [&mut b]).unwrap();
    (
        a.signal("hub/theta").to_vec(),
        b.signal("hub/theta").to_vec(),
    )
}

#[test]
fn at_small_amplitude_the_exact_model_is_the_linear_one() {
    // The models differ in terms of second order in the amplitude: the relative difference
    // is O(theta0^2), so halving theta0 divides it by 4.
    let rel = |s: f64| {
        let (a, b) = fig4_pair(s);
        max_diff(&a, &b) / max_abs(&b)
    };
    let (r1, r2) = (rel(0.02), rel(0.01));
    assert!(
        r1 < 1e-6,
        "relative difference {r1:e} at theta0 = 0.02 theta_fig4"
    );
    let ratio = r1 / r2;
    eprintln!("relative differences {r1:e}, {r2:e}, ratio {ratio}");
    assert!(
        (3.6..4.4).contains(&ratio),
        "ratio {ratio} ({r1:e} / {r2:e})"
    );
}

#[test]
fn a_steady_spin_stretches_the_tip_by_the_closed_form() {
    // Kane's beam spun up slowly to 2 rad/s, below its first bending frequency, with its
    // vibrations damped: u(L) -> rhoA Omega^2 L^3 / (3 EA) (1 + 2 k^2 L^2 / 5 + ...),
    // k^2 = rhoA Omega^2 / EA (l0 = 0). Hermite cubics hold the leading, cubic profile
    // exactly, so what is left is the closed form's own O(k^4 L^4) = 5e-11.
    let text = std::fs::read_to_string(scenario("spinup_kane.toml"))
        .unwrap()
        .replace("Omega_s = 6.0", "Omega_s = 2.0")
        .replace("T_s = 15.0", "T_s = 10.0")
        .replace(
            "eta = 0.0          # no damping",
            "eta = 0.2\neta_axial = 0.01",
        )
        .replace("elements = 32", "elements = 8")
        .replace("dt = 0.001", "dt = 0.004")
        .replace("t_end = 20.0", "t_end = 25.0");
    let sc = Scenario::parse(&text, "t", "t", &Overrides::default()).unwrap();
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(1);
    sim.run(&mut [&mut rec]).unwrap();
    let u = *rec.signal("beam/tip_axial").last().unwrap();
    let p = &sc.plant;
    let lead = p.rho_a * 4.0 * p.l.powi(3) / (3.0 * 2.8e7);
    let k2 = p.rho_a * 4.0 / 2.8e7;
    let expect = lead * (1.0 + 0.4 * k2 * p.l * p.l);
    eprintln!(
        "u(L) = {u:e}: against the leading term {:e}, with the next {:e}",
        (u - lead) / lead,
        (u - expect) / expect
    );
    // The leading term alone misses by the next one, 2 k^2 L^2 / 5 = 6.9e-6.
    assert!(((u - lead) / lead - 0.4 * k2 * p.l * p.l).abs() < 1e-8);
    assert!(
        ((u - expect) / expect).abs() < 1e-8,
        "u(L) = {u:e}, closed form {expect:e}"
    );
    // The root carries the centripetal force rhoA Omega^2 L^2 / 2.
    let n0 = *rec.signal("beam/root_axial_force").last().unwrap();
    let force = p.rho_a * 4.0 * p.l * p.l / 2.0;
    assert!(((n0 - force) / force).abs() < 1e-4, "N0 = {n0}, {force}");
}

#[test]
fn kanes_spinup_stays_bounded_near_the_published_peak() {
    // Kane, Ryan and Banerjee (1987), Fig. 5: the tip's deflection in the hub frame peaks
    // at about -0.57 m; the linear model would give about -0.63 m.
    let sc = load("spinup_kane.toml");
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(10);
    let s = sim.run(&mut [&mut rec]).unwrap();
    assert_eq!(s.status, Status::Complete);
    let w = rec.signal("beam/tip_deflection");
    let peak = w.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!(
        "peak tip deflection {peak} m, identity residual {:e} J",
        s.max_identity_residual
    );
    assert!((-0.58..-0.56).contains(&peak), "peak tip deflection {peak}");
    // Bounded after the spin-up: the deflection settles to small oscillations.
    let tail = &w[w.len() * 4 / 5..];
    assert!(max_abs(tail) < 0.1, "late deflection {}", max_abs(tail));
    // The energy identity holds with the drive's power to 1e-13 of H (M(0) = 0, so the
    // residual is in J).
    assert!(
        s.max_identity_residual < 1e-13 * s.m_end,
        "{:e} J",
        s.max_identity_residual
    );
}

#[test]
fn the_strict_monitor_passes_on_fig4_nonlinear() {
    let text = std::fs::read_to_string(scenario("fig4_nonlinear.toml")).unwrap();
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(5.0),
        ..Default::default()
    };
    let mut sc = Scenario::parse(&text, "fig4_nonlinear", "f", &ov).unwrap();
    sc.config.strict_lyapunov = true;
    let mut sim = sc.simulation().unwrap();
    let s = sim.run(&mut []).unwrap();
    assert_eq!(s.status, Status::Complete, "{:?}", s.status);
    assert_eq!(s.violations, 0);
    assert!(s.max_increase <= 0.0, "M rose by {:e}", s.max_increase);
    // Relative to M(0): a tenth of the strict monitor's 1e-12, at Newton's 1e-14.
    assert!(
        s.max_identity_residual < 1e-13,
        "{:e}",
        s.max_identity_residual
    );
}

struct Keep(Vec<Checkpoint>);

impl slewlab::sim::Observer for Keep {
    fn observe_init(
        &mut self,
        _: &slewlab::sim::RunInfo,
        _: &slewlab::sim::Snapshot,
    ) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_step(&mut self, _: &slewlab::sim::Snapshot) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_final(&mut self, _: &slewlab::sim::RunSummary) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_checkpoint(&mut self, c: &Checkpoint) -> Result<(), ObserverError> {
        self.0.push(c.clone());
        Ok(())
    }
}

#[test]
fn a_resumed_nonlinear_run_continues_to_the_bit() {
    // The frozen Newton matrix is rebuilt from the checkpoint, so the iterates are the same.
    let p = PlantParams {
        force: Some(slewlab::plant::PointForce { f: -0.01, x_f: 0.6 }),
        ..PlantParams::benchmark()
    };
    let make = || {
        let (plant, ex) = exact(p.clone(), 1e4, 1e-4, 8);
        let mut cfg = SimConfig::new(1e-3, 2.0);
        cfg.checkpoint_every = 700;
        let init = InitialState {
            theta: common::THETA0,
            theta_dot: 0.0,
        };
        Simulation::with_model(plant, Some(ex), Box::new(ConstantGain::paper()), init, cfg).unwrap()
    };
    let (mut a, mut keep, mut ra) = (make(), Keep(vec![]), Recorder::every(1));
    a.run(&mut [&mut keep, &mut ra]).unwrap();
    let (mut b, mut rb) = (make(), Recorder::every(1));
    b.resume(&mut [&mut rb], &keep.0[1]).unwrap();
    // The resumed record starts with the checkpoint's state, whose step-made signals (the
    // mid-step forces, the iterations) the checkpoint does not carry: compare the steps.
    for path in [
        "hub/theta",
        "hub/torque",
        "beam/tip_axial",
        "beam/root_axial_force",
        "lyapunov/M",
        "newton/iterations",
    ] {
        let (x, y) = (ra.signal(path), rb.signal(path));
        let same = x[x.len() - y.len() + 1..] == y[1..];
        assert!(same, "{path} differs after the resume");
    }
    // The point force's extra power is there and is part of the identity.
    assert!(max_abs(ra.signal("lyapunov/force_power")) > 0.0);
    assert_eq!(Mechanics::dofs(a.exact().unwrap()), 4 * 9);
}

#[test]
fn kanes_spinup_diverges_under_the_softening_model() {
    // Centrifugal softening without stiffening: the beam's bending stiffness K - Omega^2 M
    // loses its first mode once Omega passes 3.80 rad/s (t = 8.5 s of the spin-up).
    let sc = load("spinup_kane_softening.toml");
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(100);
    let s = sim.run(&mut [&mut rec]).unwrap();
    let Status::Diverged { time, reason, .. } = &s.status else {
        panic!("expected a divergence, got {:?}", s.status)
    };
    assert!(reason.contains("diverged"), "{reason}");
    // Not before the spin reaches the first bending frequency.
    let omega1 = 1.875_104_f64.powi(2) * (1.4e4 / (1.2 * 1e4_f64)).sqrt();
    let reached = rec
        .signal("hub/theta_dot")
        .iter()
        .position(|&w| w > omega1)
        .map(|i| rec.signal("time")[i])
        .unwrap();
    assert!(
        *time > reached,
        "diverged at {time} s, before Omega = omega1 at {reached} s"
    );
    // Until then it stayed within a tip deflection of the exact model's order.
    let t = rec.signal("time");
    let w = rec.signal("beam/tip_deflection");
    let early = t
        .iter()
        .zip(w)
        .filter(|(t, _)| **t < 6.0)
        .map(|(_, w)| w.abs());
    assert!(early.fold(0.0, f64::max) < 1.0);
}

#[test]
fn kanes_spinup_on_the_linear_model_overshoots_the_exact_peak_by_a_tenth() {
    // Kane et al.: the linear model's peak is about 0.63 m against the exact 0.57 m.
    let peak = |file: &str| {
        let mut sim = load(file).simulation().unwrap();
        let mut rec = Recorder::every(1);
        let s = sim.run(&mut [&mut rec]).unwrap();
        assert_eq!(s.status, Status::Complete);
        // The drive followed the profile: Omega_s (t - T_s / 2) at the end.
        let th = *rec.signal("hub/theta").last().unwrap();
        assert!((th - 6.0 * 12.5).abs() < 1e-6, "theta(20) = {th}");
        rec.signal("beam/tip_deflection")
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    };
    let (lin, ex) = (peak("spinup_kane_linear.toml"), peak("spinup_kane.toml"));
    eprintln!("peaks: linear {lin} m, exact {ex} m, ratio {}", lin / ex);
    assert!((-0.64..-0.62).contains(&lin), "linear peak {lin}");
    assert!((1.08..1.12).contains(&(lin / ex)), "ratio {}", lin / ex);
}

// The published-table check of the spinning beam: `data/reference/spinning_cantilever.toml`.
fn spin_table() -> Vec<(f64, Vec<f64>)> {
    let path = format!(
        "{}/data/reference/spinning_cantilever.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let v: toml::Value = std::fs::read_to_string(path).unwrap().parse().unwrap();
    v["row"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let mu = r["flapwise"].as_array().unwrap();
            (
                r["lambda"].as_float().unwrap(),
                mu.iter().map(|m| m.as_float().unwrap()).collect(),
            )
        })
        .collect()
}

fn kane_with(edits: &[(&str, &str)]) -> Scenario {
    let mut text = std::fs::read_to_string(scenario("spinup_kane.toml")).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    Scenario::parse(&text, "k", "k", &Overrides::default()).unwrap()
}

#[test]
fn spinning_frequencies_match_the_inextensible_table() {
    // Kane's beam made inextensible (EA = 1e10 N): its in-plane bending frequencies about
    // the steady spin are sqrt(mu^2 - lam^2) in units of c = sqrt(EI / (rhoA L^4)), mu the
    // flapwise values of the independent power-series table (Wright et al. 1982). The
    // Coriolis coupling to the stretch lowers mode 1 by about 2 Omega^2 / omega_axial^2,
    // 2e-7 here; the elements' error at N = 32 is below 3e-6.
    let sc = kane_with(&[("EA = 2.8e7", "EA = 1.0e10")]);
    let p = sc.exact_plant().unwrap();
    let c = (1.4e4f64 / (1.2 * 1e4)).sqrt();
    for (lam, mu) in spin_table() {
        let s = slewlab::analysis::spin::spinning_modes(&p, lam * c, 3).unwrap();
        for (k, m) in mu.iter().enumerate() {
            let expect = c * (m * m - lam * lam).sqrt() / (2.0 * std::f64::consts::PI);
            let rel = (s.hz[k] - expect) / expect;
            assert!(rel.abs() < 1e-5, "lambda {lam} mode {}: {rel:e}", k + 1);
        }
        assert!(s.unstable.is_empty());
        // The steady stretch, to leading order: rhoA Omega^2 L^3 / (3 EA).
        let lead = 1.2 * (lam * c).powi(2) * 1e3 / (3.0 * 1e10);
        assert!(
            (s.tip_axial - lead).abs() <= 1e-6 * lead.max(1e-30),
            "{}",
            s.tip_axial
        );
    }
}

#[test]
fn under_the_softening_model_the_spin_lowers_every_frequency_and_then_destabilizes() {
    // K - Omega^2 M: omega^2 = omega_0^2 - Omega^2 for every mode, and past the first
    // bending frequency (3.80 rad/s) a real pair +-sqrt(Omega^2 - omega_1^2).
    let sc = kane_with(&[
        ("model = \"nonlinear\"", "model = \"linear_softening\""),
        ("EA = 2.8e7", ""),
    ]);
    let p = sc.exact_plant().unwrap();
    let at = |w: f64| slewlab::analysis::spin::spinning_modes(&p, w, 3).unwrap();
    let rest = at(0.0);
    let w1 = 2.0 * std::f64::consts::PI * rest.hz[0];
    assert!((w1 - 3.80).abs() < 0.01, "omega_1 = {w1}");
    let spun = at(2.0);
    for k in 0..3 {
        let w0 = 2.0 * std::f64::consts::PI * rest.hz[k];
        let expect = (w0 * w0 - 4.0).sqrt() / (2.0 * std::f64::consts::PI);
        assert!(
            (spun.hz[k] - expect).abs() < 1e-9 * expect,
            "mode {}",
            k + 1
        );
    }
    let past = at(6.0);
    assert_eq!(past.unstable.len(), 1, "{:?}", past.unstable);
    assert!((past.unstable[0] - (36.0 - w1 * w1).sqrt()).abs() < 1e-8);
}

#[test]
fn spinning_frequencies_match_the_issues_cases() {
    // Issue 17's points: Kane's beam at Omega = 2, 4, 6 rad/s (EA = 1e10 N) and the
    // benchmark plant (hub radius 0.1 m, EA = 1e8 N) at 1 rad/s, against the independent
    // power series of `data/reference/spinning_cantilever.toml`, to 1e-5.
    let path = format!(
        "{}/data/reference/spinning_cantilever.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let v: toml::Value = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let cases = v["case"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    let kane = kane_with(&[("EA = 2.8e7", "EA = 1.0e10")]);
    let bench = Scenario::parse(
        &std::fs::read_to_string(scenario("fig4_nonlinear.toml"))
            .unwrap()
            .replace("EA = 1.0e4", "EA = 1.0e8"),
        "b",
        "b",
        &Overrides::default(),
    )
    .unwrap();
    for c in cases {
        let sc = match c["beam"].as_str().unwrap() {
            "kane" => &kane,
            _ => &bench,
        };
        let p = sc.exact_plant().unwrap();
        let omega = c["omega"].as_float().unwrap();
        let lam = c["lambda"].as_float().unwrap();
        let unit = (p.params.ei / (p.params.rho_a * p.params.l.powi(4))).sqrt();
        let s = slewlab::analysis::spin::spinning_modes(&p, omega, 3).unwrap();
        for (k, m) in c["flapwise"].as_array().unwrap().iter().enumerate() {
            let m = m.as_float().unwrap();
            let expect = unit * (m * m - lam * lam).sqrt() / (2.0 * std::f64::consts::PI);
            let rel = (s.hz[k] - expect) / expect;
            eprintln!("{} at {omega} rad/s, mode {}: {rel:e}", c["beam"], k + 1);
            assert!(
                rel.abs() < 1e-5,
                "{} at {omega} rad/s mode {}: {rel:e}",
                c["beam"],
                k + 1
            );
        }
    }
}

// A reference table of `scripts/ritz_reference.py`: its rows' times and one column, with
// the table's own error bound (the difference between its two resolutions).
fn ritz_table(file: &str, column: &str) -> (Vec<(f64, f64)>, f64) {
    let path = format!("{}/data/reference/{file}", env!("CARGO_MANIFEST_DIR"));
    let v: toml::Value = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let rows = v["row"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["t"].as_float().unwrap(), r[column].as_float().unwrap()))
        .collect();
    (rows, v["self_difference"][column].as_float().unwrap())
}

// The largest distance between a run's signal and a table, at the table's times.
fn distance_from(rec: &Recorder, signal: &str, rows: &[(f64, f64)], dt: f64) -> f64 {
    let (t, x) = (rec.signal("time"), rec.signal(signal));
    rows.iter()
        .map(|&(tr, xr)| {
            let i = (tr / dt).round() as usize;
            assert!((t[i] - tr).abs() < 1e-9, "no sample at {tr} s");
            (x[i] - xr).abs()
        })
        .fold(0.0, f64::max)
}

// The largest distance of a scenario's run at time step `dt` from a Ritz table's column.
fn ritz_distance(file: &str, signal: &str, rows: &[(f64, f64)], dt: f64) -> f64 {
    let o = Overrides {
        dt: Some(dt),
        ..Overrides::default()
    };
    let text = std::fs::read_to_string(scenario(file)).unwrap();
    let mut sim = Scenario::parse(&text, file, file, &o)
        .unwrap()
        .simulation()
        .unwrap();
    let mut rec = Recorder::every(1);
    assert_eq!(sim.run(&mut [&mut rec]).unwrap().status, Status::Complete);
    distance_from(&rec, signal, rows, dt)
}

#[test]
fn kanes_spinup_matches_the_independent_ritz_solution() {
    // Issue 17: N = 32, dt = 1 ms against a spectral Ritz model in strain coordinates
    // (scripts/ritz_reference.py), to 0.2 % of the peak tip deflection over 0-20 s. The
    // distance is slewlab's own time error: doubling dt multiplies it by 4 (measured 4.16),
    // so the table resolves well below it.
    let (rows, own) = ritz_table("spinup_kane_ritz.toml", "tip_deflection");
    let peak = rows.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    assert!(own < 1e-8 * peak, "the table's own error {own:e}");
    let at = |dt| ritz_distance("spinup_kane.toml", "beam/tip_deflection", &rows, dt);
    let (d1, d2) = (at(1e-3), at(2e-3));
    eprintln!(
        "Kane: largest distance {d1:.3e} m ({:.3e} of the peak {peak} m); at 2 ms {d2:.3e}",
        d1 / peak
    );
    assert!(d1 < 2e-3 * peak, "{d1:e} m against the peak {peak} m");
    let order = (d2 / d1).log2();
    assert!((1.8..2.2).contains(&order), "observed order {order}");
}

#[test]
fn fig4_nonlinear_matches_the_independent_ritz_solution() {
    // Issue 17: N = 64, dt = 1 ms against the Ritz model closed by Eq. 71 through the rate
    // of the beam's angular momentum, to 1e-5 rad in theta over 30 s. The table's own bound
    // (its 7-function level against its 9-function one) is 1.1e-7 rad; the distance halves
    // twice with dt (measured 4.02), so it is slewlab's time error, not the table's.
    let (rows, own) = ritz_table("fig4_nonlinear_ritz.toml", "theta");
    assert!(own < 1e-6, "the table's own error {own:e}");
    let at = |dt| ritz_distance("fig4_nonlinear.toml", "hub/theta", &rows, dt);
    let (d1, d2) = (at(1e-3), at(2e-3));
    eprintln!("fig4_nonlinear: largest distance in theta {d1:.3e} rad; at 2 ms {d2:.3e}");
    assert!(d1 < 1e-5, "{d1:e} rad");
    let order = (d2 / d1).log2();
    assert!((1.8..2.2).contains(&order), "observed order {order}");
}
