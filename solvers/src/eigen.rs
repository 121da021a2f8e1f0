//! Dense symmetric-definite generalized eigenproblems, `K x = lambda M x`, for verification.
//!
//! Reduced to a standard symmetric problem with the Cholesky factor of `M`
//! (`L^{-1} K L^{-T}`), which is accurate for the well-conditioned consistent mass matrices
//! of beam elements. Used for natural frequencies; not in the time-step loop.

use crate::SolverError;
use nalgebra::DMatrix;

/// Eigenvalues of `K x = lambda M x`, ascending. `M` must be symmetric positive definite.
pub fn generalized_eigenvalues(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<Vec<f64>, SolverError> {
    let chol = m.clone().cholesky().ok_or(SolverError::Dense {
        what: "Cholesky factorization of the mass matrix",
        reason: "the matrix is not positive definite".into(),
    })?;
    let l = chol.l();
    // A = L^{-1} K L^{-T}
    let linv_k = l.solve_lower_triangular(k).ok_or(SolverError::Dense {
        what: "triangular solve",
        reason: "singular factor".into(),
    })?;
    let a = l
        .solve_lower_triangular(&linv_k.transpose())
        .ok_or(SolverError::Dense {
            what: "triangular solve",
            reason: "singular factor".into(),
        })?;
    let a = (&a + a.transpose()) * 0.5;
    let mut ev: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| x.total_cmp(y));
    Ok(ev)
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
    }
}
