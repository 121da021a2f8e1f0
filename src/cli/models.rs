//! `slewlab compare-models`: the linear and softening models against the geometrically
//! exact one ([`crate::analysis::models`]): the table, the HDF5 file and the PNG.

use super::args::CompareModelsArgs;
use super::input::{load, png_beside, CliError};
use crate::analysis::models::{compare_models, SIGNALS};
use crate::io::TableFile;
use crate::plot::{time_panels, Panel, Series};
use crate::scenario::Overrides;
use std::path::PathBuf;

pub fn run(a: &CompareModelsArgs) -> Result<(), CliError> {
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let sc = load(Some(&a.scenario), &ov)?;
    crate::cli::input::one_weight(&sc, "`compare-models`")?;
    if sc.free_hub.is_some() {
        return Err(CliError::Input(format!(
            "{}: `hub.free` = true: compare-models runs the linear and softening models from the scenario, and neither takes a free hub; compare a pinned run with the free one instead",
            sc.name
        )));
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-compare-models-{}.h5", sc.name)));
    let png = png_beside(&out, a.force)?;
    let table = TableFile::create(&out, a.force)?;
    let cmp = compare_models(&sc, a.save_every, a.levels as usize)?;

    println!(
        "compare-models: {}, {} elements, dt = {} s, to t = {} s; largest |model - nonlinear|",
        sc.name, sc.elements, sc.config.dt, sc.config.t_end
    );
    print!("{:<18}", "model");
    for (n, _, u) in SIGNALS {
        print!(" {:>14}", format!("{n} ({u})"));
    }
    println!("  status");
    for r in &cmp.runs {
        let name = r.model.name();
        let d = cmp.differences.iter().find(|d| d.model == r.model);
        print!("{name:<18}");
        for k in 0..SIGNALS.len() {
            match d {
                Some(d) => print!(" {:>14.4e}", d.max_abs[k]),
                None => print!(" {:>14}", "(reference)"),
            }
        }
        println!("  {}", r.status);
        let g = format!("models/{name}");
        table.dataset(&format!("{g}/time"), &r.time, "s", "sample times")?;
        for (k, (_, path, units)) in SIGNALS.iter().enumerate() {
            let what = if name == "linear" && (k == 1 || k == 2) {
                "linear, averaged over each step (the mid-step instants of the others)"
            } else {
                name
            };
            table.dataset(&format!("{g}/{path}"), &r.signals[k], units, what)?;
        }
        table.attr(&g, "status", &r.status)?;
    }
    for d in &cmp.differences {
        let g = format!("differences/{}", d.model.name());
        for (k, (n, _, u)) in SIGNALS.iter().enumerate() {
            table.dataset(
                &format!("{g}/{n}"),
                &[d.max_abs[k]],
                u,
                "largest |model - nonlinear| over the time both ran",
            )?;
        }
        table.num(&g, "until", d.until)?;
    }
    if let Some(s) = &cmp.scaling {
        println!(
            "amplitude scaling (linear vs nonlinear; odd quantities ~ theta0^3, even ~ theta0^2):"
        );
        print!("{:>14}", "theta0 (rad)");
        for (n, _, _) in SIGNALS {
            print!(" {n:>12} {:>6}", "ratio");
        }
        println!(" {:>12} {:>6}", "|u(L)|", "ratio");
        for i in 0..s.theta0.len() {
            print!("{:>14.6e}", s.theta0[i]);
            for k in 0..SIGNALS.len() {
                let r = if i > 0 {
                    s.max_abs[i - 1][k] / s.max_abs[i][k]
                } else {
                    f64::NAN
                };
                print!(" {:>12.4e} {:>6.3}", s.max_abs[i][k], r);
            }
            let r = if i > 0 {
                s.tip_axial[i - 1] / s.tip_axial[i]
            } else {
                f64::NAN
            };
            println!(" {:>12.4e} {:>6.3}", s.tip_axial[i], r);
        }
        table.dataset("scaling/theta0", &s.theta0, "rad", "initial angles")?;
        for (k, (n, _, u)) in SIGNALS.iter().enumerate() {
            let v: Vec<f64> = s.max_abs.iter().map(|m| m[k]).collect();
            table.dataset(
                &format!("scaling/{n}"),
                &v,
                u,
                "largest |linear - nonlinear| at each theta0",
            )?;
        }
        table.dataset(
            "scaling/tip_axial",
            &s.tip_axial,
            "m",
            "the nonlinear model's largest |u(L)| at each theta0",
        )?;
    }
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &sc.text)?;
    let path = table.finish()?;

    // The differences against time. A model that runs away is drawn only while it stays
    // within 20 times the linear model's largest difference, so that the others stay legible.
    let exact = &cmp.runs[0];
    let panels: Vec<Panel> = SIGNALS
        .iter()
        .enumerate()
        .map(|(k, (n, _, u))| {
            let cap = 20.0 * cmp.differences[0].max_abs[k].max(f64::MIN_POSITIVE);
            let series = cmp.runs[1..]
                .iter()
                .map(|r| {
                    let pts: Vec<(f64, f64)> = (0..r.time.len().min(exact.time.len()))
                        .map(|i| (r.time[i], r.signals[k][i] - exact.signals[k][i]))
                        .filter(|p| p.1.abs() <= cap)
                        .collect();
                    Series {
                        name: format!("{} - nonlinear", r.model.name()),
                        points: pts,
                    }
                })
                .collect();
            Panel {
                title: format!("{n}: model - nonlinear"),
                y_label: format!("d{n} ({u})"),
                series,
            }
        })
        .collect();
    time_panels(
        &png,
        &format!("compare-models: {}", sc.name),
        &format!(
            "{} elements, dt = {} s; the geometrically exact model is the reference",
            sc.elements, sc.config.dt
        ),
        &panels,
    )
    .map_err(|e| CliError::Run(e.to_string()))?;
    println!("wrote {} and {}", path.display(), png.display());
    Ok(())
}
