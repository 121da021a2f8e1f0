//! Law design: a certified search over a law's gains on the converged FE model
//! (`slewlab design`). The paper closes by recommending "design of frequency-dependent
//! control laws with better performance"; this searches inside each law family's certified
//! set and measures performance on the FE model, not on a reduced one.
//!
//! - **Points.** A point sets `[law]` keys (dotted for law tables) within a box, or a plant's
//!   (`plant.KEY`, `beam.K.KEY`, `hub.mass`: the structure designed with its law). Each is the
//!   scenario text with those keys replaced, parsed and validated like any scenario, so every
//!   measure runs on the point's own plant.
//! - **Only certified points count.** A point is infeasible when its scenario is invalid,
//!   when the law's stability condition fails (Theorem 1 and the law's conditions, as `run`
//!   checks them), when a constraint is violated, or when its decay rate cannot be certified
//!   by counting ([`certify`]). The history keeps why; an infeasible point is never returned.
//! - **Objectives** ([`Metric`]): `decay_rate` (maximized: it enters a sum with a minus
//!   sign), `settling_time`, `peak_torque`, `ise`, `tip_ise` (minimized), and weighted sums
//!   of them.
//! - **Search** ([`search`]): Nelder-Mead (argmin) in coordinates that map onto the box,
//!   `p = lo + (hi - lo) (1 - cos z) / 2`, so that every trial point is inside it and the
//!   bounds are reached smoothly; or argmin's particle swarm, which keeps its particles in
//!   the box. Multistarts run in parallel, and a swarm's particles too.
//! - **Polish** ([`coalesce`]): for a decay-rate objective, the local solve on the active
//!   set (poles coalesced at one real part), which reaches the nonsmooth optimum that a
//!   direct search stalls below. It solves for law keys on one plant's return function, so a
//!   design that varies a plant key skips it (and says so).

pub mod certify;
pub mod coalesce;
mod search;
mod spec;

pub use search::*;
pub use spec::*;

use self::certify::{certify, decay_rate_found, DecayRate};
use super::gains::{qualified, split_key, value_in, with_value};
use super::montecarlo::{last_exit, Exit};
use super::AnalysisError;
use crate::control::{LinearLaw, Verdict};
use crate::scenario::PlantModel;
use crate::scenario::{Overrides, Scenario};
use crate::sim::record::Recorder;
use rayon::prelude::*;

/// One scenario's metrics and found decay rate, or why it is infeasible with the
/// optimizer's penalty.
type Measured = Result<(Metrics, Option<DecayRate>), (Status, String, f64)>;

/// One evaluation of the search.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub params: Vec<f64>,
    pub metrics: Metrics,
    /// The value minimized; NaN unless feasible.
    pub objective: f64,
    pub status: Status,
    pub why: String,
    /// The decay rate's certificate, where counted (for a robust design, the worst
    /// sample's).
    pub decay: Option<DecayRate>,
    /// A robust design's decay rate per sample.
    pub sample_decays: Vec<DecayRate>,
    /// Which start (multistart index) and which phase (`search` or `polish`).
    pub start: usize,
    pub phase: &'static str,
    /// The penalty the optimizer saw for an infeasible point.
    penalty: f64,
}

impl Evaluation {
    pub fn feasible(&self) -> bool {
        self.status == Status::Feasible
    }
}

/// A design problem: a scenario, the keys varied, the objective and the constraints.
#[derive(Debug, Clone)]
pub struct Problem {
    pub base: Scenario,
    pub source: String,
    pub vars: Vec<Var>,
    pub objective: Objective,
    pub constraints: Vec<Constraint>,
    pub ov: Overrides,
    /// Evaluate over the `[uncertainty]` samples, aggregated ([`Problem::robust`]).
    pub robust: Option<Robustness>,
}

impl Problem {
    /// Evaluates every point over `samples` draws of the scenario's `[uncertainty]` (sample
    /// `i` from ChaCha20 stream `i` of `seed`, as `study montecarlo` draws them), each
    /// metric aggregated by `aggregate`.
    pub fn robust(
        mut self,
        aggregate: Aggregate,
        samples: usize,
        seed: u64,
    ) -> Result<Self, AnalysisError> {
        let keys = &self.base.uncertainty;
        if keys.is_empty() {
            return Err(AnalysisError::Input(format!(
                "`--robust`: {} has no [uncertainty] table to draw samples from",
                self.source
            )));
        }
        if samples < 1 {
            return Err(AnalysisError::Input(
                "`--samples` = 0: a robust design needs at least 1".into(),
            ));
        }
        for k in keys {
            if self.vars.iter().any(|v| qualified(&v.key) == k.path()) {
                return Err(AnalysisError::Input(format!(
                    "`--vary` {} and `[uncertainty]` {}: a key cannot be both designed and uncertain",
                    k.key,
                    k.path()
                )));
            }
        }
        let draws = (0..samples as u64)
            .map(|i| crate::scenario::uncertainty::draw(keys, seed, i))
            .collect();
        self.robust = Some(Robustness {
            aggregate,
            seed,
            samples: draws,
        });
        Ok(self)
    }

