//! Complex symmetric banded systems with a thin dense border, and through them the real
//! two-stage systems of implicit Runge-Kutta steps.
//!
//! ```text
//! [ B  E ] [x1]   [r1]      B: n x n complex symmetric band (B^T = B, not Hermitian)
//! [ F  G ] [x2] = [r2]      E, F, G: a border of m complex unknowns, general
//! ```
//!
//! **Why complex.** A two-stage step of a linear second-order system couples its stages
//! through the tableau `A`: with the stages as the columns of `X`,
//! `P0 X + P1 X (h A)^T + P2 X (h A)^(2T) = R`. When `A` has complex eigenvalues
//! `lambda`, `conj(lambda)` (Gauss-Legendre and Radau IIA both do), `A^T V = V diag(lambda,
//! conj lambda)` with `V = [v, conj v]` decouples it: `Y = X V`, whose first column solves
//! the single complex system `(P0 + h lambda P1 + (h lambda)^2 P2) y = R v`, and
//! `X = Y V^{-1}`, that is `x_i = 2 Re(u_i y)` with `u` the first row of `V^{-1}`
//! ([`StagePairs`]). For a beam, `P0, P1, P2` are symmetric on the band (mass, damping,
//! stiffness), so that system is complex symmetric: an `L D L^T` without pivoting of `n`
//! unknowns at the beam's half-bandwidth replaces a real LU of `2 n` unknowns at twice
//! that half-bandwidth. Per unknown of the beam the factors hold 8 reals instead of 24 (in
//! [`crate::profile`]'s packing), so a large mesh streams a third of the bytes.
//!
//! **Why no pivoting.** The step matrices are `B = M + mu C + mu^2 K`, with `M, K` symmetric
//! positive definite, `C` positive semidefinite and `mu = h lambda = |mu| e^{i phi}` in the
//! open right half-plane (`phi` = 35.3 deg for Radau IIA, 30 deg for Gauss-Legendre). Then
//! `e^{-i phi} B` has the Hermitian part `cos(phi) (M + |mu|^2 K) + |mu| C`, positive
//! definite. Elimination without pivoting keeps that property in every Schur complement, so
//! no pivot vanishes. A pivot that is tiny against its row is still reported.
//!
//! **The solve**, with `z = L^{-1} r1`:
//! `F B^{-1} r1 = f^T z` with `f = D^{-1} L^{-1} F^T`, and
//! `x1 = L^{-T} (D^{-1} z - e x2)` with `e = D^{-1} L^{-1} E`. So the border's dot product
//! rides on the forward sweep and its correction on the backward one, and the right-hand
//! side is read and written once by each sweep: two passes over it in all, where a solve
//! with `W = B^{-1} E` needs four. Both sweeps read the same rows of `L` (the backward one
//! takes column `i` of `L` from the three rows below, just read), one row and `1 / D` per
//! 64-byte line at half-bandwidth 3.

use crate::bordered::Border;
use crate::fma::{Fused, NegMulAdd, Separate};
use crate::SolverError;
use nalgebra::Complex;

/// A complex number, `re + i im`.
pub type C64 = Complex<f64>;

/// Assembles a [`CsymBordered`] entry by entry.
#[derive(Debug, Clone)]
pub struct CsymBuilder {
    /// Rows of the band, `2 kd + 1` wide: `b[i (2 kd + 1) + (j + kd - i)]`.
    b: Vec<C64>,
    border: Border<C64>,
}

impl CsymBuilder {
    /// A system of `n` band unknowns at half-bandwidth `kd` and `m` border unknowns.
    pub fn new(n: usize, m: usize, kd: usize) -> Self {
        Self {
            b: vec![C64::default(); n * (2 * kd + 1)],
            border: Border::new(n, m, kd),
        }
    }

    /// Adds `v` at `(r, c)`.
    pub fn add(&mut self, r: usize, c: usize, v: C64) {
        if self.border.add(r, c, v) {
            let kd = self.border.kd;
            self.b[r * (2 * kd + 1) + (c + kd - r)] += v;
        }
    }

