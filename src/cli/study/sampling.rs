//! `study sampling`: variant 0 is the scan for the largest stable period, variants 1 to P
//! the periods, each an exact spectral radius and a simulation.

use super::driver::{execute, list, meta, Common, Def, Named};
use crate::analysis::sampled::{limit, modal_plant, row, settings, variant, ModalPlant};
use crate::cli::args::SamplingArgs;
use crate::cli::input::{load, CliError};
use crate::cli::progress::Progress;
use crate::io::shards::{Record, StudyMeta};
use crate::io::TableFile;
use crate::scenario::{Overrides, Scenario};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Plan {
    scenario: Named,
    periods: Vec<f64>,
    ov: Overrides,
}

pub(super) struct Sampling {
    meta: StudyMeta,
    periods: Vec<f64>,
    sc: Scenario,
    mp: ModalPlant,
    variants: Vec<Scenario>,
}

impl Sampling {
    pub fn from_plan(plan: Plan, sources: &[String]) -> Result<Self, CliError> {
        let source = sources.first().cloned().unwrap_or_default();
        let sc = Scenario::parse(&plan.scenario.text, &source, &plan.scenario.name, &plan.ov)?;
        let mp = modal_plant(&sc)?;
        let variants = plan
            .periods
            .iter()
            .map(|&ts| variant(&sc, &source, ts, &plan.ov))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            meta: meta("sampling", &plan, sources, 1 + plan.periods.len() as u64),
            periods: plan.periods,
            sc,
            mp,
            variants,
        })
    }
}

pub(super) fn run(a: &SamplingArgs) -> Result<(), CliError> {
    let common = Common::new(&a.out, &a.run)?;
    let periods = list("--periods", &a.periods)?;
    if let Some(bad) = periods.iter().find(|p| !(p.is_finite() && **p > 0.0)) {
        return Err(CliError::Input(format!(
            "`--periods` = {}: must be a period > 0 (s)",
            crate::short(*bad)
        )));
    }
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let sc = load(Some(&a.scenario), &ov)?;
    crate::cli::input::one_weight(&sc, "`study sampling`")?;
    let plan = Plan {
        scenario: Named::of(&sc),
        periods,
        ov,
    };
    let def = Sampling::from_plan(plan, &[a.scenario.display().to_string()])?;
    execute(&def, common)
}

impl Def for Sampling {
    fn meta(&self) -> &StudyMeta {
        &self.meta
    }

    fn default_out(&self) -> PathBuf {
        PathBuf::from(format!("slewlab-study-sampling-{}.h5", self.sc.name))
    }

    fn run(&self, v: u64, _: &Progress) -> Result<Record, CliError> {
        let mut rec = Record::new(v);
        if v == 0 {
            let l = limit(&self.sc, &self.mp, &self.periods);
            rec.put1("period", l.period.unwrap_or(f64::NAN))
                .put("scan/period", l.scan.iter().map(|s| s.0).collect())
                .put("scan/spectral_radius", l.scan.iter().map(|s| s.1).collect())
                .put1("bisections", l.bisections as f64);
        } else {
            let i = v as usize - 1;
            let r = row(&self.sc, &self.mp, &self.variants[i], self.periods[i])?;
            rec.put1("spectral_radius", r.spectral_radius)
                .put1("predicted_rate", r.predicted_rate)
                .put1("fitted_rate", r.run.decay_rate)
                .put1("lyapunov_ratio", r.run.lyapunov_ratio)
                .put1("peak_tau", r.run.peak_tau)
                .put1("final_theta", r.run.final_theta)
                .text("certificate", &r.run.certificate);
        }
        Ok(rec)
    }

    fn assemble(&self, records: &[Record], out: &Path, png: Option<&Path>) -> Result<(), CliError> {
        let (scan, rows) = records.split_first().expect("the scan and the periods");
        let (delay, how) = settings(&self.sc);
        let sc = &self.sc;
        println!(
            "sampled loop of {} ({} elements, delay {} s, {} on the law's states, T sampled at t_k-), runs to t = {} s in parallel",
            sc.name,
            sc.elements_label(),
            delay,
            how.name(),
            sc.config.t_end
        );
        println!(
            "{:>12} {:>16} {:>18} {:>18} {:>14}",
            "Ts (s)", "rho", "-2 ln(rho)/Ts", "fitted M decay", "M(end)/M(0)"
        );
        for (ts, r) in self.periods.iter().zip(rows) {
            println!(
                "{:>12} {:>16.12} {:>18.6e} {:>18.6e} {:>14.6e}",
                ts,
                r.get1("spectral_radius"),
                r.get1("predicted_rate"),
                r.get1("fitted_rate"),
                r.get1("lyapunov_ratio")
            );
        }
        let (scan_t, scan_r) = (scan.get("scan/period"), scan.get("scan/spectral_radius"));
        let limit = scan.get1("period");
        if limit.is_nan() {
            println!(
                "max_stable_period: none found up to {:.6e} s ({} scanned periods)",
                scan_t.last().copied().unwrap_or(0.0),
                scan_t.len()
            );
        } else {
            println!(
                "max_stable_period {limit:.9e} s (rho reaches 1; {} scanned periods, {} bisections to 1e-7 relative)",
                scan_t.len(),
                scan.get1("bisections")
            );
        }
        let col = |name: &str| -> Vec<f64> { rows.iter().map(|r| r.get1(name)).collect() };
        let table = TableFile::create(out, true)?;
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "scenario", &sc.text)?;
        table.attr("/", "discretization", how.name())?;
        table.num("/", "delay", delay)?;
        table.num("/", "max_stable_period", limit)?;
        table.dataset("periods", &self.periods, "s", "the sample periods run")?;
        for (name, units, what) in [
            (
                "spectral_radius",
                "1",
                "largest |z| of the sampled closed loop",
            ),
            (
                "predicted_rate",
                "1/s",
                "-2 ln(rho)/Ts: M's decay rate from the analysis (negative: growth)",
            ),
            (
                "fitted_rate",
                "1/s",
                "-slope of ln M over the second half of the run",
            ),
            ("lyapunov_ratio", "1", "M(t_end) / M(0) of the run"),
            ("peak_tau", "N m", "max |tau| of the run"),
        ] {
            table.dataset(name, &col(name), units, what)?;
        }
        table.dataset("scan/period", scan_t, "s", "the scan's periods")?;
        table.dataset(
            "scan/spectral_radius",
            scan_r,
            "1",
            "rho at the scan's periods",
        )?;
        let p = table.finish()?;
        let points: Vec<(f64, f64)> = scan_t.iter().copied().zip(scan_r.iter().copied()).collect();
        let (t0, t1) = (
            scan_t.first().copied().unwrap_or(0.0),
            scan_t.last().copied().unwrap_or(1.0),
        );
        let series = vec![
            crate::plot::Series {
                name: "rho(Ts), exact ZOH".into(),
                points,
            },
            crate::plot::Series {
                name: "rho = 1".into(),
                points: vec![(t0, 1.0), (t1, 1.0)],
            },
        ];
        let runs = [crate::plot::Series {
            name: "periods run".into(),
            points: self
                .periods
                .iter()
                .copied()
                .zip(col("spectral_radius"))
                .collect(),
        }];
        let png = png.expect("a sampling study has a PNG");
        crate::plot::lines(
            png,
            &format!("{}: spectral radius of the sampled loop", sc.name),
            "sample period Ts (s)",
            "spectral radius rho",
            &series,
            &runs,
        )
        .map_err(|e| CliError::Run(e.to_string()))?;
        println!("wrote {} and {}", p.display(), png.display());
        Ok(())
    }
}
