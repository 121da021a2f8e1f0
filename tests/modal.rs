//! The truncated exact-modes model (the paper's) against the converged FE model.

use slewlab::analysis::modal::{vehicle_modes_exact, ModalModel};
use slewlab::analysis::modes::vehicle_modes;
use slewlab::control::Controller;
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;

fn scenario(edits: &[(&str, &str)]) -> Scenario {
    let path = format!("{}/data/scenarios/fig4_pd.toml", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (a, b) in edits {
        text = text.replace(a, b);
    }
    let ov = Overrides {
        elements: Some(128),
        t_end: Some(3.0),
        ..Default::default()
    };
    Scenario::parse(&text, &path, "fig4", &ov).unwrap()
}

fn errors(sc: &Scenario, counts: &[usize]) -> Vec<(f64, f64)> {
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(1);
    sim.run(&mut [&mut rec]).unwrap();
    let guesses: Vec<f64> = vehicle_modes(&sc.plant())
        .unwrap()
        .iter()
        .map(|m| m.hz)
        .collect();
    let modes = vehicle_modes_exact(&sc.plant, &guesses, 8).unwrap();
    counts
        .iter()
        .map(|&n| {
            let model = ModalModel::new(&sc.plant, modes[..=n].to_vec()).unwrap();
            let mut law: Box<dyn Controller> = sc.law.controller();
            let tr = model.run(
                law.as_mut(),
                sc.initial.theta,
                0.0,
                sc.config.dt,
                sc.config.steps(),
                1,
            );
            let d = |a: &[f64], b: &[f64]| {
                a.iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            };
            (
                d(&tr.theta, rec.signal("hub/theta")),
                d(&tr.tau, rec.signal("hub/torque")),
            )
        })
        .collect()
}

#[test]
fn without_the_root_force_loop_a_few_modes_reproduce_the_fe_response() {
    // a = b: the law feeds back theta and thetadot only; modal truncation then converges fast.
    let e = errors(&scenario(&[("b = 21.0", "b = 1.0")]), &[1, 2, 4, 8]);
    for w in e.windows(2) {
        assert!(w[1].0 < w[0].0, "theta errors must fall with modes: {e:?}");
    }
    assert!(e[3].0 < 1e-7, "8 modes: theta error {:e} rad", e[3].0);
}

#[test]
fn the_papers_four_mode_model_misses_the_root_force_loop() {
    // Eq. 71 with b = 21 feeds back T = l0 S0 - M0 from the modal sum: the 4-mode model's
    // torque is off by percent, its angle by 1e-3 rad (FE: 1e-9 at N = 64).
    let e = errors(&scenario(&[]), &[4, 8]);
    assert!(e[0].0 > 1e-4 && e[0].0 < 1e-1, "{e:?}");
    assert!(e[1].0 < e[0].0 && e[1].1 < e[0].1, "{e:?}");
}
