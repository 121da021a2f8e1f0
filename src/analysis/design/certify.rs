//! The decay rate of a linear law on the FE model, certified by counting.
//!
//! The rate is `alpha = -max Re s` over every closed-loop pole. Band Arnoldi
//! ([`closed_loop_poles_by`]) finds the slowest poles, but a shift strategy alone cannot rule
//! out a pole it did not converge to. So the rate is certified by counting the poles right
//! of the line `Re s = -alpha (1 - delta)`, which must be zero. No eigensolver is trusted:
//!
//! - The closed loop's characteristic determinant factors as
//!   `det(clamped beam) x Phi(s) det(s - A_law)`, with `Phi` the return function of
//!   [`super::coalesce`] (the hub's Schur complement, through `Z = T / theta`).
//! - The clamped beam's poles right of the line are counted exactly
//!   ([`clamped_right_of`]): its damping is proportional, so they follow from its undamped
//!   modes, and those are counted by Sylvester's inertia of `K - sigma M`.
//! - The rest is the winding of `Phi det(s - A_law)` along the line, by the argument
//!   principle ([`slewlab_solvers::count`]), one complex band solve of the beam a point,
//!   O(N). Divided by the clamped beam's determinant, the function turns slowly: the
//!   closed loop's fast poles are the clamped beam's, nearly, and they cancel. The full
//!   pencil's determinant turns by `pi/2` for each of its `4N` poles, and following it took
//!   1,400 determinants and lost turns at N = 64.
//!
//! The count covers the whole half-plane, so the certificate also holds without a bound at
//! high frequency: with `eta = 0` the beam's undamped high modes sit just left of the
//! imaginary axis, and the count finds them.
//!
//! `delta` climbs a ladder ([`MARGINS`]) until the count is zero. Where poles coalesce (the
//! decay-rate optima), double precision moves a triple root by about `eps^(1/3) = 6e-6`
//! relative, so the certificate there needs `delta` near 1e-5; a simple pole certifies at
//! 1e-9.

use super::coalesce::RootTorque;
use crate::analysis::modes::{closed_loop_poles_by, Method, SLOWEST};
use crate::analysis::pencil::LoopT;
use crate::control::LinearLaw;
use crate::plant::Plant;
use nalgebra::Complex;
use slewlab_solvers::count::{winding_right_of, RightCount};
use slewlab_solvers::SolverError;

/// The relative margins tried, in order: the certificate is "no pole right of
/// `-alpha (1 - delta)`".
pub const MARGINS: [f64; 6] = [1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3];

/// The number of closed-loop poles with `Re s > x0` (see the module docs): those of the
/// clamped beam ([`clamped_right_of`], exact by inertia) plus the winding of the return
/// function `Phi(s) det(s - A_law)` ([`super::coalesce::phi_taylor`]) along the line.
pub fn poles_right_of(plant: &Plant, law: &LinearLaw, x0: f64) -> Result<RightCount, SolverError> {
    let rt = RootTorque::new(plant);
    let clamped = clamped_right_of(&rt, plant.damp_mass(), plant.damp_stiff(), x0)?;
    let ns = law.n_states();
    let mut log_phi = |s: Complex<f64>| -> Result<Complex<f64>, SolverError> {
        let z = rt.taylor(s, 0)?[0];
        Ok(phi_hat(law, z, rt.ir(), s).ln())
    };
    // The scale of the slow poles: the first cantilever frequency.
    let pp = &plant.params;
    let scale = crate::reference::cantilever_omega(1, pp.ei, pp.rho_a, pp.l);
    let (w, c) = winding_right_of(x0, 2 + ns, scale, &mut log_phi)?;
    let right = clamped as i64 + w;
    if right < 0 {
        return Err(SolverError::Factorization {
            what: "the pole count",
            n: plant.free_dofs(),
            reason: format!("a negative count: {clamped} clamped poles and a winding of {w}"),
        });
    }
    Ok(RightCount {
        right: right as usize,
        ..c
    })
}

/// `Phi(s) det(s - A_law)`, finite at the law's own poles: each `det(s - A) K_x(s)` is the
/// bordered determinant `det [[s - A, -b_x], [c^T, d_x]]`, with no inverse.
fn phi_hat(law: &LinearLaw, z: Complex<f64>, ir: f64, s: Complex<f64>) -> Complex<f64> {
    let ns = law.n_states();
    let c = Complex::new;
    let bordered = |b: &[f64], d: f64| {
        let m = nalgebra::DMatrix::from_fn(ns + 1, ns + 1, |i, j| match (i < ns, j < ns) {
            (true, true) => {
                let v = c(-law.a[i * ns + j], 0.0);
                if i == j {
                    v + s
                } else {
                    v
                }
            }
            (true, false) => c(-b[i], 0.0),
            (false, true) => c(law.c[j], 0.0),
            (false, false) => c(d, 0.0),
        });
        m.determinant()
    };
    let det = bordered(&vec![0.0; ns], 1.0);
    let (nt, nr, nz) = (
        bordered(&law.b_theta, law.d_theta),
        bordered(&law.b_rate, law.d_rate),
        bordered(&law.b_t, law.d_t),
    );
    det * (s * s * ir + z) - nt - s * nr - nz * z
}

