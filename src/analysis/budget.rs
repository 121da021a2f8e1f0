//! The error budget of a run (`slewlab run --error-budget`, issue 29): how far the run's
//! theta, tau, S0 and M0 are from what a finer discretization, the other model of the beam
//! and the continuous law give, each the largest difference over the run, compared at every
//! step of the main run (the first steps included: tau's largest error sits there).
//!
//! - **Numerical, time.** A companion on the same mesh with every step halved. With the
//!   scheme's nominal order p, Richardson gives the main run's error as
//!   `|main - half| 2^p / (2^p - 1)`.
//! - **Numerical, space.** A companion with twice the elements on every beam and the same
//!   steps, with Richardson at the FE's nominal order 4. A finer companion is asymptotic where
//!   a coarse run most needs the number; a half mesh is not (at N = 4 to 8 the observed order
//!   is 3.1). Where the error is of lower order (tau's O(h) feedthrough at t = 0+), the
//!   estimate is low by at most the factor 2 (O(h): the true error is twice the difference).
//! - **Model.** The linear model against the geometrically exact one, whichever the run is;
//!   a linear scenario has no EA, and takes `EA = EI (1e4 / 0.045) m^-2` (fig4_nonlinear's
//!   1e4 N on the benchmark beam) and the energy-consistent step. The linear model's tau,
//!   S0 and M0, which its steps give at the step ends, are averaged over each step to sit at
//!   the exact stepper's mid-step instants, as in compare-models. Not for a free hub (the
//!   linear model has none).
//! - **Implementation.** A sampled run (`[implementation]`) against the continuous law.
//!
//! The companions run in parallel (rayon), beside the main run.

use super::AnalysisError;
use crate::scenario::{Overrides, PlantModel, Scenario};
use crate::sim::{Integrator, Observer, ObserverError, RunInfo, RunSummary, Snapshot, Status};
use rayon::prelude::*;

/// The compared signals: `(name, path, units)`.
pub const SIGNALS: [(&str, &str, &str); 4] = [
    ("theta", "hub/theta", "rad"),
    ("tau", "hub/torque", "N m"),
    ("S0", "beam/root_shear", "N"),
    ("M0", "beam/root_moment", "N m"),
];

/// The compared signals of a run at every step, and nothing else: a companion at dt/4 takes
/// four times the main run's steps, which a full record (every signal, the law's states)
/// would hold at many times the size.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    cols: [Vec<f64>; 4],
    get: Vec<fn(&Snapshot) -> f64>,
}

impl Trace {
    pub fn new() -> Self {
        let get = SIGNALS
            .iter()
            .map(|(_, path, _)| {
                crate::sim::SIGNALS
                    .iter()
                    .find(|s| s.path == *path)
                    .expect("a common signal")
                    .get
            })
            .collect();
        Self {
            cols: Default::default(),
            get,
        }
    }

    /// The values of the compared signal at `path` ([`SIGNALS`]), a row a step.
    pub fn signal(&self, path: &str) -> &[f64] {
        let k = SIGNALS
            .iter()
            .position(|(_, p, _)| *p == path)
            .expect("a compared signal");
        &self.cols[k]
    }

    fn push(&mut self, s: &Snapshot) {
        for (c, g) in self.cols.iter_mut().zip(&self.get) {
            c.push(g(s));
        }
    }
}

impl Observer for Trace {
    fn observe_init(&mut self, _: &RunInfo, snap: &Snapshot) -> Result<(), ObserverError> {
        self.push(snap);
        Ok(())
    }

    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError> {
        self.push(snap);
        Ok(())
    }

    fn observe_final(&mut self, _: &RunSummary) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// The default axial stiffness of a linear scenario's geometrically exact companion, per
/// unit bending stiffness: fig4_nonlinear's EA = 1e4 N on the benchmark's EI = 0.045 N m^2.
pub const EA_PER_EI: f64 = 1e4 / 0.045;

/// One part of the budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Time,
    Space,
    Model,
    Implementation,
}

impl Part {
    /// Its group under `/error_budget`.
    pub fn name(&self) -> &'static str {
        match self {
            Part::Time => "numerical_time",
            Part::Space => "numerical_space",
            Part::Model => "model",
            Part::Implementation => "implementation",
        }
    }

    /// As the table prints it.
    pub fn label(&self) -> &'static str {
        match self {
            Part::Time => "numerical, time",
            Part::Space => "numerical, space",
            Part::Model => "model",
            Part::Implementation => "implementation",
        }
    }
}