    /// Factors what was added. The band must be symmetric entry for entry.
    pub fn factor(self) -> Result<CsymBordered, SolverError> {
        let Self { b, border } = self;
        let Border {
            n,
            m,
            kd,
            e,
            f,
            g,
            error,
        } = border;
        if let Some(e) = error {
            return Err(e);
        }
        let rows = ldlt(n, kd, &b)?;
        drop(b);
        let mut sys = CsymBordered {
            n,
            m,
            kd,
            rows,
            e_cols: Vec::new(),
            e: Vec::new(),
            f_rows: Vec::new(),
            f: Vec::new(),
            s_inv: Vec::new(),
            t: vec![C64::default(); m],
        };
        let (e_cols, e) = Border::nonzero(e);
        let (f_rows, f) = Border::nonzero(f);
        // S = G - F B^{-1} E, from W = B^{-1} E.
        let mut s = g;
        for (col, &j) in e.iter().zip(&e_cols) {
            let mut w = col.clone();
            sys.solve_band(&mut w);
            for (row, &i) in f.iter().zip(&f_rows) {
                s[(i, j)] -= row.iter().zip(&w).map(|(a, b)| a * b).sum::<C64>();
            }
        }
        let s_inv = s.try_inverse().ok_or(SolverError::Factorization {
            what: "the complex symmetric band factorization",
            n: n + m,
            reason: "the Schur complement of the border is singular".into(),
        })?;
        sys.s_inv = (0..m * m).map(|k| s_inv[(k / m, k % m)]).collect();
        if sys
            .s_inv
            .iter()
            .any(|v| !(v.re.is_finite() && v.im.is_finite()))
        {
            return Err(SolverError::Factorization {
                what: "the complex symmetric band factorization",
                n: n + m,
                reason: "the Schur complement is numerically singular".into(),
            });
        }
        let scaled = |mut v: Vec<C64>| {
            sys.forward_scaled(&mut v);
            v
        };
        let (e, f): (Vec<_>, Vec<_>) = (
            e.into_iter().map(scaled).collect(),
            f.into_iter().map(scaled).collect(),
        );
        (sys.e, sys.f) = (e, f);
        sys.e_cols = e_cols;
        sys.f_rows = f_rows;
        Ok(sys)
    }
}

/// A factored complex symmetric bordered band.
#[derive(Debug, Clone)]
pub struct CsymBordered {
    n: usize,
    m: usize,
    kd: usize,
    /// Row `i`: `L[i, i - kd .. i]` (unit lower `L`, zeros outside the matrix), then
    /// `1 / D[i]`; `kd + 1` entries. Then `kd` rows of zeros.
    rows: Vec<C64>,
    /// The nonzero border columns `j` of `E`, and `D^{-1} L^{-1} E` there.
    e_cols: Vec<usize>,
    e: Vec<Vec<C64>>,
    /// The nonzero border rows `i` of `F`, and `D^{-1} L^{-1} F^T` there.
    f_rows: Vec<usize>,
    f: Vec<Vec<C64>>,
    /// `S^{-1}`, row-major m x m.
    s_inv: Vec<C64>,
    t: Vec<C64>,
}

/// How a pair of reals maps to one complex unknown and back: `z = v_0 r_0 + v_1 r_1` on the
/// way in, `r_i = 2 Re(u_i y)` on the way out. For a real two-stage system it is built from
/// the tableau's eigenvectors ([`StagePairs::from_tableau`]); [`StagePairs::COMPLEX`] reads
/// a pair as `(re, im)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagePairs {
    /// `lambda`, the eigenvalue of `A` with positive imaginary part.
    pub lambda: C64,
    pub v: [C64; 2],
    pub u: [C64; 2],
}

impl StagePairs {
    /// The identity: a pair is `(re, im)` of one complex number.
    pub const COMPLEX: Self = Self {
        lambda: C64::new(0.0, 0.0),
        v: [C64::new(1.0, 0.0), C64::new(0.0, 1.0)],
        u: [C64::new(0.5, 0.0), C64::new(0.0, -0.5)],
    };

    /// From a real 2 x 2 matrix `a` (a tableau's `A`): `v` with `a^T v = lambda v`,
    /// `Im lambda > 0`, and `u` the first row of `[v, conj v]^{-1}`. `None` when the
    /// eigenvalues are real.
    pub fn from_tableau(a: [[f64; 2]; 2]) -> Option<Self> {
        let (tr, det) = (a[0][0] + a[1][1], a[0][0] * a[1][1] - a[0][1] * a[1][0]);
        let disc = tr * tr / 4.0 - det;
        if !(disc < 0.0) {
            return None;
        }
        let lambda = C64::new(tr / 2.0, (-disc).sqrt());
        // (a^T - lambda) v = 0: the first row gives v = (a10, lambda - a00).
        let v = [C64::new(a[1][0], 0.0), lambda - a[0][0]];
        if v[0] == C64::default() {
            return None;
        }
        let det_v = v[0] * v[1].conj() - v[0].conj() * v[1];
        let u = [v[1].conj() / det_v, -v[0].conj() / det_v];
        Some(Self { lambda, v, u })
    }

