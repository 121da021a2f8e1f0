//! `slewlab study mesh|dt`: the table, the HDF5 file and the PNG of a convergence study.

use crate::cli::{load, CliError, StudyArgs, StudyCommand};
use crate::io::TableFile;
use crate::plot::{loglog, Series};
use crate::progress::Progress;
use crate::scenario::Overrides;
use crate::study::{run_study, StudyError, StudyKind, STUDY_SIGNALS};
use std::path::PathBuf;

fn list(key: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                CliError::Input(format!(
                    "`{key}` = {text}: `{}` is not a number (give a comma-separated list)",
                    v.trim()
                ))
            })
        })
        .collect()
}

pub fn run(cmd: &StudyCommand) -> Result<(), CliError> {
    let (kind, a) = match cmd {
        StudyCommand::Mesh(a) => (StudyKind::Mesh, a),
        StudyCommand::Dt(a) => (StudyKind::Dt, a),
        StudyCommand::Decay(a) => return crate::decay::run(a),
        StudyCommand::Gains(a) => return crate::gains::run(a),
    };
    run_kind(kind, a)
}

fn run_kind(kind: StudyKind, a: &StudyArgs) -> Result<(), CliError> {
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
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-study-{}-{}.h5", kind.name(), sc.name)));
    let png = out.with_extension("png");
    if png.exists() && !a.force {
        return Err(CliError::Input(format!(
            "output file {} exists; pass --force to overwrite it",
            png.display()
        )));
    }
    let table = TableFile::create(&out, a.force)?;
    let source = a.scenario.display().to_string();
    let total: u64 = match kind {
        StudyKind::Mesh => sc.config.steps() * values.len() as u64,
        StudyKind::Dt => values
            .iter()
            .map(|dt| (sc.config.t_end / dt).round().max(0.0) as u64)
            .sum(),
    };
    let progress = Progress::new(total, &format!("study {}", kind.name()), a.quiet);
    let study = run_study(&sc.text, &source, &sc.name, kind, &values, &base, &progress);
    progress.finish();
    let study = study.map_err(|e| match e {
        StudyError::Input(m) => CliError::Input(m),
        StudyError::Scenario(e) => CliError::Scenario(e),
        StudyError::Sim(e) => CliError::Sim(e),
    })?;
    print!("{}", study.table());

    let (lv_name, lv_units) = match kind {
        StudyKind::Mesh => ("levels/elements", "1"),
        StudyKind::Dt => ("levels/dt", "s"),
    };
    let vals: Vec<f64> = (0..study.levels.len()).map(|i| study.value(i)).collect();
    table.dataset(lv_name, &vals, lv_units, "the refinement levels")?;
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "version", env!("CARGO_PKG_VERSION"))?;
    table.attr("/", "study", kind.name())?;
    table.attr("/", "scenario", &sc.text)?;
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
        "wall time of each level (levels run in parallel)",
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
    loglog(
        &png,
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

fn single(key: &str, v: &[f64]) -> Result<f64, CliError> {
    match v {
        [x] => Ok(*x),
        _ => Err(CliError::Input(format!(
            "`{key}` = {v:?}: this study takes a single value here"
        ))),
    }
}
