//! Dense generalized eigenproblems for verification and modal analysis, not for the
//! time-step loop:
//! - symmetric-definite `K x = lambda M x`, reduced with the Cholesky factor of `M`
//!   (`L^{-1} K L^{-T}`), which is accurate for the well-conditioned consistent mass
//!   matrices of beam elements;
//! - general `A z = s E z` by faer's QZ algorithm (closed-loop poles).

use crate::SolverError;
use nalgebra::{Complex, DMatrix};

/// The Cholesky factor `L` of the mass matrix, `M = L L^T`.
fn mass_factor(m: &DMatrix<f64>) -> Result<DMatrix<f64>, SolverError> {
    let chol = m.clone().cholesky().ok_or(SolverError::Dense {
        what: "Cholesky factorization of the mass matrix",
        reason: "the matrix is not positive definite".into(),
    })?;
    Ok(chol.l())
}

fn singular() -> SolverError {
    SolverError::Dense {
        what: "triangular solve",
        reason: "singular factor".into(),
    }
}

fn to_faer(a: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// Eigenvalues (ascending) and `M`-orthonormal eigenvectors (columns) of `K x = lambda M x`,
/// by faer's symmetric eigensolver on `L^{-1} K L^{-T}`.
pub fn generalized_symmetric(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), SolverError> {
    let l = mass_factor(m)?;
    let linv_k = l.solve_lower_triangular(k).ok_or_else(singular)?;
    let a = l
        .solve_lower_triangular(&linv_k.transpose())
        .ok_or_else(singular)?;
    let a = (&a + a.transpose()) * 0.5;
    let evd = to_faer(&a)
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|e| SolverError::Dense {
            what: "symmetric eigensolver",
            reason: format!("{e:?}"),
        })?;
    let n = a.nrows();
    let (s, u) = (evd.S(), evd.U());
    let vals: Vec<f64> = (0..n).map(|i| s.column_vector()[i]).collect();
    let u = DMatrix::from_fn(n, n, |i, j| u[(i, j)]);
    let x = l
        .transpose()
        .solve_upper_triangular(&u)
        .ok_or_else(singular)?;
    Ok((vals, x))
}

/// `K x = lambda M x` by shift-invert: the symmetric-definite pencil
/// `M x = mu (K + sigma M) x`, `mu = 1 / (lambda + sigma)`, reduced with the Cholesky
/// factor of `K + sigma M`. The low modes then come out with relative accuracy near eps,
/// where the plain reduction loses `eps lambda_max / lambda` (1e-3 relative at N = 128 for a
/// stiff beam). `sigma > 0` admits a singular `K` (a free rigid mode). Ascending, with
/// `M`-orthonormal eigenvectors.
pub fn generalized_symmetric_shift_invert(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    sigma: f64,
) -> Result<(Vec<f64>, DMatrix<f64>), SolverError> {
    let b = k + m * sigma;
    let (mu, x) = generalized_symmetric(m, &b)?;
    // mu descending <=> lambda ascending.
    let n = mu.len();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| mu[j].total_cmp(&mu[i]));
    let lam: Vec<f64> = idx.iter().map(|&i| 1.0 / mu[i] - sigma).collect();
    let mut out = DMatrix::zeros(n, n);
    for (c, &i) in idx.iter().enumerate() {
        // x is (K + sigma M)-orthonormal: x^T M x = mu, so rescale to M-orthonormal.
        let col = x.column(i) / mu[i].max(f64::MIN_POSITIVE).sqrt();
        out.column_mut(c).copy_from(&col);
    }
    Ok((lam, out))
}

