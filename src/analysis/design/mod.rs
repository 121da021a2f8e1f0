//! Law design: a certified search over a law's gains on the converged FE model
//! (`slewlab design`). The paper closes by recommending "design of frequency-dependent
//! control laws with better performance"; this searches inside each law family's certified
//! set and measures performance on the FE model, not on a reduced one.
//!
//! - **Points.** A point sets `[law]` keys (dotted for law tables) within a box. Each is the
//!   scenario text with those keys replaced, parsed and validated like any scenario.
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
//!   direct search stalls below.

pub mod certify;
pub mod coalesce;

use self::certify::{certify, decay_rate_found, DecayRate};
use self::coalesce::{candidates, solve, Coalescence, RootTorque};
use super::gains::with_value;
use super::montecarlo::SETTLING_BAND;
use super::AnalysisError;
use crate::control::{LinearLaw, Verdict};
use crate::scenario::PlantModel;
use crate::scenario::{Overrides, Scenario};
use crate::sim::record::Recorder;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// A varied law key and its box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Var {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
}

impl Var {
    /// `KEY=LOW..HIGH`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let rule = "the form is KEY=LOW..HIGH with LOW < HIGH, e.g. k=0.01..3";
        let (key, range) = s
            .split_once('=')
            .ok_or_else(|| format!("`--vary` = {s}: no `=`; {rule}"))?;
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| format!("`--vary` = {s}: no `..` in the range; {rule}"))?;
        let num = |x: &str| {
            x.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`--vary` = {s}: `{x}` is not a finite number; {rule}"))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        let key = key.trim().trim_start_matches("law.").to_string();
        if key.is_empty() {
            return Err(format!("`--vary` = {s}: the key is empty; {rule}"));
        }
        if !(lo < hi) {
            return Err(format!("`--vary` = {s}: LOW = {lo} is not below HIGH = {hi}; {rule}"));
        }
        Ok(Self { key, lo, hi })
    }

    fn from_z(&self, z: f64) -> f64 {
        (self.lo + (self.hi - self.lo) * 0.5 * (1.0 - z.cos())).clamp(self.lo, self.hi)
    }

    fn to_z(&self, p: f64) -> f64 {
        let t = ((p - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0);
        (1.0 - 2.0 * t).acos()
    }
}

/// What a point is measured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Metric {
    /// `-max Re s` over the FE closed loop's poles, certified by counting (1/s).
    DecayRate,
    /// The last exit of theta from `SETTLING_BAND |theta(0)|` around 0, crossings
    /// interpolated (s).
    SettlingTime,
    /// `max |tau|` (N m).
    PeakTorque,
    /// `int theta^2 dt` (rad^2 s).
    Ise,
    /// `int w_tip^2 dt` (m^2 s).
    TipIse,
    /// The least phase margin over the gain crossovers of the loop broken at the torque
    /// input (deg; [`crate::analysis::margins`], over [`LOOP_RANGE`]).
    PhaseMargin,
    /// `min |1 + L(i omega)|`.
    ModulusMargin,
    /// `min PM / omega_c` (s).
    DelayMargin,
    /// The sampled loop's spectral radius at the period of the constraint
    /// `spectral_radius(TS)` ([`crate::analysis::sampled`]: ZOH, the scenario's delay).
    SpectralRadius,
}

/// The frequencies (rad/s) over which the margins are sought, on 400 log-spaced points.
pub const LOOP_RANGE: (f64, f64) = (1e-2, 1e3);

/// Every metric, in the order of the history's columns.
pub const METRICS: [Metric; 9] = [
    Metric::DecayRate,
    Metric::SettlingTime,
    Metric::PeakTorque,
    Metric::Ise,
    Metric::TipIse,
    Metric::PhaseMargin,
    Metric::ModulusMargin,
    Metric::DelayMargin,
    Metric::SpectralRadius,
];

