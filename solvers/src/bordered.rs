//! Bordered banded solves: a band plus a thin dense border.
//!
//! ```text
//! [ B  E ] [x1]   [r1]      B: n x n band (the beam), E: n x m, F: m x n, G: m x m
//! [ F  G ] [x2] = [r2]      m small (the hub, the torque and the law's states)
//! ```
//!
//! Factored once: a banded LU of `B` without pivoting, `W = B^{-1} E` and the inverse of
//! the Schur complement `S = G - F W`. A solve is then `y = B^{-1} r1`,
//! `x2 = S^{-1} (r2 - F y)`, `x1 = y - W x2`: O(n (kd + m)) work and no allocation. Only the
//! nonzero columns of `E` and rows of `F` are kept: in the slewing steps the torque and the
//! law's states do not enter the beam rows, so the hub's own unknowns are all that couple
//! to the band (1 of 2 border columns under Newmark, 2 of 4 under the collocation schemes).
//! A general sparse LU with partial pivoting can instead pull the dense border rows into the
//! band and fill the factors.
//!
//! The two triangular sweeps are serial in the rows and set the solve's time. Their kernels
//! keep one multiply-add per row on that serial chain (see `band_solve_kernel`), and a copy
//! compiled with FMA is chosen at run time where the CPU has it.
//! When the band is block tridiagonal, as the step matrices are, its factors are packed
//! into that profile and the sweeps skip the band's structural zeros ([`crate::profile`]).
//! When its blocks are 2 x 2, as Newmark's are (a node's deflection and slope), a twisted
//! factorization replaces the LU (`crate::twisted`): it eliminates from both ends at once,
//! so two independent chains share each instruction, and a border that couples through one
//! column of `E` and one row of `F` (the hub) is folded into its two sweeps.
//!
//! No pivoting is safe here because the band blocks of the step matrices are
//! `M + c1 C + c2 K` (symmetric positive definite) or, for Gauss-Legendre stages, the
//! same coupled through a matrix with positive-definite symmetric part; a pivot that is
//! tiny against its row is still reported as an error.

use crate::fma::{sweep_with_fma, NegMulAdd};
use crate::SolverError;
use nalgebra::DMatrix;

/// A factored bordered banded system.
#[derive(Debug, Clone)]
pub struct BorderedBand {
    n: usize,
    m: usize,
    kd: usize,
    /// LDU factors of the band (`L` and `U1` unit triangular): first the rows of `L`,
    /// `lu[i kd + (j + kd - i)] = L[i, j]`, then the rows of `[1/D | U1]`,
    /// `lu[n kd + i (kd + 1) + (j - i)]`, with `1 / D[i]` at `j = i`, so that each row of the
    /// back substitution is multiply-adds only. When `blocks` is set, packed instead into
    /// the block-tridiagonal profile of [`crate::profile`].
    lu: Vec<f64>,
    /// The block size `p` when the factors have the block-tridiagonal profile.
    blocks: Option<usize>,
    /// The twisted factorization that replaces `lu` for bands of 2 x 2 blocks
    /// ([`crate::twisted`]): its two chains take half the sweeps' time.
    twisted: Option<Box<crate::twisted::Twisted>>,
    /// The border folded into the twisted sweeps, when it couples through one column of
    /// `E` and one row of `F`.
    folded: Option<crate::twisted::FoldedBorder>,
    /// The border columns `j` where `E` is not zero, and `W = B^{-1} E` there, one
    /// column each. Most border unknowns (the torque, the law's states) do not enter the
    /// beam's rows at all: their columns of `W` would be zeros to store and multiply.
    e_cols: Vec<usize>,
    w: Vec<Vec<f64>>,
    /// The border rows `i` where `F` is not zero, and those rows. Two rows that live on the
    /// even and the odd band columns alone (the two collocation stages' hub rows, each of
    /// which touches only its own stage's unknowns) are kept merged into one, `f[0]`, with
    /// `f_parity` set: one pass over the band's unknowns gives both products.
    f_rows: Vec<usize>,
    f: Vec<Vec<f64>>,
    f_parity: bool,
    /// `S^{-1}`, row-major m x m.
    s_inv: Vec<f64>,
    tmp: Vec<f64>,
}

impl BorderedBand {
    /// Factors the system of size `n + m` given by `(row, col, value)` entries (duplicates
    /// add up). Entries of the leading `n x n` block must lie within half-bandwidth `kd`.
    pub fn from_triplets(
        n: usize,
        m: usize,
        kd: usize,
        entries: &[(usize, usize, f64)],
    ) -> Result<Self, SolverError> {
        BorderedBuilder::with_triplets(n, m, kd, entries).factor()
    }

