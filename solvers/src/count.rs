//! Counting the eigenvalues of a pencil to the right of a vertical line, by the argument
//! principle, from determinants alone (one LU a point, no eigensolver).
//!
//! For a real regular pencil whose determinant `d(s) = det(A - s E)` is a polynomial of
//! degree `n` (its finite eigenvalues `lambda_i`), take the line `s = x0 + i w` and
//!
//! ```text
//! g(s) = d(s) / (s - x0 + beta)^n,        beta > 0,
//! ```
//!
//! which tends to a real constant as `|s| -> oo` and has the `n` poles of its denominator to
//! the left of the line. Along the whole line, from `-i oo` to `+i oo`, each eigenvalue on the
//! left turns `arg g` by `+pi`, each on the right by `-pi`, and the denominator by `-n pi`,
//! so the change is `-2 pi R`, with `R` the count on the right. `d` is real, so the half line
//! `w >= 0` carries half of it, and
//!
//! ```text
//! R = -(arg g(x0 + i oo) - arg g(x0)) / pi.
//! ```
//!
//! The argument is followed from `w = 0` upward on a grid of four points a decade from
//! `w = 1e-6 scale` to `1e14 scale` at most. An interval is accepted when it and both its
//! halves turn `arg d` by less than [`MAX_TURN`] and the halves add up to the whole, else it
//! is halved, so that no turn of `2 pi` hides in one interval. The denominator's argument is
//! known in closed form and subtracted. The sweep stops once `|d|` grows as `w^n` to 1% and
//! `arg g` has settled to 0.01 rad over two decades, at a multiple of `pi`. An eigenvalue on
//! the line itself (to round-off) is an error: the count is then not defined.
//!
//! Rigour: every determinant is backward stable, so the count is exact for a pencil within
//! round-off of the given one, as long as the sampling resolved every turn. The halving
//! criterion guards that; it cannot exclude an eigenvalue closer to the line than the
//! narrowest interval, which the error then reports.

use crate::SolverError;
use nalgebra::Complex;
use std::f64::consts::PI;

/// The largest change of the argument accepted across one interval (rad).
pub const MAX_TURN: f64 = 0.4;

/// How a count went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RightCount {
    /// Eigenvalues with `Re s > x0`.
    pub right: usize,
    /// Determinants evaluated.
    pub points: usize,
    /// The highest `w` sampled.
    pub omega_max: f64,
    /// How far `R` was from an integer before rounding.
    pub residual: f64,
}

/// The principal value of an angle, in `(-pi, pi]`.
fn wrap(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y > PI {
        y - 2.0 * PI
    } else {
        y
    }
}

/// Counts the eigenvalues with `Re s > x0` of a pencil whose determinant has `degree` finite
/// roots, given `log_det(s) = ln det(A - s E)` (any branch of the imaginary part). `scale`
/// is a typical magnitude of the eigenvalues of interest (it sets `beta` and where the grid
/// starts); the grid runs up to `1e14 scale` at most.
pub fn count_right_of(
    x0: f64,
    degree: usize,
    scale: f64,
    log_det: &mut dyn FnMut(Complex<f64>) -> Result<Complex<f64>, SolverError>,
) -> Result<RightCount, SolverError> {
    let (r, c) = winding_right_of(x0, degree, scale, log_det)?;
    if r < 0 {
        return Err(SolverError::Factorization {
            what: "the pole count",
            n: degree,
            reason: format!("a negative count ({r}): the degree {degree} is wrong"),
        });
    }
    Ok(RightCount {
        right: r as usize,
        ..c
    })
}

