//! The loop broken at the torque input, on the FE model (`slewlab loop`), and its margins.
//!
//! The plant's transfers from the applied torque follow from `Z(s) = T / theta`, the root
//! torque per unit hub angle with the hub's angle prescribed ([`RootTorque`]: one complex band
//! solve of the beam a frequency, O(N)): the hub obeys `I_r s^2 theta = tau - T`, so
//!
//! ```text
//! G_theta = theta / tau = 1 / (I_r s^2 + Z),    G_T = T / tau = Z G_theta.
//! ```
//!
//! A linear law `tau = K_theta theta + K_rate s theta + K_T T` (its transfers
//! `K_x = d_x + c^T (s - A)^-1 b_x`) closes the loop, and broken at the torque input
//!
//! ```text
//! L(s) = -(K_theta + s K_rate) G_theta - K_T G_T,
//! ```
//!
//! so that `1 + L = 0` at the closed-loop poles. For Eq. 71 that is
//! `L = (1/a) [(c + k s) G_theta + (b - a) G_T]`. The laws read theta, thetadot and `T`
//! only (no copy of the applied torque), so no other path crosses the break.
//!
//! The margins are refined by root-finding on `L`, not read off the grid: every gain
//! crossover (`|L| = 1`, by bisection-secant on `ln |L|`) with its phase margin
//! `arg(-L)`; the modulus margin `min |1 + L|` (golden section on the grid's bracket); the
//! delay margin `min (PM mod 360 deg) / omega_c`, the least delay whose lag takes `L` to -1
//! at a crossover; and the gain margins
//! at the phase crossovers (`Im L = 0` with `Re L < 0`), infinite without one.
//!
//! High frequency: the continuum's `L` tends to 0 (slowly, like `omega^-1/4` for a
//! Kelvin-Voigt beam); the FE model's tends to its feedthrough, an `O(h)` constant
//! `(b - a) J_h / (a (I_r + J_h))` for Eq. 71, with `J_h` the root inertia the mesh cannot
//! resolve.

use super::design::coalesce::{law_taylor, RootTorque};
use super::AnalysisError;
use crate::control::LinearLaw;
use crate::plant::Plant;
use nalgebra::Complex;

type C64 = Complex<f64>;

/// The open-loop transfers and the law, evaluated at a frequency.
pub struct Loop {
    rt: RootTorque,
    law: LinearLaw,
    /// The weights `(a, b)` of the law's Lyapunov function.
    pub weights: (f64, f64),
}

/// `L` and the plant's transfers at one point `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    pub s: C64,
    pub g_theta: C64,
    pub g_t: C64,
    pub l: C64,
}

/// A gain crossover.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Crossover {
    pub omega: f64,
    /// `arg(-L)` in degrees, in `(-180, 180]`.
    pub phase_margin_deg: f64,
}

/// The loop's margins over a frequency range.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Margins {
    pub crossovers: Vec<Crossover>,
    pub modulus_margin: f64,
    pub modulus_omega: f64,
    /// `min (PM mod 360 deg) / omega_c` over the crossovers (s): the least delay whose
    /// lag takes `L` to -1 at a crossover; infinite without one.
    pub delay_margin: f64,
    /// The phase crossovers `(omega, 1 / |L|)`.
    pub phase_crossovers: Vec<(f64, f64)>,
    /// The least gain factor above 1 that destabilizes (infinite without one), and the
    /// largest below 1 (none without one).
    pub gain_margin_upper: f64,
    pub gain_margin_lower: Option<f64>,
}

