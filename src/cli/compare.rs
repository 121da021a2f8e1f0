//! `slewlab compare-modal`: what the paper's truncated-modes model costs against the
//! converged FE model ([`crate::analysis::compare`]): the table, the HDF5 file and the PNG.

use super::args::CompareArgs;
use super::input::{linear_model_only, load, png_beside, CliError};
use crate::analysis::compare::{compare_modal, MAX_MODES, SIGNALS};
use crate::io::TableFile;
use crate::plot::{loglog, Series};
use crate::scenario::Overrides;
use std::path::PathBuf;

pub fn run(a: &CompareArgs) -> Result<(), CliError> {
    let counts: Vec<usize> = a
        .modes
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=MAX_MODES).contains(n))
                .ok_or_else(|| {
                    CliError::Input(format!(
                        "`--modes` = {}: `{}` is not a mode count from 1 to {MAX_MODES} (beyond, the closed-form shapes lose their digits to cosh(beta l) ~ e^(beta l))",
                        a.modes,
                        v.trim()
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    let ov = Overrides {
        elements: Some(a.elements),
        t_end: a.t_end,
        ..Default::default()
    };
    let sc = load(Some(&a.scenario), &ov)?;
    crate::cli::input::one_weight(&sc, "`compare-modal`")?;
    linear_model_only(&sc, "`compare-modal`")?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-compare-modal-{}.h5", sc.name)));
    let png = png_beside(&out, a.force)?;
    let table = TableFile::create(&out, a.force)?;

    let cmp = compare_modal(&sc, &counts)?;
    let (rec, modes) = (&cmp.reference, &cmp.modes);
    println!(
        "compare-modal: {} to t = {} s; FE reference N = {} ({}); errors are max over time relative to the FE peak",
        sc.name,
        sc.config.t_end,
        sc.elements_label(),
        sc.config.integrator.describe()
    );
    print!("{:>6}", "modes");
    for (n, _, _) in SIGNALS {
        print!(" {n:>11}");
    }
    // Each further beam's root forces, after beam 1's (M0, S0).
    for k in 2..=1 + sc.more.len() {
        print!(" {:>11} {:>11}", format!("M0_{k}"), format!("S0_{k}"));
    }
    println!(" {:>14}", "theta (rad)");
    let mut errors = vec![Vec::new(); SIGNALS.len()];
    let mut more_errors = vec![[Vec::new(), Vec::new()]; sc.more.len()];
    let mut theta_abs = Vec::new();
    for t in &cmp.truncations {
        let (n, tr) = (t.modes, &t.trace);
        print!("{n:>6}");
        for (k, e) in t.errors.iter().enumerate() {
            errors[k].push(*e);
            print!(" {e:>11.3e}");
        }
        for (e, all) in t.more_errors.iter().zip(&mut more_errors) {
            for (x, v) in e.iter().zip(all.iter_mut()) {
                v.push(*x);
                print!(" {x:>11.3e}");
            }
        }
        theta_abs.push(t.theta_abs);
        println!(" {:>14.3e}", t.theta_abs);
        let g = format!("traces/modes_{n}");
        table.dataset(&format!("{g}/hub/theta"), &tr.theta, "rad", "modal model")?;
        table.dataset(&format!("{g}/hub/torque"), &tr.tau, "N m", "modal model")?;
        table.dataset(
            &format!("{g}/beam/root_moment"),
            &tr.root_moment,
            "N m",
            "modal model, from the modal sum",
        )?;
        table.dataset(
            &format!("{g}/beam/root_shear"),
            &tr.root_shear,
            "N",
            "modal model, from the modal sum",
        )?;
        for (k, (s0, m0)) in tr.more_roots.iter().enumerate() {
            let b = format!("{g}/beam/{}", k + 2);
            table.dataset(
                &format!("{b}/root_moment"),
                m0,
                "N m",
                "modal model, from the modal sum",
            )?;
            table.dataset(
                &format!("{b}/root_shear"),
                s0,
                "N",
                "modal model, from the modal sum",
            )?;
        }
    }
    let freq: Vec<f64> = modes[1..]
        .iter()
        .map(|m| m.omega / (2.0 * std::f64::consts::PI))
        .collect();
    let cnt: Vec<f64> = counts.iter().map(|&n| n as f64).collect();
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &sc.text)?;
    table.attr(
        "/",
        "reference",
        &format!(
            "FE, N = {}, {}",
            sc.elements_label(),
            sc.config.integrator.describe()
        ),
    )?;
    table.dataset("modes/count", &cnt, "1", "flexible modes kept")?;
    table.dataset(
        "modes/exact_hz",
        &freq,
        "Hz",
        "exact undamped vehicle frequencies used",
    )?;
    table.dataset("time", rec.signal("time"), "s", "sample times")?;
    for (k, (name, path, units)) in SIGNALS.iter().enumerate() {
        table.dataset(
            &format!("errors/{name}"),
            &errors[k],
            "1",
            &format!("max over time |modal - FE| / max |FE| ({units})"),
        )?;
        table.dataset(
            &format!("reference/{path}"),
            rec.signal(path),
            units,
            "FE reference",
        )?;
    }
    for (k, e) in more_errors.iter().enumerate() {
        for ((name, path, units), v) in [("M0", "root_moment", "N m"), ("S0", "root_shear", "N")]
            .iter()
            .zip(e)
        {
            let at = format!("beam/{}/{path}", k + 2);
            table.dataset(
                &format!("errors/{name}_{}", k + 2),
                v,
                "1",
                &format!(
                    "beam {}: max over time |modal - FE| / max |FE| ({units})",
                    k + 2
                ),
            )?;
            table.dataset(
                &format!("reference/{at}"),
                rec.signal(&at),
                units,
                "FE reference",
            )?;
        }
    }
    table.dataset(
        "errors/theta_abs",
        &theta_abs,
        "rad",
        "max over time |theta_modal - theta_FE|",
    )?;
    let path = table.finish()?;
    let series: Vec<Series> = SIGNALS
        .iter()
        .enumerate()
        .map(|(k, (name, _, _))| Series {
            name: name.to_string(),
            points: cnt.iter().copied().zip(errors[k].iter().copied()).collect(),
        })
        .collect();
    loglog(
        &png,
        &format!(
            "truncated exact modes vs FE (N = {}): {}",
            sc.elements_label(),
            sc.name
        ),
        "flexible modes kept",
        "max error / FE peak",
        &series,
    )
    .map_err(|e| CliError::Run(e.to_string()))?;
    println!("wrote {} and {}", path.display(), png.display());
    Ok(())
}
