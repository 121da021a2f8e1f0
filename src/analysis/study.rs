//! Convergence studies: one scenario at several meshes or time steps. Each level runs on
//! its own ([`Levels::run`]: in parallel, or in shards by the CLI's study driver), and the
//! study is made from their signals ([`Levels::finish`]).
//!
//! The floor comes first: it is where the differences between consecutive levels stop
//! falling at the order they had (they fall at less than half the best order seen so far,
//! or less than 0.5), and it is reported, not hidden. For every signal the reference is then the Richardson extrapolation of the two
//! finest levels before the floor (all levels without one),
//! `R = f_k + (f_k - f_{k-1}) / (r^p - 1)`, with `p` the order observed in the differences
//! of the three finest of them. Without an order in `[0.5, 8]` the finest of them is the
//! reference, and the study says so. Errors are maxima over the saved times relative to the
//! reference's peak, so levels beyond the floor show their round-off.

use super::AnalysisError;
use crate::scenario::{Overrides, Scenario};
use crate::sim::record::Recorder;
use crate::sim::{Observer, SimError};
use std::time::Instant;

/// What is refined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyKind {
    Mesh,
    Dt,
}

impl StudyKind {
    pub fn name(&self) -> &'static str {
        match self {
            StudyKind::Mesh => "mesh",
            StudyKind::Dt => "dt",
        }
    }
}

/// The signals a study reports: (name, recorded path, units).
pub const STUDY_SIGNALS: [(&str, &str, &str); 6] = [
    ("theta", "hub/theta", "rad"),
    ("theta_dot", "hub/theta_dot", "rad/s"),
    ("M0", "beam/root_moment", "N m"),
    ("S0", "beam/root_shear", "N"),
    ("tau", "hub/torque", "N m"),
    ("M", "lyapunov/M", "J"),
];

/// One level's cost.
#[derive(Debug, Clone)]
pub struct LevelCost {
    pub elements: usize,
    pub dt: f64,
    pub steps: u64,
    pub wall_seconds: f64,
}

impl LevelCost {
    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.wall_seconds.max(1e-12)
    }
}

/// A signal's convergence record.
#[derive(Debug, Clone)]
pub struct SignalStudy {
    pub name: &'static str,
    /// Error against the reference, per level, relative to the reference's peak.
    pub errors: Vec<f64>,
    /// Observed order between level i-1 and i (NaN at level 0).
    pub orders: Vec<f64>,
    /// `max |f_i - f_{i-1}|` relative to peak (NaN at level 0).
    pub differences: Vec<f64>,
    /// How the reference was formed.
    pub reference: String,
    /// Index of the level where the differences stop falling, if they do.
    pub floor: Option<usize>,
}

/// A finished study.
#[derive(Debug, Clone)]
pub struct Study {
    pub kind: StudyKind,
    pub scenario: String,
    pub levels: Vec<LevelCost>,
    pub signals: Vec<SignalStudy>,
    pub t_end: f64,
}