impl Metric {
    pub fn parse(s: &str) -> Option<Self> {
        METRICS.into_iter().find(|m| m.name() == s)
    }
    pub fn name(self) -> &'static str {
        match self {
            Metric::DecayRate => "decay_rate",
            Metric::SettlingTime => "settling_time",
            Metric::PeakTorque => "peak_torque",
            Metric::Ise => "ise",
            Metric::TipIse => "tip_ise",
            Metric::PhaseMargin => "phase_margin",
            Metric::ModulusMargin => "modulus_margin",
            Metric::DelayMargin => "delay_margin",
            Metric::SpectralRadius => "spectral_radius",
        }
    }
    pub fn units(self) -> &'static str {
        match self {
            Metric::DecayRate => "1/s",
            Metric::SettlingTime => "s",
            Metric::PeakTorque => "N m",
            Metric::Ise => "rad^2 s",
            Metric::TipIse => "m^2 s",
            Metric::PhaseMargin => "deg",
            Metric::ModulusMargin => "1",
            Metric::DelayMargin => "s",
            Metric::SpectralRadius => "1",
        }
    }
    /// Whether it needs a simulation (else the poles alone).
    pub fn needs_run(self) -> bool {
        matches!(
            self,
            Metric::SettlingTime | Metric::PeakTorque | Metric::Ise | Metric::TipIse
        )
    }
    /// The sign it enters a minimized sum with: rates and margins are maximized.
    fn sense(self) -> f64 {
        match self {
            Metric::DecayRate | Metric::PhaseMargin | Metric::ModulusMargin | Metric::DelayMargin => -1.0,
            _ => 1.0,
        }
    }
}

fn known() -> String {
    METRICS.map(Metric::name).join(", ")
}

/// A weighted sum of metrics, minimized (`decay_rate` with a minus sign).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Objective {
    pub terms: Vec<(f64, Metric)>,
    pub text: String,
}

impl Objective {
    /// `decay_rate`, `settling_time + 2*peak_torque`, `0.5*ise - tip_ise`, ...
    pub fn parse(s: &str) -> Result<Self, String> {
        let rule = format!("the objective is a sum of [WEIGHT*]METRIC terms, METRIC one of {}", known());
        let mut terms = Vec::new();
        let t = s.replace(' ', "");
        if t.is_empty() {
            return Err(format!("`--objective` is empty; {rule}"));
        }
        // Split at each '+' or '-' that is not the sign of a number's exponent (2e-3).
        let chars: Vec<char> = t.chars().collect();
        let mut pieces: Vec<(f64, String)> = Vec::new();
        let (mut sign, mut cur) = (1.0, String::new());
        for (i, &ch) in chars.iter().enumerate() {
            let exponent = i >= 2
                && matches!(chars[i - 1], 'e' | 'E')
                && (chars[i - 2].is_ascii_digit() || chars[i - 2] == '.');
            if (ch == '+' || ch == '-') && !exponent {
                if !cur.is_empty() {
                    pieces.push((sign, std::mem::take(&mut cur)));
                    sign = 1.0;
                }
                if ch == '-' {
                    sign = -sign;
                }
            } else {
                cur.push(ch);
            }
        }
        if cur.is_empty() {
            return Err(format!("`--objective` = {s}: it ends in a sign; {rule}"));
        }
        pieces.push((sign, cur));
        for (sign, term) in pieces {
            let (w, name) = match term.split_once('*') {
                Some((w, n)) => (
                    w.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| format!("`--objective` = {s}: weight `{w}` is not a number; {rule}"))?,
                    n,
                ),
                None => (1.0, term.as_str()),
            };
            if name.starts_with("spectral_radius") {
                return Err(format!(
                    "`--objective` = {s}: spectral_radius(TS) is a constraint's metric (`--constraint 'spectral_radius(0.02) <= 0.99'`)"
                ));
            }
            let m = Metric::parse(name)
                .ok_or_else(|| format!("`--objective` = {s}: `{name}` is no metric; {rule}"))?;
            terms.push((sign * w, m));
        }
        Ok(Self {
            terms,
            text: s.to_string(),
        })
    }

    /// The value to minimize.
    pub fn value(&self, m: &Metrics) -> f64 {
        self.terms
            .iter()
            .map(|&(w, k)| w * k.sense() * m.get(k))
            .sum()
    }
}

