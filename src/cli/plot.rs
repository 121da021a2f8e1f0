//! `slewlab plot FILE.h5` and `slewlab figures`: the paper's figures from slewlab's own files.
//!
//! A run file gives two PNGs: the four signals of the paper's Figs. 4-9 (theta, thetadot with
//! the observer's estimate when there is one, M0, tau) and the monitored Lyapunov function on
//! a log scale with its parts `a H_hub`, `b H_beam`, `V(q)` and the controller-state terms.
//! Study, bench and modal-comparison files give their log-log charts. Everything is drawn
//! from what the file holds, so a figure shows exactly what was written.

use super::args::{FiguresArgs, PlotArgs};
use super::input::CliError;
use super::progress::Progress;
use crate::io::{FileKind, H5File, Hdf5Writer};
use crate::plot::{loglog, semilogy, time_panels, Panel, Series};
use crate::scenario::{Overrides, Scenario};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The six scenarios of the paper's Figs. 4-9, embedded so that `figures` needs no files.
pub const PAPER_FIGURES: [(&str, &str); 6] = [
    ("fig4_pd", include_str!("../../data/scenarios/fig4_pd.toml")),
    (
        "fig5_filter",
        include_str!("../../data/scenarios/fig5_filter.toml"),
    ),
    (
        "fig6_observer",
        include_str!("../../data/scenarios/fig6_observer.toml"),
    ),
    (
        "fig7_prefilter",
        include_str!("../../data/scenarios/fig7_prefilter.toml"),
    ),
    (
        "fig8_pd_force",
        include_str!("../../data/scenarios/fig8_pd_force.toml"),
    ),
    (
        "fig9_integral_force",
        include_str!("../../data/scenarios/fig9_integral_force.toml"),
    ),
];

fn plot_err(e: crate::plot::PlotError) -> CliError {
    CliError::Run(e.to_string())
}

/// Refuses to overwrite any of `paths` without `force`, before anything is written.
fn refuse_clobber(paths: &[PathBuf], force: bool) -> Result<(), CliError> {
    let existing: Vec<String> = paths
        .iter()
        .filter(|p| p.exists())
        .map(|p| p.display().to_string())
        .collect();
    if existing.is_empty() || force {
        Ok(())
    } else {
        Err(CliError::Input(format!(
            "output file(s) exist: {}; pass --force to overwrite them",
            existing.join(", ")
        )))
    }
}

fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::Input(format!(
            "cannot create output directory {}: {e}",
            dir.display()
        ))
    })
}

/// The PNGs `plot` writes for a file of this kind.
fn outputs(kind: FileKind, dir: &Path, stem: &str) -> Vec<PathBuf> {
    match kind {
        FileKind::Run => vec![
            dir.join(format!("{stem}.png")),
            dir.join(format!("{stem}_lyapunov.png")),
        ],
        _ => vec![dir.join(format!("{stem}.png"))],
    }
}