    /// [`BorderedBand::from_triplets`], keeping the band layout whatever the profile: the
    /// reference the profile kernels are tested against.
    #[cfg(test)]
    pub(crate) fn from_triplets_in_band_layout(
        n: usize,
        m: usize,
        kd: usize,
        entries: &[(usize, usize, f64)],
    ) -> Result<Self, SolverError> {
        BorderedBuilder::with_triplets(n, m, kd, entries).factor_with(Kernels::Band)
    }

    /// [`BorderedBand::from_triplets`] with the profile kernels wherever the profile allows,
    /// never the twisted ones.
    #[cfg(test)]
    pub(crate) fn from_triplets_in_profile(
        n: usize,
        m: usize,
        kd: usize,
        entries: &[(usize, usize, f64)],
    ) -> Result<Self, SolverError> {
        BorderedBuilder::with_triplets(n, m, kd, entries).factor_with(Kernels::Profile)
    }

    /// The block size of the factors' block-tridiagonal profile, when the band has one and
    /// the sweeps use it (see [`crate::profile`]): 2 also for the twisted factorization.
    pub fn block_size(&self) -> Option<usize> {
        if self.twisted.is_some() {
            Some(2)
        } else {
            self.blocks
        }
    }

    /// Whether the band is solved by the twisted factorization of `twisted`.
    pub fn is_twisted(&self) -> bool {
        self.twisted.is_some()
    }

