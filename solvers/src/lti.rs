//! Dense algebra of small linear time-invariant systems `(A, B, C, D)`: stability,
//! minimality, frequency response, Lyapunov and Sylvester equations, and the
//! Kalman-Yakubovich-Popov (positive-real) lemma.
//!
//! The systems here are controllers with a handful of states, so every equation is solved
//! by its Kronecker form, `O(n^6)`, which is exact to round-off and needs no ordering of a
//! Schur form. Every solver returns what it computed together with the residual of the
//! equation it claims to solve, so that callers can state it.

use crate::SolverError;
use nalgebra::{Complex, DMatrix};

/// Largest real part of the eigenvalues of `a` (`-inf` for an empty matrix).
pub fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    if a.is_empty() {
        return f64::NEG_INFINITY;
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Singular values, or `None` for a matrix with a NaN or infinite entry.
///
/// nalgebra's SVD panics when a singular value comes out NaN, which entries near f64::MAX
/// cause by overflowing; the matrix is scaled to unit largest entry first, so every finite
/// matrix gets its singular values.
pub fn singular_values(m: &DMatrix<f64>) -> Option<Vec<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m.is_empty() || scale == 0.0 {
        return Some(vec![0.0; m.nrows().min(m.ncols())]);
    }
    let sv = (m / scale).svd(false, false).singular_values;
    Some(sv.iter().map(|s| s * scale).collect())
}

/// Numerical rank, with the usual threshold `max(m, n) eps sigma_max`; 0 for a matrix that
/// is not finite.
pub fn numerical_rank(m: &DMatrix<f64>) -> usize {
    if m.is_empty() {
        return 0;
    }
    let Some(sv) = singular_values(m) else {
        return 0;
    };
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let tol = (m.nrows().max(m.ncols()) as f64) * f64::EPSILON * smax;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Rank of the controllability matrix `[B, AB, ..., A^(n-1) B]`.
///
/// Its columns are scaled to unit norm first, so that the powers of a stiff `A` do not
/// decide the rank by their size alone.
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    let n = a.nrows();
    let mut k = DMatrix::zeros(n, n * b.ncols());
    let mut blk = b.clone();
    for i in 0..n {
        for j in 0..b.ncols() {
            let col = blk.column(j);
            let nrm = col.norm();
            let scaled = if nrm > 0.0 {
                col / nrm
            } else {
                col.into_owned()
            };
            k.column_mut(i * b.ncols() + j).copy_from(&scaled);
        }
        blk = a * &blk;
    }
    numerical_rank(&k)
}

/// Rank of the observability matrix, by duality.
pub fn observability_rank(a: &DMatrix<f64>, c: &DMatrix<f64>) -> usize {
    controllability_rank(&a.transpose(), &c.transpose())
}

/// `G(s) = C (sI - A)^-1 B + D` of a single-input single-output system at `s = j w`.
pub fn siso_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
    w: f64,
) -> Complex<f64> {
    let n = a.nrows();
    if n == 0 {
        return Complex::new(d, 0.0);
    }
    let m = DMatrix::from_fn(n, n, |i, j| {
        let diag = if i == j {
            Complex::new(0.0, w)
        } else {
            Complex::new(0.0, 0.0)
        };
        diag - Complex::new(a[(i, j)], 0.0)
    });
    let rhs = DMatrix::from_fn(n, 1, |i, _| Complex::new(b[(i, 0)], 0.0));
    match m.lu().solve(&rhs) {
        Some(x) => (0..n).map(|i| x[(i, 0)] * c[(0, i)]).sum::<Complex<f64>>() + d,
        // (jw I - A) singular: a pole on the imaginary axis.
        None => Complex::new(f64::INFINITY, f64::INFINITY),
    }
}

/// The least of `Re G(jw)` over `w = 0`, a logarithmic grid of `points` frequencies that
/// spans four decades either side of the system's eigenvalue magnitudes, and `w = inf`
/// (where it is `D`). Returns `(min, w_at_min)`, with `w = inf` reported as `f64::INFINITY`.
pub fn min_real_part_on_axis(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
    points: usize,
) -> (f64, f64) {
    let mags: Vec<f64> = if a.is_empty() {
        vec![1.0]
    } else {
        a.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .filter(|m| *m > 0.0)
            .collect()
    };
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min).min(1.0) * 1e-4;
    let hi = mags.iter().copied().fold(0.0, f64::max).max(1.0) * 1e4;
    let mut best = (d, f64::INFINITY);
    let mut consider = |w: f64| {
        let re = siso_response(a, b, c, d, w).re;
        if re < best.0 || re.is_nan() {
            best = (re, w);
        }
    };
    consider(0.0);
    let steps = points.max(2) - 1;
    for i in 0..=steps {
        consider(lo * (hi / lo).powf(i as f64 / steps as f64));
    }
    best
}

