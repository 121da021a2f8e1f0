//! `slewlab study mesh|dt|decay|gains|sampling`: the tables, HDF5 files and PNGs of the studies
//! in [`crate::analysis`].

use super::args::{DecayArgs, GainArgs, MonteCarloArgs, SamplingArgs, StudyArgs, StudyCommand};
use super::input::{linear_only, load, png_beside, CliError};
use super::progress::Progress;
use crate::analysis::decay::decay;
use crate::analysis::gains::{sweep, variants};
use crate::analysis::study::{run_study, StudyKind, STUDY_SIGNALS};
use crate::io::TableFile;
use crate::plot::{loglog, Series};
use crate::scenario::Overrides;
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
        StudyCommand::Decay(a) => return run_decay(a),
        StudyCommand::Gains(a) => return run_gains(a),
        StudyCommand::Sampling(a) => return run_sampling(a),
        StudyCommand::Montecarlo(a) => return run_montecarlo(a),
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
    let png = png_beside(&out, a.force)?;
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
    let watch = || Box::new(progress.ticker()) as Box<dyn crate::sim::Observer>;
    let study = run_study(&sc.text, &source, &sc.name, kind, &values, &base, &watch);
    progress.finish();
    let study = study?;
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

/// `study decay`: one row a scenario, printed as each is done.
fn run_decay(a: &DecayArgs) -> Result<(), CliError> {
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("slewlab-study-decay.h5"));
    let table = TableFile::create(&out, a.force)?;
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
    let mut names = Vec::new();
    let (mut fitted, mut predicted, mut d_open, mut d_closed) = (vec![], vec![], vec![], vec![]);
    for path in &a.scenarios {
        let sc = load(Some(path), &ov)?;
        linear_only(&sc, "`study decay`")?;
        let d = decay(&sc)?;
        let slow = d.slowest;
        println!(
            "{:<24} {:>6} {:>12.5e} {:>12.5e} {:>8.4} {:>24} {:>10.5} {:>10.5} {:>24}",
            sc.name,
            d.kind,
            d.fitted_rate,
            d.predicted_rate,
            d.fitted_rate / d.predicted_rate,
            format!("{:+.5} {:+.5}i", slow.re, slow.im),
            d.decrement_open,
            d.decrement_closed,
            d.first_flexible
                .map_or("-".to_string(), |s| format!("{:+.4} {:+.4}i", s.re, s.im))
        );
        names.push(sc.name.clone());
        fitted.push(d.fitted_rate);
        predicted.push(d.predicted_rate);
        d_open.push(d.decrement_open);
        d_closed.push(d.decrement_closed);
    }
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenarios", &names.join(", "))?;
    table.dataset(
        "decay/fitted_rate",
        &fitted,
        "1/s",
        "-slope of ln M over the second half of each run",
    )?;
    table.dataset(
        "decay/predicted_rate",
        &predicted,
        "1/s",
        "2 |Re s| of the slowest FE closed-loop pole",
    )?;
    table.dataset(
        "decrement/open_loop",
        &d_open,
        "1",
        "log decrement of the first flexible mode, hub free",
    )?;
    table.dataset(
        "decrement/closed_loop",
        &d_closed,
        "1",
        "log decrement of the first flexible mode in closed loop",
    )?;
    let p = table.finish()?;
    println!(
        "M ~ exp(-r t) fitted over the second half of each run; a law with an equilibrium offset or integral action need not drain M to zero."
    );
    println!("wrote {}", p.display());
    Ok(())
}

