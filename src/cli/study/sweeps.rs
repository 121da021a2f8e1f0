//! `study gains` (a variant per value of the swept law key) and `study decay` (a variant
//! per scenario file).

use super::driver::{execute, list, meta, Common, Def, Named};
use crate::analysis::budget;
use crate::analysis::decay::decay;
use crate::analysis::gains::{run_variant, variants};
use crate::cli::args::{DecayArgs, GainArgs};
use crate::cli::input::{linear_model_only, load, CliError};
use crate::cli::progress::Progress;
use crate::io::shards::{Record, StudyMeta};
use crate::io::TableFile;
use crate::scenario::{Overrides, Scenario};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct GainPlan {
    scenario: Named,
    key: String,
    values: Vec<f64>,
    ov: Overrides,
    /// Each variant's error budget (`--error-budget`); absent in older plans.
    #[serde(default)]
    budget: bool,
}

pub(super) struct Gains {
    meta: StudyMeta,
    plan: GainPlan,
    base: Scenario,
    variants: Vec<Scenario>,
}

impl Gains {
    pub fn from_plan(plan: GainPlan, sources: &[String]) -> Result<Self, CliError> {
        let source = sources.first().cloned().unwrap_or_default();
        let base = Scenario::parse(&plan.scenario.text, &source, &plan.scenario.name, &plan.ov)?;
        let variants = variants(&base, &source, &plan.key, &plan.values, &plan.ov)?;
        Ok(Self {
            meta: meta("gains", &plan, sources, plan.values.len() as u64),
            plan,
            base,
            variants,
        })
    }
}

/// `study gains`: the sweep's table and HDF5 file.
pub(super) fn run_gains(a: &GainArgs) -> Result<(), CliError> {
    let common = Common::new(&a.out, &a.run)?;
    let values = list("--values", &a.values)?;
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    let plan = GainPlan {
        scenario: Named::of(&base),
        key: a.key.clone(),
        values,
        ov,
        budget: a.error_budget,
    };
    let def = Gains::from_plan(plan, &[a.scenario.display().to_string()])?;
    execute(&def, common)
}

const GAIN_COLUMNS: [(&str, &str, &str); 4] = [
    ("final_theta", "rad", "theta at t_end"),
    ("peak_tau", "N m", "max |tau|"),
    ("lyapunov_ratio", "1", "M(t_end) / M(0)"),
    ("decay_rate", "1/s", "-slope of ln M over the second half"),
];

impl Def for Gains {
    fn meta(&self) -> &StudyMeta {
        &self.meta
    }

    fn default_out(&self) -> PathBuf {
        PathBuf::from(format!("slewlab-study-gains-{}.h5", self.base.name))
    }

    fn has_png(&self) -> bool {
        false
    }

    fn run(&self, v: u64, _: &Progress) -> Result<Record, CliError> {
        let sc = &self.variants[v as usize];
        let mut rec = Record::new(v);
        if self.plan.budget {
            let b = budget::of_scenario(sc, &self.plan.ov, &self.meta.sources)?;
            for (name, v) in b.columns() {
                rec.put1(&name, v);
            }
        }
        let r = run_variant(sc)?;
        rec.text("certificate", &r.certificate)
            .put1("final_theta", r.final_theta)
            .put1("peak_tau", r.peak_tau)
            .put1("lyapunov_ratio", r.lyapunov_ratio)
            .put1("decay_rate", r.decay_rate);
        Ok(rec)
    }

    fn assemble(&self, records: &[Record], out: &Path, _: Option<&Path>) -> Result<(), CliError> {
        let key = &self.plan.key;
        let named = crate::analysis::gains::qualified(key);
        println!(
            "gain sweep of {named} in {} to t = {} s (variants run in parallel)",
            self.base.name, self.base.config.t_end
        );
        println!(
            "{:>12} {:>30} {:>16} {:>12} {:>12} {:>12}",
            key, "certificate", "final theta", "peak tau", "M(end)/M(0)", "decay rate"
        );
        for (v, r) in self.plan.values.iter().zip(records) {
            print!(
                "{v:>12} {:>30} {:>16.6e} {:>12.5e} {:>12.4e} {:>12.5e}",
                r.get_text("certificate").unwrap_or("?"),
                r.get1("final_theta"),
                r.get1("peak_tau"),
                r.get1("lyapunov_ratio"),
                r.get1("decay_rate")
            );
            if self.plan.budget {
                print!(
                    "  error of theta: numerical {:.3e}, model {:.3e}, implementation {:.3e}",
                    r.get1("numerical_theta"),
                    r.get1("model_theta"),
                    r.get1("implementation_theta")
                );
            }
            println!();
        }
        let table = TableFile::create(out, true)?;
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "scenario", &self.base.text)?;
        table.attr("/", "key", &named)?;
        let units = if named.starts_with("law.") {
            "law units"
        } else {
            "the key's units"
        };
        table.dataset("values", &self.plan.values, units, "the swept values")?;
        for (name, units, what) in GAIN_COLUMNS {
            let col: Vec<f64> = records.iter().map(|r| r.get1(name)).collect();
            table.dataset(name, &col, units, what)?;
        }
        if self.plan.budget {
            for (_, part) in budget::STUDY_PARTS {
                for (signal, units) in [("theta", "rad"), ("tau", "N m")] {
                    let col: Vec<f64> = records
                        .iter()
                        .map(|r| r.get1(&format!("{part}_{signal}")))
                        .collect();
                    table.dataset(
                        &format!("error_budget/{part}/{signal}"),
                        &col,
                        units,
                        "each variant's estimate of its largest error (NaN: no such part)",
                    )?;
                }
            }
        }
        let p = table.finish()?;
        println!("wrote {}", p.display());
        Ok(())
    }
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct DecayPlan {
    scenarios: Vec<Named>,
    ov: Overrides,
}