/// Solves the Sylvester equation `A X + X B = C` through its Kronecker form.
pub fn sylvester(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<DMatrix<f64>, SolverError> {
    let (m, n) = (a.nrows(), b.nrows());
    assert!(a.is_square() && b.is_square() && c.shape() == (m, n));
    // vec(A X) = (I_n ⊗ A) vec X and vec(X B) = (B^T ⊗ I_m) vec X, column-major.
    let k = DMatrix::from_fn(m * n, m * n, |r, s| {
        let (i, j) = (r % m, r / m);
        let (p, q) = (s % m, s / m);
        let mut v = 0.0;
        if j == q {
            v += a[(i, p)];
        }
        if i == p {
            v += b[(q, j)];
        }
        v
    });
    let rhs = DMatrix::from_column_slice(m * n, 1, c.as_slice());
    let x = k.lu().solve(&rhs).ok_or_else(|| SolverError::Dense {
        what: "Sylvester solve",
        reason: "A and -B share an eigenvalue, so A X + X B = C has no unique solution".into(),
    })?;
    Ok(DMatrix::from_column_slice(m, n, x.as_slice()))
}

/// Solves the Lyapunov equation `A^T X + X A = -Q` (Eqs. 30 and 49) and symmetrizes.
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, SolverError> {
    let x = sylvester(&a.transpose(), a, &(-q))?;
    Ok((&x + x.transpose()) * 0.5)
}

/// Eigenvalues and eigenvectors (columns) of a small symmetric matrix, by cyclic Jacobi
/// rotations.
///
/// nalgebra's `symmetric_eigen` (0.33) can return eigenvectors that do not reconstruct
/// the matrix when eigenvalues are close (a reconstruction error of 0.23 on a 5 x 5 PSD
/// block met here); Jacobi is slower but accurate to round-off, and these matrices are tiny.
pub fn symmetric_eigen(m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = m.nrows();
    let mut a = (m + m.transpose()) * 0.5;
    let mut v = DMatrix::<f64>::identity(n, n);
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)] * a[(i, j)])
            .sum();
        if off <= (f64::EPSILON * a.norm()).powi(2) || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[(i, i)]).collect(), v)
}

/// `L` with `L^T L = M` for a symmetric positive semidefinite `M`: one row per positive
/// eigenvalue, `sqrt(lambda) v^T`. Eigenvalues below `rel_tol * max|lambda|` count as zero
/// (negative ones beyond it are the caller's to detect, see [`min_eigenvalue`]).
pub fn psd_factor(m: &DMatrix<f64>, rel_tol: f64) -> DMatrix<f64> {
    let n = m.nrows();
    if n == 0 {
        return DMatrix::zeros(0, 0);
    }
    let (vals, vecs) = symmetric_eigen(m);
    let top = vals.iter().map(|l| l.abs()).fold(0.0, f64::max);
    let keep: Vec<usize> = (0..n).filter(|&i| vals[i] > rel_tol * top).collect();
    DMatrix::from_fn(keep.len(), n, |r, j| {
        let i = keep[r];
        vals[i].sqrt() * vecs[(j, i)]
    })
}

/// Least eigenvalue of a symmetric matrix (`+inf` when empty).
pub fn min_eigenvalue(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::INFINITY;
    }
    symmetric_eigen(m)
        .0
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// A solution of the positive-real lemma (Eqs. 11-13):
/// `A^T P + P A = -L^T L`, `B^T P + J^T L = C`, `J^T J = D^T + D`.
#[derive(Debug, Clone, PartialEq)]
pub struct Kyp {
    pub p: DMatrix<f64>,
    pub l: DMatrix<f64>,
    pub j: DMatrix<f64>,
    /// Frobenius norms of the residuals of Eqs. 11, 12 and 13, each relative to the size
    /// of its terms.
    pub residuals: [f64; 3],
    /// Least eigenvalue of `P`.
    pub p_min_eig: f64,
    /// Least eigenvalue of the block `[[L^T L, L^T J], [J^T L, J^T J]]`; positive when `P`
    /// lies strictly inside the lemma's feasible set, as the solver aims for.
    pub block_min_eig: f64,
    /// How `P` was found.
    pub method: &'static str,
}