/// `study gains`: the sweep's table and HDF5 file.
fn run_gains(a: &GainArgs) -> Result<(), CliError> {
    let values: Vec<f64> = a
        .values
        .split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                CliError::Input(format!(
                    "`--values` = {}: `{}` is not a number",
                    a.values,
                    v.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    let source = a.scenario.display().to_string();
    let variants = variants(&base, &source, &a.key, &values, &ov)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-study-gains-{}.h5", base.name)));
    let table = TableFile::create(&out, a.force)?;
    let runs = sweep(&variants);
    println!(
        "gain sweep of law.{} in {} to t = {} s (variants run in parallel)",
        a.key, base.name, base.config.t_end
    );
    println!(
        "{:>12} {:>30} {:>16} {:>12} {:>12} {:>12}",
        a.key, "certificate", "final theta", "peak tau", "M(end)/M(0)", "decay rate"
    );
    let mut cols = vec![Vec::new(); 4];
    for (v, r) in values.iter().zip(runs) {
        let r = r?;
        let (cert, th, tau, ratio, rate) = (
            r.certificate,
            r.final_theta,
            r.peak_tau,
            r.lyapunov_ratio,
            r.decay_rate,
        );
        println!("{v:>12} {cert:>30} {th:>16.6e} {tau:>12.5e} {ratio:>12.4e} {rate:>12.5e}");
        for (c, x) in cols.iter_mut().zip([th, tau, ratio, rate]) {
            c.push(x);
        }
    }
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &base.text)?;
    table.attr("/", "key", &format!("law.{}", a.key))?;
    table.dataset("values", &values, "law units", "the swept values")?;
    table.dataset("final_theta", &cols[0], "rad", "theta at t_end")?;
    table.dataset("peak_tau", &cols[1], "N m", "max |tau|")?;
    table.dataset("lyapunov_ratio", &cols[2], "1", "M(t_end) / M(0)")?;
    table.dataset(
        "decay_rate",
        &cols[3],
        "1/s",
        "-slope of ln M over the second half",
    )?;
    let p = table.finish()?;
    println!("wrote {}", p.display());
    Ok(())
}

fn run_sampling(a: &SamplingArgs) -> Result<(), CliError> {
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
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-study-sampling-{}.h5", sc.name)));
    let png = png_beside(&out, a.force)?;
    let table = TableFile::create(&out, a.force)?;
    let source = a.scenario.display().to_string();
    let st = crate::analysis::sampled::study(&sc, &source, &periods, &ov)?;
    println!(
        "sampled loop of {} ({} elements, delay {} s, {} on the law's states, T sampled at t_k-), runs to t = {} s in parallel",
        sc.name,
        sc.elements,
        st.delay,
        st.discretization.name(),
        sc.config.t_end
    );
    println!(
        "{:>12} {:>16} {:>18} {:>18} {:>14}",
        "Ts (s)", "rho", "-2 ln(rho)/Ts", "fitted M decay", "M(end)/M(0)"
    );
    for r in &st.rows {
        println!(
            "{:>12} {:>16.12} {:>18.6e} {:>18.6e} {:>14.6e}",
            r.period, r.spectral_radius, r.predicted_rate, r.run.decay_rate, r.run.lyapunov_ratio
        );
    }
    let limit = st.limit.period.unwrap_or(f64::NAN);
    match st.limit.period {
        Some(p) => println!(
            "max_stable_period {p:.9e} s (rho reaches 1; {} scanned periods, {} bisections to 1e-7 relative)",
            st.limit.scan.len(),
            st.limit.bisections
        ),
        None => println!(
            "max_stable_period: none found up to {:.6e} s ({} scanned periods)",
            st.limit.scan.last().map_or(0.0, |s| s.0),
            st.limit.scan.len()
        ),
    }
    let col = |f: &dyn Fn(&crate::analysis::sampled::SamplingRow) -> f64| -> Vec<f64> {
        st.rows.iter().map(f).collect()
    };
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &sc.text)?;
    table.attr("/", "discretization", st.discretization.name())?;
    table.num("/", "delay", st.delay)?;
    table.num("/", "max_stable_period", limit)?;
    table.dataset("periods", &periods, "s", "the sample periods run")?;
    table.dataset(
        "spectral_radius",
        &col(&|r| r.spectral_radius),
        "1",
        "largest |z| of the sampled closed loop",
    )?;
    table.dataset(
        "predicted_rate",
        &col(&|r| r.predicted_rate),
        "1/s",
        "-2 ln(rho)/Ts: M's decay rate from the analysis (negative: growth)",
    )?;
    table.dataset(
        "fitted_rate",
        &col(&|r| r.run.decay_rate),
        "1/s",
        "-slope of ln M over the second half of the run",
    )?;
    table.dataset(
        "lyapunov_ratio",
        &col(&|r| r.run.lyapunov_ratio),
        "1",
        "M(t_end) / M(0) of the run",
    )?;
    table.dataset(
        "peak_tau",
        &col(&|r| r.run.peak_tau),
        "N m",
        "max |tau| of the run",
    )?;
    let scan_t: Vec<f64> = st.limit.scan.iter().map(|s| s.0).collect();
    let scan_r: Vec<f64> = st.limit.scan.iter().map(|s| s.1).collect();
    table.dataset("scan/period", &scan_t, "s", "the scan's periods")?;
    table.dataset(
        "scan/spectral_radius",
        &scan_r,
        "1",
        "rho at the scan's periods",
    )?;
    let p = table.finish()?;
    let mut series = vec![crate::plot::Series {
        name: "rho(Ts), exact ZOH".into(),
        points: st.limit.scan.clone(),
    }];
    let (t0, t1) = (
        scan_t.first().copied().unwrap_or(0.0),
        scan_t.last().copied().unwrap_or(1.0),
    );
    series.push(crate::plot::Series {
        name: "rho = 1".into(),
        points: vec![(t0, 1.0), (t1, 1.0)],
    });
    let runs = [crate::plot::Series {
        name: "periods run".into(),
        points: st
            .rows
            .iter()
            .map(|r| (r.period, r.spectral_radius))
            .collect(),
    }];
    crate::plot::lines(
        &png,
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

/// `study montecarlo`: the summary, the HDF5 file (one row per sample) and the PNG.
fn run_montecarlo(a: &MonteCarloArgs) -> Result<(), CliError> {
    use crate::analysis::montecarlo::{metric, study, summarize, METRICS};
    let ov = Overrides {
        elements: a.elements,
        dt: a.dt,
        t_end: a.t_end,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    if base.uncertainty.is_empty() {
        return Err(CliError::Input(format!(
            "{}: `[uncertainty]` is missing or empty: a Monte Carlo study needs at least one uncertain [plant] or [law] key",
            a.scenario.display()
        )));
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-study-montecarlo-{}.h5", base.name)));
    let png = png_beside(&out, a.force)?;
    let table = TableFile::create(&out, a.force)?;
    println!(
        "Monte Carlo of {}: {} samples, seed {}, {} elements, to t = {} s (in parallel)",
        base.name, a.samples, a.seed, base.elements, base.config.t_end
    );
    for u in &base.uncertainty {
        println!("  {:<24} {}", u.path(), u.dist.describe());
    }
    let bar = Progress::new(a.samples, "montecarlo: samples", a.quiet);
    let samples = study(&base, a.seed, 0..a.samples, &ov, &|| bar.inc(1));
    bar.finish();
    let samples = samples?;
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
    let col = |f: &dyn Fn(&crate::analysis::montecarlo::SampleRun) -> f64| -> Vec<f64> {
        samples
            .iter()
            .map(|s| s.outcome.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &base.text)?;
    table.num("/", "seed", a.seed as f64)?;
    table.num("/", "samples", a.samples as f64)?;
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
    let p = table.finish()?;
    println!("wrote {}", p.display());
    if let Some((key, _)) = &sum.most_sensitive {
        let k = base
            .uncertainty
            .iter()
            .position(|u| &u.path() == key)
            .expect("a key of the study");
        let x: Vec<f64> = samples.iter().map(|s| s.values[k]).collect();
        let theta = col(&|r| r.final_abs_theta);
        crate::plot::histogram_and_scatter(
            &png,
            &format!("{}: final |theta| over {} samples", base.name, a.samples),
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