/// [`count_right_of`] for a function `f` that is a ratio of polynomials, growing as
/// `|s|^degree`: the zeros minus the poles right of the line, which may be negative
/// (`RightCount::right` is left 0).
pub fn winding_right_of(
    x0: f64,
    degree: usize,
    scale: f64,
    log_det: &mut dyn FnMut(Complex<f64>) -> Result<Complex<f64>, SolverError>,
) -> Result<(i64, RightCount), SolverError> {
    let beta = scale.abs().max(f64::MIN_POSITIVE);
    let n = degree as f64;
    let points = std::cell::Cell::new(0usize);
    let fail = |reason: String| SolverError::Factorization {
        what: "the pole count",
        n: degree,
        reason,
    };
    // (arg d, ln|d|) at x0 + i w. arg d is followed by its steps; the denominator's
    // argument n atan(w / beta) is known in closed form and subtracted at the end.
    let mut eval = |w: f64| -> Result<(f64, f64), SolverError> {
        points.set(points.get() + 1);
        let l = log_det(Complex::new(x0, w))?;
        if !(l.re.is_finite() && l.im.is_finite()) {
            return Err(fail(format!(
                "the determinant is {l} at s = {x0} + {w}i: an eigenvalue lies on the line, or the pencil is singular"
            )));
        }
        Ok((l.im, l.re))
    };
    let (mut phi_a, _) = eval(0.0)?;
    let mut w_a = 0.0;
    let mut total = 0.0;
    let mut k = -24i32;
    let mut history: Vec<(f64, f64, f64)> = Vec::new(); // (w, accumulated arg d, ln|d|)
    loop {
        let w_b = beta * 10f64.powf(f64::from(k) / 4.0);
        k += 1;
        let b = eval(w_b)?;
        let mut stack = vec![(w_b, b.0, b.1)];
        // An interval is accepted when it and both its halves turn arg d by less than
        // MAX_TURN, and the halves add up to the whole: a turn of 2 pi hidden in one
        // interval would have to hide in both halves too. Otherwise it is halved.
        while let Some(&(w_c, phi_c, ln_c)) = stack.last() {
            let mid = if w_a > 0.0 && w_c / w_a > 1.5 {
                (w_a * w_c).sqrt()
            } else {
                0.5 * (w_a + w_c)
            };
            if !(mid > w_a && mid < w_c) || w_c - w_a <= 1e-13 * w_c {
                return Err(fail(format!(
                    "an eigenvalue lies on the line Re s = {x0} (near s = {x0} + {w_a:.6e}i), to round-off"
                )));
            }
            if points.get() > 200_000 {
                return Err(fail(
                    "the argument did not resolve in 200,000 points".into(),
                ));
            }
            let (phi_m, ln_m) = eval(mid)?;
            let (d1, d2, d) = (
                wrap(phi_m - phi_a),
                wrap(phi_c - phi_m),
                wrap(phi_c - phi_a),
            );
            if d1.abs() <= MAX_TURN && d2.abs() <= MAX_TURN && (d1 + d2 - d).abs() < 1e-9 {
                total += d1 + d2;
                history.push((mid, total - d2, ln_m));
                history.push((w_c, total, ln_c));
                (w_a, phi_a) = (w_c, phi_c);
                stack.pop();
            } else {
                stack.push((mid, phi_m, ln_m));
            }
        }
        // Settled: over the last two decades arg g moved by less than 1e-2, |d| grew as
        // w^n to 1%, and -arg g / pi sits at an integer.
        if k % 4 == 0 && k > 8 {
            let end = *history.last().unwrap();
            let g = |h: &(f64, f64, f64)| h.1 - n * h.0.atan2(beta);
            if let Some(back) = history.iter().rev().find(|h| h.0 <= end.0 / 99.0) {
                let moved = (g(&end) - g(back)).abs();
                let slope = (end.2 - back.2) / (end.0 / back.0).ln();
                // arg g at infinity: the denominator's pi/2 a root in full.
                let r = -(end.1 - n * std::f64::consts::FRAC_PI_2) / PI;
                if moved < 1e-2
                    && (slope - n).abs() <= 0.01 * n.max(1.0)
                    && (r - r.round()).abs() < 0.05
                {
                    let right = r.round();
                    return Ok((
                        right as i64,
                        RightCount {
                            right: 0,
                            points: points.get(),
                            omega_max: end.0,
                            residual: (r - right).abs(),
                        },
                    ));
                }
            }
        }
        if k > 56 {
            let end = *history.last().unwrap();
            let back = history
                .iter()
                .rev()
                .find(|h| h.0 <= end.0 / 99.0)
                .copied()
                .unwrap_or(end);
            let slope = (end.2 - back.2) / (end.0 / back.0).ln();
            return Err(fail(format!(
                "the argument had not settled at w = {w_b:.3e}: |det| grows as w^{slope:.3} (should be w^{degree}), \
                 -arg g / pi = {:.3} after {} determinants",
                -(end.1 - n * std::f64::consts::FRAC_PI_2) / PI,
                points.get()
            )));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ln prod (lambda_i - s)`, the determinant of `diag(lambda) - s I`.
    fn diag(
        lambda: &[Complex<f64>],
    ) -> impl FnMut(Complex<f64>) -> Result<Complex<f64>, SolverError> + '_ {
        move |s| Ok(lambda.iter().map(|l| (*l - s).ln()).sum())
    }

    #[test]
    fn counts_poles_right_of_a_line_including_near_ones_and_far_ones() {
        let c = Complex::new;
        // A triple root at -1 split by 1e-5, a pair at -0.5 +- 30i, a far real pole, and
        // the Kelvin-Voigt-like fast ones far to the left.
        let mut l = vec![
            c(-1.0 + 1e-5, 0.0),
            c(-1.0 - 0.5e-5, 0.866e-5),
            c(-1.0 - 0.5e-5, -0.866e-5),
            c(-0.5, 30.0),
            c(-0.5, -30.0),
            c(3.0, 0.0),
            c(-200.0, 0.0),
        ];
        l.extend((1..40).map(|i| c(-1e3 * f64::from(i * i), 0.0)));
        let n = l.len();
        for (x0, want) in [
            (-1.1, 6),
            (-1.0 + 2e-5, 3),
            (-1.0 - 1e-5, 6),
            (-0.9, 3),
            (-0.4, 1),
            (4.0, 0),
            (-300.0, 7),
        ] {
            let got = count_right_of(x0, n, 1.0, &mut diag(&l)).unwrap();
            assert_eq!(got.right, want, "x0 = {x0}: {got:?}");
            assert!(got.residual < 1e-3, "{got:?}");
        }
    }

    #[test]
    fn a_real_pencil_with_a_negative_determinant_at_the_axis() {
        // One real pole to the right makes d(x0) negative at the start.
        let c = Complex::new;
        let l = [c(2.0, 0.0), c(-3.0, 1.0), c(-3.0, -1.0)];
        assert_eq!(count_right_of(0.0, 3, 1.0, &mut diag(&l)).unwrap().right, 1);
        assert_eq!(
            count_right_of(-3.5, 3, 1.0, &mut diag(&l)).unwrap().right,
            3
        );
    }

    #[test]
    fn a_pole_on_the_line_is_an_error_and_a_wrong_degree_is_caught() {
        let c = Complex::new;
        let l = [c(-1.0, 2.0), c(-1.0, -2.0)];
        let err = count_right_of(-1.0, 2, 1.0, &mut diag(&l)).unwrap_err();
        assert!(err.to_string().contains("on the line"), "{err}");
        assert!(count_right_of(0.0, 3, 1.0, &mut diag(&l)).is_err());
    }
}
