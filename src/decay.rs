//! `slewlab study decay`: how fast each law drains its Lyapunov function, measured and
//! predicted.
//!
//! - Measured: the least-squares slope of `ln M(t)` over the second half of the run,
//!   `M ~ exp(-r t)`.
//! - Predicted: a quadratic function of states that decay as `exp(Re(s) t)` decays at
//!   `2 |Re s|` of the slowest pole (the one with the largest real part), from the FE
//!   closed-loop poles.
//! - The logarithmic decrement `delta = 2 pi |Re s| / |Im s|` of the first flexible mode,
//!   with the hub free (Kelvin-Voigt damping alone) and in closed loop. The first flexible
//!   mode is the slowest oscillatory pole whose kinetic energy lies mostly in the beam's
//!   elastic DOFs ([`crate::modes::first_flexible`]): in closed loop the rigid-body pair
//!   oscillates too, and frequencies alone do not tell the two apart.

use crate::cli::{load, CliError, DecayArgs};
use crate::io::TableFile;
use crate::modes::{closed_loop_modes, closed_loop_poles, first_flexible, PoleMode};
use crate::sim::record::Recorder;
use crate::scenario::Overrides;
use std::path::PathBuf;

/// The least-squares slope of `ln y` against `t`, over `y > 0`.
pub fn log_slope(t: &[f64], y: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(_, v)| **v > 0.0)
        .map(|(a, b)| (*a, b.ln()))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    sxy / sxx
}

pub fn run(a: &DecayArgs) -> Result<(), CliError> {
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
        let plant = sc.plant();
        let ctrl = sc.law.controller();
        let law = ctrl.law();
        let dim = 2 * (plant.free_dofs() + 1) + law.n_states();
        if dim > crate::modes::DENSE_LIMIT {
            return Err(CliError::Input(format!(
                "`--elements` = {}: the decay study finds mode shapes densely, which allows at most {} elements",
                sc.elements,
                (crate::modes::DENSE_LIMIT - law.n_states() - 2) / 4
            )));
        }
        let poles = closed_loop_poles(&plant, &law).map_err(|e| CliError::Run(e.to_string()))?;
        let slow = poles
            .iter()
            .copied()
            .filter(|s| s.norm() > 1e-9)
            .max_by(|x, y| x.re.total_cmp(&y.re))
            .unwrap_or_default();
        let delta = |m: Option<PoleMode>| {
            m.map_or(f64::NAN, |m| {
                2.0 * std::f64::consts::PI * m.s.re.abs() / m.s.im.abs()
            })
        };
        let open = closed_loop_modes(&plant, &crate::control::LinearLaw::default())
            .map_err(|e| CliError::Run(e.to_string()))?;
        let closed = closed_loop_modes(&plant, &law).map_err(|e| CliError::Run(e.to_string()))?;
        let dopen = delta(first_flexible(&open));
        let flex = first_flexible(&closed);
        let dcl = delta(flex);
        let mut sim = sc.simulation()?;
        let mut rec = Recorder::every(10);
        sim.run(&mut [&mut rec])?;
        let (t, m) = (rec.signal("time"), rec.signal("lyapunov/M"));
        let half = t.len() / 2;
        let rate = -log_slope(&t[half..], &m[half..]);
        let pred = 2.0 * slow.re.abs();
        println!(
            "{:<24} {:>6} {:>12.5e} {:>12.5e} {:>8.4} {:>24} {:>10.5} {:>10.5} {:>24}",
            sc.name,
            ctrl.lyapunov_kind(),
            rate,
            pred,
            rate / pred,
            format!("{:+.5} {:+.5}i", slow.re, slow.im),
            dopen,
            dcl,
            flex.map_or("-".to_string(), |m| format!(
                "{:+.4} {:+.4}i",
                m.s.re, m.s.im
            ))
        );
        names.push(sc.name.clone());
        fitted.push(rate);
        predicted.push(pred);
        d_open.push(dopen);
        d_closed.push(dcl);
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

#[cfg(test)]
mod tests {
    #[test]
    fn log_slope_of_an_exponential() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|x| 3.0 * (-0.7 * x).exp()).collect();
        assert!((super::log_slope(&t, &y) + 0.7).abs() < 1e-12);
    }
}