/// A bound on a metric.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Constraint {
    pub metric: Metric,
    /// The sample period of `spectral_radius(TS)` (s).
    pub period: Option<f64>,
    /// `true` for `<=`, `false` for `>=`.
    pub upper: bool,
    pub bound: f64,
    pub text: String,
}

impl Constraint {
    /// `peak_torque <= 0.5`, `decay_rate >= 0.2`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let rule = format!(
            "a constraint is `METRIC <= VALUE` or `METRIC >= VALUE`, METRIC one of {} (spectral_radius with its period: spectral_radius(0.02))",
            known()
        );
        let (lhs, rhs, upper) = if let Some((l, r)) = s.split_once("<=") {
            (l, r, true)
        } else if let Some((l, r)) = s.split_once(">=") {
            (l, r, false)
        } else {
            return Err(format!("`--constraint` = {s}: no `<=` or `>=`; {rule}"));
        };
        let name = lhs.trim();
        let mut period = None;
        let metric = if let Some(arg) = name.strip_prefix("spectral_radius(").and_then(|r| r.strip_suffix(')')) {
            let ts = arg.trim().parse::<f64>().ok().filter(|t| t.is_finite() && *t > 0.0).ok_or_else(|| {
                format!("`--constraint` = {s}: the period `{arg}` is not a number > 0 (s); {rule}")
            })?;
            period = Some(ts);
            Metric::SpectralRadius
        } else {
            Metric::parse(name)
                .filter(|m| *m != Metric::SpectralRadius)
                .ok_or_else(|| format!("`--constraint` = {s}: `{name}` is no metric; {rule}"))?
        };
        let bound = rhs
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`--constraint` = {s}: `{}` is not a finite number; {rule}", rhs.trim()))?;
        Ok(Self {
            metric,
            period,
            upper,
            bound,
            text: s.to_string(),
        })
    }

    /// How far `v` breaks the bound (0 when it holds; NaN breaks it by infinity).
    fn violation(&self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::INFINITY;
        }
        if self.upper {
            (v - self.bound).max(0.0)
        } else {
            (self.bound - v).max(0.0)
        }
    }
}

/// How a robust design aggregates a metric over the `[uncertainty]` samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Aggregate {
    /// The worst sample: the least decay rate, the largest of the others.
    Worst,
    /// The 95% quantile in the bad direction (nearest rank): the 5% quantile of the decay
    /// rate, the 95% of the others. With 20 samples or fewer it is the worst.
    Q95,
}

impl Aggregate {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "worst" => Ok(Self::Worst),
            "q95" => Ok(Self::Q95),
            _ => Err(format!("`--robust` = {s}: the choices are worst and q95")),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Worst => "worst",
            Self::Q95 => "q95",
        }
    }
    /// The aggregate of `v` for a metric entering with `sense` (see [`Metric`]); NaN if
    /// any is.
    fn of(self, v: &mut [f64], sense: f64) -> f64 {
        if v.iter().any(|x| x.is_nan()) {
            return f64::NAN;
        }
        // Sorted from best to worst.
        v.sort_by(|a, b| (sense * a).total_cmp(&(sense * b)));
        let n = v.len();
        match self {
            Self::Worst => v[n - 1],
            Self::Q95 => v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1],
        }
    }
}

/// The samples a robust design evaluates every point on: the same draws at every point,
/// so that the optimizer sees a deterministic function.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    pub aggregate: Aggregate,
    pub seed: u64,
    /// One value per `[uncertainty]` key, per sample.
    pub samples: Vec<Vec<f64>>,
}

/// A point's metrics; NaN where not computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics([f64; 9]);

impl Default for Metrics {
    fn default() -> Self {
        Self([f64::NAN; 9])
    }
}

