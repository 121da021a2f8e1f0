//! A rigid tip body (mass, rotary inertia, offset) on the geometrically exact beam (issue
//! 28): conservation with its constraints, the constraints themselves, the linear model's
//! tip body as its small-amplitude limit, and bit-exact resumes.

mod common;

use common::{max_abs, max_diff};
use slewlab::control::{ConstantGain, OpenLoop, TorqueTable};
use slewlab::plant::{ExactPlant, Plant, PlantParams};
use slewlab::sim::record::Recorder;
use slewlab::sim::{Checkpoint, InitialState, ObserverError, SimConfig, Simulation, Status};
use slewlab::solvers::hermite::Mesh;

/// The benchmark beam with antenna_boom's dish: 0.1 kg, 2e-3 kg m^2, 0.1 m beyond the tip.
fn with_dish(mut p: PlantParams) -> PlantParams {
    (p.tip_mass, p.tip_inertia, p.tip_offset) = (0.1, 2e-3, 0.1);
    p
}

fn exact(params: PlantParams, ea: f64, eta_axial: f64, n: usize) -> (Plant, ExactPlant) {
    let mesh = Mesh::uniform(params.l0, params.l, n);
    (
        Plant::new(params.clone(), n),
        ExactPlant::new(params, ea, eta_axial, mesh),
    )
}

fn free() -> Box<OpenLoop> {
    Box::new(OpenLoop {
        torque: TorqueTable {
            t: vec![],
            tau: vec![],
        },
    })
}

/// Keeps every checkpoint.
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

// No damping, no torque, spinning at 2 rad/s from the undeformed shape with a soft axial
// stiffness: the beam stretches and bends, and the dish turns with the tip. Energy and
// angular momentum stay what they were to the Newton tolerance, each step's change far
// below the strict monitor's 1e-12 M(0); the director stays the unit tangent.
#[test]
fn a_spinning_beam_with_a_dish_conserves_energy_and_angular_momentum() {
    let mut p = with_dish(PlantParams::benchmark());
    p.eta = 0.0;
    let (plant, ex) = exact(p, 50.0, 0.0, 8);
    let init = InitialState {
        theta: 0.0,
        theta_dot: 2.0,
    };
    let mut cfg = SimConfig::new(1e-3, 10.0);
    cfg.checkpoint_every = 2500;
    let mut sim = Simulation::with_model(plant, Some(ex), free(), init, cfg).unwrap();
    let (mut rec, mut keep) = (Recorder::every(1), Keep(vec![]));
    let s = sim.run(&mut [&mut rec, &mut keep]).unwrap();
    assert_eq!(s.status, Status::Complete);
    let h = rec.signal("lyapunov/M");
    let l = rec.signal("diagnostics/angular_momentum");
    let (h0, l0) = (h[0], l[0]);
    let step = h.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs()));
    assert!(
        step < 1e-13 * h0,
        "largest step change {step:e} of H = {h0:e}"
    );
    let drift = max_abs(&h.iter().map(|v| v - h0).collect::<Vec<_>>()) / h0;
    let ldrift = max_abs(&l.iter().map(|v| v - l0).collect::<Vec<_>>()) / l0.abs();
    eprintln!("energy drift {drift:e}, angular momentum drift {ldrift:e}");
    assert!(drift < 1e-10, "energy drift {drift:e}");
    assert!(ldrift < 1e-10, "angular momentum drift {ldrift:e}");
    assert!(max_abs(rec.signal("beam/tip_deflection")) > 1e-4);
    // The constraints at every checkpoint: |d| = 1 and d along r'_L, to the Newton
    // tolerance; and the dish has turned with the tip (d_y = w'_L / |r'_L| is not zero).
    let ex = sim.exact().unwrap();
    let t = ex.tips[0];
    assert_eq!(keep.0.len(), 4);
    let mut turned = 0.0f64;
    for c in &keep.0 {
        let q = c.get("q").unwrap();
        let g = t.constraints(q);
        assert!(
            g[0].abs() < 1e-12 && g[1].abs() < 1e-12,
            "constraints {g:?} at step {}",
            c.step
        );
        turned = turned.max(q[t.at + 3].abs());
    }
    assert!(turned > 1e-4, "the dish turned by {turned:e} only");
}

