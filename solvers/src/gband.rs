//! General banded LU with partial pivoting, and a thin dense border: the shift-invert
//! solves of large, indefinite, unsymmetric pencils.
//!
//! ```text
//! [ B  E ] [x1]   [r1]      B: band (after the caller's ordering), pivoted LU
//! [ F  G ] [x2] = [r2]      E, F, G: a few border unknowns that couple to everything
//! ```
//!
//! [`crate::bordered`] factors without pivoting, which suits step matrices whose band
//! blocks are positive definite. A first-order pencil `A - sigma E` in energy coordinates
//! is not: its constraint rows have zero diagonals and its strain rows a tiny `-sigma`
//! beside large curvature entries, so rows must be exchanged. LAPACK's `gbtrf` scheme is
//! used: partial pivoting inside the band, which lets the upper bandwidth grow to
//! `kl + ku`, with the multipliers of each column left where they were made. The cost is
//! O(n kl (kl + ku)) to factor and O(n (kl + ku + m)) a solve, with no fill outside the
//! band; a general sparse LU instead fills from the dense border rows (faer took 15 s to
//! factor a 24,578-unknown pencil that this factors in milliseconds).

use crate::SolverError;
use nalgebra::{Complex, ComplexField, DMatrix};

/// The scalars the band LU works in: `f64` for shift-invert at a real shift, and
/// `Complex<f64>` for the pencil at a complex point (the determinant's argument along a
/// contour, `slewlab` counting its poles). The pivot is chosen by `|re| + |im|`, as
/// LAPACK's complex `gbtrf` does; for `f64` that is `|x|`, so the real path is unchanged.
pub trait BandScalar:
    ComplexField<RealField = f64> + Copy + std::iter::Sum + std::ops::SubAssign + From<f64>
{
    /// As a complex number, for the log-determinant.
    fn to_complex(self) -> Complex<f64>;
}

impl BandScalar for f64 {
    fn to_complex(self) -> Complex<f64> {
        Complex::new(self, 0.0)
    }
}

impl BandScalar for Complex<f64> {
    fn to_complex(self) -> Complex<f64> {
        self
    }
}

/// A banded matrix factored by LU with partial pivoting.
#[derive(Debug, Clone)]
pub struct BandLu<T = f64> {
    n: usize,
    kl: usize,
    ku: usize,
    /// The multipliers of column `k`, `L[k + 1 + i, k]` at `k kl + i` (as made at step
    /// `k`: later interchanges do not move them, as in LAPACK's `gbtrf`).
    l: Vec<T>,
    /// Row `k` of `U` at `k w`, `w = kl + ku + 1`: `1 / U[k, k]`, then `U[k, k + d]`.
    u: Vec<T>,
    piv: Vec<usize>,
}