/// The clamped beam's poles with `Re s > x0`, exactly: its damping is `C = alpha M + beta K`,
/// so each undamped mode `omega^2` has the poles of `s^2 + (alpha + beta omega^2) s +
/// omega^2`, and how many lie right of `x0` changes only where a real pole crosses `x0`
/// (`omega^2 (1 + beta x0) = -(x0^2 + alpha x0)`) or a pair does
/// (`alpha + beta omega^2 = -2 x0`). Between those thresholds the modes are counted by
/// Sylvester's inertia of `K - sigma M` (an `L D L^T` of the band).
pub fn clamped_right_of(
    rt: &RootTorque,
    alpha: f64,
    beta: f64,
    x0: f64,
) -> Result<usize, SolverError> {
    let per_mode = |w2: f64| -> usize {
        let c = alpha + beta * w2;
        let disc = c * c - 4.0 * w2;
        if disc < 0.0 {
            if -0.5 * c > x0 {
                2
            } else {
                0
            }
        } else {
            let r = disc.sqrt();
            usize::from(0.5 * (-c + r) > x0) + usize::from(0.5 * (-c - r) > x0)
        }
    };
    let mut cuts: Vec<f64> = Vec::new();
    if beta != 0.0 {
        cuts.push((-2.0 * x0 - alpha) / beta);
    }
    if 1.0 + beta * x0 != 0.0 {
        cuts.push(-(x0 * x0 + alpha * x0) / (1.0 + beta * x0));
    }
    cuts.retain(|t| t.is_finite() && *t > 0.0);
    cuts.sort_by(f64::total_cmp);
    let n = rt.beam_dofs();
    let below = |sigma: f64| rt.modes_below(sigma);
    let mut total = 0;
    let mut lo_count = 0;
    let mut lo = 0.0;
    for &t in cuts.iter().chain(std::iter::once(&f64::INFINITY)) {
        let hi_count = if t.is_finite() { below(t)? } else { n };
        let mid = if t.is_finite() {
            0.5 * (lo + t)
        } else {
            2.0 * lo + 1.0
        };
        total += (hi_count - lo_count) * per_mode(mid);
        (lo, lo_count) = (t, hi_count);
    }
    Ok(total)
}

/// A decay rate and how it was certified.
#[derive(Debug, Clone, PartialEq)]
pub struct DecayRate {
    /// `-max Re s` over the poles found (1/s).
    pub alpha: f64,
    /// The rightmost poles found, by decreasing real part (at most 6).
    pub rightmost: Vec<Complex<f64>>,
    /// The smallest margin of [`MARGINS`] at which no pole lies right of
    /// `-alpha (1 - margin)`; `None`: not certified at any.
    pub margin: Option<f64>,
    /// Determinants the counts took.
    pub points: usize,
}

impl DecayRate {
    /// The certified lower bound `alpha - margin |alpha|` (no pole right of its negative),
    /// if certified.
    pub fn certified(&self) -> Option<f64> {
        self.margin
            .map(|m| self.alpha - m * self.alpha.abs().max(1e-12))
    }
}

/// The slowest poles' decay rate, uncertified (band Arnoldi).
pub fn decay_rate_found(
    plant: &Plant,
    law: &LinearLaw,
) -> Result<(f64, Vec<Complex<f64>>), SolverError> {
    let mut s = closed_loop_poles_by(
        plant,
        law,
        LoopT::Reaction,
        Method::Band,
        SLOWEST,
        &mut |_| {},
    )?;
    s.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    s.truncate(6);
    let alpha = -s.first().map_or(f64::NAN, |z| z.re);
    Ok((alpha, s))
}

/// Certifies `alpha` (the rate of the poles found, or a value solved for elsewhere) by
/// counting, from the smallest margin up.
pub fn certify(
    plant: &Plant,
    law: &LinearLaw,
    alpha: f64,
    rightmost: Vec<Complex<f64>>,
) -> DecayRate {
    let mut points = 0;
    let mut margin = None;
    if alpha.is_finite() {
        for m in MARGINS {
            // A rate at or below 0 is certified at its own line: no pole right of it.
            let x0 = -alpha + m * alpha.abs().max(1e-12);
            match poles_right_of(plant, law, x0) {
                Ok(c) => {
                    points += c.points;
                    if c.right == 0 {
                        margin = Some(m);
                        break;
                    }
                }
                // A pole on the line: the next margin moves off it.
                Err(_) => continue,
            }
        }
    }
    DecayRate {
        alpha,
        rightmost,
        margin,
        points,
    }
}

/// [`decay_rate_found`], then [`certify`].
pub fn decay_rate(plant: &Plant, law: &LinearLaw) -> Result<DecayRate, SolverError> {
    let (alpha, rightmost) = decay_rate_found(plant, law)?;
    Ok(certify(plant, law, alpha, rightmost))
}