/// A companion run: its scenario, what it is, and how its rows meet the main run's.
#[derive(Debug, Clone)]
pub struct Companion {
    pub part: Part,
    pub what: String,
    pub scenario: Scenario,
    /// Its steps per main step (2 for the halved steps).
    per: usize,
    /// Richardson's factor on the difference.
    factor: f64,
    /// Which side's tau, S0 and M0 are averaged over each step (the linear model's, against
    /// the exact model's mid-step values); `Some(true)`: the companion's.
    average: Option<bool>,
    /// The companion's mid-step values at halved steps: each main row takes the mean of the
    /// companion's two.
    mid_pairs: bool,
    /// A sampled law: its torque is the one applied over each step in every model, so it
    /// is neither averaged nor paired.
    held_torque: bool,
    /// A third level (dt/4, 4N): it only checks the observed order of its part.
    pub third: bool,
    /// The part's nominal order (time and space).
    order: u32,
}

/// One part's result.
#[derive(Debug, Clone)]
pub struct Entry {
    pub part: Part,
    pub what: String,
    /// The largest estimated error of [`SIGNALS`].
    pub max_abs: [f64; 4],
    /// The companion's wall time (s).
    pub seconds: f64,
    /// The order observed over three levels (time, space), when above round-off, and a
    /// warning when it is far from the nominal one.
    pub observed_order: Option<f64>,
    pub warning: Option<String>,
}

/// The budget: its parts, and those left out with the reason.
#[derive(Debug, Clone)]
pub struct Budget {
    pub entries: Vec<Entry>,
    pub skipped: Skipped,
}

impl Budget {
    /// The numerical estimate of each signal's largest error: the time part's plus the
    /// space part's (an upper bound of the largest combined error to first order: the two
    /// need not peak together). `None` unless both parts are there.
    pub fn numerical(&self) -> Option<[f64; 4]> {
        let of = |p: Part| self.entries.iter().find(|e| e.part == p).map(|e| e.max_abs);
        let (t, x) = (of(Part::Time)?, of(Part::Space)?);
        Some(std::array::from_fn(|k| t[k] + x[k]))
    }
}

/// The nominal order of a scheme on a model.
fn order(sc: &Scenario) -> u32 {
    if sc.model != PlantModel::Linear {
        return 2; // the energy-consistent midpoint step
    }
    match sc.config.integrator {
        Integrator::Newmark(_) => 2,
        Integrator::GaussLegendre2 => 4,
        Integrator::RadauIIA2 => 3,
    }
}

/// How far the observed order may sit from the nominal one before the budget warns: at
/// N = 4 to 8 the spatial order is 3.1 against 4, where the estimate is not asymptotic.
pub const ORDER_SLACK: f64 = 0.5;

/// The parts without a companion, each with why.
pub type Skipped = Vec<(Part, String)>;

