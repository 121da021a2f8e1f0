//! Arnoldi's method for a few eigenvalues of largest magnitude of a linear operator, for
//! shift-invert on large sparse pencils.
//!
//! One Arnoldi factorization `Y V_m = V_m H_m + h e_m^T` with full (twice-iterated
//! Gram-Schmidt) reorthogonalization, grown until the wanted Ritz values of `H_m` have a
//! residual `|h_{m+1,m}| |e_m^T y|` below the tolerance. With shift-invert the wanted
//! eigenvalues are the largest and best separated, so a factorization of modest size
//! converges them without restarts. Only the leading run is trusted: the largest Ritz
//! values down to the first that has not converged, so that none is missing between them.
//! A cluster that Arnoldi cannot separate (the Kelvin-Voigt poles' accumulation point, for
//! one) stops the run from growing, and the factorization stops there too.

use nalgebra::{Complex, DMatrix};

/// A converged Ritz value with its residual bound.
#[derive(Debug, Clone, Copy)]
pub struct Ritz {
    pub value: Complex<f64>,
    pub residual: f64,
}

/// When [`arnoldi_converge`] stops, and what it returns.
#[derive(Debug, Clone, Copy)]
pub struct Converge {
    /// Stop once this many of the largest Ritz values have converged.
    pub want: usize,
    /// At most this many steps (the basis holds `max_steps + 1` vectors of length `n`).
    pub max_steps: usize,
    /// Steps between convergence checks (each an eigensolve of the Hessenberg matrix).
    pub check_every: usize,
    /// Stop early when this many checks in a row add no converged value to the leading
    /// run (0: never). A cluster that Arnoldi cannot separate stalls the run there.
    pub stall_checks: usize,
    /// Relative residual bound of a converged Ritz value.
    pub tol: f64,
    /// Whether to return the Ritz vectors of the converged values.
    pub vectors: bool,
    /// Return only the leading run: the largest values, down to the first that has not
    /// converged, so that none is missing between them. Otherwise every converged value.
    pub leading_only: bool,
}

/// What [`arnoldi_converge`] found.
#[derive(Debug, Clone, Default)]
pub struct Converged {
    /// The converged Ritz values, largest first.
    pub ritz: Vec<Ritz>,
    /// Their Ritz vectors (unit norm), when asked for.
    pub vectors: Vec<Vec<Complex<f64>>>,
    /// Arnoldi steps taken.
    pub steps: usize,
}

/// An Arnoldi factorization grown until the `want` largest Ritz values have converged (or
/// `max_steps`), checked every `check_every` steps. Step `j` costs one `apply` and O(j n)
/// for the reorthogonalization. `progress` hears the step count after each step.
pub fn arnoldi_converge(
    n: usize,
    opts: &Converge,
    start: &[f64],
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut progress: impl FnMut(usize),
) -> Converged {
    let m = opts.max_steps.min(n);
    let mut v: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    let nrm = start.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.push(start.iter().map(|x| x / nrm).collect());
    let mut h = DMatrix::<f64>::zeros(m + 1, m);
    let mut w = vec![0.0; n];
    let (mut best, mut stalled) = (0, 0);
    for j in 0..m {
        apply(&v[j], &mut w);
        for _pass in 0..2 {
            for (i, vi) in v.iter().enumerate() {
                let c = crate::reduce::dot(vi, &w);
                h[(i, j)] += c;
                for (wk, vk) in w.iter_mut().zip(vi) {
                    *wk -= c * vk;
                }
            }
        }
        let beta = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        h[(j + 1, j)] = beta;
        progress(j + 1);
        // An invariant subspace: its Ritz values are exact.
        let invariant = beta <= 1e-14 * h.view((0, 0), (j + 1, j + 1)).norm();
        let last = invariant || j + 1 == m;
        if last || (j + 1) % opts.check_every.max(1) == 0 {
            let (found, leading) = ritz_pairs(&h, &v, j + 1, opts);
            if leading > best {
                (best, stalled) = (leading, 0);
            } else if best > 0 {
                stalled += 1;
            }
            let stall = opts.stall_checks > 0 && stalled >= opts.stall_checks;
            if last || leading >= opts.want || stall {
                return found;
            }
        }
        v.push(w.iter().map(|x| x / beta).collect());
    }
    Converged::default()
}