/// Why the positive-real lemma could not be satisfied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KypError {
    #[error("the system is not single-input single-output ({inputs} inputs, {outputs} outputs); only SISO filters are supported")]
    NotSiso { inputs: usize, outputs: usize },
    #[error("D = {d} < 0, so Re G(j inf) < 0")]
    NegativeFeedthrough { d: f64 },
    #[error("D = 0 and C B = {cb} <= 0: a strictly proper positive-real filter has relative degree 1 and C B > 0")]
    RelativeDegree { cb: f64 },
    #[error("the Riccati equation has no positive definite solution: {reason}")]
    Riccati { reason: String },
}

/// Finds `P_f > 0`, `L` and `J` for a SISO positive-real filter.
///
/// - `D > 0`: `P` solves the Riccati equation
///   `A^T P + P A + (P B - C^T)(B^T P - C) / (2D) + eps I = 0`, taken from an invariant
///   subspace of its Hamiltonian (matrix-sign iteration) and polished by Newton steps. The
///   margin `eps > 0` (the largest of `|Q| 4^-k` that has a solution) puts `P` strictly
///   inside the lemma's feasible set. With `eps = 0` the block below would have rank 1, and
///   Theorem 1's condition 54 could fail for a filter that meets it.
/// - `D = 0`: Eq. 12 becomes the constraint `P B = C^T`, which a regularized Riccati
///   equation would only meet to `O(sqrt(D))`. Instead, in coordinates `(C x, W x)` with
///   `W B = 0` the constraint fixes `P`'s first row and column to `(1/CB, 0)`, and the
///   remaining block solves the lemma for the zero dynamics
///   `(A22, a21, -a12/CB, -a11/CB)`, recursively.
///
/// Then `[L J]` factors `[[-(A^T P + P A), C^T - P B], [C - B^T P, 2D]] >= 0`, and the
/// residuals of Eqs. 11-13 are reported.
pub fn kyp(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<Kyp, KypError> {
    if b.ncols() != 1 || c.nrows() != 1 || d.shape() != (1, 1) {
        return Err(KypError::NotSiso {
            inputs: b.ncols(),
            outputs: c.nrows(),
        });
    }
    let dv = d[(0, 0)];
    let (p, method) = kyp_p(a, b, c, dv)?;
    let n = a.nrows();
    // [L J] factors the lemma's block [[-(A^T P + P A), C^T - P B], [C - B^T P, 2D]].
    let blk = kyp_block(a, b, c, dv, &p);
    let lj = psd_factor(&blk, 1e-13);
    let lj = if lj.nrows() == 0 {
        DMatrix::zeros(1, n + 1)
    } else {
        lj
    };
    let l = lj.columns(0, n).into_owned();
    let j = lj.columns(n, 1).into_owned();
    let scale11 = 2.0 * a.norm() * p.norm() + f64::MIN_POSITIVE;
    let r11 = (a.transpose() * &p + &p * a + l.transpose() * &l).norm() / scale11;
    let scale12 = b.norm() * p.norm() + c.norm() + f64::MIN_POSITIVE;
    let r12 = (b.transpose() * &p + j.transpose() * &l - c).norm() / scale12;
    let r13 = (j.transpose() * &j - d - d.transpose()).norm() / (2.0 * dv.abs()).max(scale12);
    let p_min_eig = min_eigenvalue(&p);
    if !(p_min_eig > 0.0) {
        return Err(KypError::Riccati {
            reason: format!("the solution found has least eigenvalue {p_min_eig:.3e}"),
        });
    }
    let block_min_eig = min_eigenvalue(&blk);
    if block_min_eig < -1e-9 * blk.norm() {
        return Err(KypError::Riccati {
            reason: format!(
                "the solution found violates the lemma: its block has least eigenvalue {block_min_eig:.3e}"
            ),
        });
    }
    Ok(Kyp {
        p,
        l,
        j,
        residuals: [r11, r12, r13],
        block_min_eig,
        p_min_eig,
        method,
    })
}

fn kyp_p(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
) -> Result<(DMatrix<f64>, &'static str), KypError> {
    let n = a.nrows();
    if d < 0.0 {
        return Err(KypError::NegativeFeedthrough { d });
    }
    if n == 0 {
        return Ok((DMatrix::zeros(0, 0), "static"));
    }
    if d > 0.0 {
        return riccati_pr(a, b, c, d).map(|p| (p, "Riccati (Hamiltonian sign iteration)"));
    }
    let cb = (c * b)[(0, 0)];
    if !(cb > 0.0) {
        return Err(KypError::RelativeDegree { cb });
    }
    // T = [C; W], W's rows an orthonormal basis of B's orthogonal complement.
    let bn = b.column(0) / b.norm();
    let mut basis = DMatrix::<f64>::identity(n, n);
    basis.column_mut(0).copy_from(&bn);
    let q = basis.qr().q();
    let mut t = DMatrix::zeros(n, n);
    t.row_mut(0).copy_from(&c.row(0));
    for i in 1..n {
        t.row_mut(i).copy_from(&q.column(i).transpose());
    }
    let ti = t.clone().try_inverse().ok_or_else(|| KypError::Riccati {
        reason: "the normal-form change of coordinates is singular".into(),
    })?;
    let at = &t * a * &ti;
    let pinv = 1.0 / cb;
    let mut pt = DMatrix::zeros(n, n);
    pt[(0, 0)] = pinv;
    if n > 1 {
        let a11 = at[(0, 0)];
        let a12 = at.view((0, 1), (1, n - 1)).into_owned();
        let a21 = at.view((1, 0), (n - 1, 1)).into_owned();
        let a22 = at.view((1, 1), (n - 1, n - 1)).into_owned();
        let (p22, _) =
            kyp_p(&a22, &a21, &(-a12 * pinv), -a11 * pinv).map_err(|e| KypError::Riccati {
                reason: format!("zero dynamics of the strictly proper filter: {e}"),
            })?;
        pt.view_mut((1, 1), (n - 1, n - 1)).copy_from(&p22);
    } else if at[(0, 0)] > 0.0 {
        return Err(KypError::Riccati {
            reason: format!("A = {} > 0", at[(0, 0)]),
        });
    }
    let p = t.transpose() * pt * &t;
    Ok(((&p + p.transpose()) * 0.5, "normal form (D = 0)"))
}

/// `A^T P + P A + (P B - C^T) R^-1 (B^T P - C) = 0` with `R = 2D > 0`, SISO.
fn riccati_pr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
) -> Result<DMatrix<f64>, KypError> {
    let r = 2.0 * d;
    let q0 = c.transpose() * c / r;
    let top = q0.norm().max(a.norm() * 1e-3);
    let mut last = None;
    for k in 1..=24 {
        let eps = top * 0.25f64.powi(k);
        match riccati_pr_margin(a, b, c, d, eps) {
            Ok(p) => return Ok(p),
            Err(e) => last = Some(e),
        }
    }
    riccati_pr_margin(a, b, c, d, 0.0).map_err(|e| last.unwrap_or(e))
}