/// The companions of `sc`, which was parsed from its text with `ov` (the run's overrides)
/// under the name `source`; and the parts that have none, with why.
pub fn companions(
    sc: &Scenario,
    ov: &Overrides,
    source: &str,
) -> Result<(Vec<Companion>, Skipped), AnalysisError> {
    let reparse = |ov: &Overrides, what: &str| {
        Scenario::parse(&sc.text, &format!("{source} ({what})"), &sc.name, ov)
            .map(|mut s| {
                s.config.strict_lyapunov = false;
                s
            })
            .map_err(AnalysisError::from)
    };
    let (mut out, mut skipped) = (Vec::new(), Vec::new());
    let nonlinear = sc.model != PlantModel::Linear;
    let p = order(sc);
    let half = Overrides {
        dt: Some(0.5 * sc.config.dt),
        ..ov.clone()
    };
    out.push(Companion {
        part: Part::Time,
        what: format!(
            "dt/2 = {} s, Richardson at order {p}",
            crate::short(0.5 * sc.config.dt)
        ),
        scenario: reparse(&half, "dt/2")?,
        per: 2,
        factor: f64::powi(2.0, p as i32) / (f64::powi(2.0, p as i32) - 1.0),
        average: None,
        mid_pairs: nonlinear,
        held_torque: sc.implementation.is_some(),
        third: false,
        order: p,
    });
    let quarter = Overrides {
        dt: Some(0.25 * sc.config.dt),
        ..ov.clone()
    };
    out.push(Companion {
        part: Part::Time,
        what: format!(
            "dt/4 = {} s (the order's check)",
            crate::short(0.25 * sc.config.dt)
        ),
        scenario: reparse(&quarter, "dt/4")?,
        per: 4,
        factor: 1.0,
        average: None,
        mid_pairs: false,
        held_torque: false,
        third: true,
        order: p,
    });
    let fine = Overrides {
        elements: Some(2 * sc.elements as i64),
        ..ov.clone()
    };
    let finer = Overrides {
        elements: Some(4 * sc.elements as i64),
        ..ov.clone()
    };
    match (reparse(&fine, "2N"), reparse(&finer, "4N")) {
        (Ok(s), Ok(s4)) => {
            out.push(Companion {
                part: Part::Space,
                what: format!(
                    "2N = {} elements, Richardson at order 4",
                    s.elements_label()
                ),
                scenario: s,
                per: 1,
                factor: 16.0 / 15.0,
                average: None,
                mid_pairs: false,
                held_torque: false,
                third: false,
                order: 4,
            });
            out.push(Companion {
                part: Part::Space,
                what: format!("4N = {} elements (the order's check)", s4.elements_label()),
                scenario: s4,
                per: 1,
                factor: 1.0,
                average: None,
                mid_pairs: false,
                held_torque: false,
                third: true,
                order: 4,
            });
        }
        (Err(e), _) | (_, Err(e)) => skipped.push((
            Part::Space,
            format!("twice and four times the elements: {e}"),
        )),
    }
    if sc.free_hub.is_some() {
        skipped.push((Part::Model, "a free hub: the linear model has none".into()));
    } else if matches!(sc.law, crate::scenario::LawChoice::Weighted(_)) {
        skipped.push((
            Part::Model,
            "a weight per beam: the geometrically exact step takes one weight".into(),
        ));
    } else {
        let mut s = sc.clone();
        s.config.strict_lyapunov = false;
        let what = if nonlinear {
            s.model = PlantModel::Linear;
            "the linear model".to_string()
        } else {
            let ea = EA_PER_EI * sc.plant.ei;
            s.model = PlantModel::Nonlinear { ea, eta_axial: 0.0 };
            for b in &mut s.more {
                b.ea = Some(EA_PER_EI * b.params.ei);
            }
            s.config.integrator = Integrator::average_acceleration();
            format!(
                "the geometrically exact model, EA = {} N (EI x {:.4e} m^-2, the default)",
                crate::short(ea),
                EA_PER_EI
            )
        };
        let body = std::iter::once(&sc.plant)
            .chain(sc.more.iter().map(|b| &b.params))
            .any(|p| p.tip_inertia != 0.0 || p.tip_offset != 0.0);
        if sc.model == PlantModel::Softening && body {
            skipped.push((Part::Model, "linear_softening with a tip body".into()));
        } else {
            out.push(Companion {
                part: Part::Model,
                what,
                scenario: s,
                per: 1,
                factor: 1.0,
                average: Some(nonlinear),
                mid_pairs: false,
                held_torque: sc.implementation.is_some(),
                third: false,
                order: 0,
            });
        }
    }
    if sc.implementation.is_some() {
        let mut s = sc.clone();
        s.implementation = None;
        s.config.strict_lyapunov = false;
        out.push(Companion {
            part: Part::Implementation,
            what: "the continuous law".into(),
            scenario: s,
            per: 1,
            factor: 1.0,
            average: None,
            mid_pairs: false,
            held_torque: false,
            third: false,
            order: 0,
        });
    } else {
        skipped.push((Part::Implementation, "the law runs continuously".into()));
    }
    Ok((out, skipped))
}

/// What [`run_all`] gives: each companion's trace and wall time, or why it failed.
pub type Runs = Vec<Result<(Trace, f64), AnalysisError>>;

/// Runs every companion, in parallel: each its trace and wall time.
pub fn run_all(cs: &[Companion]) -> Runs {
    cs.par_iter()
        .map(|c| {
            let t0 = std::time::Instant::now();
            let mut sim = c.scenario.simulation()?;
            let mut rec = Trace::new();
            let s = sim.run(&mut [&mut rec])?;
            match s.status {
                Status::Complete => Ok((rec, t0.elapsed().as_secs_f64())),
                other => Err(AnalysisError::Input(format!(
                    "the {} companion ({}) did not complete: {other:?}",
                    c.part.label(),
                    c.what
                ))),
            }
        })
        .collect()
}

// `x` averaged over each step, in place (row 0 kept).
fn step_means(x: &mut [f64]) {
    for i in (1..x.len()).rev() {
        x[i] = 0.5 * (x[i - 1] + x[i]);
    }
}