pub(super) struct Decays {
    meta: StudyMeta,
    scenarios: Vec<Scenario>,
}

impl Decays {
    pub fn from_plan(plan: DecayPlan, sources: &[String]) -> Result<Self, CliError> {
        let scenarios = plan
            .scenarios
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let source = sources.get(i).cloned().unwrap_or_default();
                let sc = Scenario::parse(&n.text, &source, &n.name, &plan.ov)?;
                linear_model_only(&sc, "`study decay`")?;
                crate::cli::input::one_weight(&sc, "`study decay`")?;
                Ok(sc)
            })
            .collect::<Result<Vec<_>, CliError>>()?;
        Ok(Self {
            meta: meta("decay", &plan, sources, plan.scenarios.len() as u64),
            scenarios,
        })
    }
}

/// `study decay`: a row per scenario.
pub(super) fn run_decay(a: &DecayArgs) -> Result<(), CliError> {
    let common = Common::new(&a.out, &a.run)?;
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let scenarios = a
        .scenarios
        .iter()
        .map(|p| load(Some(p), &ov).map(|sc| Named::of(&sc)))
        .collect::<Result<Vec<_>, _>>()?;
    let sources: Vec<String> = a
        .scenarios
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let def = Decays::from_plan(DecayPlan { scenarios, ov }, &sources)?;
    execute(&def, common)
}

const DECAY_COLUMNS: [(&str, &str, &str, &str); 4] = [
    (
        "fitted_rate",
        "decay/fitted_rate",
        "1/s",
        "-slope of ln M over the second half of each run",
    ),
    (
        "predicted_rate",
        "decay/predicted_rate",
        "1/s",
        "2 |Re s| of the slowest FE closed-loop pole",
    ),
    (
        "decrement_open",
        "decrement/open_loop",
        "1",
        "log decrement of the first flexible mode, hub free",
    ),
    (
        "decrement_closed",
        "decrement/closed_loop",
        "1",
        "log decrement of the first flexible mode in closed loop",
    ),
];

impl Def for Decays {
    fn meta(&self) -> &StudyMeta {
        &self.meta
    }

    fn default_out(&self) -> PathBuf {
        PathBuf::from("slewlab-study-decay.h5")
    }

    fn has_png(&self) -> bool {
        false
    }

    fn run(&self, v: u64, _: &Progress) -> Result<Record, CliError> {
        let d = decay(&self.scenarios[v as usize])?;
        let flex = d
            .first_flexible
            .unwrap_or(nalgebra::Complex::new(f64::NAN, f64::NAN));
        let mut rec = Record::new(v);
        rec.text("kind", d.kind)
            .put1("fitted_rate", d.fitted_rate)
            .put1("predicted_rate", d.predicted_rate)
            .put("slowest", vec![d.slowest.re, d.slowest.im])
            .put1("decrement_open", d.decrement_open)
            .put1("decrement_closed", d.decrement_closed)
            .put("first_flexible", vec![flex.re, flex.im]);
        Ok(rec)
    }

    fn assemble(&self, records: &[Record], out: &Path, _: Option<&Path>) -> Result<(), CliError> {
        println!(
            "{:<24} {:>6} {:>12} {:>12} {:>8} {:>24} {:>10} {:>10} {:>24}",
            "scenario",
            "M",
            "fitted rate",
            "2|Re s|",
            "ratio",
            "slowest pole",
            "delta open",
            "delta CL",
            "first flexible pole (CL)"
        );
        for (sc, r) in self.scenarios.iter().zip(records) {
            let (slow, flex) = (r.get("slowest"), r.get("first_flexible"));
            println!(
                "{:<24} {:>6} {:>12.5e} {:>12.5e} {:>8.4} {:>24} {:>10.5} {:>10.5} {:>24}",
                sc.name,
                r.get_text("kind").unwrap_or("?"),
                r.get1("fitted_rate"),
                r.get1("predicted_rate"),
                r.get1("fitted_rate") / r.get1("predicted_rate"),
                format!("{:+.5} {:+.5}i", slow[0], slow[1]),
                r.get1("decrement_open"),
                r.get1("decrement_closed"),
                if flex[0].is_nan() {
                    "-".to_string()
                } else {
                    format!("{:+.4} {:+.4}i", flex[0], flex[1])
                }
            );
        }
        let names: Vec<&str> = self.scenarios.iter().map(|s| s.name.as_str()).collect();
        let table = TableFile::create(out, true)?;
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "scenarios", &names.join(", "))?;
        for (field, path, units, what) in DECAY_COLUMNS {
            let col: Vec<f64> = records.iter().map(|r| r.get1(field)).collect();
            table.dataset(path, &col, units, what)?;
        }
        let p = table.finish()?;
        println!(
            "M ~ exp(-r t) fitted over the second half of each run; a law with an equilibrium offset or integral action need not drain M to zero."
        );
        println!("wrote {}", p.display());
        Ok(())
    }
}