/// `K x = lambda M x` for `K = C^T C` given by its factor `C` (for a beam, the weighted
/// element curvatures): `lambda = sigma^2` of `C L^-T`, `M = L L^T`, by faer's SVD.
///
/// Assembling `K` squares the condition number: its eigenvalues come out with an absolute
/// error `eps |K|`, a relative `eps N^4` for the low modes of a beam. The singular values
/// of the factor keep a relative `eps N^2`. Ascending, with `M`-orthonormal eigenvectors;
/// directions that `C` does not see (a free rigid mode) get `lambda = 0`.
pub fn factored_symmetric(
    c: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), SolverError> {
    let l = mass_factor(m)?;
    let gt = l
        .solve_lower_triangular(&c.transpose())
        .ok_or_else(singular)?;
    let g = gt.transpose();
    let svd = to_faer(&g).svd().map_err(|e| SolverError::Dense {
        what: "SVD",
        reason: format!("{e:?}"),
    })?;
    let n = m.nrows();
    let r = g.nrows().min(n);
    let (sv, v) = (svd.S(), svd.V());
    let mut pairs: Vec<(f64, usize)> = (0..n)
        .map(|j| {
            let s = if j < r { sv.column_vector()[j] } else { 0.0 };
            (s * s, j)
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let vm = DMatrix::from_fn(n, n, |i, j| v[(i, pairs[j].1)]);
    let x = l
        .transpose()
        .solve_upper_triangular(&vm)
        .ok_or_else(singular)?;
    Ok((pairs.iter().map(|p| p.0).collect(), x))
}

/// Eigenvalues `s` of the pencil `A z = s E z` by shift-invert: the eigenvalues `mu` of
/// `(A - sigma E)^-1 E` (LU solves, then faer's dense eigensolver) give `s = sigma + 1/mu`.
/// The slow poles, which verification needs, then keep their relative accuracy, where a
/// plain QZ loses `eps |s_max| / |s|` to the stiff Kelvin-Voigt poles.
pub fn pencil_shift_invert(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
    sigma: f64,
) -> Result<Vec<Complex<f64>>, SolverError> {
    let shifted = a - e * sigma;
    let y = shifted.lu().solve(e).ok_or_else(|| SolverError::Dense {
        what: "shift-invert LU",
        reason: format!("A - sigma E is singular for sigma = {sigma}"),
    })?;
    let ev = to_faer(&y)
        .eigenvalues()
        .map_err(|err| SolverError::Dense {
            what: "dense eigensolver",
            reason: format!("{err:?}"),
        })?;
    Ok(ev
        .iter()
        .filter(|z| z.norm() > 0.0)
        .map(|z| {
            let w = Complex::new(z.re, z.im);
            Complex::new(sigma, 0.0) + Complex::new(1.0, 0.0) / w
        })
        .filter(|z| z.re.is_finite() && z.im.is_finite())
        .collect())
}

/// An eigenvalue with its right eigenvector.
pub type EigenPair = (Complex<f64>, Vec<Complex<f64>>);

/// [`pencil_shift_invert`] with the right eigenvectors.
pub fn pencil_shift_invert_vectors(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
    sigma: f64,
) -> Result<Vec<EigenPair>, SolverError> {
    let shifted = a - e * sigma;
    let y = shifted.lu().solve(e).ok_or_else(|| SolverError::Dense {
        what: "shift-invert LU",
        reason: format!("A - sigma E is singular for sigma = {sigma}"),
    })?;
    let ev = to_faer(&y).eigen().map_err(|err| SolverError::Dense {
        what: "dense eigensolver",
        reason: format!("{err:?}"),
    })?;
    let (s, u) = (ev.S(), ev.U());
    let n = y.nrows();
    Ok((0..n)
        .filter_map(|j| {
            let z = s.column_vector()[j];
            if z.norm() == 0.0 {
                return None;
            }
            let lam = Complex::new(sigma, 0.0) + Complex::new(1.0, 0.0) / Complex::new(z.re, z.im);
            let v = (0..n)
                .map(|i| Complex::new(u[(i, j)].re, u[(i, j)].im))
                .collect();
            Some((lam, v))
        })
        .collect())
}

/// Finite eigenvalues of the pencil `A z = s E z`, by faer's QZ algorithm.
pub fn generalized_general(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
) -> Result<Vec<Complex<f64>>, SolverError> {
    // The complex QZ: faer 0.24.4's real entry point under-sizes its scratch buffer and
    // panics.
    let cplx = |m: &DMatrix<f64>| {
        faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| faer::c64::new(m[(i, j)], 0.0))
    };
    let g = faer::linalg::solvers::GeneralizedEigen::new(cplx(a).as_ref(), cplx(e).as_ref())
        .map_err(|err| SolverError::Dense {
            what: "generalized eigensolver (QZ)",
            reason: format!("{err:?}"),
        })?;
    let (sa, sb) = (g.S_a(), g.S_b());
    Ok((0..a.nrows())
        .filter_map(|i| {
            let (x, y) = (sa.column_vector()[i], sb.column_vector()[i]);
            (y.norm() > 0.0).then(|| {
                let z = x / y;
                Complex::new(z.re, z.im)
            })
        })
        .filter(|z| z.re.is_finite() && z.im.is_finite())
        .collect())
}

/// Eigenvalues of a general real matrix, by faer's (complex) Schur decomposition: more
/// accurate than nalgebra's real Schur on the badly scaled matrices of FE models.
/// The matrix is balanced first (as LAPACK's `dgebal` does): a diagonal similarity by powers
/// of 2, exact in floating point, that evens out row and column norms, so that the small
/// eigenvalues of a matrix whose entries span many decades keep their accuracy.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, SolverError> {
    let b = balanced(a);
    // Complex, as in `generalized_general`: the real entry point's scratch is under-sized.
    let m = faer::Mat::from_fn(b.nrows(), b.ncols(), |i, j| faer::c64::new(b[(i, j)], 0.0));
    let ev = m.eigenvalues().map_err(|err| SolverError::Dense {
        what: "eigensolver (Schur)",
        reason: format!("{err:?}"),
    })?;
    Ok(ev.iter().map(|z| Complex::new(z.re, z.im)).collect())
}