impl Metrics {
    pub fn get(&self, m: Metric) -> f64 {
        self.0[METRICS.iter().position(|x| *x == m).unwrap()]
    }
    fn set(&mut self, m: Metric, v: f64) {
        self.0[METRICS.iter().position(|x| *x == m).unwrap()] = v;
    }
}

/// Why a point is infeasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Feasible,
    /// The scenario with these values is invalid, or its run failed.
    Invalid,
    /// The law's stability condition fails.
    Uncertified,
    /// The decay rate could not be certified by counting.
    DecayUncertified,
    /// A constraint is violated.
    Violated,
}

impl Status {
    pub fn code(self) -> f64 {
        match self {
            Status::Feasible => 0.0,
            Status::Invalid => 1.0,
            Status::Uncertified => 2.0,
            Status::DecayUncertified => 3.0,
            Status::Violated => 4.0,
        }
    }
}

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
    pub fn robust(mut self, aggregate: Aggregate, samples: usize, seed: u64) -> Result<Self, AnalysisError> {
        let keys = &self.base.uncertainty;
        if keys.is_empty() {
            return Err(AnalysisError::Input(format!(
                "`--robust`: {} has no [uncertainty] table to draw samples from",
                self.source
            )));
        }
        if samples < 1 {
            return Err(AnalysisError::Input("`--samples` = 0: a robust design needs at least 1".into()));
        }
        for k in keys {
            if k.table == "law" && self.vars.iter().any(|v| v.key == k.key) {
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
                    "`--vary` names law.{} twice; each key once",
                    v.key
                )));
            }
            with_value(&base.text, "law", &v.key, v.lo).map_err(|e| {
                AnalysisError::Input(format!("`--vary` = {}: {e} to vary", v.key))
            })?;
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
        for m in [Metric::PhaseMargin, Metric::ModulusMargin, Metric::DelayMargin] {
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
        self.objective.terms.iter().any(|t| t.1 == m) || self.constraints.iter().any(|c| c.metric == m)
    }

    /// The scenario text at `p`.
    pub fn text_at(&self, p: &[f64]) -> Result<String, String> {
        let mut text = self.base.text.clone();
        for (v, &x) in self.vars.iter().zip(p) {
            text = with_value(&text, "law", &v.key, x)?;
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
            .map(|(v, x)| format!("law.{} = {x}", v.key))
            .collect::<Vec<_>>()
            .join(", ");
        Scenario::parse(&text, &format!("{} with {label}", self.source), &self.base.name, &self.ov)
            .map_err(|e| e.to_string())
    }

    /// The linear law at `p`, if the scenario is valid there.
    pub fn law_at(&self, p: &[f64]) -> Option<LinearLaw> {
        self.scenario_at(p).ok().map(|s| s.law.controller().law())
    }

    /// The initial point: the scenario's own values, clamped into the box.
    pub fn initial(&self) -> Vec<f64> {
        let doc: Option<toml::Value> = toml::from_str(&self.base.text).ok();
        self.vars
            .iter()
            .map(|v| {
                let mut node = doc.as_ref().and_then(|d| d.get("law"));
                for part in v.key.split('.') {
                    node = node.and_then(|n| n.get(part));
                }
                let x = node
                    .and_then(|n| n.as_float().or_else(|| n.as_integer().map(|i| i as f64)))
                    .unwrap_or(0.5 * (v.lo + v.hi));
                x.clamp(v.lo, v.hi)
            })
            .collect()
    }

    /// The metrics of one scenario (the point, or one of its robust samples), or why it is
    /// infeasible with the optimizer's penalty.
    fn measure(&self, sc: &Scenario) -> Result<(Metrics, Option<DecayRate>), (Status, String, f64)> {
        let ctrl = sc.law.controller();
        let cert = ctrl.certificate();
        if cert.verdict != Verdict::Holds {
            let why = format!(
                "{} {}: {}",
                cert.condition,
                if cert.verdict == Verdict::Fails { "fails" } else { "not certified" },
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
        if [Metric::PhaseMargin, Metric::ModulusMargin, Metric::DelayMargin].iter().any(|m| self.uses(*m)) {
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
        let measured: Vec<Result<(Metrics, Option<DecayRate>), (Status, String, f64)>> = if scs.len() > 1 {
            scs.par_iter().map(|s| self.measure(s)).collect()
        } else {
            scs.iter().map(|s| self.measure(s)).collect()
        };
        let mut per = Vec::with_capacity(measured.len());
        for (i, m) in measured.into_iter().enumerate() {
            match m {
                Ok(x) => per.push(x),
                Err((st, why, pen)) => {
                    let why = if self.robust.is_some() { format!("sample {i}: {why}") } else { why };
                    return fail(e, st, why, pen);
                }
            }
        }
        if self.robust.is_none() {
            let (m, d) = per.pop().expect("one scenario");
            e.metrics = m;
            e.decay = d;
        } else {
            let agg = self.robust.as_ref().unwrap().aggregate;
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
                .map(|c| format!("{} ({} = {:.6e})", c.text, c.metric.name(), e.metrics.get(c.metric)))
                .collect();
            let pen = 1e6 * (1.0 + violation.min(1e5));
            return fail(e, Status::Violated, format!("violates {}", broken.join(", ")), pen);
        }
        e.objective = self.objective.value(&e.metrics);
        if !e.objective.is_finite() {
            let why = format!("the objective is {} (a metric is undefined, e.g. theta did not settle)", e.objective);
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
        let Ok(sc) = self.scenario_at(&e.params) else { return };
        let Ok(scs) = self.measured_at(&sc) else { return };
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
                "decay rate {:.9}{} not certified: the count finds poles right of -alpha (1 - 1e-3)",
                c.alpha,
                if self.robust.is_some() { format!(" of sample {i}") } else { String::new() }
            );
            e.penalty = 1e9;
            e.objective = f64::NAN;
        }
        // The weakest margin speaks for all.
        let worst_margin = certs.iter().map(|c| c.margin.unwrap_or(f64::NAN)).fold(0.0, f64::max);
        let points = certs.iter().map(|c| c.points).sum();
        e.decay = certs
            .iter()
            .min_by(|a, b| a.alpha.total_cmp(&b.alpha))
            .cloned()
            .map(|mut c| {
                c.margin = c.margin.map(|_| worst_margin);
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
    let Some(&first) = theta.first() else {
        return f64::NAN;
    };
    let band = SETTLING_BAND * first.abs();
    match theta.iter().rposition(|x| x.abs() > band) {
        None => t[0],
        Some(i) if i + 1 == theta.len() => f64::NAN,
        Some(i) => {
            let (a, b) = (theta[i].abs(), theta[i + 1].abs());
            t[i] + (t[i + 1] - t[i]) * (a - band) / (a - b)
        }
    }
}

/// Which optimizer searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Optimizer {
    NelderMead,
    Swarm,
}

impl Optimizer {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "nelder-mead" | "nm" => Ok(Self::NelderMead),
            "swarm" | "pso" | "particle-swarm" => Ok(Self::Swarm),
            _ => Err(format!(
                "`--optimizer` = {s}: the optimizers are nelder-mead and swarm (particle swarm)"
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::NelderMead => "nelder-mead",
            Self::Swarm => "swarm",
        }
    }
}

/// How to search.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Options {
    pub optimizer: Optimizer,
    /// Evaluations in all (the search's; the polish adds its own few).
    pub budget: usize,
    pub multistart: usize,
    pub seed: u64,
    /// Run the active-set polish (decay-rate objectives).
    pub polish: bool,
}

/// What the polish did.
#[derive(Debug, Clone)]
pub struct Polish {
    /// The solution adopted, if one improved on the search.
    pub adopted: Option<Coalescence>,
    /// Candidate active sets tried and solved.
    pub tried: usize,
    pub solved: usize,
    /// Why nothing was adopted, when so.
    pub note: String,
}

/// The outcome of a search.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub initial: Evaluation,
    /// The best feasible point, if any.
    pub best: Option<Evaluation>,
    /// Every evaluation, by start, then in the order made.
    pub history: Vec<Evaluation>,
    pub polish: Option<Polish>,
    /// Stopped by the flag before the budget was spent.
    pub interrupted: bool,
}

/// The per-start search state: evaluations made and the best feasible value so far.
struct Start<'a> {
    problem: &'a Problem,
    start: usize,
    budget: usize,
    stop: &'a AtomicBool,
    done: &'a AtomicUsize,
    tick: &'a (dyn Fn(usize) + Sync),
    history: Mutex<Vec<Evaluation>>,
    best: Mutex<f64>,
}

impl Start<'_> {
    /// Evaluates the points in parallel, then certifies in order each that improves on the
    /// best so far, so that the outcome does not depend on the threads.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<f64>, argmin::core::Error> {
        let made = self.history.lock().unwrap().len();
        if self.stop.load(Ordering::Relaxed) || made >= self.budget {
            return Err(argmin::core::Error::msg("budget spent or interrupted"));
        }
        let take = points.len().min(self.budget - made);
        let mut evals: Vec<Evaluation> = points[..take]
            .par_iter()
            .map(|p| self.problem.evaluate_raw(p))
            .collect();
        let mut best = self.best.lock().unwrap();
        let mut costs = Vec::with_capacity(points.len());
        for e in &mut evals {
            e.start = self.start;
            if e.feasible() && e.objective < *best {
                self.problem.certify(e);
                if e.feasible() {
                    *best = e.objective;
                }
            }
            costs.push(Problem::cost(e));
        }
        // Points past the budget get the worst penalty (the swarm asks in batches).
        costs.resize(points.len(), 1e12);
        self.done.fetch_add(take, Ordering::Relaxed);
        (self.tick)(self.done.load(Ordering::Relaxed));
        self.history.lock().unwrap().extend(evals);
        Ok(costs)
    }
}