impl<T: BandScalar> BandLu<T> {
    /// Factors the `n x n` matrix given by entries within `kl` sub- and `ku`
    /// superdiagonals (duplicates add up).
    pub fn from_entries(
        n: usize,
        kl: usize,
        ku: usize,
        entries: impl IntoIterator<Item = (usize, usize, T)>,
    ) -> Result<Self, SolverError> {
        let zero = T::zero();
        // Working storage: row i holds columns i - kl ..= i + kl + ku, room for the fill
        // that the interchanges bring into U.
        let wd = 2 * kl + ku + 1;
        let at = |i: usize, j: usize| i * wd + (j + kl - i);
        let mut a = vec![zero; n * wd];
        for (i, j, v) in entries {
            assert!(
                i < n && j < n && i <= j + kl && j <= i + ku,
                "entry ({i}, {j}) outside the band ({kl}, {ku})"
            );
            a[at(i, j)] += v;
        }
        let mut piv = vec![0; n];
        for k in 0..n {
            let last = (k + kl).min(n - 1);
            let right = (k + kl + ku).min(n - 1);
            let mut p = k;
            let mut big = a[at(k, k)].norm1();
            for r in k + 1..=last {
                let v = a[at(r, k)].norm1();
                if v > big {
                    (big, p) = (v, r);
                }
            }
            if !(big > 0.0) || !big.is_finite() {
                return Err(SolverError::Factorization {
                    what: "the pivoted band LU",
                    n,
                    reason: format!("column {k} has no nonzero pivot ({big:e})"),
                });
            }
            piv[k] = p;
            if p != k {
                for j in k..=right {
                    a.swap(at(k, j), at(p, j));
                }
            }
            let kk = at(k, k);
            let inv = T::one() / a[kk];
            a[kk] = inv;
            for r in k + 1..=last {
                let rk = at(r, k);
                let l = a[rk] * inv;
                a[rk] = l;
                if l != zero {
                    for d in 1..=right - k {
                        let u = a[kk + d];
                        a[rk + d] -= l * u;
                    }
                }
            }
        }
        // Split into contiguous columns of L and rows of U for the sweeps.
        let w = kl + ku + 1;
        let (mut l, mut u) = (vec![zero; n * kl], vec![zero; n * w]);
        for k in 0..n {
            for i in 0..kl.min(n - 1 - k) {
                l[k * kl + i] = a[at(k + 1 + i, k)];
            }
            for d in 0..w.min(n - k) {
                u[k * w + d] = a[at(k, k + d)];
            }
        }
        Ok(Self {
            n,
            kl,
            ku,
            l,
            u,
            piv,
        })
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// `ln det A`, as a complex number whose imaginary part is the argument (not reduced
    /// to one turn): the pivots' logarithms, plus `i pi` for each row interchange.
    pub fn log_det(&self) -> Complex<f64> {
        let w = self.kl + self.ku + 1;
        let swaps = self.piv.iter().enumerate().filter(|(k, p)| k != *p).count();
        let pivots: Complex<f64> = (0..self.n).map(|k| -self.u[k * w].to_complex().ln()).sum();
        pivots + Complex::new(0.0, std::f64::consts::PI * (swaps % 2) as f64)
    }

    /// Overwrites `b` with the solution of `A x = b`. Allocates nothing.
    pub fn solve_in_place(&self, b: &mut [T]) {
        let (n, kl) = (self.n, self.kl);
        assert_eq!(b.len(), n);
        if n == 0 {
            return;
        }
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                b.swap(k, p);
            }
            let (head, tail) = b.split_at_mut(k + 1);
            let bk = head[k];
            if bk != T::zero() {
                let l = &self.l[k * kl..(k + 1) * kl];
                for (x, li) in tail.iter_mut().zip(l) {
                    *x -= *li * bk;
                }
            }
        }
        let w = kl + self.ku + 1;
        for k in (0..n).rev() {
            let row = &self.u[k * w..(k + 1) * w];
            let (head, tail) = b.split_at_mut(k + 1);
            let s: T = row[1..].iter().zip(tail.iter()).map(|(u, x)| *u * *x).sum();
            head[k] = (head[k] - s) * row[0];
        }
    }
}

/// Where an unknown of the bordered system went.
#[derive(Debug, Clone, Copy)]
enum Slot {
    Band(usize),
    Border(usize),
}

/// A sparse system reordered into a pivoted band and a dense border, factored once.
#[derive(Debug, Clone)]
pub struct PivotedBordered<T: BandScalar = f64> {
    n: usize,
    slot: Vec<Slot>,
    band: BandLu<T>,
    /// `W = B^-1 E`, one column per border unknown.
    w: Vec<Vec<T>>,
    /// The border rows of `F`, over the band's positions.
    f: Vec<Vec<T>>,
    /// The Schur complement `G - F W`, factored.
    schur: nalgebra::LU<T, nalgebra::Dyn, nalgebra::Dyn>,
    band_rhs: Vec<T>,
    border_rhs: nalgebra::DVector<T>,
}

impl<T: BandScalar> PivotedBordered<T> {
    /// Factors the `n x n` system given by `entries` (duplicates add up). `band_order`
    /// lists the unknowns that form the band, in band order; `border` the rest. The
    /// bandwidths follow from the entries: the ordering is what keeps them small.
    pub fn from_triplets(
        n: usize,
        entries: &[(usize, usize, T)],
        band_order: &[usize],
        border: &[usize],
    ) -> Result<Self, SolverError> {
        assert_eq!(band_order.len() + border.len(), n, "every unknown once");
        let mut slot = vec![None; n];
        for (p, &i) in band_order.iter().enumerate() {
            slot[i] = Some(Slot::Band(p));
        }
        for (b, &i) in border.iter().enumerate() {
            assert!(slot[i].is_none(), "unknown {i} listed twice");
            slot[i] = Some(Slot::Border(b));
        }
        let slot: Vec<Slot> = slot
            .into_iter()
            .enumerate()
            .map(|(i, s)| s.unwrap_or_else(|| panic!("unknown {i} not listed")))
            .collect();
        let (nb, mb) = (band_order.len(), border.len());
        let (mut kl, mut ku) = (0, 0);
        for &(i, j, _) in entries {
            if let (Slot::Band(p), Slot::Band(q)) = (slot[i], slot[j]) {
                kl = kl.max(p.saturating_sub(q));
                ku = ku.max(q.saturating_sub(p));
            }
        }
        let zero = T::zero();
        let mut e = vec![vec![zero; nb]; mb];
        let mut f = vec![vec![zero; nb]; mb];
        let mut g = DMatrix::zeros(mb, mb);
        let mut inner = Vec::with_capacity(entries.len());
        for &(i, j, v) in entries {
            match (slot[i], slot[j]) {
                (Slot::Band(p), Slot::Band(q)) => inner.push((p, q, v)),
                (Slot::Band(p), Slot::Border(c)) => e[c][p] += v,
                (Slot::Border(r), Slot::Band(q)) => f[r][q] += v,
                (Slot::Border(r), Slot::Border(c)) => g[(r, c)] += v,
            }
        }
        let band = BandLu::from_entries(nb, kl, ku, inner)?;
        for col in &mut e {
            band.solve_in_place(col);
        }
        let w = e;
        for r in 0..mb {
            for c in 0..mb {
                let fw: T = f[r].iter().zip(&w[c]).map(|(a, b)| *a * *b).sum();
                g[(r, c)] -= fw;
            }
        }
        let schur = g.lu();
        if mb > 0 && !schur.is_invertible() {
            return Err(SolverError::Factorization {
                what: "the border's Schur complement (pivoted band LU)",
                n,
                reason: "it is singular".into(),
            });
        }
        Ok(Self {
            n,
            slot,
            band,
            w,
            f,
            schur,
            band_rhs: vec![zero; nb],
            border_rhs: nalgebra::DVector::zeros(mb),
        })
    }

