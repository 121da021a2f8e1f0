//! The three plant models on one scenario (`slewlab compare-models`): the linear hybrid
//! model, the geometrically exact beam and the linearization that keeps the centrifugal
//! softening without the stiffening. Each runs the scenario's law, mesh and step; the
//! differences from the geometrically exact model are the linear models' modelling error.
//!
//! For a free hub it also measures how that error scales with the amplitude. The system is
//! odd under reflection (theta, w -> -theta, -w), so the models differ in theta, w, T and
//! tau at third order: halving theta(0) divides those differences by about 8, and the even
//! quantities (the stretch u(L), the axial force) by about 4.

use super::AnalysisError;
use crate::scenario::{PlantModel, Scenario};
use crate::sim::record::Recorder;
use crate::sim::Status;

/// The signals compared, `(name, path, units)`.
pub const SIGNALS: [(&str, &str, &str); 4] = [
    ("theta", "hub/theta", "rad"),
    ("tau", "hub/torque", "N m"),
    ("M0", "beam/root_moment", "N m"),
    ("tip", "beam/tip_deflection", "m"),
];

/// One model's run.
#[derive(Debug, Clone)]
pub struct ModelRun {
    pub model: PlantModel,
    /// `complete`, or why it stopped (a divergence).
    pub status: String,
    /// The recorded `time` and [`SIGNALS`], to where the run got (the linear model's
    /// torque and root moment averaged over each step; see [`compare_models`]).
    pub time: Vec<f64>,
    pub signals: Vec<Vec<f64>>,
}

/// A model's largest differences from the geometrically exact one, per signal, over the
/// time both reached.
#[derive(Debug, Clone)]
pub struct Difference {
    pub model: PlantModel,
    pub max_abs: [f64; 4],
    /// Until when both ran (s).
    pub until: f64,
}

/// The amplitude study: at `theta(0) / 2^k`, the linear model's largest differences from
/// the exact one in [`SIGNALS`], and the exact model's largest tip stretch.
#[derive(Debug, Clone)]
pub struct Scaling {
    pub theta0: Vec<f64>,
    pub max_abs: Vec<[f64; 4]>,
    pub tip_axial: Vec<f64>,
}

/// What [`compare_models`] gives.
#[derive(Debug, Clone)]
pub struct ModelComparison {
    pub runs: Vec<ModelRun>,
    pub differences: Vec<Difference>,
    pub scaling: Option<Scaling>,
}

fn with_model(sc: &Scenario, model: PlantModel) -> Scenario {
    let mut s = sc.clone();
    s.model = model;
    s
}

// Runs `sc`, recording every step: the linear model's torque and root moment, which its
// steps give at the step ends, are then averaged over each step, to sit at the instants of
// the exact stepper's mid-step values (a half step apart, they would differ by dt/2 tau',
// which is linear in the amplitude and would hide the models' cubic difference).
fn run(sc: &Scenario) -> Result<(ModelRun, Recorder), AnalysisError> {
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec])?;
    let status = match &s.status {
        Status::Complete => "complete".to_string(),
        Status::Diverged { time, reason, .. } => format!("diverged at t = {time:.4} s: {reason}"),
        other => format!("{other:?}"),
    };
    let mut signals: Vec<Vec<f64>> = SIGNALS
        .iter()
        .map(|(_, path, _)| rec.signal(path).to_vec())
        .collect();
    if sc.model == PlantModel::Linear {
        for x in &mut signals[1..3] {
            for i in (1..x.len()).rev() {
                x[i] = 0.5 * (x[i - 1] + x[i]);
            }
        }
    }
    Ok((
        ModelRun {
            model: sc.model,
            status,
            time: rec.signal("time").to_vec(),
            signals,
        },
        rec,
    ))
}

fn max_diff(a: &ModelRun, b: &ModelRun) -> ([f64; 4], f64) {
    let n = a.time.len().min(b.time.len());
    let mut out = [0.0; 4];
    for (k, o) in out.iter_mut().enumerate() {
        *o = (0..n).fold(0.0f64, |m, i| {
            m.max((a.signals[k][i] - b.signals[k][i]).abs())
        });
    }
    (out, if n > 0 { a.time[n - 1] } else { 0.0 })
}

/// Runs the scenario under the three models and, for a free hub, the amplitude study over
/// `levels` halvings of `theta(0)`; the differences are taken at every step, and the traces
/// kept at every `every`-th. The scenario must be the geometrically exact one (its `EA`
/// defines that model).
pub fn compare_models(
    sc: &Scenario,
    every: u64,
    levels: usize,
) -> Result<ModelComparison, AnalysisError> {
    let PlantModel::Nonlinear { .. } = sc.model else {
        return Err(AnalysisError::Input(format!(
            "{}: `plant.model` = \"{}\": compare-models takes the geometrically exact scenario \
             (plant.model = \"nonlinear\" with its EA) and runs the other models from it",
            sc.name,
            sc.model.name()
        )));
    };
    let mut sc = sc.clone();
    sc.config.strict_lyapunov = false;
    let (exact, _) = run(&sc)?;
    let mut runs = vec![exact];
    // The softening model carries a point tip mass only (its `u` and `u'` are held): with a
    // tip body (rotary inertia or offset) it is left out, and the comparison is the linear
    // model's alone.
    let body = std::iter::once(&sc.plant)
        .chain(sc.more.iter().map(|b| &b.params))
        .any(|p| p.tip_inertia != 0.0 || p.tip_offset != 0.0);
    let others: &[PlantModel] = if body {
        &[PlantModel::Linear]
    } else {
        &[PlantModel::Linear, PlantModel::Softening]
    };
    for &m in others {
        runs.push(run(&with_model(&sc, m))?.0);
    }
    let differences = runs[1..]
        .iter()
        .map(|r| {
            let (max_abs, until) = max_diff(r, &runs[0]);
            Difference {
                model: r.model,
                max_abs,
                until,
            }
        })
        .collect();
    let free_hub = sc.law.controller().hub_motion().is_none();
    let scaling = if free_hub && levels > 0 && sc.initial.theta != 0.0 {
        let mut s = Scaling {
            theta0: vec![],
            max_abs: vec![],
            tip_axial: vec![],
        };
        for k in 0..levels {
            let mut v = sc.clone();
            v.initial.theta = sc.initial.theta / f64::powi(2.0, k as i32);
            let (ex, rec) = run(&v)?;
            let (lin, _) = run(&with_model(&v, PlantModel::Linear))?;
            s.theta0.push(v.initial.theta);
            s.max_abs.push(max_diff(&lin, &ex).0);
            s.tip_axial.push(
                rec.signal("beam/tip_axial")
                    .iter()
                    .fold(0.0f64, |m, u| m.max(u.abs())),
            );
        }
        Some(s)
    } else {
        None
    };
    let every = every.max(1) as usize;
    for r in &mut runs {
        r.time = r.time.iter().step_by(every).copied().collect();
        for x in &mut r.signals {
            *x = x.iter().step_by(every).copied().collect();
        }
    }
    Ok(ModelComparison {
        runs,
        differences,
        scaling,
    })
}