/// Nelder-Mead in the box coordinates `z` (see the module docs).
struct InZ<'a, 'b>(&'a Start<'b>);

impl argmin::core::CostFunction for InZ<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, z: &Self::Param) -> Result<f64, argmin::core::Error> {
        let p: Vec<f64> = self.0.problem.vars.iter().zip(z).map(|(v, &z)| v.from_z(z)).collect();
        Ok(self.0.evaluate(&[p])?[0])
    }
}

/// The swarm in the gains themselves (argmin keeps its particles in the box).
struct InP<'a, 'b>(&'a Start<'b>);

impl argmin::core::CostFunction for InP<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.0.evaluate(std::slice::from_ref(p))?[0])
    }
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Self::Param> + argmin::core::SyncAlias,
        Self::Output: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        let pts: Vec<Vec<f64>> = params
            .iter()
            .map(|p| {
                let p: &Vec<f64> = p.borrow();
                // The swarm may step a hair outside; the box is the problem's.
                p.iter()
                    .zip(&self.0.problem.vars)
                    .map(|(x, v)| x.clamp(v.lo, v.hi))
                    .collect()
            })
            .collect();
        self.0.evaluate(&pts)
    }
}

/// The starting points: the scenario's own values, then uniform draws in the box from
/// ChaCha20 stream `start` of the seed.
pub fn starts(problem: &Problem, k: usize, seed: u64) -> Vec<Vec<f64>> {
    use rand_chacha::rand_core::RngCore;
    let mut out = vec![problem.initial()];
    for i in 1..k {
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        rng.set_stream(i as u64);
        out.push(
            problem
                .vars
                .iter()
                .map(|v| {
                    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    v.lo + (v.hi - v.lo) * u
                })
                .collect(),
        );
    }
    out
}