impl Margins {
    /// The phase margin (degrees): the least phase distance `|arg(-L)|` from -1 over the
    /// crossovers; infinite without one. With several crossovers the sign of `arg(-L)` says
    /// on which side of -1 the crossing passes, not whether the loop is stable: a crossover
    /// near `L = +1` (fig6 at 9.2 rad/s, -176.7 deg) is far from -1 either way.
    pub fn phase_margin(&self) -> f64 {
        self.crossovers
            .iter()
            .map(|c| c.phase_margin_deg.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// `d + c^T (s - A)^-1 b`.
fn law_tf(law: &LinearLaw, d: f64, b: &[f64], s: C64) -> C64 {
    law_taylor(law, d, b, s, 0)[0]
}

impl Loop {
    pub fn new(plant: &Plant, law: LinearLaw, weights: (f64, f64)) -> Result<Self, AnalysisError> {
        if law.drive {
            return Err(AnalysisError::Input(
                "law.kind = \"prescribed\": a prescribed motion has no feedback loop to break"
                    .into(),
            ));
        }
        Ok(Self {
            rt: RootTorque::new(plant),
            law,
            weights,
        })
    }

    /// The transfers and `L` at `s`.
    pub fn at(&self, s: C64) -> Result<Response, AnalysisError> {
        let z = self.rt.taylor(s, 0)?[0];
        let g_theta = C64::new(1.0, 0.0) / (s * s * self.rt.ir() + z);
        let g_t = z * g_theta;
        let law = &self.law;
        let kt = law_tf(law, law.d_theta, &law.b_theta, s);
        let kr = law_tf(law, law.d_rate, &law.b_rate, s);
        let kz = law_tf(law, law.d_t, &law.b_t, s);
        let l = -(kt + s * kr) * g_theta - kz * g_t;
        Ok(Response { s, g_theta, g_t, l })
    }

    /// `L(i omega)`.
    pub fn l(&self, omega: f64) -> Result<C64, AnalysisError> {
        Ok(self.at(C64::new(0.0, omega))?.l)
    }

    /// The margins over `[lo, hi]` rad/s, bracketed on `points` log-spaced frequencies.
    pub fn margins(&self, lo: f64, hi: f64, points: usize) -> Result<Margins, AnalysisError> {
        margins_of(&|w| self.l(w), lo, hi, points)
    }
}

/// The margins of any loop transfer `l(omega) = L(i omega)` (see the module docs).
pub fn margins_of(
    l: &dyn Fn(f64) -> Result<C64, AnalysisError>,
    lo: f64,
    hi: f64,
    points: usize,
) -> Result<Margins, AnalysisError> {
    let omegas = log_grid(lo, hi, points);
    let ls: Vec<C64> = omegas.iter().map(|&w| l(w)).collect::<Result<_, _>>()?;
    margins_on(l, &omegas, &ls)
}

/// [`margins_of`] bracketed on a grid already evaluated, `ls[i] = l(omegas[i])`.
pub fn margins_on(
    l: &dyn Fn(f64) -> Result<C64, AnalysisError>,
    omegas: &[f64],
    ls: &[C64],
) -> Result<Margins, AnalysisError> {
    {
        let mut crossovers = Vec::new();
        let mut phase_crossovers = Vec::new();
        let f_gain = |w: f64| l(w).map(|l| l.norm().ln()).unwrap_or(f64::NAN);
        let f_phase = |w: f64| l(w).map(|l| l.im).unwrap_or(f64::NAN);
        for i in 0..omegas.len() - 1 {
            let (a, b) = (ls[i], ls[i + 1]);
            if (a.norm() - 1.0).signum() != (b.norm() - 1.0).signum() {
                let w = refine(&f_gain, omegas[i], omegas[i + 1]);
                let l = l(w)?;
                crossovers.push(Crossover {
                    omega: w,
                    phase_margin_deg: (-l).arg().to_degrees(),
                });
            }
            if a.im.signum() != b.im.signum() && (a.re < 0.0 || b.re < 0.0) {
                let w = refine(&f_phase, omegas[i], omegas[i + 1]);
                let l = l(w)?;
                if l.re < 0.0 {
                    phase_crossovers.push((w, 1.0 / l.norm()));
                }
            }
        }
        let (imin, _) = ls
            .iter()
            .enumerate()
            .map(|(i, l)| (i, (C64::new(1.0, 0.0) + l).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        let (wa, wb) = (
            omegas[imin.saturating_sub(1)],
            omegas[(imin + 1).min(omegas.len() - 1)],
        );
        let (modulus_omega, modulus_margin) = golden(
            &|w: f64| {
                l(w).map(|l| (C64::new(1.0, 0.0) + l).norm())
                    .unwrap_or(f64::NAN)
            },
            wa,
            wb,
        );
        // A delay lags the phase by omega tau: the lag that takes L at a crossover to -180 deg
        // is its phase margin modulo 360 (a crossover near L = +1 needs about 180 deg).
        let delay_margin = crossovers
            .iter()
            .map(|c| c.phase_margin_deg.rem_euclid(360.0).to_radians() / c.omega)
            .fold(f64::INFINITY, f64::min);
        let gain_margin_upper = phase_crossovers
            .iter()
            .map(|p| p.1)
            .filter(|g| *g > 1.0)
            .fold(f64::INFINITY, f64::min);
        let gain_margin_lower = phase_crossovers
            .iter()
            .map(|p| p.1)
            .filter(|g| *g < 1.0)
            .fold(None, |m: Option<f64>, g| Some(m.map_or(g, |m| m.max(g))));
        Ok(Margins {
            crossovers,
            modulus_margin,
            modulus_omega,
            delay_margin,
            phase_crossovers,
            gain_margin_upper,
            gain_margin_lower,
        })
    }
}

/// `points` frequencies log-spaced over `[lo, hi]`.
pub fn log_grid(lo: f64, hi: f64, points: usize) -> Vec<f64> {
    let n = points.max(2);
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// A root of `f` in `[a, b]` (a sign change), by the Illinois variant of regula falsi in
/// `ln omega`, to 1e-14 relative.
fn refine(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (mut x0, mut x1) = (a.ln(), b.ln());
    let (mut f0, mut f1) = (f(a), f(b));
    let mut side = 0;
    for _ in 0..200 {
        if !(f0.is_finite() && f1.is_finite()) || f0 == f1 {
            break;
        }
        let x = (x0 * f1 - x1 * f0) / (f1 - f0);
        let fx = f(x.exp());
        if fx == 0.0 || (x1 - x0).abs() < 1e-15 * x.abs().max(1.0) {
            return x.exp();
        }
        if fx.signum() == f1.signum() {
            (x1, f1) = (x, fx);
            if side == -1 {
                f0 *= 0.5;
            }
            side = -1;
        } else {
            (x0, f0) = (x, fx);
            if side == 1 {
                f1 *= 0.5;
            }
            side = 1;
        }
        if (x1 - x0).abs() < 1e-15 * x1.abs().max(1.0) {
            break;
        }
    }
    (0.5 * (x0 + x1)).exp()
}

/// The minimum of `f` on `[a, b]` by golden section in `ln omega`: `(omega, f)`.
fn golden(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (a.ln(), b.ln());
    let mut c = hi - g * (hi - lo);
    let mut d = lo + g * (hi - lo);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    while hi - lo > 1e-13 * hi.abs().max(1.0) {
        if fc < fd {
            hi = d;
            (d, fd) = (c, fc);
            c = hi - g * (hi - lo);
            fc = f(c.exp());
        } else {
            lo = c;
            (c, fc) = (d, fd);
            d = lo + g * (hi - lo);
            fd = f(d.exp());
        }
    }
    let x = 0.5 * (lo + hi);
    (x.exp(), f(x.exp()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_margins() {
        // L = 1 / (s (s + 1)): omega_c^2 = (sqrt 5 - 1) / 2, PM = 90 - atan(omega_c) deg, no
        // phase crossover; |1 + L|^2 = (u^2 - u + 1) / (u^2 + u), u = w^2, is least where
        // 2 u^2 - 2 u - 1 = 0, u = (1 + sqrt 3) / 2.
        let m = margins_of(
            &|w| Ok(C64::new(1.0, 0.0) / (C64::new(0.0, w) * C64::new(1.0, w))),
            1e-2,
            1e2,
            400,
        )
        .unwrap();
        let wc = ((5f64.sqrt() - 1.0) / 2.0).sqrt();
        assert_eq!(m.crossovers.len(), 1);
        assert!((m.crossovers[0].omega - wc).abs() < 1e-12, "{m:?}");
        let pm = 90.0 - wc.atan().to_degrees();
        assert!(
            (m.crossovers[0].phase_margin_deg - pm).abs() < 1e-10,
            "{m:?}"
        );
        assert!((m.delay_margin - pm.to_radians() / wc).abs() < 1e-10);
        assert!(m.gain_margin_upper.is_infinite() && m.gain_margin_lower.is_none());
        let u = 0.5 * (1.0 + 3f64.sqrt());
        let mm = ((u * u - u + 1.0) / (u * u + u)).sqrt();
        assert!(
            (m.modulus_margin - mm).abs() < 1e-12 && (m.modulus_omega - u.sqrt()).abs() < 1e-6,
            "{m:?}"
        );
        // L = 2 / (s + 1)^3: the phase crosses -180 at omega = sqrt 3, where |L| = 2/8: gain
        // margin 4; |L| = 1 at omega^2 = 2^(2/3) - 1.
        let m = margins_of(
            &|w| Ok(C64::new(2.0, 0.0) / C64::new(1.0, w).powi(3)),
            1e-2,
            1e2,
            400,
        )
        .unwrap();
        assert_eq!(m.phase_crossovers.len(), 1);
        assert!((m.phase_crossovers[0].0 - 3f64.sqrt()).abs() < 1e-12);
        assert!((m.gain_margin_upper - 4.0).abs() < 1e-12, "{m:?}");
        let wc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
        assert!((m.crossovers[0].omega - wc).abs() < 1e-12);
        assert!((m.phase_margin() - (180.0 - 3.0 * wc.atan().to_degrees())).abs() < 1e-10);
    }

    #[test]
    fn refine_and_golden_find_a_root_and_a_minimum() {
        let w = refine(&|w: f64| (w / 3.0).ln(), 1.0, 10.0);
        assert!((w - 3.0).abs() < 1e-13, "{w}");
        let (w, v) = golden(&|w: f64| (w.ln() - 2f64.ln()).powi(2) + 0.5, 0.5, 8.0);
        assert!((w - 2.0).abs() < 1e-6 && (v - 0.5).abs() < 1e-13, "{w} {v}");
    }
}