    fn factor_parts(parts: BorderedBuilder, kernels: Kernels) -> Result<Self, SolverError> {
        let BorderedBuilder { b, border } = parts;
        let Border {
            n, m, kd, e, f, g, ..
        } = border;
        let twisted = if kernels == Kernels::Best && blocks_of_two(n, kd, &b) {
            Some(Box::new(crate::twisted::Twisted::factor(n, |i, j| {
                b[band_index(n, kd, i, j)]
            })?))
        } else {
            None
        };
        let (e_cols, mut w) = Border::nonzero(e);
        let (mut f_rows, mut f) = Border::nonzero(f);
        // One coupling column and one coupling row, as in the Newmark steps, fold into the
        // twisted sweeps; that needs the factorization of the transpose too, for F B^{-1},
        // unless the band is symmetric.
        let fold = twisted.is_some() && e_cols.len() == 1 && f_rows.len() == 1;
        let transposed = match &twisted {
            Some(t) if fold && !t.is_symmetric() => {
                Some(crate::twisted::Twisted::factor(n, |i, j| {
                    b[band_index(n, kd, j, i)]
                })?)
            }
            _ => None,
        };
        let e_col = fold.then(|| w[0].clone());
        let (lu, blocks) = if twisted.is_some() {
            (Vec::new(), None)
        } else {
            let mut lu = band_lu(n, kd, b)?;
            let blocks = if kernels == Kernels::Band {
                None
            } else {
                crate::profile::block_size(n, kd, &lu)
            };
            if let Some(p) = blocks {
                crate::profile::compact(n, kd, p, &mut lu);
            }
            (lu, blocks)
        };
        for col in &mut w {
            match &twisted {
                Some(t) => t.solve(col),
                None => sweeps(n, kd, blocks, &lu, col),
            }
        }
        let folded = match (&twisted, &e_col) {
            (Some(t), Some(e)) => Some(t.border(transposed.as_ref(), e, &f[0])),
            _ => None,
        };
        // S = G - F W
        let mut s = g;
        for (fr, &i) in f.iter().zip(&f_rows) {
            for (wc, &j) in w.iter().zip(&e_cols) {
                s[(i, j)] -= crate::reduce::dot(fr, wc);
            }
        }
        let f_parity = merge_by_parity(&mut f_rows, &mut f);
        if folded.is_some() {
            // The folded sweeps carry W and F's row as e_hat and phi.
            (w, f) = (vec![Vec::new()], vec![Vec::new()]);
        }
        let s_inv = s.try_inverse().ok_or(SolverError::Factorization {
            what: "the bordered band LU factorization",
            n: n + m,
            reason: "the Schur complement of the border is singular".into(),
        })?;
        let s_inv: Vec<f64> = (0..m)
            .flat_map(|i| (0..m).map(move |j| (i, j)))
            .map(|(i, j)| s_inv[(i, j)])
            .collect();
        if s_inv.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::Factorization {
                what: "the bordered band LU factorization",
                n: n + m,
                reason: "the Schur complement is numerically singular".into(),
            });
        }
        Ok(Self {
            n,
            m,
            kd,
            lu,
            blocks,
            twisted,
            folded,
            e_cols,
            w,
            f_rows,
            f,
            f_parity,
            s_inv,
            tmp: vec![0.0; m],
        })
    }

    /// Size of the whole system.
    pub fn dim(&self) -> usize {
        self.n + self.m
    }

    /// Overwrites `rhs` with the solution. Allocates nothing.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        assert_eq!(rhs.len(), n + m);
        let (r1, r2) = rhs.split_at_mut(n);
        if let (Some(tw), Some(fb)) = (&self.twisted, &self.folded) {
            let (fi, ej, s_inv, t) = (self.f_rows[0], self.e_cols[0], &self.s_inv, &mut self.tmp);
            tw.solve_bordered(r1, fb, |f_y| {
                // x2 = S^{-1} (r2 - F y), and the coupling unknown back to the sweep.
                t.copy_from_slice(r2);
                t[fi] -= f_y;
                for (i, x) in r2.iter_mut().enumerate() {
                    *x = (0..m).map(|j| s_inv[i * m + j] * t[j]).sum();
                }
                r2[ej]
            });
            return;
        }
        match &self.twisted {
            Some(t) => t.solve(r1),
            None => sweeps(n, self.kd, self.blocks, &self.lu, r1),
        }
        // t = r2 - F y
        let t = &mut self.tmp;
        t.copy_from_slice(r2);
        // The border's products stream over the band's unknowns: four to a vector where
        // the CPU has AVX2 (`wide`), with the same rounding.
        crate::wide::wide(
            #[inline(always)]
            || {
                if self.f_parity {
                    let [even, odd] = crate::reduce::dot_even_odd(&self.f[0], r1);
                    t[self.f_rows[0]] -= even;
                    t[self.f_rows[1]] -= odd;
                } else {
                    for (fr, &i) in self.f.iter().zip(&self.f_rows) {
                        t[i] -= crate::reduce::dot(fr, r1);
                    }
                }
            },
        );
        for (i, x) in r2.iter_mut().enumerate() {
            *x = (0..m).map(|j| self.s_inv[i * m + j] * t[j]).sum();
        }
        // y - W x2, in one pass for the common counts of nonzero columns.
        let x = |k: usize| r2[self.e_cols[k]];
        crate::wide::wide(
            #[inline(always)]
            || match self.w.as_slice() {
                [] => {}
                [w0] => {
                    let x0 = x(0);
                    for (y, a) in r1.iter_mut().zip(w0) {
                        *y -= a * x0;
                    }
                }
                [w0, w1] => {
                    let (x0, x1) = (x(0), x(1));
                    for ((y, a), b) in r1.iter_mut().zip(w0).zip(w1) {
                        *y -= a * x0 + b * x1;
                    }
                }
                cols => {
                    for (k, wc) in cols.iter().enumerate() {
                        let xk = x(k);
                        for (y, a) in r1.iter_mut().zip(wc) {
                            *y -= a * xk;
                        }
                    }
                }
            },
        );
    }
}

/// Assembles a [`BorderedBand`] entry by entry straight into its band and border storage,
/// so that a large system never exists as a list of triplets (at N = 65536 the collocation
/// matrix's list alone took 176 MB).
#[derive(Debug, Clone)]
pub struct BorderedBuilder {
    b: Vec<f64>,
    border: Border<f64>,
}

impl BorderedBuilder {
    pub fn new(n: usize, m: usize, kd: usize) -> Self {
        Self {
            b: vec![0.0; n * (2 * kd + 1)],
            border: Border::new(n, m, kd),
        }
    }

    fn with_triplets(n: usize, m: usize, kd: usize, entries: &[(usize, usize, f64)]) -> Self {
        let mut bld = Self::new(n, m, kd);
        for &(r, c, v) in entries {
            bld.add(r, c, v);
        }
        bld
    }

    /// Adds `v` at `(r, c)`.
    pub fn add(&mut self, r: usize, c: usize, v: f64) {
        if self.border.add(r, c, v) {
            let (n, kd) = (self.border.n, self.border.kd);
            self.b[band_index(n, kd, r, c)] += v;
        }
    }

    /// Factors what was added.
    pub fn factor(self) -> Result<BorderedBand, SolverError> {
        self.factor_with(Kernels::Best)
    }