    /// The scenarios a point is measured on: the point itself, or its robust samples.
    fn measured_at(&self, sc: &Scenario) -> Result<Vec<Scenario>, String> {
        match &self.robust {
            None => Ok(vec![sc.clone()]),
            Some(r) => r
                .samples
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    super::montecarlo::sample_scenario(sc, v, i as u64, &self.ov)
                        .map_err(|e| e.to_string())?
                        .map_err(|e| format!("sample {i}: {e}"))
                })
                .collect(),
        }
    }

    /// Checks that the keys exist and that the metrics apply to this scenario.
    pub fn new(
        base: Scenario,
        source: &str,
        vars: Vec<Var>,
        objective: Objective,
        constraints: Vec<Constraint>,
        ov: Overrides,
    ) -> Result<Self, AnalysisError> {
        if vars.is_empty() {
            return Err(AnalysisError::Input(
                "`design` needs at least one `--vary KEY=LOW..HIGH`".into(),
            ));
        }
        for (i, v) in vars.iter().enumerate() {
            if vars[..i].iter().any(|w| w.key == v.key) {
                return Err(AnalysisError::Input(format!(
                    "`--vary` names {} twice; each key once",
                    qualified(&v.key)
                )));
            }
            if v.key.starts_with(FILTER) {
                continue;
            }
            let (table, key) = split_key(&v.key);
            with_value(&base.text, table, key, v.lo)
                .map_err(|e| AnalysisError::Input(format!("`--vary` = {}: {e} to vary", v.key)))?;
        }
        if vars
            .iter()
            .filter(|v| v.key == format!("{FILTER}d"))
            .count()
            > 1
        {
            return Err(AnalysisError::Input(
                "`--vary`: one general filter (filter:ORDER=SCALE) a design".into(),
            ));
        }
        let uses = |m: Metric| {
            objective.terms.iter().any(|t| t.1 == m) || constraints.iter().any(|c| c.metric == m)
        };
        let periods: Vec<f64> = constraints.iter().filter_map(|c| c.period).collect();
        if periods.windows(2).any(|w| w[0] != w[1]) {
            return Err(AnalysisError::Input(format!(
                "`--constraint`: spectral_radius at periods {periods:?}; give one period (one sampled loop a design)"
            )));
        }
        let linear_continuous = |what: &str| -> Result<(), AnalysisError> {
            if base.model != PlantModel::Linear || base.implementation.is_some() {
                return Err(AnalysisError::Input(format!(
                    "`{what}` is an analysis of the linear FE model's continuous loop; {} is {}{}. Use a linear, continuous scenario, or objectives from the run",
                    source,
                    base.model.name(),
                    if base.implementation.is_some() { " with an [implementation]" } else { "" }
                )));
            }
            Ok(())
        };
        for m in [
            Metric::PhaseMargin,
            Metric::ModulusMargin,
            Metric::DelayMargin,
        ] {
            if uses(m) {
                linear_continuous(m.name())?;
            }
        }
        if uses(Metric::SpectralRadius) && base.model != PlantModel::Linear {
            return Err(AnalysisError::Input(format!(
                "`spectral_radius` is the sampled analysis of the linear model; {source} is {}",
                base.model.name()
            )));
        }
        if uses(Metric::DecayRate) {
            linear_continuous("decay_rate")?;
        }
        Ok(Self {
            base,
            source: source.to_string(),
            vars,
            objective,
            constraints,
            ov,
            robust: None,
        })
    }

    fn uses(&self, m: Metric) -> bool {
        self.objective.terms.iter().any(|t| t.1 == m)
            || self.constraints.iter().any(|c| c.metric == m)
    }

    /// The order and SCALE of a general filter among the varied gains, if any.
    pub fn filter(&self) -> Option<(usize, f64)> {
        let n = self
            .vars
            .iter()
            .filter(|v| v.key.starts_with(&format!("{FILTER}r")))
            .count();
        let d = self.vars.iter().find(|v| v.key == format!("{FILTER}d"))?;
        Some((n, d.hi * d.hi))
    }

    /// The scenario text at `p`. A general filter becomes the `[law.filter]` table
    /// (`A`, `B`, `C`, `D`), replacing the law's own rate gain (`k`, or `k1` and `T`).
    pub fn text_at(&self, p: &[f64]) -> Result<String, String> {
        let mut text = self.base.text.clone();
        for (v, &x) in self.vars.iter().zip(p) {
            if !v.key.starts_with(FILTER) {
                let (table, key) = split_key(&v.key);
                text = with_value(&text, table, key, x)?;
            }
        }
        if let Some((n, scale)) = self.filter() {
            let fp: Vec<f64> = self
                .vars
                .iter()
                .zip(p)
                .filter(|(v, _)| v.key.starts_with(FILTER))
                .map(|(_, x)| *x)
                .collect();
            let (a, b, c, d) = filter_matrices(n, scale, &fp);
            let mut doc: toml::Value = toml::from_str(&text)
                .map_err(|e| format!("the scenario is not valid TOML: {e}"))?;
            let law = doc
                .get_mut("law")
                .and_then(|l| l.as_table_mut())
                .ok_or("the scenario has no [law] table")?;
            for k in ["k", "k1", "T"] {
                law.remove(k);
            }
            // Eq. 71 with its rate gain replaced by the filter is a filter law.
            if law.get("kind").and_then(|k| k.as_str()) == Some("constant_gain") {
                law.insert("kind".into(), toml::Value::String("pr_filter".into()));
            }
            let arr =
                |v: &[f64]| toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect());
            let mut f = toml::map::Map::new();
            f.insert(
                "A".into(),
                toml::Value::Array(a.iter().map(|r| arr(r)).collect()),
            );
            f.insert("B".into(), arr(&b));
            f.insert("C".into(), arr(&c));
            f.insert("D".into(), toml::Value::Float(d));
            law.insert("filter".into(), toml::Value::Table(f));
            text = toml::to_string(&doc).map_err(|e| e.to_string())?;
        }
        Ok(text)
    }

    /// The scenario at `p`, validated.
    pub fn scenario_at(&self, p: &[f64]) -> Result<Scenario, String> {
        let text = self.text_at(p)?;
        let label = self
            .vars
            .iter()
            .zip(p)
            .map(|(v, x)| format!("{} = {x}", qualified(&v.key)))
            .collect::<Vec<_>>()
            .join(", ");
        let sc = Scenario::parse(
            &text,
            &format!("{} with {label}", self.source),
            &self.base.name,
            &self.ov,
        )
        .map_err(|e| e.to_string())?;
        // The certificate counts every beam's clamped poles with one Kelvin-Voigt time: a
        // point that varies one beam's damping away from the others' is not certified.
        let c1 = sc.plant.eta + sc.plant.rayleigh_beta;
        let other = sc
            .more
            .iter()
            .position(|b| b.params.eta + b.params.rayleigh_beta != c1);
        if let Some(k) = other {
            return Err(format!(
                "{label}: beam.{}'s eta + rayleigh_beta differs from beam 1's; the design's certificate needs every beam's equal",
                k + 2
            ));
        }
        Ok(sc)
    }

    /// The linear law at `p`, if the scenario is valid there.
    pub fn law_at(&self, p: &[f64]) -> Option<LinearLaw> {
        self.scenario_at(p).ok().map(|s| s.law.controller().law())
    }

    /// The initial point: the scenario's own values, clamped into the box (a general
    /// filter's gains at the middle of theirs).
    pub fn initial(&self) -> Vec<f64> {
        let doc: Option<toml::Value> = toml::from_str(&self.base.text).ok();
        self.vars
            .iter()
            .map(|v| {
                let x = doc
                    .as_ref()
                    .and_then(|d| value_in(d, &v.key))
                    .unwrap_or(0.5 * (v.lo + v.hi));
                x.clamp(v.lo, v.hi)
            })
            .collect()
    }

    /// The metrics of one scenario (the point, or one of its robust samples), or why it is
    /// infeasible with the optimizer's penalty.
    fn measure(&self, sc: &Scenario) -> Measured {
        let ctrl = sc.law.controller();
        let cert = ctrl.certificate();
        if cert.verdict != Verdict::Holds {
            let why = format!(
                "{} {}: {}",
                cert.condition,
                if cert.verdict == Verdict::Fails {
                    "fails"
                } else {
                    "not certified"
                },
                cert.detail
            );
            return Err((Status::Uncertified, why, 1e10));
        }
        let mut metrics = Metrics::default();
        let mut decay = None;
        if self.uses(Metric::DecayRate) {
            match decay_rate_found(&sc.plant(), &ctrl.law()) {
                Ok((alpha, rightmost)) => {
                    metrics.set(Metric::DecayRate, alpha);
                    decay = Some(DecayRate {
                        alpha,
                        rightmost,
                        margin: None,
                        points: 0,
                    });
                }
                Err(err) => return Err((Status::Invalid, format!("poles: {err}"), 1e12)),
            }
        }
        if [
            Metric::PhaseMargin,
            Metric::ModulusMargin,
            Metric::DelayMargin,
        ]
        .iter()
        .any(|m| self.uses(*m))
        {
            let m = crate::analysis::margins::Loop::new(&sc.plant(), ctrl.law(), ctrl.weights())
                .and_then(|l| l.margins(LOOP_RANGE.0, LOOP_RANGE.1, 400));
            match m {
                Ok(m) => {
                    metrics.set(Metric::PhaseMargin, m.phase_margin());
                    metrics.set(Metric::ModulusMargin, m.modulus_margin);
                    metrics.set(Metric::DelayMargin, m.delay_margin);
                }
                Err(err) => return Err((Status::Invalid, format!("loop: {err}"), 1e12)),
            }
        }
        if let Some(ts) = self.constraints.iter().find_map(|c| c.period) {
            let (delay, how) = crate::analysis::sampled::settings(sc);
            match crate::analysis::sampled::modal_plant(sc) {
                Ok(mp) => metrics.set(
                    Metric::SpectralRadius,
                    crate::analysis::sampled::spectral_radius(&mp, &*ctrl, ts, delay, how),
                ),
                Err(err) => return Err((Status::Invalid, format!("sampled loop: {err}"), 1e12)),
            }
        }
        if METRICS.iter().any(|&m| m.needs_run() && self.uses(m)) {
            match run_metrics(sc) {
                Ok(m) => {
                    for k in METRICS.iter().filter(|k| k.needs_run()) {
                        metrics.set(*k, m.get(*k));
                    }
                }
                Err(err) => return Err((Status::Invalid, format!("run: {err}"), 1e12)),
            }
        }
        Ok((metrics, decay))
    }

    /// Evaluates `p` without the counting certificate (`decay` holds the poles found).
    pub fn evaluate_raw(&self, p: &[f64]) -> Evaluation {
        let mut e = Evaluation {
            params: p.to_vec(),
            metrics: Metrics::default(),
            objective: f64::NAN,
            status: Status::Feasible,
            why: String::new(),
            decay: None,
            sample_decays: Vec::new(),
            start: 0,
            phase: "search",
            penalty: 0.0,
        };
        let fail = |mut e: Evaluation, st: Status, why: String, pen: f64| {
            e.status = st;
            e.why = why;
            e.penalty = pen;
            e
        };
        let sc = match self.scenario_at(p) {
            Ok(s) => s,
            Err(why) => return fail(e, Status::Invalid, why, 1e12),
        };
        let scs = match self.measured_at(&sc) {
            Ok(v) => v,
            Err(why) => return fail(e, Status::Invalid, why, 1e12),
        };
        let measured: Vec<Measured> = if scs.len() > 1 {
            scs.par_iter().map(|s| self.measure(s)).collect()
        } else {
            scs.iter().map(|s| self.measure(s)).collect()
        };
        let mut per = Vec::with_capacity(measured.len());
        for (i, m) in measured.into_iter().enumerate() {
            match m {
                Ok(x) => per.push(x),
                Err((st, why, pen)) => {
                    let why = if self.robust.is_some() {
                        format!("sample {i}: {why}")
                    } else {
                        why
                    };
                    return fail(e, st, why, pen);
                }
            }
        }
        if let Some(r) = &self.robust {
            let agg = r.aggregate;
            for k in METRICS {
                let mut v: Vec<f64> = per.iter().map(|(m, _)| m.get(k)).collect();
                e.metrics.set(k, agg.of(&mut v, k.sense()));
            }
            e.sample_decays = per.iter().filter_map(|(_, d)| d.clone()).collect();
            e.decay = e
                .sample_decays
                .iter()
                .min_by(|a, b| a.alpha.total_cmp(&b.alpha))
                .cloned();
        } else {
            let (m, d) = per.pop().expect("one scenario");
            e.metrics = m;
            e.decay = d;
        }
        let violation: f64 = self
            .constraints
            .iter()
            .map(|c| c.violation(e.metrics.get(c.metric)))
            .sum();
        if violation > 0.0 {
            let broken: Vec<String> = self
                .constraints
                .iter()
                .filter(|c| c.violation(e.metrics.get(c.metric)) > 0.0)
                .map(|c| {
                    format!(
                        "{} ({} = {:.6e})",
                        c.text,
                        c.metric.name(),
                        e.metrics.get(c.metric)
                    )
                })
                .collect();
            let pen = 1e6 * (1.0 + violation.min(1e5));
            return fail(
                e,
                Status::Violated,
                format!("violates {}", broken.join(", ")),
                pen,
            );
        }
        e.objective = self.objective.value(&e.metrics);
        if !e.objective.is_finite() {
            let why = format!(
                "the objective is {} (a metric is undefined, e.g. theta did not settle)",
                e.objective
            );
            return fail(e, Status::Invalid, why, 1e8);
        }
        e
    }

    /// Counts the poles right of the decay rate found at `e` (see [`certify`]), for each
    /// robust sample at its own rate; a rate that does not certify makes `e` infeasible.
    pub fn certify(&self, e: &mut Evaluation) {
        let Some(d) = e.decay.clone() else { return };
        if d.margin.is_some() || !e.feasible() {
            return;
        }
        let Ok(sc) = self.scenario_at(&e.params) else {
            return;
        };
        let Ok(scs) = self.measured_at(&sc) else {
            return;
        };
        let found: Vec<DecayRate> = if self.robust.is_some() {
            e.sample_decays.clone()
        } else {
            vec![d]
        };
        let certs: Vec<DecayRate> = scs
            .par_iter()
            .zip(found)
            .map(|(s, d)| certify(&s.plant(), &s.law.controller().law(), d.alpha, d.rightmost))
            .collect();
        if let Some((i, c)) = certs.iter().enumerate().find(|(_, c)| c.margin.is_none()) {
            e.status = Status::DecayUncertified;
            e.why = format!(
                "decay rate {:.9}{} not certified: the count finds poles right of -alpha (1 - 1e-3), or could not count",
                c.alpha,
                if self.robust.is_some() { format!(" of sample {i}") } else { String::new() }
            );
            e.penalty = 1e9;
            e.objective = f64::NAN;
        }
        // The weakest margin speaks for all, and none if one sample did not certify.
        let worst_margin = if certs.iter().all(|c| c.margin.is_some()) {
            Some(certs.iter().filter_map(|c| c.margin).fold(0.0, f64::max))
        } else {
            None
        };
        let points = certs.iter().map(|c| c.points).sum();
        e.decay = certs
            .iter()
            .min_by(|a, b| a.alpha.total_cmp(&b.alpha))
            .cloned()
            .map(|mut c| {
                c.margin = worst_margin;
                c.points = points;
                c
            });
        if self.robust.is_some() {
            e.sample_decays = certs;
        }
    }

    /// `e`'s value for the optimizer.
    fn cost(e: &Evaluation) -> f64 {
        if e.feasible() {
            e.objective
        } else {
            e.penalty
        }
    }
}

