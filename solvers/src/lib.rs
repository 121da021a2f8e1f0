//! Numerics that know nothing of slewing.
//!
//! `slewlab-solvers` is the lower layer of slewlab: it holds what a structural-dynamics
//! code needs whatever it models, and depends on nothing above it.
//!
//! - [`hermite`]: Euler-Bernoulli beam elements with Hermite-cubic shape functions,
//!   consistent mass, and point-load vectors anywhere along an element; the element loops
//!   of a Newmark step also run four elements to a vector where the CPU has AVX2.
//! - [`arnoldi`]: a few largest eigenvalues of an operator (shift-invert on large pencils).
//! - [`band`]: symmetric banded storage, assembly of element matrices into it, and
//!   allocation-free matrix-vector products and quadratic forms.
//! - [`bordered`]: the step solver: banded LU of the beam block plus a dense Schur
//!   complement for the hub and controller unknowns, O(n) per solve; for bands of 2 x 2
//!   blocks (the Newmark steps) a twisted factorization instead (`twisted`), whose two
//!   chains run in the two lanes of one register.
//! - [`gband`]: banded LU with partial pivoting plus a dense border, real or complex, for the shift-invert
//!   solves of indefinite pencils and their determinants, O(n) a solve.
//! - [`count`]: the eigenvalues of a pencil right of a line, counted by the argument
//!   principle from determinants.
//! - [`sparse`]: a sparse LU built on faer, factored once and solved many times without
//!   allocating (the symbolic and numeric factorizations are kept).
//! - [`planar`]: geometrically exact planar beams on Hermite cubics (4 DOFs a node), with
//!   rotation-invariant strains and energy-consistent (discrete-gradient) forces.
//! - [`newmark`]: parameters of the Newmark family (average acceleration, HHT-alpha) with
//!   their admissible ranges checked, and the predictor/corrector formulas.
//! - [`csym`]: complex symmetric bordered bands, and the real two-stage collocation systems
//!   solved through one of them (the tableau's complex eigenvalues), at a third of the
//!   factor bytes.
//! - [`collocation`]: two-stage Gauss-Legendre (order 4, exact discrete Lyapunov identity)
//!   and Radau IIA (order 3, L-stable, algebraically stable) tableaux.
//! - [`profile`]: the block-tridiagonal profile of the bordered solver's band factors,
//!   packed and swept without the band's structural zeros.
//! - [`reduce`]: dot products and sums with several accumulators, so that their adds
//!   overlap instead of waiting on each other.
//! - [`eigen`]: a dense symmetric-definite generalized eigensolver for verification.
//!
//! - [`lti`]: small LTI systems: stability, minimality, frequency response, Lyapunov and
//!   Sylvester equations, and the positive-real (KYP) lemma of Eqs. 11-13.
//! - [`theorem1`]: the paper's Theorem 1, N(A) ⊂ N(B) by SVD ranks, and the Appendix's C.
//! - [`wide`]: streaming loops run through a copy compiled for AVX2 where the CPU has it.
//!
//! Errors are structured ([`SolverError`]) so callers can match on them.

// Index loops mirror the equations they implement; negated comparisons such as
// `!(x > 0.0)` are deliberate: they also catch NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod arnoldi;
pub mod band;
pub mod bordered;
pub mod collocation;
pub mod count;
pub mod csym;
pub mod eigen;
mod fma;
pub mod gband;
pub mod hermite;
pub mod lti;
pub mod newmark;
pub mod planar;
pub mod profile;
pub mod reduce;
pub mod sparse;
pub mod theorem1;
pub(crate) mod twisted;
pub mod wide;

/// Errors of the numerical layer. Each variant says what failed and with which numbers.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SolverError {
    /// A parameter lies outside the range for which the method is defined.
    #[error("parameter `{name}` = {value} violates the rule: {rule}")]
    Parameter {
        name: &'static str,
        value: f64,
        rule: &'static str,
    },
    /// A factorization of the step matrix met a (numerically) singular matrix; `what`
    /// names the factorization.
    #[error("{what} of the {n}x{n} step matrix failed: {reason}")]
    Factorization {
        what: &'static str,
        n: usize,
        reason: String,
    },
    /// A dense decomposition failed (for example a mass matrix that is not positive definite).
    #[error("dense {what} failed: {reason}")]
    Dense { what: &'static str, reason: String },
}
