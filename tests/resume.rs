//! A run resumed from a checkpoint repeats the uninterrupted run to the bit, for every
//! integrator. Each scheme hands work from one step to the next (Radau IIA's end pass forms
//! the next step's stage forces, a direct Newmark step's corrector the next step's beam
//! forces), and a resumed step forms that work itself: this checks that both give the same
//! numbers, and that nothing carried over is stale after a restore.

mod common;
use common::*;
use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams};
use slewlab::sim::record::Recorder;
use slewlab::sim::{
    Checkpoint, InitialState, Integrator, Observer, ObserverError, RunInfo, RunSummary, SimConfig,
    Simulation, Snapshot,
};

// Keeps the checkpoint written at step `at`.
struct Grab {
    at: u64,
    got: Option<Checkpoint>,
}

impl Observer for Grab {
    fn observe_init(&mut self, _: &RunInfo, _: &Snapshot) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_step(&mut self, _: &Snapshot) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_final(&mut self, _: &RunSummary) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_checkpoint(&mut self, c: &Checkpoint) -> Result<(), ObserverError> {
        if c.step == self.at {
            self.got = Some(c.clone());
        }
        Ok(())
    }
}

#[test]
fn a_resumed_run_repeats_the_uninterrupted_one() {
    let schemes = integrators();
    // 18 elements: four four-element blocks and a tail of two, both paths of the passes.
    let n = 18;
    let sim = |integrator: Integrator| {
        let mut cfg = SimConfig::new(1e-3, 0.6);
        cfg.integrator = integrator;
        cfg.checkpoint_every = 250;
        let init = InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        };
        Simulation::new(
            Plant::new(PlantParams::benchmark(), n),
            Box::new(ConstantGain::paper()),
            init,
            cfg,
        )
        .expect("simulation set-up")
    };
    for (name, integrator) in schemes {
        let mut full = Recorder::every(1).with_field();
        let mut grab = Grab { at: 250, got: None };
        sim(integrator).run(&mut [&mut full, &mut grab]).unwrap();
        let checkpoint = grab.got.expect("a checkpoint at step 250");
        let mut resumed = Recorder::every(1).with_field();
        sim(integrator)
            .resume(&mut [&mut resumed], &checkpoint)
            .unwrap();
        // The resumed record starts with the restored state, step 250. Its energies come
        // from the separate passes, where the run's came from the corrector's, which sums
        // in four lanes (the last bits differ; the file keeps the run's row): the signals
        // are compared from the first resumed step, the states from the restored one.
        assert_eq!(resumed.len(), full.len() - 250, "{name}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (k, (a, b)) in full.columns.iter().zip(&resumed.columns).enumerate() {
            assert_eq!(bits(&a[251..]), bits(&b[1..]), "{name}: signal {k}");
        }
        for (i, (a, b)) in full.field[250..].iter().zip(&resumed.field).enumerate() {
            assert_eq!(bits(&a.0), bits(&b.0), "{name}: q at step {}", 250 + i);
            assert_eq!(bits(&a.1), bits(&b.1), "{name}: qd at step {}", 250 + i);
        }
        // A checkpoint that moves the clamped root is refused by name, not run.
        let mut bad = checkpoint.clone();
        let qdd = bad.values.iter_mut().find(|(k, _)| k == "qdd").unwrap();
        qdd.1[1] = 1e-3;
        let err = sim(integrator)
            .resume(&mut [&mut Recorder::every(1)], &bad)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`qdd`") && err.contains("clamped DOF 1"),
            "{name}: {err}"
        );
        // Not a test that cannot fail: the beam moves between the checkpoint and the end.
        let (q0, q1) = (&full.field[250].0, &full.field[full.len() - 1].0);
        assert!(max_diff(q0, q1) > 1e-6 * max_abs(q1), "{name}");
    }
}

