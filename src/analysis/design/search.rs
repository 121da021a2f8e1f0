//! The search: Nelder-Mead (argmin) in box coordinates or argmin's particle swarm, from
//! several starts in parallel, each point certified in order as it improves on the best;
//! then the active-set polish ([`super::coalesce`]) of a decay-rate design.

use super::certify::certify;
use super::coalesce::{candidates, solve, Coalescence, RootTorque};
use super::{Evaluation, Metric, Problem, Status};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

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
    /// Nelder-Mead stops when its simplex's values spread (their standard deviation) less
    /// than this times the initial point's |objective| (1 if infeasible), or when its share
    /// of the budget is spent.
    pub sd_tolerance: f64,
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
        let p: Vec<f64> = self
            .0
            .problem
            .vars
            .iter()
            .zip(z)
            .map(|(v, &z)| v.at_z(z))
            .collect();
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
    let scale = if initial.feasible() && initial.objective != 0.0 {
        initial.objective.abs()
    } else {
        1.0
    };
    // A budget of 0 evaluates the scenario's own point alone. Each start needs a simplex (n + 1 points) and a step: a small budget has fewer starts,
    // so that the starts never spend more than the budget between them.
    let least = problem.vars.len() + 2;
    let k = if opts.budget == 0 {
        0
    } else {
        opts.multistart.max(1).min((opts.budget / least).max(1))
    };
    let per = (opts.budget / k.max(1)).max(least);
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
            run_start(&st, opts, &p0, i, scale);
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
    if initial.feasible()
        && best
            .as_ref()
            .is_none_or(|b| initial.objective < b.objective)
    {
        best = Some(initial.clone());
    }
    let decay_only = problem.objective.terms.len() == 1
        && problem.objective.terms[0].1 == Metric::DecayRate
        && problem.objective.terms[0].0 > 0.0;
    let polish = match (
        &best,
        opts.polish && opts.budget > 0 && decay_only && !interrupted && problem.robust.is_none(),
    ) {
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

fn run_start(st: &Start, opts: &Options, p0: &[f64], i: usize, scale: f64) {
    use argmin::core::Executor;
    let n = st.problem.vars.len();
    match opts.optimizer {
        Optimizer::NelderMead => {
            let z0: Vec<f64> = st
                .problem
                .vars
                .iter()
                .zip(p0)
                .map(|(v, &p)| v.to_z(p))
                .collect();
            let mut simplex = vec![z0.clone()];
            for j in 0..n {
                let mut z = z0.clone();
                // A step of a fifth of the box near its middle; away from z = 0, where
                // the map is flat.
                z[j] = if z[j] < 2.5 { z[j] + 0.45 } else { z[j] - 0.45 };
                simplex.push(z);
            }
            let Ok(nm) = argmin::solver::neldermead::NelderMead::new(simplex)
                .with_sd_tolerance(opts.sd_tolerance * scale)
            else {
                return;
            };
            // The search's outcome is the history; a spent budget or a stop ends it by error.
            let _ = Executor::new(InZ(st), nm)
                .configure(|s| s.max_iters(st.budget as u64))
                .run();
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
    // The coalescence solves for law keys on the best point's plant: a plant key varied
    // would move that plant under it.
    if let Some(v) = problem
        .vars
        .iter()
        .find(|v| crate::analysis::gains::split_key(&v.key).0 != "law")
    {
        out.note = format!(
            "skipped: {} is a plant key, and the polish solves for law keys on one plant",
            v.key
        );
        return (out, Vec::new());
    }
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
    let mut sols: Vec<Coalescence> =
        cands
            .par_iter()
            .filter_map(|(st, s0, w)| solve(&rt, &law_of, st, &b.params, *s0, w))
            .filter(|c| {
                c.params.iter().zip(&bounds).all(|(x, (lo, hi))| {
                    *x >= *lo - 1e-12 * (hi - lo) && *x <= *hi + 1e-12 * (hi - lo)
                }) && c.omegas.iter().all(|w| *w > 1e-8 * c.s0.abs())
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
            let rightmost = e
                .decay
                .as_ref()
                .map(|d| d.rightmost.clone())
                .unwrap_or_default();
            let cert = certify(&sc.plant(), &sc.law.controller().law(), alpha, rightmost);
            if cert.margin.is_none() {
                e.status = Status::DecayUncertified;
                e.why = format!(
                    "the coalescence at s0 = {:.12} ({}) has poles to its right",
                    c.s0,
                    c.structure.describe(
                        &problem
                            .vars
                            .iter()
                            .map(|v| v.key.clone())
                            .collect::<Vec<_>>()
                    )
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
