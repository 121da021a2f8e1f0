//! Monte Carlo robustness (`slewlab study montecarlo`, issue 20): samples of the
//! scenario's `[uncertainty]` keys, each validated like any scenario and run, in parallel
//! (rayon). A sample that breaks a rule (say `EI <= 0`) is recorded as rejected with the
//! validation's message and not run. Sample `i` is drawn from its own stream of the seed
//! ([`crate::scenario::uncertainty::draw`]), so the study's results do not depend on how
//! its samples are split across threads, processes or machines.

use super::gains::with_value;
use super::modes::{closed_loop_poles_by, LoopT, Method, SLOWEST};
use super::AnalysisError;
use crate::control::Verdict;
use crate::scenario::uncertainty::draw;
use crate::scenario::{Overrides, PlantModel, Scenario, Uncertain};
use crate::sim::record::Recorder;
use rayon::prelude::*;

/// The band within which theta has settled: 2% of its initial distance from 0.
pub const SETTLING_BAND: f64 = 0.02;

/// What one sample gave.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleRun {
    /// Whether the law's stability condition holds for the sample's plant and gains.
    pub certified: bool,
    /// The largest real part of the closed loop's 20 slowest poles (1/s), from band Arnoldi
    /// on the FE model: where Kelvin-Voigt damping puts the spectral abscissa. NaN for the
    /// nonlinear models and digital laws, which have no such pencil.
    pub spectral_abscissa: f64,
    pub final_abs_theta: f64,
    pub peak_tau: f64,
    /// The earliest recorded time after which |theta| stays within [`SETTLING_BAND`] of
    /// |theta(0)| (s); NaN when it never does before t_end.
    pub settling_time: f64,
    /// `M(t_end) / M(0)`.
    pub lyapunov_ratio: f64,
    /// Steps at which the monitor saw M rise above its round-off tolerance, and the largest
    /// rise (J).
    pub increases: u64,
    pub max_increase: f64,
}

/// One sample: its index, its values (one per uncertain key) and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub index: u64,
    pub values: Vec<f64>,
    /// The run, or why the sample was rejected.
    pub outcome: Result<SampleRun, String>,
}

/// The sample scenario for `values`, validated; a broken rule gives the validation's
/// message as the rejection.
pub fn sample_scenario(
    base: &Scenario,
    values: &[f64],
    index: u64,
    ov: &Overrides,
) -> Result<Result<Scenario, String>, AnalysisError> {
    let mut text = base.text.clone();
    for (k, &v) in base.uncertainty.iter().zip(values) {
        text = with_value(&text, k.table, &k.key, v)
            .map_err(|e| AnalysisError::Input(format!("`uncertainty.{}`: {e}", k.key)))?;
    }
    let source = format!("{} sample {index}", base.name);
    Ok(Scenario::parse(&text, &source, &base.name, ov).map_err(|e| e.to_string()))
}