/// The lemma's block `[[-(A^T P + P A), C^T - P B], [C - B^T P, 2D]]` for a SISO system.
pub fn kyp_block(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
    p: &DMatrix<f64>,
) -> DMatrix<f64> {
    let n = a.nrows();
    let mut k = DMatrix::zeros(n + 1, n + 1);
    k.view_mut((0, 0), (n, n))
        .copy_from(&-(a.transpose() * p + p * a));
    let off = c.transpose() - p * b;
    k.view_mut((0, n), (n, 1)).copy_from(&off);
    k.view_mut((n, 0), (1, n)).copy_from(&off.transpose());
    k[(n, n)] = 2.0 * d;
    k
}

fn riccati_pr_margin(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: f64,
    eps: f64,
) -> Result<DMatrix<f64>, KypError> {
    let n = a.nrows();
    let r = 2.0 * d;
    // In the form At^T P + P At + P G P + Q = 0.
    let at = a - b * c / r;
    let g = b * b.transpose() / r;
    let q = c.transpose() * c / r + DMatrix::identity(n, n) * eps;
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&at);
    h.view_mut((0, n), (n, n)).copy_from(&g);
    h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
    h.view_mut((n, n), (n, n)).copy_from(&(-at.transpose()));
    let z = matrix_sign(&h).ok_or_else(|| KypError::Riccati {
        reason: "the Hamiltonian has eigenvalues on the imaginary axis (Re G(jw) touches 0), or the sign iteration did not converge".into(),
    })?;
    let residual = |p: &DMatrix<f64>| at.transpose() * p + p * &at + p * &g * p + &q;
    let mut best: Option<(f64, DMatrix<f64>)> = None;
    // The stable subspace, then the antistable one: (Z +- I) [I; P] = 0.
    for sgn in [1.0, -1.0] {
        let mut lhs = DMatrix::zeros(2 * n, n);
        lhs.view_mut((0, 0), (n, n))
            .copy_from(&z.view((0, n), (n, n)));
        lhs.view_mut((n, 0), (n, n))
            .copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n) * sgn));
        let mut rhs = DMatrix::zeros(2 * n, n);
        rhs.view_mut((0, 0), (n, n))
            .copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n) * sgn)));
        rhs.view_mut((n, 0), (n, n))
            .copy_from(&(-z.view((n, 0), (n, n))));
        if !lhs.iter().chain(rhs.iter()).all(|v| v.is_finite()) {
            continue;
        }
        let Ok(p) = lhs.svd(true, true).solve(&rhs, 1e-14) else {
            continue;
        };
        let mut p = (&p + p.transpose()) * 0.5;
        // Newton steps on the Riccati residual: (At + G P)^T X + X (At + G P) = -res.
        for _ in 0..3 {
            let ac = &at + &g * &p;
            let Ok(x) = lyapunov(&ac, &residual(&p)) else {
                break;
            };
            p += x;
        }
        let res = residual(&p).norm();
        // A residual beyond round-off means there is no real solution for this margin
        // (the Hamiltonian has eigenvalues on the imaginary axis).
        let scale = 2.0 * at.norm() * p.norm() + g.norm() * p.norm() * p.norm() + q.norm();
        let blk = kyp_block(a, b, c, d, &p);
        if min_eigenvalue(&p) > 0.0
            && res <= 1e-10 * scale
            && min_eigenvalue(&blk) >= -1e-12 * blk.norm()
            && best.as_ref().is_none_or(|(r0, _)| res < *r0)
        {
            best = Some((res, p));
        }
    }
    best.map(|(_, p)| p).ok_or_else(|| KypError::Riccati {
        reason: "neither invariant subspace of the Hamiltonian gives P > 0".into(),
    })
}