/// `slewlab plot FILE.h5 [--out DIR]`.
pub fn run(a: &PlotArgs) -> Result<(), CliError> {
    let f = H5File::open(&a.file)?;
    let kind = f.kind()?;
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => a
            .file
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from(".")),
    };
    let stem = a
        .file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("slewlab")
        .to_string();
    let outs = outputs(kind, &dir, &stem);
    refuse_clobber(&outs, a.force)?;
    ensure_dir(&dir)?;
    draw(&f, kind, &stem, &outs)?;
    if !a.quiet {
        for p in &outs {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

fn draw(f: &H5File, kind: FileKind, stem: &str, outs: &[PathBuf]) -> Result<(), CliError> {
    match kind {
        FileKind::Run => {
            draw_run(f, stem, &outs[0])?;
            draw_lyapunov(f, stem, &outs[1])
        }
        FileKind::Study => draw_study(f, &outs[0]),
        FileKind::Bench => draw_bench(f, &outs[0]),
        FileKind::CompareModal => draw_compare(f, &outs[0]),
    }
}

fn pairs(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    t.iter().copied().zip(y.iter().copied()).collect()
}

fn series(name: &str, t: &[f64], y: &[f64]) -> Series {
    Series {
        name: name.to_string(),
        points: pairs(t, y),
    }
}

/// The figure title (the run's name, its law and the paper's equations) and subtitle (the
/// law's parameters, the mesh and the step).
fn run_title(f: &H5File, stem: &str) -> (String, String) {
    let law = f
        .str_attr("", "law")
        .unwrap_or_else(|| "unknown law".into());
    let eq = f.str_attr("", "equation").unwrap_or_default();
    // `law` reads "name (Eq. N): parameters".
    let (name, params) = law.split_once(": ").unwrap_or((&law, ""));
    let name = name.split(" (Eq").next().unwrap_or(name);
    let title = format!("{stem}: {name}, {eq}");
    let mesh = match (f.num_attr("", "elements"), f.num_attr("", "dt")) {
        (Some(n), Some(dt)) => format!("; N = {n:.0} elements, dt = {dt} s"),
        _ => String::new(),
    };
    (title, format!("{params}{mesh}"))
}

fn draw_run(f: &H5File, stem: &str, out: &Path) -> Result<(), CliError> {
    let t = f.series("time")?;
    let mut theta = vec![series("θ, hub angle", &t, &f.series("hub/theta")?)];
    if let Some(r) = f.optional("controller/theta_ref") {
        theta.push(series("θ_r, prefilter output (Eq. 79)", &t, &r));
    }
    let mut rate = vec![series("dθ/dt, hub rate", &t, &f.series("hub/theta_dot")?)];
    if let Some(e) = f.optional("controller/theta_dot_estimate") {
        rate.push(series("observer estimate of dθ/dt (Eq. 77)", &t, &e));
    }
    let panels = [
        Panel {
            title: "hub angle".into(),
            y_label: "θ (rad)".into(),
            series: theta,
        },
        Panel {
            title: "hub angular rate".into(),
            y_label: "dθ/dt (rad/s)".into(),
            series: rate,
        },
        Panel {
            title: "root bending moment".into(),
            y_label: "M0 (N m)".into(),
            series: vec![series(
                "M0, by reaction recovery",
                &t,
                &f.series("beam/root_moment")?,
            )],
        },
        Panel {
            title: "control torque".into(),
            y_label: "τ (N m)".into(),
            series: vec![series("τ", &t, &f.series("hub/torque")?)],
        },
    ];
    let (title, sub) = run_title(f, stem);
    time_panels(out, &title, &sub, &panels).map_err(plot_err)
}

fn draw_lyapunov(f: &H5File, stem: &str, out: &Path) -> Result<(), CliError> {
    let t = f.series("time")?;
    let kind = f.str_attr("lyapunov", "kind").unwrap_or_else(|| "M".into());
    // Files from before the weights were recorded plot the unweighted parts.
    let a = f.num_attr("lyapunov", "a").unwrap_or(1.0);
    let b = f.num_attr("lyapunov", "b").unwrap_or(1.0);
    let scaled = |path: &str, w: f64| -> Result<Vec<f64>, CliError> {
        Ok(f.series(path)?.iter().map(|v| w * v).collect())
    };
    let potential = f.series("lyapunov/potential")?;
    let state = f
        .optional("lyapunov/state_terms")
        .unwrap_or_else(|| vec![0.0; potential.len()]);
    let v: Vec<f64> = potential.iter().zip(&state).map(|(p, s)| p - s).collect();
    let mut list = vec![
        series(
            &format!("{kind}, the monitored function"),
            &t,
            &f.series("lyapunov/M")?,
        ),
        series(
            &format!("a H_hub (a = {a})"),
            &t,
            &scaled("lyapunov/H_hub", a)?,
        ),
        match f.vec_attr("lyapunov", "b_beams") {
            // A weight per beam: sum_i b_i H_beam_i from each beam's own.
            Some(bw) => {
                let mut sum = vec![0.0; t.len()];
                for (k, w) in bw.iter().enumerate() {
                    let h = scaled(&format!("beam/{}/H_beam", k + 1), *w)?;
                    sum.iter_mut().zip(h).for_each(|(s, x)| *s += x);
                }
                let shown: Vec<String> = bw.iter().map(|x| crate::short(*x)).collect();
                series(
                    &format!("sum b_i H_beam_i (b = [{}])", shown.join(", ")),
                    &t,
                    &sum,
                )
            }
            None => series(
                &format!("b H_beam (b = {b})"),
                &t,
                &scaled("lyapunov/H_beam", b)?,
            ),
        },
        series("V(q), the law's potential", &t, &v),
    ];
    if state.iter().any(|s| *s != 0.0) {
        list.push(series("controller-state terms", &t, &state));
    }
    let increases = f
        .num_attr("lyapunov", "violations")
        .map_or("?".into(), |v| format!("{v:.0}"));
    let certified = f.str_attr("", "certified").unwrap_or_default();
    let verdict = if certified == "yes" {
        format!("certified to decrease; {increases} step(s) increased it")
    } else {
        format!("not certified to decrease ({certified}); it rose in {increases} step(s)")
    };
    // Parts that change sign (a point-force potential, integral action) cannot go on a log
    // axis: a linear one shows them as they are.
    let peak = list
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
        .fold(0.0, f64::max);
    if list
        .iter()
        .any(|s| s.points.iter().any(|p| p.1 < -1e-6 * peak))
    {
        let panel = Panel {
            title: "linear scale: some parts change sign".into(),
            y_label: "energy (J)".into(),
            series: list,
        };
        return time_panels(
            out,
            &format!("{stem}: {kind} and its parts"),
            &verdict,
            &[panel],
        )
        .map_err(plot_err);
    }
    let title = format!("{stem}: {kind} and its parts; {verdict}");
    semilogy(
        out,
        &title,
        "energy (J); values under 1e-7 of the peak, or <= 0, drawn on the floor",
        7.0,
        &list,
    )
    .map_err(plot_err)
}

// The signals of a study's or comparison's `errors/` group, against `x`.
fn error_series(f: &H5File, x: &[f64]) -> Result<Vec<Series>, CliError> {
    f.members("errors")
        .iter()
        .map(|name| {
            Ok(Series {
                name: name.clone(),
                points: pairs(x, &f.series(&format!("errors/{name}"))?),
            })
        })
        .collect()
}

fn draw_study(f: &H5File, out: &Path) -> Result<(), CliError> {
    let study = f.str_attr("", "study").unwrap_or_default();
    let (x, label) = if f.has("levels/elements") {
        (f.series("levels/elements")?, "elements N")
    } else {
        (f.series("levels/dt")?, "time step dt (s)")
    };
    let list = error_series(f, &x)?;
    let t_end = f.num_attr("", "t_end").unwrap_or(f64::NAN);
    loglog(
        out,
        &format!("{study} convergence (t_end = {t_end} s)"),
        label,
        "max error / peak",
        &list,
    )
    .map_err(plot_err)
}

fn draw_bench(f: &H5File, out: &Path) -> Result<(), CliError> {
    let n = f.series("bench/elements")?;
    let us = f.series("bench/us_per_step")?;
    let e = f.num_attr("", "scaling_exponent").unwrap_or(f64::NAN);
    let mut list = vec![series("measured", &n, &us)];
    if let (Some(&n0), Some(&u0)) = (n.first(), us.first()) {
        // The O(N) line through the first point: where linear cost would put the rest.
        list.push(series(
            "O(N) through the first point",
            &n,
            &n.iter().map(|v| u0 * v / n0).collect::<Vec<_>>(),
        ));
    }
    loglog(
        out,
        &format!(
            "cost per step ({}), fitted exponent {e:.3}",
            f.str_attr("", "bench").unwrap_or_default()
        ),
        "elements N",
        "wall time per step (us)",
        &list,
    )
    .map_err(plot_err)
}

fn draw_compare(f: &H5File, out: &Path) -> Result<(), CliError> {
    let x = f.series("modes/count")?;
    loglog(
        out,
        "truncated modes against the converged FE model",
        "flexible modes kept",
        "max error / peak",
        &error_series(f, &x)?,
    )
    .map_err(plot_err)
}

/// `slewlab figures [--out DIR]`: runs the six scenarios in parallel and plots them.
pub fn figures(a: &FiguresArgs) -> Result<(), CliError> {
    let dir = a.out.clone();
    let mut all = Vec::new();
    for (stem, _) in PAPER_FIGURES {
        all.push(dir.join(format!("{stem}.h5")));
        all.extend(outputs(FileKind::Run, &dir, stem));
    }
    refuse_clobber(&all, a.force)?;
    ensure_dir(&dir)?;
    let scenarios: Vec<(&str, Scenario)> = PAPER_FIGURES
        .iter()
        .map(|(stem, text)| {
            let source = format!("embedded {stem}.toml");
            Ok((
                *stem,
                Scenario::parse(text, &source, stem, &Overrides::default())?,
            ))
        })
        .collect::<Result<_, CliError>>()?;
    let total = scenarios.iter().map(|(_, sc)| sc.config.steps()).sum();
    let progress = Progress::new(total, "figures", a.quiet);
    let done: Vec<Result<(String, f64), CliError>> = scenarios
        .par_iter()
        .map(|(stem, sc)| -> Result<(String, f64), CliError> {
            let h5 = dir.join(format!("{stem}.h5"));
            let mut w = Hdf5Writer::create(&h5, &sc.text, 1, a.force)?;
            let mut sim = sc.simulation()?;
            let mut ticker = progress.ticker();
            let s = sim.run(&mut [&mut w, &mut ticker])?;
            let f = H5File::open(&h5)?;
            draw(&f, FileKind::Run, stem, &outputs(FileKind::Run, &dir, stem))?;
            Ok((stem.to_string(), s.wall_seconds))
        })
        .collect();
    progress.finish();
    for r in done {
        let (stem, wall) = r?;
        if !a.quiet {
            println!(
                "{stem}: {} and {} ({wall:.2} s simulated run)",
                dir.join(format!("{stem}.png")).display(),
                dir.join(format!("{stem}_lyapunov.png")).display()
            );
        }
    }
    Ok(())
}