/// The part of companion `c` (recorded in `comp`) against the main run `main`, both with
/// every step: the largest estimated error of each signal over the main run's rows.
pub fn entry(c: &Companion, main: &Trace, comp: &Trace, seconds: f64) -> Entry {
    let mut max_abs = [0.0; 4];
    for (k, (_, path, _)) in SIGNALS.iter().enumerate() {
        let mut a = main.signal(path).to_vec();
        let mut b = comp.signal(path).to_vec();
        // theta is a state at the step ends in every model; the forces may be mid-step, but a
        // sampled torque is the one held over the step.
        let held = k == 1 && c.held_torque;
        if k > 0 && !held {
            match c.average {
                Some(true) => step_means(&mut b),
                Some(false) => step_means(&mut a),
                None => {}
            }
        }
        let at = |i: usize| -> Option<f64> {
            let j = c.per * i;
            if c.mid_pairs && k > 0 && !held && i > 0 {
                Some(0.5 * (*b.get(j - 1)? + *b.get(j)?))
            } else {
                b.get(j).copied()
            }
        };
        max_abs[k] = a
            .iter()
            .enumerate()
            .filter_map(|(i, x)| at(i).map(|y| (x - y).abs()))
            .fold(0.0, f64::max)
            * c.factor;
    }
    Entry {
        part: c.part,
        what: c.what.clone(),
        max_abs,
        seconds,
        observed_order: None,
        warning: None,
    }
}

/// The budget from the companions `cs`, their runs, and the main run: each part's entry,
/// with the order its third level observes in theta (`log2` of the successive differences'
/// ratio, over the main run's rows) and a warning when that is more than [`ORDER_SLACK`]
/// from nominal.
/// A companion that failed (diverged) is a finding, stated as its part's reason.
pub fn make(cs: &[Companion], runs: Runs, main: &Trace, mut skipped: Skipped) -> Budget {
    let runs: Vec<Option<(Trace, f64)>> = runs
        .into_iter()
        .zip(cs)
        .map(|(r, c)| match r {
            Ok(x) => Some(x),
            Err(e) => {
                if !c.third {
                    skipped.push((c.part, format!("its companion failed: {e}")));
                }
                None
            }
        })
        .collect();
    let mut entries = Vec::new();
    for (i, c) in cs.iter().enumerate().filter(|(_, c)| !c.third) {
        let Some((rec, secs)) = &runs[i] else {
            continue;
        };
        let mut e = entry(c, main, rec, *secs);
        let third = cs
            .iter()
            .zip(&runs)
            .find(|(t, _)| t.third && t.part == c.part);
        if let Some((t, Some((rec4, secs4)))) = third {
            e.seconds += secs4;
            let path = SIGNALS[0].1;
            let (a, b, d) = (main.signal(path), rec.signal(path), rec4.signal(path));
            let diff = |x: &dyn Fn(usize) -> Option<f64>, y: &dyn Fn(usize) -> Option<f64>| {
                (0..a.len())
                    .filter_map(|i| Some((x(i)? - y(i)?).abs()))
                    .fold(0.0, f64::max)
            };
            let (d1, d2) = (
                diff(&|i| a.get(i).copied(), &|i| b.get(c.per * i).copied()),
                diff(&|i| b.get(c.per * i).copied(), &|i| {
                    d.get(t.per * i).copied()
                }),
            );
            let floor = 1e-13 * a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if d2 > floor && d1 > floor {
                let p = (d1 / d2).log2();
                e.observed_order = Some(p);
                if (p - c.order as f64).abs() > ORDER_SLACK {
                    e.warning = Some(format!(
                        "theta's observed order is {p:.2} over dt, dt/2 and dt/4 (or N, 2N, 4N), far from the nominal {}: the estimate is not asymptotic",
                        c.order
                    ));
                }
            }
        }
        entries.push(e);
    }
    Budget { entries, skipped }
}

/// The budget of `sc` (parsed with `ov` from `source`) from scratch: its own run's trace
/// beside the companions, in parallel (a study's variant, which runs apart for its metrics).
pub fn of_scenario(sc: &Scenario, ov: &Overrides, source: &str) -> Result<Budget, AnalysisError> {
    let (cs, skipped) = companions(sc, ov, source)?;
    let (main, runs) = rayon::join(
        || -> Result<Trace, AnalysisError> {
            let mut t = Trace::new();
            sc.simulation()?.run(&mut [&mut t])?;
            Ok(t)
        },
        || run_all(&cs),
    );
    Ok(make(&cs, runs, &main?, skipped))
}

/// The parts a study keeps per variant, by column prefix: `None` is the numerical sum.
pub const STUDY_PARTS: [(Option<Part>, &str); 3] = [
    (None, "numerical"),
    (Some(Part::Model), "model"),
    (Some(Part::Implementation), "implementation"),
];

impl Budget {
    /// `(column, value)` of a study's variant: each of [`STUDY_PARTS`]' estimates of theta's
    /// and tau's largest errors, `PART_theta` and `PART_tau`, NaN where the part is absent.
    pub fn columns(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (part, name) in STUDY_PARTS {
            let v = match part {
                None => self.numerical(),
                Some(p) => self.entries.iter().find(|e| e.part == p).map(|e| e.max_abs),
            }
            .unwrap_or([f64::NAN; 4]);
            out.push((format!("{name}_theta"), v[0]));
            out.push((format!("{name}_tau"), v[1]));
        }
        out
    }
}