/// Runs the search (and the polish), stopping early when `stop` is set; `tick` sees the
/// number of evaluations made.
pub fn search(
    problem: &Problem,
    opts: &Options,
    stop: &AtomicBool,
    tick: &(dyn Fn(usize) + Sync),
) -> Outcome {
    let mut initial = problem.evaluate_raw(&problem.initial());
    initial.phase = "initial";
    problem.certify(&mut initial);
    // A budget of 0 evaluates the scenario's own point alone.
    let k = if opts.budget == 0 { 0 } else { opts.multistart.max(1) };
    let per = (opts.budget / k.max(1)).max(problem.vars.len() + 2);
    let done = AtomicUsize::new(0);
    let runs: Vec<(usize, Vec<Evaluation>)> = starts(problem, k, opts.seed)
        .into_iter()
        .take(k)
        .collect::<Vec<_>>()
        .into_par_iter()
        .enumerate()
        .map(|(i, p0)| {
            let st = Start {
                problem,
                start: i,
                budget: per,
                stop,
                done: &done,
                tick,
                history: Mutex::new(Vec::new()),
                best: Mutex::new(f64::INFINITY),
            };
            run_start(&st, opts, &p0, i);
            (i, st.history.into_inner().unwrap())
        })
        .collect();
    let mut history: Vec<Evaluation> = runs.into_iter().flat_map(|(_, h)| h).collect();
    let interrupted = stop.load(Ordering::Relaxed);
    let pick = |h: &[Evaluation]| -> Option<Evaluation> {
        h.iter()
            .filter(|e| e.feasible() && e.decay.as_ref().is_none_or(|d| d.margin.is_some()))
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .cloned()
    };
    let mut best = pick(&history);
    if initial.feasible() && best.as_ref().is_none_or(|b| initial.objective < b.objective) {
        best = Some(initial.clone());
    }
    let decay_only = problem.objective.terms.len() == 1
        && problem.objective.terms[0].1 == Metric::DecayRate
        && problem.objective.terms[0].0 > 0.0;
    let polish = match (&best, opts.polish && decay_only && !interrupted && problem.robust.is_none()) {
        (Some(b), true) => {
            let (pol, evals) = polish(problem, b);
            history.extend(evals);
            if pol.adopted.is_some() {
                best = pick(&history);
            }
            Some(pol)
        }
        _ => None,
    };
    Outcome {
        initial,
        best,
        history,
        polish,
        interrupted,
    }
}