/// Runs one validated sample.
pub fn run_sample(sc: &Scenario) -> Result<SampleRun, AnalysisError> {
    let ctrl = sc.law.controller();
    let certified = ctrl.certificate().verdict == Verdict::Holds;
    let spectral_abscissa = if sc.model == PlantModel::Linear && sc.implementation.is_none() {
        let law = ctrl.law();
        closed_loop_poles_by(
            &sc.plant(),
            &law,
            LoopT::Reaction,
            Method::Band,
            SLOWEST,
            &mut |_| {},
        )
        .map(|p| p.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(10);
    let s = sim.run(&mut [&mut rec])?;
    Ok(SampleRun {
        certified,
        spectral_abscissa,
        final_abs_theta: s.final_theta.abs(),
        peak_tau: s.peak_tau,
        settling_time: settling_time(rec.signal("time"), rec.signal("hub/theta")),
        lyapunov_ratio: s.m_end / s.m0,
        increases: s.violations,
        max_increase: s.max_increase,
    })
}

/// The earliest time after which `|theta|` stays within [`SETTLING_BAND`] `|theta(0)|`;
/// NaN if the last sample is outside.
pub fn settling_time(t: &[f64], theta: &[f64]) -> f64 {
    match last_exit(theta) {
        Exit::Never => t[0],
        Exit::After(k, _) => t[k + 1],
        Exit::Outside => f64::NAN,
    }
}

/// Where `|theta|` last leaves [`SETTLING_BAND`] `|theta(0)|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exit {
    /// Inside from the first sample on.
    Never,
    /// Sample `k` is the last outside the band (whose half-width is the second field);
    /// `k + 1` is inside.
    After(usize, f64),
    /// The last sample is outside (or there is none).
    Outside,
}

/// The last exit of `|theta|` from the settling band.
pub fn last_exit(theta: &[f64]) -> Exit {
    let Some(&first) = theta.first() else {
        return Exit::Outside;
    };
    let band = SETTLING_BAND * first.abs();
    match theta.iter().rposition(|x| x.abs() > band) {
        None => Exit::Never,
        Some(k) if k + 1 < theta.len() => Exit::After(k, band),
        Some(_) => Exit::Outside,
    }
}

/// Samples `indices` of `base`'s `[uncertainty]` under `seed`, in parallel, in order;
/// `done` hears of each finished sample (from any thread).
pub fn study(
    base: &Scenario,
    seed: u64,
    indices: std::ops::Range<u64>,
    ov: &Overrides,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Sample>, AnalysisError> {
    if base.uncertainty.is_empty() {
        return Err(AnalysisError::Input(format!(
            "the scenario {} has no [uncertainty] table: a Monte Carlo study needs at least one uncertain key",
            base.name
        )));
    }
    indices
        .collect::<Vec<u64>>()
        .par_iter()
        .map(|&index| {
            let s = sample(base, seed, index, ov);
            done();
            s
        })
        .collect()
}

/// Sample `index` of the seed: drawn, validated and, unless rejected, run.
pub fn sample(
    base: &Scenario,
    seed: u64,
    index: u64,
    ov: &Overrides,
) -> Result<Sample, AnalysisError> {
    let values = draw(&base.uncertainty, seed, index);
    let outcome = match sample_scenario(base, &values, index, ov)? {
        Ok(sc) => Ok(run_sample(&sc)?),
        Err(why) => Err(why),
    };
    Ok(Sample {
        index,
        values,
        outcome,
    })
}

/// The study's summary: shares and quantiles over the samples that ran.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub samples: usize,
    pub rejected: usize,
    /// Shares of the samples that ran.
    pub certified: f64,
    pub stable: f64,
    /// The 5%, 50% and 95% quantiles (nearest rank) of each metric, by name.
    pub quantiles: Vec<(&'static str, [f64; 3])>,
    /// The uncertain key whose values correlate most with the final |theta| (Spearman's
    /// rank correlation), and that correlation.
    pub most_sensitive: Option<(String, f64)>,
}

/// The metrics the summary and the file report, by name, with their units.
pub const METRICS: [(&str, &str); 6] = [
    ("final_abs_theta", "rad"),
    ("peak_tau", "N m"),
    ("settling_time", "s"),
    ("lyapunov_ratio", "1"),
    ("spectral_abscissa", "1/s"),
    ("max_increase", "J"),
];

/// The metric `name` of a run.
pub fn metric(r: &SampleRun, name: &str) -> f64 {
    match name {
        "final_abs_theta" => r.final_abs_theta,
        "peak_tau" => r.peak_tau,
        "settling_time" => r.settling_time,
        "lyapunov_ratio" => r.lyapunov_ratio,
        "spectral_abscissa" => r.spectral_abscissa,
        "max_increase" => r.max_increase,
        _ => f64::NAN,
    }
}

fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    for (rank, &i) in idx.iter().enumerate() {
        r[i] = rank as f64;
    }
    r
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Summarizes `samples` drawn over `keys`.
pub fn summarize(keys: &[Uncertain], samples: &[Sample]) -> Summary {
    let ran: Vec<(&Sample, &SampleRun)> = samples
        .iter()
        .filter_map(|s| s.outcome.as_ref().ok().map(|r| (s, r)))
        .collect();
    let n = ran.len().max(1) as f64;
    let share =
        |f: &dyn Fn(&SampleRun) -> bool| ran.iter().filter(|(_, r)| f(r)).count() as f64 / n;
    let quantiles = METRICS
        .iter()
        .map(|&(name, _)| {
            let mut v: Vec<f64> = ran
                .iter()
                .map(|(_, r)| metric(r, name))
                .filter(|x| !x.is_nan())
                .collect();
            v.sort_by(f64::total_cmp);
            let q = |p: f64| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
                }
            };
            (name, [q(0.05), q(0.5), q(0.95)])
        })
        .collect();
    let theta: Vec<f64> = ran.iter().map(|(_, r)| r.final_abs_theta).collect();
    let most_sensitive = if ran.len() > 2 {
        keys.iter()
            .enumerate()
            .map(|(k, u)| {
                let x: Vec<f64> = ran.iter().map(|(s, _)| s.values[k]).collect();
                (u.path(), correlation(&ranks(&x), &ranks(&theta)))
            })
            .filter(|(_, c)| c.is_finite())
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    } else {
        None
    };
    Summary {
        samples: samples.len(),
        rejected: samples.len() - ran.len(),
        certified: share(&|r| r.certified),
        stable: share(&|r| r.spectral_abscissa < 0.0),
        quantiles,
        most_sensitive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_is_the_last_exit_from_the_band() {
        // theta = cos(t) e^-t from 1: within 2% for good once e^-t < 0.02 bounds it, at
        // the first sample after the last one outside.
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 0.005).collect();
        let th: Vec<f64> = t.iter().map(|&x| (3.0 * x).cos() * (-x).exp()).collect();
        let ts = settling_time(&t, &th);
        let last_out = t
            .iter()
            .zip(&th)
            .filter(|(_, y)| y.abs() > 0.02)
            .map(|(x, _)| *x)
            .fold(0.0, f64::max);
        assert!(
            (ts - (last_out + 0.005)).abs() < 1e-12,
            "{ts} vs {last_out}"
        );
        assert!(ts < (50f64).ln() + 0.01 && ts > 3.0, "{ts}");
        // Still outside at the end: not settled.
        assert!(settling_time(&t[..400], &th[..400]).is_nan());
    }
}
