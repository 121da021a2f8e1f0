//! Energy decay: how fast a law drains its Lyapunov function, measured and predicted
//! (`slewlab study decay`).
//!
//! - Measured: the least-squares slope of `ln M(t)` over the second half of the run,
//!   `M ~ exp(-r t)`.
//! - Predicted: a quadratic function of states that decay as `exp(Re(s) t)` decays at
//!   `2 |Re s|` of the slowest pole (the one with the largest real part), from the FE
//!   closed-loop poles.
//! - The logarithmic decrement `delta = 2 pi |Re s| / |Im s|` of the first flexible mode,
//!   with the hub free (Kelvin-Voigt damping alone) and in closed loop. The first flexible
//!   mode is the slowest oscillatory pole whose kinetic energy lies mostly in the beam's
//!   elastic DOFs ([`super::modes::first_flexible`]): in closed loop the rigid-body pair
//!   oscillates too, and frequencies alone do not tell the two apart.

use super::modes::{closed_loop_modes, closed_loop_poles, first_flexible, PoleMode, DENSE_LIMIT};
use super::AnalysisError;
use crate::control::LinearLaw;
use crate::scenario::Scenario;
use crate::sim::record::Recorder;
use nalgebra::Complex;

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

/// The decay rate of `M` fitted over the second half of a recorded run.
pub fn fitted_rate(rec: &Recorder) -> f64 {
    let (t, m) = (rec.signal("time"), rec.signal("lyapunov/M"));
    let half = t.len() / 2;
    -log_slope(&t[half..], &m[half..])
}

/// One scenario's decay, measured and predicted.
#[derive(Debug, Clone)]
pub struct Decay {
    /// The monitored function's name (`M`, `M_i`, ...).
    pub kind: &'static str,
    /// `-d ln M / dt` over the second half of the run (1/s).
    pub fitted_rate: f64,
    /// `2 |Re s|` of the slowest FE closed-loop pole (1/s).
    pub predicted_rate: f64,
    /// That pole.
    pub slowest: Complex<f64>,
    /// The first flexible mode's logarithmic decrement with the hub free.
    pub decrement_open: f64,
    /// The same in closed loop.
    pub decrement_closed: f64,
    /// The closed-loop first flexible pole, if one is found.
    pub first_flexible: Option<Complex<f64>>,
}

/// Measures and predicts the decay of `sc`'s monitored function.
pub fn decay(sc: &Scenario) -> Result<Decay, AnalysisError> {
    let plant = sc.plant();
    let ctrl = sc.law.controller();
    let law = ctrl.law();
    let dim = 2 * (plant.free_dofs() + 1) + law.n_states();
    if dim > DENSE_LIMIT {
        return Err(AnalysisError::Input(format!(
            "`--elements` = {}: the decay study finds mode shapes densely, which allows at most {} elements",
            sc.elements,
            (DENSE_LIMIT - law.n_states() - 2) / 4
        )));
    }
    let poles = closed_loop_poles(&plant, &law)?;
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
    let open = closed_loop_modes(&plant, &LinearLaw::default())?;
    let closed = closed_loop_modes(&plant, &law)?;
    let decrement_open = delta(first_flexible(&open));
    let flex = first_flexible(&closed);
    let decrement_closed = delta(flex);
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(10);
    sim.run(&mut [&mut rec])?;
    Ok(Decay {
        kind: ctrl.lyapunov_kind(),
        fitted_rate: fitted_rate(&rec),
        predicted_rate: 2.0 * slow.re.abs(),
        slowest: slow,
        decrement_open,
        decrement_closed,
        first_flexible: flex.map(|m| m.s),
    })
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