/// The refinement ratio from level `i - 1` to `i` (> 1).
fn ratio(kind: StudyKind, levels: &[LevelCost], i: usize) -> f64 {
    match kind {
        StudyKind::Mesh => levels[i].elements as f64 / levels[i - 1].elements as f64,
        StudyKind::Dt => levels[i - 1].dt / levels[i].dt,
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// A study's levels, parsed and checked, before any is run: each level runs on its own
/// ([`Levels::run`]), in any process, and [`Levels::finish`] makes the study from their
/// signals alone, so a study run in shards is the study run whole.
pub struct Levels {
    pub kind: StudyKind,
    pub scenarios: Vec<Scenario>,
    /// Every `strides[i]`-th step of level `i` is a common sample time (every step of the
    /// coarsest dt).
    pub strides: Vec<u64>,
}

/// One level's recorded signals ([`STUDY_SIGNALS`], at the common sample times) and cost.
#[derive(Debug, Clone)]
pub struct LevelRun {
    pub signals: Vec<Vec<f64>>,
    pub cost: LevelCost,
}

impl Levels {
    /// Parses the levels. `values` are element counts (mesh) or time steps (dt), in
    /// refinement order; the scenario text is parsed once per level with that override.
    pub fn new(
        text: &str,
        source: &str,
        name: &str,
        kind: StudyKind,
        values: &[f64],
        base: &Overrides,
    ) -> Result<Self, AnalysisError> {
        if values.len() < 2 {
            return Err(AnalysisError::Input(format!(
                "a {} study needs at least 2 levels, got {}",
                kind.name(),
                values.len()
            )));
        }
        let refines = values.windows(2).all(|w| match kind {
            StudyKind::Mesh => w[1] > w[0],
            StudyKind::Dt => w[1] < w[0],
        });
        if !refines {
            return Err(AnalysisError::Input(format!(
                "the levels {values:?} must refine strictly ({})",
                match kind {
                    StudyKind::Mesh => "increasing element counts",
                    StudyKind::Dt => "decreasing time steps",
                }
            )));
        }
        let scenarios: Vec<Scenario> = values
            .iter()
            .map(|&v| {
                let mut ov = base.clone();
                match kind {
                    StudyKind::Mesh => ov.elements = Some(v as i64),
                    StudyKind::Dt => ov.dt = Some(v),
                }
                Scenario::parse(text, source, name, &ov)
            })
            .collect::<Result<_, _>>()?;
        let coarse_dt = scenarios.iter().map(|s| s.config.dt).fold(0.0, f64::max);
        let strides: Vec<u64> = scenarios
            .iter()
            .map(|s| (coarse_dt / s.config.dt).round() as u64)
            .collect();
        for (s, k) in scenarios.iter().zip(&strides) {
            let err = (*k as f64 * s.config.dt - coarse_dt).abs();
            if err > 1e-9 * coarse_dt {
                return Err(AnalysisError::Input(format!(
                    "time step {} does not divide the coarsest step {coarse_dt}: the levels must share their sample times",
                    s.config.dt
                )));
            }
        }
        Ok(Self {
            kind,
            scenarios,
            strides,
        })
    }

    /// Runs level `i`, with `extra` observing it (a progress bar).
    pub fn run(&self, i: usize, extra: &mut dyn Observer) -> Result<LevelRun, SimError> {
        let sc = &self.scenarios[i];
        let start = Instant::now();
        let mut sim = sc.simulation()?;
        let mut rec = Recorder::every(self.strides[i]);
        let s = sim.run(&mut [&mut rec, extra])?;
        Ok(LevelRun {
            signals: STUDY_SIGNALS
                .iter()
                .map(|(_, path, _)| rec.signal(path).to_vec())
                .collect(),
            cost: LevelCost {
                elements: sc.elements,
                dt: sc.config.dt,
                steps: s.steps,
                wall_seconds: start.elapsed().as_secs_f64(),
            },
        })
    }

    /// The study from every level's run, in level order.
    pub fn finish(&self, runs: Vec<LevelRun>) -> Study {
        let len = runs
            .iter()
            .flat_map(|r| r.signals.iter().map(|s| s.len()))
            .min()
            .unwrap_or(0);
        let levels: Vec<LevelCost> = runs.iter().map(|r| r.cost.clone()).collect();
        let signals = STUDY_SIGNALS
            .iter()
            .enumerate()
            .map(|(k, (sig, _, _))| {
                let f: Vec<&[f64]> = runs.iter().map(|r| &r.signals[k][..len]).collect();
                analyse(sig, &f, self.kind, &levels)
            })
            .collect();
        Study {
            kind: self.kind,
            scenario: self.scenarios[0].name.clone(),
            levels,
            signals,
            t_end: self.scenarios[0].config.t_end,
        }
    }
}

fn analyse(name: &'static str, f: &[&[f64]], kind: StudyKind, levels: &[LevelCost]) -> SignalStudy {
    let nl = f.len();
    let l = nl - 1;
    let peak = f[l]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let mut differences = vec![f64::NAN; nl];
    for i in 1..nl {
        differences[i] = max_abs_diff(f[i], f[i - 1]) / peak;
    }
    // The floor: the first refinement whose differences fall at an order below half the best
    // order seen so far (and below 0.5 at least). Levels past it carry round-off more than
    // discretization error.
    let mut floor = None;
    let mut best = 0.0f64;
    for i in 2..nl {
        let p = (differences[i - 1] / differences[i]).ln() / ratio(kind, levels, i).ln();
        if !(p >= 0.5f64.max(0.5 * best)) {
            floor = Some(i - 1);
            break;
        }
        best = best.max(p);
    }
    // Richardson from the two finest levels before the floor, with the order of the three
    // finest of them.
    let top = floor.unwrap_or(l);
    let (reference_vals, reference) = {
        let p = if top >= 2 {
            (differences[top - 1] / differences[top]).ln() / ratio(kind, levels, top - 1).ln()
        } else {
            f64::NAN
        };
        let which = if floor.is_some() {
            format!(
                "levels {} and {}, the finest before the floor",
                top - 1,
                top
            )
        } else {
            "the two finest levels".to_string()
        };
        if p.is_finite() && (0.5..=8.0).contains(&p) {
            let c = 1.0 / (ratio(kind, levels, top).powf(p) - 1.0);
            (
                f[top]
                    .iter()
                    .zip(f[top - 1])
                    .map(|(a, b)| a + (a - b) * c)
                    .collect::<Vec<f64>>(),
                format!("Richardson extrapolation of {which} with the observed order p = {p:.2}"),
            )
        } else {
            (
                f[top].to_vec(),
                format!("level {top} itself (the levels up to it show no order in [0.5, 8]: p = {p:.2})"),
            )
        }
    };
    let errors: Vec<f64> = f
        .iter()
        .map(|fi| max_abs_diff(fi, &reference_vals) / peak)
        .collect();
    let mut orders = vec![f64::NAN; nl];
    for i in 1..nl {
        orders[i] = (errors[i - 1] / errors[i]).ln() / ratio(kind, levels, i).ln();
    }
    SignalStudy {
        name,
        errors,
        orders,
        differences,
        reference,
        floor,
    }
}

impl Study {
    /// The level's refinement value (elements or dt).
    pub fn value(&self, i: usize) -> f64 {
        match self.kind {
            StudyKind::Mesh => self.levels[i].elements as f64,
            StudyKind::Dt => self.levels[i].dt,
        }
    }

    /// A text table of errors and orders, and the costs.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let head = match self.kind {
            StudyKind::Mesh => "elements",
            StudyKind::Dt => "dt (s)",
        };
        out.push_str(&format!(
            "{} study of {} to t = {} s; errors are max over time relative to the reference's peak\n",
            self.kind.name(),
            self.scenario,
            self.t_end
        ));
        out.push_str(&format!("{head:>10}"));
        for s in &self.signals {
            out.push_str(&format!(" {:>10} {:>5}", s.name, "order"));
        }
        out.push_str(&format!(" {:>9} {:>10}\n", "wall (s)", "steps/s"));
        for i in 0..self.levels.len() {
            out.push_str(&format!("{:>10}", format!("{}", self.value(i))));
            for s in &self.signals {
                let o = if s.orders[i].is_finite() {
                    format!("{:.2}", s.orders[i])
                } else {
                    "-".into()
                };
                out.push_str(&format!(" {:>10.3e} {o:>5}", s.errors[i]));
            }
            let c = &self.levels[i];
            out.push_str(&format!(
                " {:>9.3} {:>10.0}\n",
                c.wall_seconds,
                c.steps_per_second()
            ));
        }
        for s in &self.signals {
            out.push_str(&format!("{}: reference = {}", s.name, s.reference));
            match s.floor {
                Some(i) => out.push_str(&format!(
                    "; the differences stop falling after {} = {} at {:.2e} of peak: a floor\n",
                    head,
                    self.value(i),
                    s.differences[i]
                )),
                None => out.push_str("; no floor within these levels\n"),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(ns: &[usize]) -> Vec<LevelCost> {
        ns.iter()
            .map(|&n| LevelCost {
                elements: n,
                dt: 1e-3,
                steps: 1,
                wall_seconds: 1.0,
            })
            .collect()
    }

    #[test]
    fn synthetic_fourth_order_with_a_round_off_floor() {
        // f_N(t) = g(t) + C N^-4 + a round-off-like noise of size 1e-13 N^2.
        let ns = [4, 8, 16, 32, 64, 128, 256, 512];
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let noise =
            |n: usize, k: usize| 1e-13 * (n * n) as f64 * ((k * 7919 + n) % 13) as f64 / 13.0;
        let data: Vec<Vec<f64>> = ns
            .iter()
            .map(|&n| {
                t.iter()
                    .enumerate()
                    .map(|(k, x)| x.sin() + (1.0 + x) * (n as f64).powi(-4) + noise(n, k))
                    .collect()
            })
            .collect();
        let f: Vec<&[f64]> = data.iter().map(|v| v.as_slice()).collect();
        let s = analyse("x", &f, StudyKind::Mesh, &levels(&ns));
        // Fourth order while the discretization error dominates ...
        for i in 1..4 {
            assert!((s.orders[i] - 4.0).abs() < 0.2, "{:?}", s.orders);
        }
        // ... and a floor found where round-off takes over, not hidden.
        let floor = s.floor.expect("a floor");
        assert!(
            (4..=6).contains(&floor),
            "floor at level {floor}: {:?}",
            s.differences
        );
        assert!(s.reference.contains("before the floor"), "{}", s.reference);
    }

    #[test]
    fn a_clean_sequence_has_no_floor_and_is_extrapolated() {
        let ns = [4, 8, 16, 32];
        let data: Vec<Vec<f64>> = ns
            .iter()
            .map(|&n| vec![1.0 + (n as f64).powi(-2), 2.0])
            .collect();
        let f: Vec<&[f64]> = data.iter().map(|v| v.as_slice()).collect();
        let s = analyse("x", &f, StudyKind::Mesh, &levels(&ns));
        assert!(s.floor.is_none());
        // Richardson with p = 2 recovers the limit, so the errors are the N^-2 terms exactly.
        for (i, n) in ns.iter().enumerate() {
            let want = (*n as f64).powi(-2) / 2.0;
            assert!(
                (s.errors[i] - want).abs() < 1e-12,
                "{} vs {want}",
                s.errors[i]
            );
        }
    }
}