/// The run's metrics (those with [`Metric::needs_run`]).
pub fn run_metrics(sc: &Scenario) -> Result<Metrics, AnalysisError> {
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec])?;
    let t = rec.signal("time");
    let theta = rec.signal("hub/theta");
    let tip = rec.signal("beam/tip_deflection");
    let mut m = Metrics::default();
    m.set(Metric::PeakTorque, s.peak_tau);
    m.set(Metric::SettlingTime, settling_time_interpolated(t, theta));
    let integral = |y: &[f64]| -> f64 {
        t.windows(2)
            .zip(y.windows(2))
            .map(|(t, y)| 0.5 * (t[1] - t[0]) * (y[0] * y[0] + y[1] * y[1]))
            .sum()
    };
    m.set(Metric::Ise, integral(theta));
    m.set(Metric::TipIse, integral(tip));
    Ok(m)
}

/// The last exit of `|theta|` from `SETTLING_BAND |theta(0)|`, the crossing interpolated
/// linearly between the recorded steps; NaN when the last sample is outside the band.
pub fn settling_time_interpolated(t: &[f64], theta: &[f64]) -> f64 {
    match last_exit(theta) {
        Exit::Never => t[0],
        Exit::Outside => f64::NAN,
        Exit::After(i, band) => {
            let (a, b) = (theta[i].abs(), theta[i + 1].abs());
            t[i] + (t[i + 1] - t[i]) * (a - band) / (a - b)
        }
    }
}