    fn factor_with(mut self, kernels: Kernels) -> Result<BorderedBand, SolverError> {
        if let Some(e) = self.border.error.take() {
            return Err(e);
        }
        BorderedBand::factor_parts(self, kernels)
    }
}

/// Which sweeps a factorization may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kernels {
    /// The band layout's (the reference the others are tested against).
    Band,
    /// The block-tridiagonal profile's where the band has one.
    #[cfg_attr(not(test), allow(dead_code))]
    Profile,
    /// The twisted factorization for bands of 2 x 2 blocks, else as `Profile`.
    Best,
}

// Whether the band (half-bandwidth 3, in the layout of `band_index`) is block tridiagonal in
// 2 x 2 blocks, with enough blocks for a twisted factorization: within half-bandwidth 3,
// only rows 2 g + 1 and 2 g + 4 can reach two blocks apart.
fn blocks_of_two(n: usize, kd: usize, b: &[f64]) -> bool {
    kd == 3
        && n.is_multiple_of(2)
        && n >= 6
        && (0..n / 2 - 2).all(|g| {
            b[band_index(n, kd, 2 * g + 1, 2 * g + 4)] == 0.0
                && b[band_index(n, kd, 2 * g + 4, 2 * g + 1)] == 0.0
        })
}

/// The border of a bordered system under assembly, for any scalar: the columns of `E` and
/// rows of `F`, each allocated when its first entry arrives, and `G`. It also checks that the
/// band's entries lie within its half-bandwidth.
#[derive(Debug, Clone)]
pub(crate) struct Border<T: nalgebra::Scalar> {
    pub n: usize,
    pub m: usize,
    pub kd: usize,
    pub e: Vec<Vec<T>>,
    pub f: Vec<Vec<T>>,
    pub g: DMatrix<T>,
    pub error: Option<SolverError>,
}

impl<T: nalgebra::Scalar + Copy + Default + std::ops::AddAssign> Border<T> {
    pub fn new(n: usize, m: usize, kd: usize) -> Self {
        Self {
            n,
            m,
            kd,
            e: vec![Vec::new(); m],
            f: vec![Vec::new(); m],
            g: DMatrix::from_element(m, m, T::default()),
            error: None,
        }
    }

    /// Adds `v` at `(r, c)` if it lies in the border. Returns whether it belongs to the band
    /// instead, and lies within the half-bandwidth; an entry outside it is recorded as the
    /// error that `factor` returns.
    pub fn add(&mut self, r: usize, c: usize, v: T) -> bool {
        let (n, kd) = (self.n, self.kd);
        let dense = |w: &mut Vec<T>| {
            if w.is_empty() {
                w.resize(n, T::default());
            }
        };
        match (r < n, c < n) {
            (true, true) => {
                if r.abs_diff(c) <= kd {
                    return true;
                }
                self.error.get_or_insert(SolverError::Factorization {
                    what: "the bordered band LU factorization",
                    n,
                    reason: format!("entry ({r}, {c}) lies outside the half-bandwidth {kd}"),
                });
            }
            (true, false) => {
                dense(&mut self.e[c - n]);
                self.e[c - n][r] += v;
            }
            (false, true) => {
                dense(&mut self.f[r - n]);
                self.f[r - n][c] += v;
            }
            (false, false) => self.g[(r - n, c - n)] += v,
        }
        false
    }

    /// The columns or rows that are not all zero, with their indices.
    pub fn nonzero(v: Vec<Vec<T>>) -> (Vec<usize>, Vec<Vec<T>>) {
        v.into_iter()
            .enumerate()
            .filter(|(_, c)| c.iter().any(|&x| x != T::default()))
            .unzip()
    }
}

// Two rows of F that are zero on the odd and on the even columns respectively become one
// row, ordered (even row, odd row) in `rows`. Returns whether it merged them.
fn merge_by_parity(rows: &mut Vec<usize>, f: &mut Vec<Vec<f64>>) -> bool {
    let on = |r: &[f64], parity: usize| r.iter().skip(1 - parity).step_by(2).all(|&v| v == 0.0);
    if f.len() != 2 {
        return false;
    }
    let (even, odd) = if on(&f[0], 0) && on(&f[1], 1) {
        (0, 1)
    } else if on(&f[0], 1) && on(&f[1], 0) {
        (1, 0)
    } else {
        return false;
    };
    let merged: Vec<f64> = f[even]
        .iter()
        .zip(&f[odd])
        .enumerate()
        .map(|(j, (a, b))| if j % 2 == 0 { *a } else { *b })
        .collect();
    *rows = vec![rows[even], rows[odd]];
    *f = vec![merged];
    true
}

