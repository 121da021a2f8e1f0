//! `study mesh` and `study dt`: a variant per refinement level. A level's record is its
//! signals at the common sample times and its cost; the errors, orders and floor are made
//! from all of them at assembly ([`crate::analysis::study::Levels::finish`]).

use super::driver::{execute, list, meta, Common, Def, Named};
use crate::analysis::study::{LevelCost, LevelRun, Levels, StudyKind, STUDY_SIGNALS};
use crate::cli::args::StudyArgs;
use crate::cli::input::{load, CliError};
use crate::cli::progress::Progress;
use crate::io::shards::{Record, StudyMeta};
use crate::io::TableFile;
use crate::plot::{loglog, Series};
use crate::scenario::Overrides;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Plan {
    scenario: Named,
    values: Vec<f64>,
    base: Overrides,
}

pub(super) struct Convergence {
    meta: StudyMeta,
    levels: Levels,
}

impl Convergence {
    pub fn from_plan(kind: StudyKind, plan: Plan, sources: &[String]) -> Result<Self, CliError> {
        let source = sources.first().cloned().unwrap_or_default();
        let levels = Levels::new(
            &plan.scenario.text,
            &source,
            &plan.scenario.name,
            kind,
            &plan.values,
            &plan.base,
        )?;
        Ok(Self {
            meta: meta(kind.name(), &plan, sources, plan.values.len() as u64),
            levels,
        })
    }

    fn kind(&self) -> StudyKind {
        self.levels.kind
    }
}

pub(super) fn run(kind: StudyKind, a: &StudyArgs) -> Result<(), CliError> {
    let common = Common::new(&a.out, &a.run)?;
    let mut base = Overrides {
        t_end: a.t_end,
        integrator: a.integrator.clone(),
        ..Default::default()
    };
    let values = match kind {
        StudyKind::Mesh => {
            let v = list(
                "--elements",
                a.elements.as_deref().ok_or_else(|| {
                    CliError::Input(
                        "`--elements` (missing): a mesh study needs a list, e.g. 4,8,16,32".into(),
                    )
                })?,
            )?;
            if let Some(bad) = v.iter().find(|x| !(x.fract() == 0.0 && **x >= 1.0)) {
                return Err(CliError::Input(format!(
                    "`--elements` = {bad}: must be a positive integer"
                )));
            }
            if let Some(dt) = &a.dt {
                base.dt = Some(list("--dt", dt).and_then(|v| single("--dt", &v))?);
            }
            v
        }
        StudyKind::Dt => {
            let v = list(
                "--dt",
                a.dt.as_deref().ok_or_else(|| {
                    CliError::Input(
                        "`--dt` (missing): a dt study needs a list, e.g. 0.004,0.002,0.001".into(),
                    )
                })?,
            )?;
            if let Some(e) = &a.elements {
                base.elements =
                    Some(list("--elements", e).and_then(|v| single("--elements", &v))? as i64);
            }
            v
        }
    };
    let sc = load(Some(&a.scenario), &base)?;
    let plan = Plan {
        scenario: Named::of(&sc),
        values,
        base,
    };
    let def = Convergence::from_plan(kind, plan, &[a.scenario.display().to_string()])?;
    execute(&def, common)
}

fn single(key: &str, v: &[f64]) -> Result<f64, CliError> {
    match v {
        [x] => Ok(*x),
        _ => Err(CliError::Input(format!(
            "`{key}` = {v:?}: this study takes a single value here"
        ))),
    }
}

const COST: [&str; 4] = ["elements", "dt", "steps", "wall_seconds"];

impl Def for Convergence {
    fn meta(&self) -> &StudyMeta {
        &self.meta
    }

    fn default_out(&self) -> PathBuf {
        PathBuf::from(format!(
            "slewlab-study-{}-{}.h5",
            self.kind().name(),
            self.levels.scenarios[0].name
        ))
    }

    fn counts_steps(&self) -> bool {
        true
    }

    fn weight(&self, v: u64) -> u64 {
        self.levels.scenarios[v as usize].config.steps()
    }