    #[inline(always)]
    fn inward(&self, r0: f64, r1: f64) -> C64 {
        C64::new(
            self.v[0].re * r0 + self.v[1].re * r1,
            self.v[0].im * r0 + self.v[1].im * r1,
        )
    }

    #[inline(always)]
    fn outward(&self, y: C64) -> [f64; 2] {
        self.u.map(|u| 2.0 * (u.re * y.re - u.im * y.im))
    }
}

impl CsymBordered {
    /// Size of the whole system, in complex unknowns.
    pub fn dim(&self) -> usize {
        self.n + self.m
    }

    /// Overwrites `rhs`, `n + m` complex numbers as `(re, im)` pairs, with the solution.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        self.solve_pairs_in_place(&StagePairs::COMPLEX, rhs);
    }

    /// Solves for `n + m` pairs of reals mapped through `pairs` (see [`StagePairs`]), in
    /// place. Allocates nothing.
    pub fn solve_pairs_in_place(&mut self, pairs: &StagePairs, rhs: &mut [f64]) {
        assert_eq!(rhs.len(), 2 * (self.n + self.m));
        if self.kd == 3 && self.n > 3 && self.m <= 8 && self.e.len() == 1 && self.f.len() == 1 {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has FMA, as just checked.
                return unsafe { self.solve_fma(pairs, rhs) };
            }
            return self.solve_kernel::<Separate>(pairs, rhs);
        }
        self.solve_reference(pairs, rhs);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn solve_fma(&mut self, pairs: &StagePairs, rhs: &mut [f64]) {
        self.solve_kernel::<Fused>(pairs, rhs)
    }

    // The border's step between the sweeps: x2 = S^{-1} (r2 - F B^{-1} r1), with the
    // products F B^{-1} r1 in `t` on entry (from the forward sweep). Writes x2 into `x2`.
    fn border(s_inv: &[C64], t: &mut [C64], pairs: &StagePairs, r2: &[f64], x2: &mut [C64]) {
        let m = t.len();
        for (k, t) in t.iter_mut().enumerate() {
            *t = pairs.inward(r2[2 * k], r2[2 * k + 1]) - *t;
        }
        for (i, x) in x2.iter_mut().enumerate() {
            *x = (0..m).map(|j| s_inv[i * m + j] * t[j]).sum();
        }
    }

    // Both sweeps at half-bandwidth 3 with one border row and column (the hub's), the
    // border and the pair maps folded in. The newest unknown enters each row's sum last, so
    // one complex multiply-add sits on the serial chain per row: two dependent multiply-adds
    // on both parts at once, `c - l x = (c - Re(l) x) - Im(l) (i x)`, with `i x` formed once
    // per unknown, off the chain. The window of the latest three stays in registers.
    #[inline(always)]
    fn solve_kernel<A: NegMulAdd>(&mut self, pairs: &StagePairs, rhs: &mut [f64]) {
        type P = [f64; 2];
        // c - l x, with xi = i x.
        #[inline(always)]
        fn cnma<A: NegMulAdd>(l: C64, x: P, xi: P, c: P) -> P {
            A::nma2(l.im, xi, A::nma2(l.re, x, c))
        }
        #[inline(always)]
        fn times_i(x: P) -> P {
            [-x[1], x[0]]
        }
        let n = self.n;
        let (r1, r2) = rhs.split_at_mut(2 * n);
        let rows = &self.rows[..4 * n];
        let (f, e) = (&self.f[0][..n], &self.e[0][..n]);
        let (v0, v1) = (
            [pairs.v[0].re, pairs.v[0].im],
            [pairs.v[1].re, pairs.v[1].im],
        );
        let inward = |r: P| A::nma2(-r[1], v1, [r[0] * v0[0], r[0] * v0[1]]);
        // Forward: z = L^{-1} r1 in place, and f^T z in two accumulators.
        let (mut win, mut wini) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let mut acc = [[0.0; 2]; 2];
        for ((row, r), fk) in rows.chunks_exact(4).zip(r1.chunks_exact_mut(2)).zip(f) {
            let mut s = inward([r[0], r[1]]);
            s = cnma::<A>(row[0], win[0], wini[0], s);
            s = cnma::<A>(row[1], win[1], wini[1], s);
            s = cnma::<A>(row[2], win[2], wini[2], s);
            r.copy_from_slice(&s);
            let si = times_i(s);
            acc = [A::nma2(-fk.re, s, acc[0]), A::nma2(-fk.im, si, acc[1])];
            win = [win[1], win[2], s];
            wini = [wini[1], wini[2], si];
        }
        self.t.iter_mut().for_each(|t| *t = C64::default());
        self.t[self.f_rows[0]] = C64::new(acc[0][0] + acc[1][0], acc[0][1] + acc[1][1]);
        let mut x2 = [C64::default(); 8];
        let x2 = &mut x2[..self.m];
        Self::border(&self.s_inv, &mut self.t, pairs, r2, x2);
        // Backward: x1 = L^{-T} (D^{-1} z - e x2), row i from the bottom up:
        // x_i = y_i - L[i+3, i] x_{i+3} - L[i+2, i] x_{i+2} - L[i+1, i] x_{i+1}. Those entries
        // lie in the three rows below, just read, so they come from the cache through three
        // walks lagging by 1-3 rows over the zero rows that pad the factors; every access to
        // the right-hand side is at row i. (Carried in registers instead, they ran the loop
        // out of them, and LLVM fell back to scalar code.)
        let ex = x2[self.e_cols[0]];
        let (ex, exi) = ([ex.re, ex.im], [-ex.im, ex.re]);
        let (u_re, u_im) = (
            [2.0 * pairs.u[0].re, 2.0 * pairs.u[1].re],
            [2.0 * pairs.u[0].im, 2.0 * pairs.u[1].im],
        );
        let below = |k: usize| self.rows[4 * k..4 * (n + k)].chunks_exact(4).rev();
        let (mut win, mut wini) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let walk = rows
            .chunks_exact(4)
            .rev()
            .zip(r1.chunks_exact_mut(2).rev())
            .zip(e.iter().rev())
            .zip(below(1).zip(below(2)).zip(below(3)));
        for (((row, r), ek), ((b1, b2), b3)) in walk {
            let d = row[3];
            let z = [r[0], r[1]];
            let y = A::nma2(-d.im, times_i(z), [d.re * z[0], d.re * z[1]]);
            let mut x = cnma::<A>(*ek, ex, exi, y);
            // win[k] = x_{i+3-k}: the farthest first, the newest last.
            x = cnma::<A>(b3[0], win[0], wini[0], x);
            x = cnma::<A>(b2[1], win[1], wini[1], x);
            x = cnma::<A>(b1[2], win[2], wini[2], x);
            let o = A::nma2(x[1], u_im, [x[0] * u_re[0], x[0] * u_re[1]]);
            r.copy_from_slice(&o);
            win = [win[1], win[2], x];
            wini = [wini[1], wini[2], times_i(x)];
        }
        for (r, x) in r2.chunks_exact_mut(2).zip(x2.iter()) {
            r.copy_from_slice(&pairs.outward(*x));
        }
    }

    // The same solve for any half-bandwidth and border, in plain passes: the reference the
    // kernel is tested against, and the path for other shapes.
    fn solve_reference(&mut self, pairs: &StagePairs, rhs: &mut [f64]) {
        let n = self.n;
        let (r1, r2) = rhs.split_at_mut(2 * n);
        let mut z: Vec<C64> = r1
            .chunks_exact(2)
            .map(|r| pairs.inward(r[0], r[1]))
            .collect();
        self.forward(&mut z);
        for t in &mut self.t {
            *t = C64::default();
        }
        for (f, &i) in self.f.iter().zip(&self.f_rows) {
            self.t[i] = f.iter().zip(&z).map(|(a, b)| a * b).sum();
        }
        let mut x2 = vec![C64::default(); self.m];
        Self::border(&self.s_inv, &mut self.t, pairs, r2, &mut x2);
        let kd = self.kd;
        for (i, zi) in z.iter_mut().enumerate() {
            *zi *= self.rows[i * (kd + 1) + kd];
            for (e, &j) in self.e.iter().zip(&self.e_cols) {
                *zi -= e[i] * x2[j];
            }
        }
        self.backward(&mut z);
        for (r, x) in r1.chunks_exact_mut(2).zip(&z) {
            r.copy_from_slice(&pairs.outward(*x));
        }
        for (r, x) in r2.chunks_exact_mut(2).zip(&x2) {
            r.copy_from_slice(&pairs.outward(*x));
        }
    }

    // z = L^{-1} z.
    fn forward(&self, z: &mut [C64]) {
        let kd = self.kd;
        for i in 0..self.n {
            let row = &self.rows[i * (kd + 1)..];
            let lo = i.saturating_sub(kd);
            let s: C64 = (lo..i).map(|k| row[k + kd - i] * z[k]).sum();
            z[i] -= s;
        }
    }

    // z = L^{-T} z.
    fn backward(&self, z: &mut [C64]) {
        let kd = self.kd;
        for j in (0..self.n).rev() {
            let row = &self.rows[j * (kd + 1)..];
            let x = z[j];
            for k in j.saturating_sub(kd)..j {
                z[k] -= row[k + kd - j] * x;
            }
        }
    }

    // v = D^{-1} L^{-1} v.
    fn forward_scaled(&self, v: &mut [C64]) {
        self.forward(v);
        for (i, x) in v.iter_mut().enumerate() {
            *x *= self.rows[i * (self.kd + 1) + self.kd];
        }
    }

    // v = B^{-1} v.
    fn solve_band(&self, v: &mut [C64]) {
        self.forward_scaled(v);
        self.backward(v);
    }
}