// Banded LU without pivoting, in place (Doolittle: unit lower L).
fn band_lu(n: usize, kd: usize, mut a: Vec<f64>) -> Result<Vec<f64>, SolverError> {
    let at = |i: usize, j: usize| band_index(n, kd, i, j);
    for k in 0..n {
        let hi = (k + kd).min(n - 1);
        let piv = a[at(k, k)];
        let row_norm = (k..=hi).map(|j| a[at(k, j)].abs()).fold(0.0, f64::max);
        if !(piv.abs() > 1e-14 * row_norm) || !piv.is_finite() {
            return Err(SolverError::Factorization {
                what: "the bordered band LU factorization",
                n,
                reason: format!(
                    "pivot {piv:e} at row {k} is too small for a factorization without pivoting"
                ),
            });
        }
        for i in k + 1..=hi {
            let l = a[at(i, k)] / piv;
            a[at(i, k)] = l;
            if l != 0.0 {
                for j in k + 1..=hi {
                    a[at(i, j)] -= l * a[at(k, j)];
                }
            }
        }
    }
    // U = D U1 with U1 unit upper: store 1/D and the rows of U1, so that the back
    // substitution's serial chain is one multiply-add per row, with no division.
    for k in 0..n {
        let r = 1.0 / a[at(k, k)];
        for j in k + 1..=(k + kd).min(n - 1) {
            a[at(k, j)] *= r;
        }
        a[at(k, k)] = r;
    }
    Ok(a)
}

// Where entry (i, j), |i - j| <= kd, of the band lives, in the matrix and in its factors:
// all rows of the strict lower part (kd wide), then all rows of the diagonal and upper
// part (kd + 1 wide). Each sweep then streams only its own factor. With the rows of both
// together, both sweeps pulled every row's cache lines, and at large N, where the solve is
// bound by memory bandwidth, that doubled its traffic. Assembling straight into this
// layout costs no copy, so the peak memory stays that of the matrix.
#[inline]
fn band_index(n: usize, kd: usize, i: usize, j: usize) -> usize {
    if j < i {
        i * kd + (j + kd - i)
    } else {
        n * kd + i * (kd + 1) + (j - i)
    }
}

// From rows `[L | 1/D | U1]` of width 2 kd + 1 to the layout of `band_index`.
#[cfg(test)]
fn split_factors(n: usize, kd: usize, a: &[f64]) -> Vec<f64> {
    let w1 = 2 * kd + 1;
    let mut out = Vec::with_capacity(n * w1);
    for row in a.chunks_exact(w1) {
        out.extend_from_slice(&row[..kd]);
    }
    for row in a.chunks_exact(w1) {
        out.extend_from_slice(&row[kd..]);
    }
    out
}

// Both sweeps, over the profile when the factors were packed into it.
fn sweeps(n: usize, kd: usize, blocks: Option<usize>, lu: &[f64], b: &mut [f64]) {
    match blocks {
        Some(p) => crate::profile::solve(n, p, lu, b),
        None => band_solve(n, kd, lu, b),
    }
}

// Solves L D U1 x = b in place: most of a step's cost. The half-bandwidths of the steppers
// (3 for Newmark, 7 for the collocation schemes) get kernels with the width fixed at
// compile time, whose inner products unroll into straight-line code.
fn band_solve(n: usize, kd: usize, lu: &[f64], b: &mut [f64]) {
    match kd {
        3 => band_solve_fixed::<3>(n, lu, b),
        7 => band_solve_fixed::<7>(n, lu, b),
        _ => band_solve_generic(n, kd, lu, b),
    }
}