    fn run(&self, v: u64, progress: &Progress) -> Result<Record, CliError> {
        let r = self.levels.run(v as usize, &mut progress.ticker())?;
        let mut rec = Record::new(v);
        for ((name, _, _), s) in STUDY_SIGNALS.iter().zip(r.signals) {
            rec.put(name, s);
        }
        let c = &r.cost;
        for (k, x) in COST
            .iter()
            .zip([c.elements as f64, c.dt, c.steps as f64, c.wall_seconds])
        {
            rec.put1(&format!("cost/{k}"), x);
        }
        Ok(rec)
    }

    fn assemble(&self, records: &[Record], out: &Path, png: Option<&Path>) -> Result<(), CliError> {
        let runs = records
            .iter()
            .map(|r| LevelRun {
                signals: STUDY_SIGNALS
                    .iter()
                    .map(|(n, _, _)| r.get(n).to_vec())
                    .collect(),
                cost: LevelCost {
                    elements: r.get1("cost/elements") as usize,
                    dt: r.get1("cost/dt"),
                    steps: r.get1("cost/steps") as u64,
                    wall_seconds: r.get1("cost/wall_seconds"),
                },
            })
            .collect();
        let study = self.levels.finish(runs);
        let kind = self.kind();
        print!("{}", study.table());
        let table = TableFile::create(out, true)?;
        let (lv_name, lv_units) = match kind {
            StudyKind::Mesh => ("levels/elements", "1"),
            StudyKind::Dt => ("levels/dt", "s"),
        };
        let vals: Vec<f64> = (0..study.levels.len()).map(|i| study.value(i)).collect();
        table.dataset(lv_name, &vals, lv_units, "the refinement levels")?;
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "version", env!("CARGO_PKG_VERSION"))?;
        table.attr("/", "study", kind.name())?;
        table.attr("/", "scenario", &self.levels.scenarios[0].text)?;
        table.num("/", "t_end", study.t_end)?;
        for (s, (_, _, units)) in study.signals.iter().zip(STUDY_SIGNALS) {
            table.dataset(
                &format!("errors/{}", s.name),
                &s.errors,
                "1",
                &format!("max over time of |f - reference| / max |reference| ({units} / {units})"),
            )?;
            table.dataset(
                &format!("observed_order/{}", s.name),
                &s.orders,
                "1",
                "log(e[i-1] / e[i]) / log(refinement ratio); NaN at the first level",
            )?;
            table.dataset(
                &format!("differences/{}", s.name),
                &s.differences,
                "1",
                "max |f[i] - f[i-1]| / peak; NaN at the first level",
            )?;
            table.attr(&format!("errors/{}", s.name), "reference", &s.reference)?;
            let floor = match s.floor {
                Some(i) => format!(
                    "the differences stop falling after level {} ({}) at {:.3e} of peak",
                    i, vals[i], s.differences[i]
                ),
                None => "none within these levels".into(),
            };
            table.attr(&format!("errors/{}", s.name), "floor", &floor)?;
        }
        let wall: Vec<f64> = study.levels.iter().map(|c| c.wall_seconds).collect();
        let sps: Vec<f64> = study.levels.iter().map(|c| c.steps_per_second()).collect();
        let steps: Vec<f64> = study.levels.iter().map(|c| c.steps as f64).collect();
        table.dataset(
            "cost/wall_seconds",
            &wall,
            "s",
            "wall time of each level (levels run in parallel, or in shards)",
        )?;
        table.dataset(
            "cost/steps_per_second",
            &sps,
            "1/s",
            "time steps per wall-clock second",
        )?;
        table.dataset("cost/steps", &steps, "1", "time steps of each level")?;
        let path = table.finish()?;

        let series: Vec<Series> = study
            .signals
            .iter()
            .map(|s| Series {
                name: s.name.to_string(),
                points: vals.iter().copied().zip(s.errors.iter().copied()).collect(),
            })
            .collect();
        let x_label = match kind {
            StudyKind::Mesh => "elements N",
            StudyKind::Dt => "time step dt (s)",
        };
        let png = png.expect("a convergence study has a PNG");
        loglog(
            png,
            &format!(
                "{} convergence of {} (t_end = {} s)",
                kind.name(),
                study.scenario,
                study.t_end
            ),
            x_label,
            "max error / peak",
            &series,
        )
        .map_err(|e| CliError::Run(e.to_string()))?;
        println!("wrote {} and {}", path.display(), png.display());
        Ok(())
    }
}