/// The Ritz values of the first `steps` columns of `h` whose residual
/// `|h_{k+1,k}| |e_k^T y|` is below `tol |value|`, counted from the largest until the first
/// that is not (or all the converged ones, without `leading_only`), with their vectors if
/// asked; and how many of the largest converged in a row (so that `want` means the
/// largest ones).
fn ritz_pairs(
    h: &DMatrix<f64>,
    v: &[Vec<f64>],
    steps: usize,
    opts: &Converge,
) -> (Converged, usize) {
    let last = h[(steps, steps - 1)];
    let f = faer::Mat::from_fn(steps, steps, |i, j| h[(i, j)]);
    let Ok(ev) = f.eigen() else {
        let none = Converged {
            steps,
            ..Default::default()
        };
        return (none, 0);
    };
    let (s, u) = (ev.S(), ev.U());
    let mut all: Vec<(Ritz, usize)> = (0..steps)
        .map(|k| {
            let z = s.column_vector()[k];
            let norm: f64 = (0..steps).map(|i| u[(i, k)].norm_sqr()).sum::<f64>().sqrt();
            let r = last.abs() * u[(steps - 1, k)].norm() / norm.max(f64::MIN_POSITIVE);
            let ritz = Ritz {
                value: Complex::new(z.re, z.im),
                residual: r,
            };
            (ritz, k)
        })
        .collect();
    all.sort_by(|a, b| b.0.value.norm().total_cmp(&a.0.value.norm()));
    let ok = |r: &Ritz| r.residual <= opts.tol * r.value.norm();
    let leading = all.iter().take_while(|(r, _)| ok(r)).count();
    let kept: Vec<(Ritz, usize)> = if opts.leading_only {
        all.into_iter().take(leading).collect()
    } else {
        all.into_iter().filter(|(r, _)| ok(r)).collect()
    };
    let vectors = if opts.vectors {
        kept.iter()
            .map(|&(_, k)| {
                let mut y = vec![Complex::new(0.0, 0.0); v[0].len()];
                for (i, vi) in v.iter().take(steps).enumerate() {
                    let c = u[(i, k)];
                    let c = Complex::new(c.re, c.im);
                    for (yk, x) in y.iter_mut().zip(vi) {
                        *yk += c * x;
                    }
                }
                let nrm = y.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
                y.iter_mut().for_each(|c| *c /= nrm);
                y
            })
            .collect()
    } else {
        Vec::new()
    };
    let found = Converged {
        ritz: kept.into_iter().map(|(r, _)| r).collect(),
        vectors,
        steps,
    };
    (found, leading)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diagonal(d: &[f64]) -> impl FnMut(&[f64], &mut [f64]) + '_ {
        move |x, y| {
            for i in 0..d.len() {
                y[i] = d[i] * x[i];
            }
        }
    }

    fn opts(want: usize) -> Converge {
        Converge {
            want,
            max_steps: 80,
            check_every: 5,
            stall_checks: 4,
            tol: 1e-12,
            vectors: true,
            leading_only: true,
        }
    }

    #[test]
    fn largest_eigenvalues_and_vectors_of_a_diagonal_operator() {
        // 1/(1 + i): the 6 largest are well separated; their vectors are unit vectors.
        let n = 400;
        let d: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let start: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
        let r = arnoldi_converge(n, &opts(6), &start, diagonal(&d), |_| {});
        assert!(r.ritz.len() >= 6 && r.steps < 80, "{r:?}");
        for (k, (ritz, v)) in r.ritz.iter().zip(&r.vectors).enumerate() {
            assert!(
                (ritz.value.re - d[k]).abs() < 1e-12,
                "{k}: {:?}",
                ritz.value
            );
            assert!((v[k].norm() - 1.0).abs() < 1e-10, "{k}: {}", v[k]);
        }
    }

    #[test]
    fn a_cluster_stops_the_leading_run_with_nothing_missing() {
        // Four separated values, then 200 within 1e-9 of each other: the run stalls at the
        // cluster and returns the four, in order, rather than the budget's worth of
        // scattered Ritz values.
        let n = 300;
        let d: Vec<f64> = (0..n)
            .map(|i| match i {
                0..=3 => 4.0 - i as f64,
                4..=203 => 0.5 + 1e-9 * i as f64,
                _ => 0.1 / (i as f64),
            })
            .collect();
        let start: Vec<f64> = (0..n).map(|i| 1.0 + ((i * 13) % 11) as f64).collect();
        let r = arnoldi_converge(n, &opts(10), &start, diagonal(&d), |_| {});
        let got: Vec<f64> = r.ritz.iter().map(|r| r.value.re).collect();
        assert!(r.steps < 80, "stalled late: {} steps", r.steps);
        assert!(got.len() >= 4, "{got:?}");
        for (k, g) in got.iter().take(4).enumerate() {
            assert!((g - d[k]).abs() < 1e-12, "{got:?}");
        }
        // Whatever follows the four lies in the cluster, never below it.
        assert!(got[4..].iter().all(|g| (g - 0.5).abs() < 1e-6), "{got:?}");
    }
}