    /// `ln det` of the whole system, as [`BandLu::log_det`]: the band's plus the Schur
    /// complement's. The reordering into band and border permutes rows and columns alike,
    /// so it leaves the determinant as it was.
    pub fn log_det(&self) -> Complex<f64> {
        let schur = if self.w.is_empty() {
            Complex::new(0.0, 0.0)
        } else {
            self.schur.determinant().to_complex().ln()
        };
        self.band.log_det() + schur
    }

    /// Overwrites `rhs` with the solution. Allocates nothing.
    pub fn solve_in_place(&mut self, rhs: &mut [T]) {
        assert_eq!(rhs.len(), self.n);
        for (i, s) in self.slot.iter().enumerate() {
            match *s {
                Slot::Band(p) => self.band_rhs[p] = rhs[i],
                Slot::Border(b) => self.border_rhs[b] = rhs[i],
            }
        }
        self.band.solve_in_place(&mut self.band_rhs);
        for (b, row) in self.f.iter().enumerate() {
            let fy: T = row.iter().zip(&self.band_rhs).map(|(a, y)| *a * *y).sum();
            self.border_rhs[b] -= fy;
        }
        if !self.w.is_empty() {
            self.schur.solve_mut(&mut self.border_rhs);
        }
        for (c, col) in self.w.iter().enumerate() {
            let x = self.border_rhs[c];
            for (y, wv) in self.band_rhs.iter_mut().zip(col) {
                *y -= *wv * x;
            }
        }
        for (i, s) in self.slot.iter().enumerate() {
            rhs[i] = match *s {
                Slot::Band(p) => self.band_rhs[p],
                Slot::Border(b) => self.border_rhs[b],
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The normwise backward error |b - A x| / (|A| |x| + |b|), infinity norms: partial
    // pivoting keeps it at a few eps whatever the conditioning.
    fn backward_error(n: usize, e: &[(usize, usize, f64)], x: &[f64], b: &[f64]) -> f64 {
        let mut r = b.to_vec();
        let mut rows = vec![0.0; n];
        for &(i, j, v) in e {
            r[i] -= v * x[j];
            rows[i] += v.abs();
        }
        let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        inf(&r) / (inf(&rows) * inf(x) + inf(b))
    }

    #[test]
    fn pivoting_solves_a_band_with_zero_diagonals() {
        // P T, with T diagonally dominant (condition about 3) and P swapping rows 2k and
        // 2k + 1, the entries that would land on the diagonal left out: every diagonal
        // entry is zero, which an unpivoted LU cannot start.
        let n = 41;
        let mut t = Vec::new();
        for i in 0..n {
            t.push((i, i, 4.0 + 0.01 * i as f64));
            if i + 1 < n && i % 2 == 1 {
                t.push((i, i + 1, 1.0));
                t.push((i + 1, i, -0.7));
            }
            if i + 2 < n {
                t.push((i + 2, i, 0.5));
            }
        }
        let swap = |i: usize| {
            if i.is_multiple_of(2) {
                (i + 1).min(n - 1)
            } else {
                i - 1
            }
        };
        let e: Vec<_> = t.iter().map(|&(i, j, v)| (swap(i), j, v)).collect();
        assert!(e
            .iter()
            .all(|&(i, j, _)| i != j || n % 2 == 1 && i == n - 1));
        let x: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let mut b = vec![0.0; n];
        for &(i, j, v) in &e {
            b[i] += v * x[j];
        }
        let lu = BandLu::from_entries(n, 3, 2, e.iter().copied()).unwrap();
        let mut y = b.clone();
        lu.solve_in_place(&mut y);
        let be = backward_error(n, &e, &y, &b);
        assert!(be < 4.0 * f64::EPSILON, "{be:e}");
        for i in 0..n {
            assert!((y[i] - x[i]).abs() < 1e-14, "{i}: {} vs {}", y[i], x[i]);
        }
    }

    /// A band of 30 in a scrambled numbering (band position p lives at unknown perm[p])
    /// plus two unknowns, 0 and 1, coupled to everything: `(n, entries, perm)`.
    fn scrambled_bordered() -> (usize, Vec<(usize, usize, f64)>, Vec<usize>) {
        let nb = 30;
        let perm: Vec<usize> = (0..nb).map(|p| (p * 7) % nb + 2).collect();
        let mut e = Vec::new();
        for p in 0..nb {
            e.push((perm[p], perm[p], if p % 3 == 0 { 0.0 } else { 3.0 }));
            if p + 1 < nb {
                e.push((perm[p], perm[p + 1], 1.5));
                e.push((perm[p + 1], perm[p], -1.0));
            }
            e.push((0, perm[p], 0.1 * (p as f64).sin()));
            e.push((perm[p], 1, 0.2));
        }
        e.extend([(0, 0, 2.0), (1, 1, -3.0), (0, 1, 0.5), (1, 0, 0.7)]);
        (nb + 2, e, perm)
    }

    #[test]
    fn bordered_matches_a_dense_solve_under_a_permutation() {
        let (n, e, perm) = scrambled_bordered();
        let border = [0usize, 1];
        let mut dense = DMatrix::zeros(n, n);
        for &(i, j, v) in &e {
            dense[(i, j)] += v;
        }
        let b = nalgebra::DVector::from_fn(n, |i, _| 1.0 + (i as f64 * 0.77).sin());
        let want = dense.clone().lu().solve(&b).unwrap();
        let mut s = PivotedBordered::from_triplets(n, &e, &perm, &border).unwrap();
        let mut x: Vec<f64> = b.iter().copied().collect();
        s.solve_in_place(&mut x);
        for i in 0..n {
            assert!(
                (x[i] - want[i]).abs() < 1e-12 * want.amax(),
                "{i}: {} vs {}",
                x[i],
                want[i]
            );
        }
    }

    #[test]
    fn log_det_matches_a_dense_determinant_real_and_complex() {
        // The scrambled bordered matrix, and the same shifted by a complex s on the
        // diagonal: the log-determinant's real part and its argument (mod 2 pi).
        let (n, e, perm) = scrambled_bordered();
        let shift = Complex::new(0.3, 0.8);
        let ce: Vec<(usize, usize, Complex<f64>)> = e
            .iter()
            .map(|&(i, j, v)| (i, j, Complex::new(v, 0.0)))
            .chain((0..n).map(|i| (i, i, -shift)))
            .collect();
        let mut dense = DMatrix::<Complex<f64>>::zeros(n, n);
        for &(i, j, v) in &ce {
            dense[(i, j)] += v;
        }
        let want = dense.lu().determinant().ln();
        let got = PivotedBordered::from_triplets(n, &ce, &perm, &[0, 1])
            .unwrap()
            .log_det();
        let turns = (got.im - want.im) / std::f64::consts::TAU;
        assert!(
            (got.re - want.re).abs() < 1e-12 * want.re.abs().max(1.0),
            "{got} {want}"
        );
        assert!((turns - turns.round()).abs() < 1e-12, "{got} {want}");
        let mut real = DMatrix::<f64>::zeros(n, n);
        for &(i, j, v) in &e {
            real[(i, j)] += v;
        }
        let det = real.lu().determinant();
        let got = PivotedBordered::from_triplets(n, &e, &perm, &[0, 1])
            .unwrap()
            .log_det();
        assert!(
            (got.exp().re - det).abs() < 1e-10 * det.abs(),
            "{} vs {det}",
            got.exp()
        );
    }

    #[test]
    fn a_singular_band_is_an_error_naming_the_factorization() {
        let e = [(0, 0, 1.0), (0, 1, 1.0), (1, 0, 0.0), (1, 1, 0.0)];
        let err = BandLu::from_entries(2, 1, 1, e).unwrap_err();
        assert!(err.to_string().contains("pivoted band LU"), "{err}");
    }
}
