//! Sparse LU on faer, factored once and solved many times: a general-purpose reference for
//! the specialised [`crate::bordered`] step solver, which tests compare it against.
//!
//! The step matrix of a fixed-step implicit integrator does not change, so the run pays
//! for one symbolic and one numeric factorization and then only for triangular solves.
//! [`SparseLu::solve_in_place`] reuses a workspace made at factorization time, so the
//! step loop allocates nothing.

use crate::SolverError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par};

/// An LU factorization of a square sparse matrix, with its solve workspace.
pub struct SparseLu {
    n: usize,
    nnz: usize,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    solve_buf: MemBuffer,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.n)
            .field("nnz", &self.nnz)
            .finish()
    }
}

impl SparseLu {
    /// Factors the `n x n` matrix given by `(row, col, value)` entries; duplicates add up.
    pub fn from_triplets(n: usize, entries: &[(usize, usize, f64)]) -> Result<Self, SolverError> {
        let fail = |reason: String| SolverError::Factorization {
            what: "the sparse LU factorization (faer)",
            n,
            reason,
        };
        let trip: Vec<Triplet<usize, usize, f64>> = entries
            .iter()
            .map(|&(r, c, v)| Triplet::new(r, c, v))
            .collect();
        let mat = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| fail(format!("{e:?}")))?;
        let symbolic = factorize_symbolic_lu(mat.symbolic(), Default::default())
            .map_err(|e| fail(format!("{e:?}")))?;
        let mut numeric = NumericLu::new();
        // Sequential: the systems are banded plus a thin border, too small to split.
        let par = Par::Seq;
        let mut fbuf =
            MemBuffer::new(symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()));
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                mat.as_ref(),
                par,
                MemStack::new(&mut fbuf),
                Default::default(),
            )
            .map_err(|e| fail(format!("{e:?}")))?;
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let lu = Self {
            n,
            nnz: mat.compute_nnz(),
            symbolic,
            numeric,
            solve_buf,
        };
        lu.check_finite_pivots()?;
        Ok(lu)
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Nonzeros of the factored matrix.
    pub fn nnz(&self) -> usize {
        self.nnz
    }

    /// Overwrites `rhs` with the solution of `A x = rhs`. Allocates nothing.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        assert_eq!(rhs.len(), self.n);
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let n = self.n;
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_buf),
        );
    }

    // faer reports exact zeros as errors; a numerically singular matrix shows up as a
    // non-finite solution instead, so probe one solve and say so.
    fn check_finite_pivots(&self) -> Result<(), SolverError> {
        let mut probe = vec![1.0; self.n];
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let mut buf = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut probe, self.n, 1),
            Par::Seq,
            MemStack::new(&mut buf),
        );
        if probe.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(SolverError::Factorization {
                what: "the sparse LU factorization (faer)",
                n: self.n,
                reason: "the matrix is numerically singular (non-finite solution)".into(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_an_arrow_matrix() {
        // Tridiagonal plus a dense last row and column, the shape of the hub-beam system.
        let n = 30;
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i, 4.0 + i as f64 * 0.1));
            if i + 1 < n {
                e.push((i, i + 1, -1.0));
                e.push((i + 1, i, -1.0));
            }
            if i + 1 < n {
                e.push((n - 1, i, 0.05));
                e.push((i, n - 1, 0.07));
            }
        }
        e.push((0, 0, 0.5)); // a duplicate that must be added
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        for &(r, c, v) in &e {
            b[r] += v * x[c];
        }
        let mut lu = SparseLu::from_triplets(n, &e).unwrap();
        lu.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let e = vec![(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0)];
        assert!(SparseLu::from_triplets(2, &e).is_err());
    }
}
