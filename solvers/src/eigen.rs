//! Dense generalized eigenproblems for verification and modal analysis, not for the
//! time-step loop:
//! - symmetric-definite `K x = lambda M x`, reduced with the Cholesky factor of `M`
//!   (`L^{-1} K L^{-T}`), which is accurate for the well-conditioned consistent mass
//!   matrices of beam elements;
//! - general `A z = s E z` by faer's QZ algorithm (closed-loop poles).

use crate::SolverError;
use nalgebra::{Complex, DMatrix};

fn to_faer(a: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// Eigenvalues (ascending) and `M`-orthonormal eigenvectors (columns) of `K x = lambda M x`,
/// by faer's symmetric eigensolver on `L^{-1} K L^{-T}`.
pub fn generalized_symmetric(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), SolverError> {
    let chol = m.clone().cholesky().ok_or(SolverError::Dense {
        what: "Cholesky factorization of the mass matrix",
        reason: "the matrix is not positive definite".into(),
    })?;
    let l = chol.l();
    let singular = || SolverError::Dense {
        what: "triangular solve",
        reason: "singular factor".into(),
    };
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