// theta(t) of fig4 with the dish, the initial angle scaled by `s`, on both models.
fn fig4_pair(s: f64) -> (Vec<f64>, Vec<f64>) {
    let p = with_dish(PlantParams::benchmark());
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

// The linear model's tip body (tested against its closed-form frequency equation) is this
// one's linearization: the relative difference is O(theta0^2), so halving theta0 divides it
// by 4. A director without inertia, or an offset left out, would leave a difference of
// first order (the dish's 2e-3 kg m^2 and 1e-3 kg m^2 of m e^2 are a third of the beam's
// own tip inertia), which no amplitude removes.
#[test]
fn at_small_amplitude_the_dish_is_the_linear_models() {
    let rel = |s: f64| {
        let (a, b) = fig4_pair(s);
        max_diff(&a, &b) / max_abs(&b)
    };
    let (r1, r2) = (rel(0.02), rel(0.01));
    eprintln!("relative differences {r1:e}, {r2:e}");
    assert!(
        r1 < 1e-6,
        "relative difference {r1:e} at theta0 = 0.02 theta_fig4"
    );
    let ratio = r1 / r2;
    assert!(
        (3.6..4.4).contains(&ratio),
        "ratio {ratio} ({r1:e} / {r2:e})"
    );
}

// The multipliers' guess is the last step's, and the checkpoint carries it: a resumed run
// takes the same iterates.
#[test]
fn a_resumed_run_with_a_dish_continues_to_the_bit() {
    let p = with_dish(PlantParams::benchmark());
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
    for path in ["hub/theta", "hub/torque", "lyapunov/M", "newton/iterations"] {
        let (x, y) = (ra.signal(path), rb.signal(path));
        assert!(
            x[x.len() - y.len() + 1..] == y[1..],
            "{path} differs after the resume"
        );
    }
}

// A dish on beam 2 of spacecraft_free (free hub, two geometrically exact beams): its
// director's coupling to the tip enters the translation's mass B = M E, so the beams' own
// energies and the translation's still add up to H_beam, and the identity holds in strict
// mode.
#[test]
fn a_dish_on_a_free_hubs_second_beam_keeps_the_identity_and_the_energy_split() {
    use slewlab::scenario::{Overrides, Scenario};
    let text = std::fs::read_to_string(common::scenario("spacecraft_free.toml")).unwrap();
    let at = text.match_indices("[[beam]]").nth(1).unwrap().0;
    let (head, tail) = text.split_at(at);
    let tail = tail.replacen(
        "grading = 0.25",
        "grading = 0.25\ntip_mass = 0.05\ntip_inertia = 1e-3\ntip_offset = 0.05",
        1,
    );
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(3.0),
        ..Default::default()
    };
    let mut sc = Scenario::parse(&format!("{head}{tail}"), "t", "t", &ov).unwrap();
    sc.config.strict_lyapunov = true;
    let mut sim = sc.simulation().unwrap();
    assert_eq!(sim.exact().unwrap().tips.len(), 1);
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec]).unwrap();
    assert_eq!(s.status, Status::Complete);
    assert_eq!(s.violations, 0);
    assert!(
        s.max_identity_residual <= s.tolerance,
        "{:e}",
        s.max_identity_residual
    );
    let hb = rec.signal("lyapunov/H_beam");
    let parts: Vec<f64> = (0..rec.len())
        .map(|k| {
            rec.signal("beam/1/H_beam")[k]
                + rec.signal("beam/2/H_beam")[k]
                + rec.signal("lyapunov/H_translation")[k]
        })
        .collect();
    let d = max_diff(hb, &parts);
    assert!(d < 1e-13 * max_abs(hb), "energy split off by {d:e}");
    assert!(max_abs(rec.signal("hub/x")) > 1e-3, "the hub stayed put");
}