// L D L^T of a complex symmetric band given as full rows, without pivoting. Returns the
// rows of `CsymBordered::rows`.
fn ldlt(n: usize, kd: usize, b: &[C64]) -> Result<Vec<C64>, SolverError> {
    let w = 2 * kd + 1;
    let at = |i: usize, j: usize| b[i * w + (j + kd - i)];
    // kd zero rows past the end, for the kernel's lagging walks.
    let mut rows = vec![C64::default(); (n + kd) * (kd + 1)];
    let mut d = vec![C64::default(); n];
    for i in 0..n {
        let lo = i.saturating_sub(kd);
        for j in lo..i {
            if at(i, j) != at(j, i) {
                return Err(SolverError::Factorization {
                    what: "the complex symmetric band factorization",
                    n,
                    reason: format!(
                        "entries ({i}, {j}) and ({j}, {i}) differ: the band must be symmetric"
                    ),
                });
            }
        }
        // Squared moduli: `norm` calls hypot, which took half the factorization's time.
        let row_norm2 = (lo..=(i + kd).min(n - 1))
            .map(|j| at(i, j).norm_sqr())
            .fold(0.0, f64::max);
        // l_ij d_j = a_ij - sum_k l_ik d_k l_jk, k < j.
        for j in lo..i {
            let mut s = at(i, j);
            for k in lo.max(j.saturating_sub(kd))..j {
                s -= rows[i * (kd + 1) + (k + kd - i)] * d[k] * rows[j * (kd + 1) + (k + kd - j)];
            }
            rows[i * (kd + 1) + (j + kd - i)] = s / d[j];
        }
        let mut piv = at(i, i);
        for k in lo..i {
            let l = rows[i * (kd + 1) + (k + kd - i)];
            piv -= l * l * d[k];
        }
        let finite = piv.re.is_finite() && piv.im.is_finite();
        if !(piv.norm_sqr() > 1e-28 * row_norm2 && finite) {
            return Err(SolverError::Factorization {
                what: "the complex symmetric band factorization",
                n,
                reason: format!(
                    "pivot {piv:e} at row {i} is too small for a factorization without pivoting"
                ),
            });
        }
        d[i] = piv;
        rows[i * (kd + 1) + kd] = piv.inv();
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use proptest::prelude::*;

    // A random complex symmetric band `M + mu K`, sectorial as the step matrices are, with a
    // random border, as triplets; and its dense form.
    fn system(
        seed: &[f64],
        n: usize,
        m: usize,
        kd: usize,
        mu: C64,
    ) -> (Vec<(usize, usize, C64)>, DMatrix<C64>) {
        let mut it = seed.iter().cycle().copied();
        let mut t = Vec::new();
        for i in 0..n {
            for j in i..(i + kd + 1).min(n) {
                let (mv, kv) = if i == j {
                    (4.0 + it.next().unwrap(), 6.0 + it.next().unwrap())
                } else {
                    (0.5 * it.next().unwrap(), 0.8 * it.next().unwrap())
                };
                let v = C64::new(mv, 0.0) + mu * kv;
                t.push((i, j, v));
                if i != j {
                    t.push((j, i, v));
                }
            }
        }
        for k in 0..m {
            for i in 0..n {
                if (i + k) % 3 != 1 {
                    t.push((i, n + k, C64::new(it.next().unwrap(), it.next().unwrap())));
                    t.push((n + k, i, C64::new(it.next().unwrap(), 0.3)));
                }
            }
            for j in 0..m {
                let v = if j == k { 5.0 } else { 0.0 };
                t.push((n + k, n + j, C64::new(v + it.next().unwrap(), 0.1)));
            }
        }
        let mut a = DMatrix::zeros(n + m, n + m);
        for &(i, j, v) in &t {
            a[(i, j)] += v;
        }
        (t, a)
    }

    fn factor(t: &[(usize, usize, C64)], n: usize, m: usize, kd: usize) -> CsymBordered {
        let mut b = CsymBuilder::new(n, m, kd);
        for &(i, j, v) in t {
            b.add(i, j, v);
        }
        b.factor().unwrap()
    }

    proptest! {
        // Against nalgebra's dense LU with partial pivoting.
        #[test]
        fn agrees_with_dense_lu(
            seed in proptest::collection::vec(-1.0f64..1.0, 300),
            n in 1usize..40,
            m in 0usize..4,
            kd in 1usize..5,
            arg in 0.0f64..1.2,
        ) {
            let mu = C64::from_polar(0.7, arg);
            let (t, a) = system(&seed, n, m, kd, mu);
            let mut sys = factor(&t, n, m, kd);
            let r: Vec<C64> = (0..n + m).map(|i| C64::new((0.3 * i as f64).sin(), (0.7 * i as f64).cos())).collect();
            let want = a.lu().solve(&nalgebra::DVector::from_vec(r.clone())).unwrap();
            let mut x: Vec<f64> = r.iter().flat_map(|c| [c.re, c.im]).collect();
            sys.solve_in_place(&mut x);
            let scale = want.iter().map(|c| c.norm()).fold(1.0, f64::max);
            for i in 0..n + m {
                let got = C64::new(x[2 * i], x[2 * i + 1]);
                prop_assert!((got - want[i]).norm() < 1e-11 * scale, "i {i}: {got} vs {}", want[i]);
            }
        }
    }

    // The fused kernel (kd 3, a border row and column) against the reference passes.
    #[test]
    fn kernel_matches_the_reference() {
        let seed: Vec<f64> = (0..500).map(|k| (0.37 * k as f64).sin()).collect();
        for (n, m) in [(4, 0), (5, 1), (40, 3), (200, 2)] {
            let mut t = system(&seed, n, m, 3, C64::from_polar(0.9, 1.2)).0;
            // One border unknown couples to the band (the hub), the others do not.
            t.retain(|&(i, j, _)| (i < n && j < n) || (i >= n && j >= n) || i == n || j == n);
            let mut sys = factor(&t, n, m, 3);
            assert!(sys.e.len() <= 1 && sys.f.len() <= 1);
            let pairs =
                StagePairs::from_tableau(crate::collocation::Tableau::radau_iia().a).unwrap();
            let r: Vec<f64> = (0..2 * (n + m)).map(|i| (1.3 * i as f64).cos()).collect();
            let (mut x, mut y, mut p) = (r.clone(), r.clone(), r);
            sys.solve_pairs_in_place(&pairs, &mut x);
            sys.solve_reference(&pairs, &mut y);
            if sys.e.len() == 1 {
                sys.solve_kernel::<Separate>(&pairs, &mut p);
            } else {
                p.clone_from(&y);
            }
            let scale = y.iter().fold(1.0f64, |a, b| a.max(b.abs()));
            for i in 0..x.len() {
                assert!(
                    (p[i] - y[i]).abs() < 1e-13 * scale,
                    "portable, n {n}, m {m}, {i}"
                );
                assert!(
                    (x[i] - y[i]).abs() < 1e-13 * scale,
                    "n {n}, m {m}, {i}: {} vs {}",
                    x[i],
                    y[i]
                );
            }
        }
    }

    // The pair maps invert each other: r_i = 2 Re(u_i (v . r)) for every real pair r, and v
    // is an eigenvector of A^T, for both tableaux.
    #[test]
    fn stage_pairs_diagonalize_the_tableaux() {
        use crate::collocation::Tableau;
        for tab in [Tableau::radau_iia(), Tableau::gauss_legendre()] {
            let p = StagePairs::from_tableau(tab.a).unwrap();
            assert!(p.lambda.im > 0.0);
            for i in 0..2 {
                let atv = tab.a[0][i] * p.v[0] + tab.a[1][i] * p.v[1];
                assert!((atv - p.lambda * p.v[i]).norm() < 1e-15);
            }
            for r in [[1.0, 0.0], [0.0, 1.0], [0.3, -2.0]] {
                let back = p.outward(p.inward(r[0], r[1]));
                assert!((back[0] - r[0]).abs() < 1e-14 && (back[1] - r[1]).abs() < 1e-14);
            }
        }
        assert_eq!(StagePairs::from_tableau([[1.0, 0.0], [0.0, 2.0]]), None);
    }

    // A real two-stage system P0 X + P1 X A^T + P2 X A^2T = R, solved through one complex
    // system, against its real interleaved form solved densely.
    #[test]
    fn real_stage_system_through_one_complex_system() {
        use crate::collocation::Tableau;
        let (n, m, kd, h) = (12, 2, 2, 0.1);
        for tab in [Tableau::radau_iia(), Tableau::gauss_legendre()] {
            let p = StagePairs::from_tableau(tab.a).unwrap();
            let mu = p.lambda * h;
            let a2 = tab.a_squared();
            let mats: [Vec<(usize, usize, f64)>; 3] = [0, 1, 2].map(|k| {
                let mut t = Vec::new();
                for i in 0..n {
                    for j in i..(i + kd + 1).min(n) {
                        let v = if i == j {
                            3.0 - k as f64
                        } else {
                            0.3 / (1 + k + i) as f64
                        };
                        t.push((i, j, v));
                        if i != j {
                            t.push((j, i, v));
                        }
                    }
                }
                // The border: row and column n couple to the band; n + 1 only to n.
                for i in 0..n {
                    t.push((i, n, 0.1 * (k + i) as f64));
                    t.push((n, i, 0.2 * (1 + k) as f64 / (1 + i) as f64));
                }
                t.extend([
                    (n, n, 2.0 + k as f64),
                    (n, n + 1, -1.0),
                    (n + 1, n, 0.5 * k as f64),
                ]);
                t.push((n + 1, n + 1, if k == 0 { 1.0 } else { 0.2 }));
                t
            });
            let dim = n + m;
            let mut real = DMatrix::<f64>::zeros(2 * dim, 2 * dim);
            let mut bld = CsymBuilder::new(n, m, kd);
            for (k, t) in mats.iter().enumerate() {
                let coup = |i: usize, j: usize| match k {
                    0 => f64::from(u8::from(i == j)),
                    1 => h * tab.a[i][j],
                    _ => h * h * a2[i][j],
                };
                let c = [C64::new(1.0, 0.0), mu, mu * mu][k];
                for &(r, col, v) in t {
                    bld.add(r, col, c * v);
                    for i in 0..2 {
                        for j in 0..2 {
                            real[(2 * r + i, 2 * col + j)] += coup(i, j) * v;
                        }
                    }
                }
            }
            let mut sys = bld.factor().unwrap();
            let rhs: Vec<f64> = (0..2 * dim).map(|i| (0.9 * i as f64).sin() + 0.2).collect();
            let want = real
                .lu()
                .solve(&nalgebra::DVector::from_vec(rhs.clone()))
                .unwrap();
            let mut x = rhs;
            sys.solve_pairs_in_place(&p, &mut x);
            for i in 0..2 * dim {
                assert!(
                    (x[i] - want[i]).abs() < 1e-12,
                    "{i}: {} vs {}",
                    x[i],
                    want[i]
                );
            }
        }
    }

    #[test]
    fn an_unsymmetric_band_is_refused() {
        let mut b = CsymBuilder::new(3, 0, 1);
        for i in 0..3 {
            b.add(i, i, C64::new(2.0, 0.5));
        }
        b.add(0, 1, C64::new(0.1, 0.0));
        b.add(1, 0, C64::new(0.2, 0.0));
        let err = b.factor().unwrap_err().to_string();
        assert!(err.contains("(1, 0) and (0, 1) differ"), "{err}");
    }
}
