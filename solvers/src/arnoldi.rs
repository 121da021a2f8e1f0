//! Arnoldi's method for a few eigenvalues of largest magnitude of a linear operator, for
//! shift-invert on large sparse pencils.
//!
//! One Arnoldi factorization `Y V_m = V_m H_m + h e_m^T` with full (twice-iterated
//! Gram-Schmidt) reorthogonalization; the Ritz values of `H_m` whose residual
//! `|h_{m+1,m}| |e_m^T y|` is below the tolerance are returned. With shift-invert the wanted
//! eigenvalues are the largest and best separated, so one factorization of modest size
//! converges them without restarts.

use nalgebra::{Complex, DMatrix};

/// A converged Ritz value with its residual bound.
#[derive(Debug, Clone, Copy)]
pub struct Ritz {
    pub value: Complex<f64>,
    pub residual: f64,
}

/// Runs `m` Arnoldi steps of `apply` (`y = Y x`) from `start` and returns the Ritz values
/// whose residual is at most `tol |value|`, largest first.
pub fn arnoldi(
    n: usize,
    m: usize,
    start: &[f64],
    tol: f64,
    mut apply: impl FnMut(&[f64], &mut [f64]),
) -> Vec<Ritz> {
    let m = m.min(n);
    let mut v: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    let nrm = start.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.push(start.iter().map(|x| x / nrm).collect());
    let mut h = DMatrix::<f64>::zeros(m + 1, m);
    let mut w = vec![0.0; n];
    let mut steps = m;
    for j in 0..m {
        apply(&v[j], &mut w);
        for _pass in 0..2 {
            for (i, vi) in v.iter().enumerate() {
                let c: f64 = vi.iter().zip(&w).map(|(a, b)| a * b).sum();
                h[(i, j)] += c;
                for (wk, vk) in w.iter_mut().zip(vi) {
                    *wk -= c * vk;
                }
            }
        }
        let beta = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        h[(j + 1, j)] = beta;
        if beta <= 1e-14 * h.view((0, 0), (j + 1, j + 1)).norm() {
            // An invariant subspace: its Ritz values are exact.
            steps = j + 1;
            break;
        }
        v.push(w.iter().map(|x| x / beta).collect());
    }
    let hm = h.view((0, 0), (steps, steps)).into_owned();
    let last = h[(steps, steps - 1)];
    let f = faer::Mat::from_fn(steps, steps, |i, j| hm[(i, j)]);
    let Ok(ev) = f.eigen() else {
        return Vec::new();
    };
    let (s, u) = (ev.S(), ev.U());
    let mut out: Vec<Ritz> = (0..steps)
        .map(|k| {
            let z = s.column_vector()[k];
            let norm: f64 = (0..steps).map(|i| u[(i, k)].norm_sqr()).sum::<f64>().sqrt();
            let r = last.abs() * u[(steps - 1, k)].norm() / norm.max(f64::MIN_POSITIVE);
            Ritz {
                value: Complex::new(z.re, z.im),
                residual: r,
            }
        })
        .filter(|r| r.residual <= tol * r.value.norm())
        .collect();
    out.sort_by(|a, b| b.value.norm().total_cmp(&a.value.norm()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_eigenvalues_of_a_diagonal_operator() {
        let n = 400;
        let d: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let start: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
        let r = arnoldi(n, 60, &start, 1e-10, |x, y| {
            for i in 0..n {
                y[i] = d[i] * x[i];
            }
        });
        assert!(r.len() >= 5, "{r:?}");
        for (k, ritz) in r.iter().take(5).enumerate() {
            assert!(
                (ritz.value.re - d[k]).abs() < 1e-10,
                "{k}: {:?}",
                ritz.value
            );
        }
    }
}