fn band_solve_generic(n: usize, kd: usize, lu: &[f64], b: &mut [f64]) {
    let (l, u) = lu.split_at(n * kd);
    for i in 0..n {
        let row = &l[i * kd..(i + 1) * kd];
        let mut s = b[i];
        for k in i.saturating_sub(kd)..i {
            s -= row[k + kd - i] * b[k];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let row = &u[i * (kd + 1)..(i + 1) * (kd + 1)];
        let mut s = b[i] * row[0];
        for j in (i + 1..=(i + kd).min(n.saturating_sub(1))).rev() {
            s -= row[j - i] * b[j];
        }
        b[i] = s;
    }
}

fn band_solve_fixed<const KD: usize>(n: usize, lu: &[f64], b: &mut [f64]) {
    if n < 2 * KD + 2 {
        return band_solve_generic(n, KD, lu, b);
    }
    sweep_with_fma!(band_solve_kernel::<KD>(n, lu, b))
}

// The sweeps are serial: row i waits for row i - 1 (forward) or i + 1 (backward). The
// latest KD unknowns stay in registers, and each row's sum takes the farthest term first
// and the latest last, so that only one multiply-add per row sits on the serial chain
// (about 4 cycles with FMA, 8 without); the older terms overlap with the previous rows.
// Summing the latest term first, as before, put the whole row's sum on the chain:
// 2.5-5x slower.
//
// The window is a ring: rows go in blocks of KD, and row t of a block finds its unknowns
// at `win[(t + k) % KD]` and writes over the farthest, `win[t]`. Unrolled, every index is
// a constant, so the window lives in registers and moves nothing; shifting it instead
// cost KD register moves a row (a third of the loop), and LLVM's SLP vectorizer at times
// sent the shifts through the stack, where the loads waited on store forwarding.
#[inline(always)]
fn band_solve_kernel<const KD: usize, A: NegMulAdd>(n: usize, lu: &[f64], b: &mut [f64]) {
    let w2 = KD + 1;
    let (l, u) = lu.split_at(n * KD);
    head_rows::<KD, A>(l, b);
    // Forward, rows KD..n: win[k] = x[i - KD + k] at the start of a block.
    let mut win = [0.0; KD];
    win.copy_from_slice(&b[..KD]);
    let rows = n - KD;
    let blocks = l[KD * KD..n * KD].chunks_exact(KD * KD);
    let rest = KD + rows / KD * KD;
    for (lb, bb) in blocks.zip(b[KD..n].chunks_exact_mut(KD)) {
        for t in 0..KD {
            let lr = &lb[t * KD..(t + 1) * KD];
            let mut s = bb[t];
            for k in 0..KD {
                s = A::nma(lr[k], win[(t + k) % KD], s);
            }
            bb[t] = s;
            win[t] = s;
        }
    }
    for i in rest..n {
        let lr = &l[i * KD..(i + 1) * KD];
        let mut s = b[i];
        for k in 0..KD {
            s = A::nma(lr[k], b[i - KD + k], s);
        }
        b[i] = s;
    }
    tail_rows::<KD, A>(n, u, b);
    // Backward, rows n - KD - 1 down to 0: win[j] = x[i + KD - j] at the start of a block.
    for (j, w) in win.iter_mut().enumerate() {
        *w = b[n - 1 - j];
    }
    let top = rows % KD;
    let blocks = u[top * w2..rows * w2].rchunks_exact(KD * w2);
    for (lb, bb) in blocks.zip(b[top..rows].rchunks_exact_mut(KD)) {
        for t in 0..KD {
            let r = KD - 1 - t;
            let row = &lb[r * w2..(r + 1) * w2];
            let mut s = bb[r] * row[0];
            for j in 0..KD {
                s = A::nma(row[KD - j], win[(t + j) % KD], s);
            }
            bb[r] = s;
            win[t] = s;
        }
    }
    for i in (0..top).rev() {
        let row = &u[i * w2..(i + 1) * w2];
        let mut s = b[i] * row[0];
        for j in 0..KD {
            s = A::nma(row[KD - j], b[i + KD - j], s);
        }
        b[i] = s;
    }
}

// Forward rows 0..KD, whose windows are cut short by the top of the matrix.
#[inline(always)]
fn head_rows<const KD: usize, A: NegMulAdd>(l: &[f64], b: &mut [f64]) {
    for i in 0..KD {
        let row = &l[i * KD..(i + 1) * KD];
        let mut s = b[i];
        for k in 0..i {
            s = A::nma(row[k + KD - i], b[k], s);
        }
        b[i] = s;
    }
}

// Backward rows n - KD..n, whose windows are cut short by the bottom of the matrix.
#[inline(always)]
fn tail_rows<const KD: usize, A: NegMulAdd>(n: usize, u: &[f64], b: &mut [f64]) {
    let w2 = KD + 1;
    for i in (n - KD..n).rev() {
        let row = &u[i * w2..(i + 1) * w2];
        let mut s = b[i] * row[0];
        for j in (i + 1..n).rev() {
            s = A::nma(row[j - i], b[j], s);
        }
        b[i] = s;
    }
}

#[cfg(test)]
mod tests;
