//! `study montecarlo`: a variant per sample. Sample `i` draws from stream `i` of the seed,
//! so which shard or thread runs it does not change it.

use super::driver::{execute, meta, Common, Def, Named};
use crate::analysis::budget;
use crate::analysis::montecarlo::{
    metric, sample, sample_scenario, summarize, Sample, SampleRun, METRICS,
};
use crate::cli::args::MonteCarloArgs;
use crate::cli::input::{load, CliError};
use crate::cli::progress::Progress;
use crate::io::shards::{Record, StudyMeta};
use crate::io::TableFile;
use crate::scenario::{Overrides, Scenario};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Plan {
    scenario: Named,
    samples: u64,
    seed: u64,
    ov: Overrides,
    /// Each sample's error budget (`--error-budget`); absent in older plans.
    #[serde(default)]
    budget: bool,
}

pub(super) struct MonteCarlo {
    meta: StudyMeta,
    plan: Plan,
    base: Scenario,
}

impl MonteCarlo {
    pub fn from_plan(plan: Plan, sources: &[String]) -> Result<Self, CliError> {
        let source = sources.first().cloned().unwrap_or_default();
        let base = Scenario::parse(&plan.scenario.text, &source, &plan.scenario.name, &plan.ov)?;
        if base.uncertainty.is_empty() {
            return Err(CliError::Input(format!(
                "{source}: `[uncertainty]` is missing or empty: a Monte Carlo study needs at least one uncertain [plant] or [law] key"
            )));
        }
        Ok(Self {
            meta: meta("montecarlo", &plan, sources, plan.samples),
            plan,
            base,
        })
    }
}