fn run_start(st: &Start, opts: &Options, p0: &[f64], i: usize) {
    use argmin::core::Executor;
    let n = st.problem.vars.len();
    match opts.optimizer {
        Optimizer::NelderMead => {
            let z0: Vec<f64> = st.problem.vars.iter().zip(p0).map(|(v, &p)| v.to_z(p)).collect();
            let mut simplex = vec![z0.clone()];
            for j in 0..n {
                let mut z = z0.clone();
                // A step of a fifth of the box near its middle; away from z = 0, where
                // the map is flat.
                z[j] = if z[j] < 2.5 { z[j] + 0.45 } else { z[j] - 0.45 };
                simplex.push(z);
            }
            let Ok(nm) = argmin::solver::neldermead::NelderMead::new(simplex).with_sd_tolerance(1e-15) else {
                return;
            };
            let r = Executor::new(InZ(st), nm)
                .configure(|s| s.max_iters(st.budget as u64))
                .run();
            let _ = r;
        }
        Optimizer::Swarm => {
            let lo: Vec<f64> = st.problem.vars.iter().map(|v| v.lo).collect();
            let hi: Vec<f64> = st.problem.vars.iter().map(|v| v.hi).collect();
            let particles = (10 * n).max(12);
            let mut rng = ChaCha20Rng::seed_from_u64(opts.seed);
            rng.set_stream(1000 + i as u64);
            let pso = argmin::solver::particleswarm::ParticleSwarm::new((lo, hi), particles)
                .with_rng_generator(rng);
            let iters = (st.budget / particles).max(1) as u64;
            let _ = Executor::new(InP(st), pso)
                .configure(|s| s.max_iters(iters))
                .run();
        }
    }
}