/// `D^-1 A D` with `D` diagonal, of powers of 2, by the Parlett-Reinsch iteration (1-norms
/// off the diagonal).
pub fn balanced(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut b = a.clone();
    let mut done = false;
    let mut sweeps = 0;
    while !done && sweeps < 100 {
        done = true;
        sweeps += 1;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (s, mut f) = (c + r, 1.0);
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                c2 *= 2.0;
                r2 /= 2.0;
                f *= 2.0;
            }
            while c2 >= r2 * 2.0 {
                c2 /= 2.0;
                r2 *= 2.0;
                f /= 2.0;
            }
            if c2 + r2 < 0.95 * s {
                done = false;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
    }
    b
}

/// Eigenvalues of `K x = lambda M x`, ascending. `M` must be symmetric positive definite.
pub fn generalized_eigenvalues(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<Vec<f64>, SolverError> {
    Ok(generalized_symmetric(k, m)?.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_by_two() {
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 2.0]);
        let ev = generalized_eigenvalues(&k, &m).unwrap();
        assert!((ev[0] - 0.5).abs() < 1e-14 && (ev[1] - 1.5).abs() < 1e-14);
        let (_, x) = generalized_symmetric(&k, &m).unwrap();
        // M-orthonormal eigenvectors.
        assert!((x.transpose() * &m * &x - DMatrix::<f64>::identity(2, 2)).norm() < 1e-14);
    }

    #[test]
    fn pencil_eigenvalues() {
        // s^2 + 2 s + 5 = 0 as a first-order pencil with E = diag(1, 2).
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -10.0, -4.0]);
        let e = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let mut s = generalized_general(&a, &e).unwrap();
        s.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert!((s[0] - Complex::new(-1.0, -2.0)).norm() < 1e-14, "{s:?}");
        assert!((s[1] - Complex::new(-1.0, 2.0)).norm() < 1e-14, "{s:?}");
    }
}