pub(super) fn run(a: &MonteCarloArgs) -> Result<(), CliError> {
    let common = Common::new(&a.out, &a.run)?;
    let ov = Overrides {
        elements: a.elements,
        dt: a.dt,
        t_end: a.t_end,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    let plan = Plan {
        scenario: Named::of(&base),
        samples: a.samples,
        seed: a.seed,
        ov,
        budget: a.error_budget,
    };
    let def = MonteCarlo::from_plan(plan, &[a.scenario.display().to_string()])?;
    execute(&def, common)
}

/// A sample's record: the values drawn, then its rejection or its metrics.
fn to_record(s: &Sample) -> Record {
    let mut rec = Record::new(s.index);
    rec.put("values", s.values.clone());
    match &s.outcome {
        Err(why) => {
            rec.text("rejected", why);
        }
        Ok(r) => {
            for (name, _) in METRICS {
                rec.put1(name, metric(r, name));
            }
            rec.put1("certified", f64::from(u8::from(r.certified)))
                .put1("increases", r.increases as f64);
        }
    }
    rec
}

fn from_record(r: &Record) -> Sample {
    let outcome = match r.get_text("rejected") {
        Some(why) => Err(why.to_string()),
        None => Ok(SampleRun {
            certified: r.get1("certified") == 1.0,
            spectral_abscissa: r.get1("spectral_abscissa"),
            final_abs_theta: r.get1("final_abs_theta"),
            peak_tau: r.get1("peak_tau"),
            settling_time: r.get1("settling_time"),
            lyapunov_ratio: r.get1("lyapunov_ratio"),
            increases: r.get1("increases") as u64,
            max_increase: r.get1("max_increase"),
        }),
    };
    Sample {
        index: r.index,
        values: r.get("values").to_vec(),
        outcome,
    }
}

impl Def for MonteCarlo {
    fn meta(&self) -> &StudyMeta {
        &self.meta
    }

    fn default_out(&self) -> PathBuf {
        PathBuf::from(format!("slewlab-study-montecarlo-{}.h5", self.base.name))
    }

    fn run(&self, v: u64, _: &Progress) -> Result<Record, CliError> {
        let s = sample(&self.base, self.plan.seed, v, &self.plan.ov)?;
        let mut rec = to_record(&s);
        if self.plan.budget && s.outcome.is_ok() {
            // The sample's scenario again (the same draw), with its budget.
            if let Ok(sc) = sample_scenario(&self.base, &s.values, v, &self.plan.ov)? {
                let source = format!("{} sample {v}", self.meta.sources);
                let b = budget::of_scenario(&sc, &self.plan.ov, &source)?;
                for (name, x) in b.columns() {
                    rec.put1(&name, x);
                }
            }
        }
        Ok(rec)
    }

    fn assemble(&self, records: &[Record], out: &Path, png: Option<&Path>) -> Result<(), CliError> {
        let base = &self.base;
        let samples: Vec<Sample> = records.iter().map(from_record).collect();
        println!(
            "Monte Carlo of {}: {} samples, seed {}, {} elements, to t = {} s (in parallel)",
            base.name, self.plan.samples, self.plan.seed, base.elements, base.config.t_end
        );
        for u in &base.uncertainty {
            println!("  {:<24} {}", u.path(), u.dist.describe());
        }
        let sum = summarize(&base.uncertainty, &samples);
        println!(
            "ran {} of {} ({} rejected); certified {:.1}%, stable (spectral abscissa < 0) {:.1}%",
            sum.samples - sum.rejected,
            sum.samples,
            sum.rejected,
            100.0 * sum.certified,
            100.0 * sum.stable
        );
        println!(
            "{:>20} {:>14} {:>14} {:>14}",
            "quantiles", "5%", "50%", "95%"
        );
        for (name, q) in &sum.quantiles {
            println!("{name:>20} {:>14.6e} {:>14.6e} {:>14.6e}", q[0], q[1], q[2]);
        }
        if let Some((key, rho)) = &sum.most_sensitive {
            println!("most sensitive: {key} (rank correlation with final |theta| {rho:+.3})");
        }
        for s in samples.iter().filter(|s| s.outcome.is_err()).take(5) {
            if let Err(why) = &s.outcome {
                println!("  rejected sample {}: {}", s.index, why.replace('\n', " "));
            }
        }
        let col = |f: &dyn Fn(&SampleRun) -> f64| -> Vec<f64> {
            samples
                .iter()
                .map(|s| s.outcome.as_ref().map_or(f64::NAN, f))
                .collect()
        };
        let table = TableFile::create(out, true)?;
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "scenario", &base.text)?;
        table.num("/", "seed", self.plan.seed as f64)?;
        table.num("/", "samples", self.plan.samples as f64)?;
        table.num("/", "rejected", sum.rejected as f64)?;
        table.num("/", "fraction_certified", sum.certified)?;
        table.num("/", "fraction_stable", sum.stable)?;
        let index: Vec<f64> = samples.iter().map(|s| s.index as f64).collect();
        table.dataset(
            "index",
            &index,
            "1",
            "the sample's index (its stream of the seed)",
        )?;
        for (k, u) in base.uncertainty.iter().enumerate() {
            let v: Vec<f64> = samples.iter().map(|s| s.values[k]).collect();
            table.dataset(
                &format!("values/{}", u.path()),
                &v,
                "scenario units",
                &format!("drawn from {}", u.dist.describe()),
            )?;
        }
        let rejected: Vec<f64> = samples
            .iter()
            .map(|s| f64::from(u8::from(s.outcome.is_err())))
            .collect();
        table.dataset(
            "rejected",
            &rejected,
            "1",
            "1 where the sample broke a rule and was not run (NaN metrics)",
        )?;
        let reasons: Vec<String> = samples
            .iter()
            .filter_map(|s| {
                s.outcome
                    .as_ref()
                    .err()
                    .map(|w| format!("{}: {w}", s.index))
            })
            .collect();
        table.attr("/", "rejections", &reasons.join("\n"))?;
        table.dataset(
            "certified",
            &col(&|r| f64::from(u8::from(r.certified))),
            "1",
            "1 where the law's stability condition holds",
        )?;
        table.dataset(
            "increases",
            &col(&|r| r.increases as f64),
            "1",
            "steps where M rose above its round-off tolerance",
        )?;
        for (name, unit) in METRICS {
            table.dataset(name, &col(&|r| metric(r, name)), unit, name)?;
        }
        if self.plan.budget {
            for (_, part) in budget::STUDY_PARTS {
                for (signal, units) in [("theta", "rad"), ("tau", "N m")] {
                    let name = format!("{part}_{signal}");
                    let v: Vec<f64> = records.iter().map(|r| r.get1(&name)).collect();
                    let mut ok: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
                    ok.sort_by(f64::total_cmp);
                    if !ok.is_empty() {
                        let q = |f: f64| {
                            ok[((f * ok.len() as f64).ceil() as usize).clamp(1, ok.len()) - 1]
                        };
                        println!(
                            "error budget {name:>20}: 5% {:.3e}, 50% {:.3e}, 95% {:.3e} {units}",
                            q(0.05),
                            q(0.5),
                            q(0.95)
                        );
                    }
                    table.dataset(
                        &format!("error_budget/{part}/{signal}"),
                        &v,
                        units,
                        "each sample's estimate of its largest error (NaN: rejected, or no such part)",
                    )?;
                }
            }
        }
        let p = table.finish()?;
        println!("wrote {}", p.display());
        if let (Some((key, _)), Some(png)) = (&sum.most_sensitive, png) {
            let k = base
                .uncertainty
                .iter()
                .position(|u| &u.path() == key)
                .expect("a key of the study");
            let x: Vec<f64> = samples.iter().map(|s| s.values[k]).collect();
            let theta = col(&|r| r.final_abs_theta);
            crate::plot::histogram_and_scatter(
                png,
                &format!(
                    "{}: final |theta| over {} samples",
                    base.name, self.plan.samples
                ),
                "final |theta| (rad)",
                &theta,
                (key, &x),
                30,
            )
            .map_err(|e| CliError::Run(e.to_string()))?;
            println!("wrote {}", png.display());
        }
        Ok(())
    }
}
