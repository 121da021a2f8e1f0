//! The paper's truncated exact-modes model against the converged FE model
//! (`slewlab compare-modal`): the maximum errors of theta, thetadot, M0, S0, tau and M for
//! each number of modes kept. With several beams, `M0` and `S0` are beam 1's, and each
//! further beam's are compared too ([`Truncation::more_errors`]).

use super::modal::{check_damping, vehicle_modes_exact_beams, ModalModel, ModalTrace, VehicleMode};
use super::modes::{vehicle_modes_by, Method};
use super::AnalysisError;
use crate::scenario::Scenario;
use crate::sim::record::Recorder;

/// (name, FE signal path, units) of the compared signals.
pub const SIGNALS: [(&str, &str, &str); 6] = [
    ("theta", "hub/theta", "rad"),
    ("theta_dot", "hub/theta_dot", "rad/s"),
    ("M0", "beam/root_moment", "N m"),
    ("S0", "beam/root_shear", "N"),
    ("tau", "hub/torque", "N m"),
    ("M", "lyapunov/M", "J"),
];

/// The closed-form mode shapes cancel terms of size `e^(beta l)`: mode 8 keeps about 1e-6.
pub const MAX_MODES: usize = 8;

/// The maximum over time of `|a - b|`, relative to the peak of `|b|`.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let peak = b
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / peak
}

/// One truncation's run and its errors.
pub struct Truncation {
    /// Flexible modes kept.
    pub modes: usize,
    pub trace: ModalTrace,
    /// [`rel_err`] of each of [`SIGNALS`] against the FE reference.
    pub errors: [f64; 6],
    /// The maximum over time of `|theta_modal - theta_FE|` (rad).
    pub theta_abs: f64,
    /// [`rel_err`] of `M0` and `S0` of beams 2, 3, ... (`beam/<k>/root_moment`,
    /// `beam/<k>/root_shear`).
    pub more_errors: Vec<[f64; 2]>,
}

/// The comparison: the FE reference's record, the exact modes used and each truncation.
pub struct ModalComparison {
    pub reference: Recorder,
    /// The exact vehicle modes, the rigid rotation first.
    pub modes: Vec<VehicleMode>,
    pub truncations: Vec<Truncation>,
}

/// Runs the FE reference of `sc` and the modal model with each of `counts` flexible modes
/// (each from 1 to [`MAX_MODES`]).
pub fn compare_modal(sc: &Scenario, counts: &[usize]) -> Result<ModalComparison, AnalysisError> {
    let more: Vec<_> = sc.more.iter().map(|b| b.params.clone()).collect();
    // Before the FE run, which may take a while.
    check_damping(&sc.plant, &more).map_err(|e| AnalysisError::Input(e.to_string()))?;
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(1);
    sim.run(&mut [&mut rec])?;
    let nmax = counts.iter().copied().max().unwrap_or(1);
    let fe_modes = vehicle_modes_by(&sc.plant(), Method::Auto, nmax + 1, &mut |_| {})?;
    let guesses: Vec<f64> = fe_modes.iter().map(|m| m.hz).collect();
    let modes = vehicle_modes_exact_beams(&sc.plant, &more, &guesses, nmax)
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    let mut truncations = Vec::new();
    for &n in counts {
        let model = ModalModel::with_beams(&sc.plant, &more, modes[..=n].to_vec())
            .map_err(|e| AnalysisError::Input(e.to_string()))?;
        let mut law = sc.law.controller();
        let tr = model.run(
            law.as_mut(),
            sc.initial.theta,
            sc.initial.theta_dot,
            sc.config.dt,
            sc.config.steps(),
            1,
        );
        let modal = [
            &tr.theta,
            &tr.theta_dot,
            &tr.root_moment,
            &tr.root_shear,
            &tr.tau,
            &tr.lyapunov,
        ];
        let errors = std::array::from_fn(|k| rel_err(modal[k], rec.signal(SIGNALS[k].1)));
        let theta_abs = tr
            .theta
            .iter()
            .zip(rec.signal("hub/theta"))
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let more_errors = tr
            .more_roots
            .iter()
            .enumerate()
            .map(|(k, (s0, m0))| {
                [
                    rel_err(m0, rec.signal(&format!("beam/{}/root_moment", k + 2))),
                    rel_err(s0, rec.signal(&format!("beam/{}/root_shear", k + 2))),
                ]
            })
            .collect();
        truncations.push(Truncation {
            modes: n,
            trace: tr,
            errors,
            theta_abs,
            more_errors,
        });
    }
    Ok(ModalComparison {
        reference: rec,
        modes,
        truncations,
    })
}
