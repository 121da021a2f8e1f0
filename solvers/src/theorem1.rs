//! Theorem 1 of the paper (and its Appendix): when can a symmetric block matrix
//! `[[A, B^T], [B, C]]`, with `A` symmetric positive semidefinite, be made positive
//! semidefinite by a choice of `C >= 0`?
//!
//! If and only if `N(A) ⊂ N(B)` (Eq. 35), equivalently `rank [A B^T] = rank A` (Eq. 36).
//! Then `C = (sigma_max(B)^2 / lambda_p) I` works, where `lambda_p` is the least nonzero
//! eigenvalue of `A` (Eq. A4). Ranks are decided by an SVD with the tolerance
//! `max(m, n) * eps * sigma_max`, the usual numerical-rank rule, reported with the result.

use nalgebra::DMatrix;

/// The outcome of the test, with the numbers it rests on.
#[derive(Debug, Clone, PartialEq)]
pub struct Inclusion {
    /// Whether `N(A) ⊂ N(B)`.
    pub holds: bool,
    pub rank_a: usize,
    pub rank_ab: usize,
    /// The singular-value threshold used for both ranks.
    pub tolerance: f64,
    /// Least nonzero eigenvalue of `A` (0 when `A = 0`).
    pub lambda_p: f64,
    /// Largest singular value of `B`.
    pub sigma_max_b: f64,
}

impl Inclusion {
    /// The Appendix's `C = (sigma_max(B)^2 / lambda_p) I`, when the inclusion holds.
    pub fn completion(&self, size: usize) -> Option<DMatrix<f64>> {
        if !self.holds {
            return None;
        }
        let s = if self.lambda_p > 0.0 {
            self.sigma_max_b * self.sigma_max_b / self.lambda_p
        } else {
            0.0
        };
        Some(DMatrix::identity(size, size) * s)
    }
}

fn rank(m: &DMatrix<f64>, tol: f64) -> usize {
    crate::lti::singular_values(m)
        .unwrap_or_default()
        .iter()
        .filter(|&&s| s > tol)
        .count()
}

/// Tests `N(A) ⊂ N(B)` for `A` (n x n, symmetric PSD) and `B` (m x n).
pub fn null_space_inclusion(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Inclusion {
    assert!(
        a.is_square() && b.ncols() == a.ncols(),
        "A must be n x n and B m x n"
    );
    let ab = {
        let mut m = DMatrix::zeros(a.nrows(), a.ncols() + b.nrows());
        m.view_mut((0, 0), a.shape()).copy_from(a);
        m.view_mut((0, a.ncols()), (b.ncols(), b.nrows()))
            .copy_from(&b.transpose());
        m
    };
    if !ab.iter().all(|v| v.is_finite()) {
        // No rank is defined; the inclusion cannot be shown.
        return Inclusion {
            holds: false,
            rank_a: 0,
            rank_ab: 0,
            tolerance: f64::NAN,
            lambda_p: 0.0,
            sigma_max_b: f64::NAN,
        };
    }
    let sv_ab = crate::lti::singular_values(&ab).expect("finite");
    let smax = sv_ab.iter().copied().fold(0.0, f64::max);
    let tol = (ab.nrows().max(ab.ncols()) as f64) * f64::EPSILON * smax.max(f64::MIN_POSITIVE);
    let rank_a = rank(a, tol);
    let rank_ab = rank(&ab, tol);
    let (ev, _) = crate::lti::symmetric_eigen(a);
    let lambda_p = ev
        .iter()
        .copied()
        .filter(|&l| l > tol)
        .fold(f64::INFINITY, f64::min);
    let sigma_max_b = if b.is_empty() {
        0.0
    } else {
        crate::lti::singular_values(b)
            .expect("finite")
            .iter()
            .copied()
            .fold(0.0, f64::max)
    };
    Inclusion {
        holds: rank_a == rank_ab,
        rank_a,
        rank_ab,
        tolerance: tol,
        lambda_p: if lambda_p.is_finite() { lambda_p } else { 0.0 },
        sigma_max_b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_eig(m: &DMatrix<f64>) -> f64 {
        m.clone()
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn inclusion_and_its_completion() {
        // A = diag(2, 0): N(A) = span(e2). B = [1, 0] vanishes on it; B = [0, 1] does not.
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.0]);
        let good = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let bad = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
        let inc = null_space_inclusion(&a, &good);
        assert!(inc.holds && inc.rank_a == 1 && inc.rank_ab == 1);
        let c = inc.completion(1).unwrap();
        // The block matrix with the Appendix's C is positive semidefinite.
        let mut full = DMatrix::zeros(3, 3);
        full.view_mut((0, 0), (2, 2)).copy_from(&a);
        full.view_mut((0, 2), (2, 1)).copy_from(&good.transpose());
        full.view_mut((2, 0), (1, 2)).copy_from(&good);
        full.view_mut((2, 2), (1, 1)).copy_from(&c);
        assert!(min_eig(&full) > -1e-12, "{full}");
        let inc = null_space_inclusion(&a, &bad);
        assert!(!inc.holds && inc.completion(1).is_none());
        assert_eq!((inc.rank_a, inc.rank_ab), (1, 2));
    }
}