/// The active-set polish from the best point `b`: every candidate structure solved, the
/// solutions inside the box evaluated and certified by counting, the best adopted when it
/// beats `b`.
pub fn polish(problem: &Problem, b: &Evaluation) -> (Polish, Vec<Evaluation>) {
    let mut out = Polish {
        adopted: None,
        tried: 0,
        solved: 0,
        note: String::new(),
    };
    let Ok(sc) = problem.scenario_at(&b.params) else {
        out.note = "the best point's scenario did not parse".into();
        return (out, Vec::new());
    };
    let plant = sc.plant();
    let rt = RootTorque::new(&plant);
    let poles = match crate::analysis::modes::closed_loop_poles_by(
        &plant,
        &sc.law.controller().law(),
        crate::analysis::pencil::LoopT::Reaction,
        crate::analysis::modes::Method::Band,
        crate::analysis::modes::SLOWEST,
        &mut |_| {},
    ) {
        Ok(mut s) => {
            s.sort_by(|a, b| b.re.total_cmp(&a.re));
            s.truncate(12);
            s
        }
        Err(e) => {
            out.note = format!("poles at the best point: {e}");
            return (out, Vec::new());
        }
    };
    let bounds: Vec<(f64, f64)> = problem.vars.iter().map(|v| (v.lo, v.hi)).collect();
    let law_of = |p: &[f64]| problem.law_at(p);
    let cands = candidates(&b.params, &bounds, &poles);
    out.tried = cands.len();
    let mut sols: Vec<Coalescence> = cands
        .par_iter()
        .filter_map(|(st, s0, w)| solve(&rt, &law_of, st, &b.params, *s0, w))
        .filter(|c| {
            c.params
                .iter()
                .zip(&bounds)
                .all(|(x, (lo, hi))| *x >= *lo - 1e-12 * (hi - lo) && *x <= *hi + 1e-12 * (hi - lo))
                && c.omegas.iter().all(|w| *w > 1e-8 * c.s0.abs())
        })
        .collect();
    out.solved = sols.len();
    // The fastest first; the first that is feasible and certified, and beats the search, wins.
    sols.sort_by(|a, c| a.s0.total_cmp(&c.s0));
    let mut evals = Vec::new();
    for c in sols {
        let alpha = -c.s0;
        if !(alpha > b.metrics.get(Metric::DecayRate)) {
            break;
        }
        let params: Vec<f64> = c
            .params
            .iter()
            .zip(&bounds)
            .map(|(x, (lo, hi))| x.clamp(*lo, *hi))
            .collect();
        let mut e = problem.evaluate_raw(&params);
        e.phase = "polish";
        e.start = usize::MAX;
        if e.feasible() {
            // The coalescence's own rate: the eigensolver's is off by eps^(1/3) there.
            e.metrics.set(Metric::DecayRate, alpha);
            e.objective = problem.objective.value(&e.metrics);
            let sc = problem.scenario_at(&params).expect("evaluated above");
            let rightmost = e.decay.as_ref().map(|d| d.rightmost.clone()).unwrap_or_default();
            let cert = certify(&sc.plant(), &sc.law.controller().law(), alpha, rightmost);
            if cert.margin.is_none() {
                e.status = Status::DecayUncertified;
                e.why = format!(
                    "the coalescence at s0 = {:.12} ({}) has poles to its right",
                    c.s0,
                    c.structure.describe(&problem.vars.iter().map(|v| v.key.clone()).collect::<Vec<_>>())
                );
                e.objective = f64::NAN;
            }
            e.decay = Some(cert);
        }
        let ok = e.feasible();
        evals.push(e);
        if ok {
            out.adopted = Some(c);
            break;
        }
    }
    if out.adopted.is_none() {
        out.note = format!(
            "none of the {} active sets solved ({} tried) beat the search and certified",
            out.solved, out.tried
        );
    }
    (out, evals)
}

/// The decay rate lost when every varied gain is scaled by `1 + rel` (fragility), by the
/// eigensolver (over the robust samples, aggregated, for a robust design).
pub fn fragility(problem: &Problem, p: &[f64], alpha: f64, rel: f64) -> f64 {
    let q: Vec<f64> = p.iter().map(|x| x * (1.0 + rel)).collect();
    alpha - problem.evaluate_raw(&q).metrics.get(Metric::DecayRate)
}