/// The matrix sign function by the scaled Newton iteration `Z <- (c Z + (c Z)^-1) / 2`.
fn matrix_sign(h: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = h.nrows() as f64;
    let mut z = h.clone();
    for _ in 0..100 {
        let zi = z.clone().try_inverse()?;
        let det = z.determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / n)
        } else {
            1.0
        };
        let next = (&z * c + zi / c) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if !z.iter().all(|v| v.is_finite()) {
            return None;
        }
        if change <= 1e-13 * z.norm() {
            return Some(z);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn first_order_low_pass_matches_its_closed_form() {
        // k1/(1 + sT): P = T/k1, L^2 = 2/k1 (the paper's Eq. 72 filter).
        let (k1, t) = (0.55, 0.7);
        let s = kyp(
            &m(1, 1, &[-1.0 / t]),
            &m(1, 1, &[k1 / t]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[0.0]),
        )
        .unwrap();
        assert!((s.p[(0, 0)] - t / k1).abs() < 1e-14 * t / k1);
        assert!(((s.l.transpose() * &s.l)[(0, 0)] - 2.0 / k1).abs() < 1e-13);
        assert!(s.residuals.iter().all(|r| *r < 1e-14), "{:?}", s.residuals);
    }

    #[test]
    fn lead_lag_lies_strictly_inside_the_lemma() {
        // d + k1/(1 + sT): P between the two roots of the scalar Riccati equation, with the
        // block [[L^T L, L^T J], [J^T L, J^T J]] positive definite.
        let (d, k1, t) = (0.2, 0.55, 0.7);
        let s = kyp(
            &m(1, 1, &[-1.0 / t]),
            &m(1, 1, &[k1 / t]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[d]),
        )
        .unwrap();
        let p = s.p[(0, 0)];
        let ric = 2.0 * (-1.0 / t) * p + (p * k1 / t - 1.0).powi(2) / (2.0 * d);
        assert!(ric < 0.0, "{ric}");
        assert!(s.block_min_eig > 0.0, "{}", s.block_min_eig);
        assert!(s.residuals.iter().all(|r| *r < 1e-13), "{:?}", s.residuals);
    }

    #[test]
    fn jacobi_reconstructs_a_block_with_close_eigenvalues() {
        // The KYP block of a random 4th-order filter, on which nalgebra's symmetric_eigen
        // returned eigenvectors with a reconstruction error of 0.23.
        let m = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.06748023372100043,
                -0.18438275355238992,
                -0.08240118391468007,
                -0.07742481342888072,
                -0.18438275355238992,
                93.51689684908835,
                52.6062330947926,
                16.134185346105703,
                -0.08240118391468007,
                52.6062330947926,
                29.802740032503138,
                9.102054945952776,
                -0.07742481342888072,
                16.134185346105703,
                9.102054945952776,
                2.929988085216849,
            ],
        );
        let (vals, vecs) = symmetric_eigen(&m);
        let rec =
            &vecs * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vals)) * vecs.transpose();
        assert!(
            (&rec - &m).norm() < 1e-13 * m.norm(),
            "{:e}",
            (&rec - &m).norm()
        );
        let l = psd_factor(&m, 1e-13);
        assert!((l.transpose() * &l - &m).norm() < 1e-13 * m.norm());
    }

    #[test]
    fn sylvester_and_lyapunov_residuals() {
        let a = m(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let q = m(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let x = lyapunov(&a, &q).unwrap();
        assert!((a.transpose() * &x + &x * &a + &q).norm() < 1e-14);
        assert!(min_eigenvalue(&x) > 0.0);
        // A and -A share eigenvalues: A X - X A = C is singular.
        assert!(sylvester(&a, &(-&a), &q).is_err());
    }

    #[test]
    fn ranks_detect_a_non_minimal_realization() {
        let a = m(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        assert_eq!(controllability_rank(&a, &m(2, 1, &[1.0, 1.0])), 2);
        assert_eq!(controllability_rank(&a, &m(2, 1, &[1.0, 0.0])), 1);
        assert_eq!(observability_rank(&a, &m(1, 2, &[0.0, 1.0])), 1);
    }

    #[test]
    fn non_pr_systems_are_refused() {
        let a = m(1, 1, &[-1.0]);
        let one = m(1, 1, &[1.0]);
        assert!(matches!(
            kyp(&a, &one, &m(1, 1, &[-1.0]), &m(1, 1, &[0.0])),
            Err(KypError::RelativeDegree { .. })
        ));
        assert!(matches!(
            kyp(&a, &one, &one, &m(1, 1, &[-0.1])),
            Err(KypError::NegativeFeedthrough { .. })
        ));
        let (re, _) = min_real_part_on_axis(&a, &one, &m(1, 1, &[-1.0]), 0.0, 200);
        assert!(re < 0.0);
    }

    /// A random PR filter `d + sum r_i / (s + p_i)` in random coordinates.
    fn random_pr() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64)> {
        (1usize..=4)
            .prop_flat_map(|n| {
                (
                    proptest::collection::vec((0.1f64..10.0, 0.05f64..5.0), n),
                    proptest::collection::vec(-1.0f64..1.0, n * n),
                    prop_oneof![Just(0.0), 0.01f64..2.0],
                )
            })
            .prop_filter_map("well-conditioned coordinates", |(poles, t, d)| {
                let n = poles.len();
                let tm = DMatrix::from_row_slice(n, n, &t) + DMatrix::identity(n, n) * 2.0;
                let ti = tm.clone().try_inverse()?;
                // Distinct poles (cumulative gaps), or the realization is not minimal.
                let p: Vec<f64> = poles
                    .iter()
                    .scan(0.0, |s, x| {
                        *s += x.0;
                        Some(*s)
                    })
                    .collect();
                let a0 = DMatrix::from_fn(n, n, |i, j| if i == j { -p[i] } else { 0.0 });
                let b0 = DMatrix::from_element(n, 1, 1.0);
                let c0 = DMatrix::from_fn(1, n, |_, j| poles[j].1);
                Some((&tm * a0 * &ti, &tm * b0, c0 * ti, d))
            })
    }

    proptest! {
        #[test]
        fn kyp_holds_for_random_pr_filters((a, b, c, d) in random_pr()) {
            let s = kyp(&a, &b, &c, &DMatrix::from_element(1, 1, d)).unwrap();
            prop_assert!(s.p_min_eig > 0.0);
            prop_assert!(s.block_min_eig > -1e-12 * s.p.norm(), "{}", s.block_min_eig);
            prop_assert!(s.residuals.iter().all(|r| *r < 1e-9), "{:?} ({})", s.residuals, s.method);
            let (re, _) = min_real_part_on_axis(&a, &b, &c, d, 200);
            prop_assert!(re > -1e-12);
        }
    }
}