/// A sampled run (fig6_digital: the observer with a one-sample delay, a quantized angle and
/// noise on T) resumes to the bit, from a checkpoint at a sample (a torque pending, M's jump
/// carried into the next step) and from one between samples.
#[test]
fn a_resumed_sampled_run_repeats_the_uninterrupted_one() {
    use slewlab::scenario::{Overrides, Scenario};
    let path = scenario("fig6_digital.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    for integrator in ["radau", "newmark"] {
        let ov = Overrides {
            elements: Some(8),
            t_end: Some(0.6),
            integrator: Some(integrator.into()),
            ..Default::default()
        };
        let mut sc = Scenario::parse(&text, &path, "fig6_digital", &ov).unwrap();
        sc.config.checkpoint_every = 5;
        for at in [250, 255] {
            let mut full = Recorder::every(1).with_field();
            let mut grab = Grab { at, got: None };
            let s_full = sc
                .simulation()
                .unwrap()
                .run(&mut [&mut full, &mut grab])
                .unwrap();
            let checkpoint = grab.got.expect("a checkpoint");
            let mut resumed = Recorder::every(1).with_field();
            let s_res = sc
                .simulation()
                .unwrap()
                .resume(&mut [&mut resumed], &checkpoint)
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let k = at as usize;
            for (i, (a, b)) in full.columns.iter().zip(&resumed.columns).enumerate() {
                assert_eq!(
                    bits(&a[k + 1..]),
                    bits(&b[1..]),
                    "{integrator} at {at}: signal {i}"
                );
            }
            for (a, b) in full.field[k..].iter().zip(&resumed.field) {
                assert_eq!(bits(&a.0), bits(&b.0), "{integrator} at {at}: q");
            }
            assert_eq!(s_full.sum_of_rises.to_bits(), s_res.sum_of_rises.to_bits());
            assert_eq!(s_full.first_rise_time, s_res.first_rise_time);
            assert_eq!(s_full.max_identity_residual, s_res.max_identity_residual);
        }
    }
}

/// Several beams (issue 28) resume to the bit under the schemes they run with: the
/// checkpoint carries the other beams' root forces, and a checkpoint that moves another
/// beam's clamped root is refused.
#[test]
fn a_resumed_run_of_two_beams_repeats_the_uninterrupted_one() {
    let linear = std::fs::read_to_string(scenario("spacecraft_two_arrays.toml")).unwrap();
    let exact = std::fs::read_to_string(scenario("spacecraft_two_arrays_nonlinear.toml")).unwrap();
    // Beam 2's root `w` in the layout: two DOFs a node in the linear model, four in the
    // geometrically exact one (`u, u', w, w'`).
    for (text, integrator, root_w) in [
        (&linear, "newmark", 2 * 9 + 2 + 1),
        (&linear, "gauss", 2 * 9 + 2 + 1),
        (&linear, "radau", 2 * 9 + 2 + 1),
        (&exact, "newmark", 4 * 10 + 2),
    ] {
        let ov = slewlab::scenario::Overrides {
            elements: Some(9),
            t_end: Some(0.6),
            integrator: Some(integrator.into()),
            ..Default::default()
        };
        let sc = slewlab::scenario::Scenario::parse(text, "t", "t", &ov).unwrap();
        let sim = || {
            let mut s = sc.clone();
            s.config.checkpoint_every = 250;
            s.simulation().unwrap()
        };
        let mut full = Recorder::every(1).with_field();
        let mut grab = Grab { at: 250, got: None };
        sim().run(&mut [&mut full, &mut grab]).unwrap();
        let checkpoint = grab.got.expect("a checkpoint at step 250");
        let mut resumed = Recorder::every(1).with_field();
        sim().resume(&mut [&mut resumed], &checkpoint).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (k, (a, b)) in full.model.iter().zip(&resumed.model).enumerate() {
            assert_eq!(
                bits(&a[251..]),
                bits(&b[1..]),
                "{integrator}: beam signal {k}"
            );
        }
        for (k, (a, b)) in full.columns.iter().zip(&resumed.columns).enumerate() {
            assert_eq!(bits(&a[251..]), bits(&b[1..]), "{integrator}: signal {k}");
        }
        for (a, b) in full.field[250..].iter().zip(&resumed.field) {
            assert_eq!(bits(&a.0), bits(&b.0), "{integrator}: q");
        }
        // Beam 2's root moves in this checkpoint: refused by name.
        let mut bad = checkpoint.clone();
        let q = bad.values.iter_mut().find(|(k, _)| k == "q").unwrap();
        q.1[root_w] = 1e-3;
        let err = sim()
            .resume(&mut [&mut Recorder::every(1)], &bad)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("clamped DOF {root_w}")),
            "{integrator}: {err}"
        );
    }
}
