//! Symmetric banded matrices.
//!
//! Beam matrices assembled from Hermite elements couple a DOF only to the three DOFs
//! that follow it, so they fit in `n x (kd + 1)` numbers with half-bandwidth `kd = 3`.
//! Products and quadratic forms then cost O(n) and allocate nothing, which is what the
//! time-step loop needs.

use crate::reduce::sum_terms;

/// A symmetric matrix stored by its upper band: `data[i * (kd + 1) + j] = A[i, i + j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SymBand {
    n: usize,
    kd: usize,
    data: Vec<f64>,
}

impl SymBand {
    /// An `n x n` zero matrix with half-bandwidth `kd`.
    pub fn zeros(n: usize, kd: usize) -> Self {
        Self {
            n,
            kd,
            data: vec![0.0; n * (kd + 1)],
        }
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn kd(&self) -> usize {
        self.kd
    }

    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        if j - i > self.kd {
            0.0
        } else {
            self.data[i * (self.kd + 1) + (j - i)]
        }
    }

    /// The number of negative eigenvalues (Sylvester's law of inertia), from the signs of
    /// `D` in `A = L D L^T`, factored without pivoting in O(n kd^2). Exact in exact
    /// arithmetic whenever the factorization exists; a zero pivot (a singular leading block,
    /// for a shifted `K - sigma M` most likely a shift on an eigenvalue) is an error, for the
    /// caller to move the shift.
    pub fn negative_count(&self) -> Result<usize, crate::SolverError> {
        let (n, kd) = (self.n, self.kd);
        // l[i * kd + (i - j - 1)] = L[i, j] for i - kd <= j < i.
        let mut l = vec![0.0; n * kd.max(1)];
        let mut d = vec![0.0; n];
        let mut negative = 0;
        for i in 0..n {
            let lo = i.saturating_sub(kd);
            for j in lo..i {
                let mut v = self.get(j, i);
                for k in lo.max(j.saturating_sub(kd))..j {
                    v -= l[i * kd + (i - k - 1)] * l[j * kd + (j - k - 1)] * d[k];
                }
                l[i * kd + (i - j - 1)] = v / d[j];
            }
            let mut v = self.get(i, i);
            for k in lo..i {
                let lik = l[i * kd + (i - k - 1)];
                v -= lik * lik * d[k];
            }
            if !(v != 0.0) || !v.is_finite() {
                return Err(crate::SolverError::Factorization {
                    what: "the inertia count (L D L^T)",
                    n,
                    reason: format!("pivot {i} is {v:e}: the shift is an eigenvalue"),
                });
            }
            d[i] = v;
            if v < 0.0 {
                negative += 1;
            }
        }
        Ok(negative)
    }

    /// Adds `v` to entry (i, j) and, by symmetry, (j, i).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        assert!(j - i <= self.kd, "entry ({i}, {j}) lies outside the band");
        self.data[i * (self.kd + 1) + (j - i)] += v;
    }

    /// Scatters `scale * ke` into the rows and columns `dofs` (upper triangle only).
    pub fn add_element<const E: usize>(
        &mut self,
        dofs: [usize; E],
        ke: &[[f64; E]; E],
        scale: f64,
    ) {
        for a in 0..E {
            for b in a..E {
                let (i, j) = (dofs[a], dofs[b]);
                // Element matrices are symmetric, so the upper triangle carries everything.
                self.add(i.min(j), i.max(j), scale * ke[a][b]);
            }
        }
    }

    /// `y += alpha * A x`, one pass over the band.
    pub fn mul_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        let (n, kd) = (self.n, self.kd);
        assert!(x.len() == n && y.len() == n);
        let w = kd + 1;
        for i in 0..n {
            let row = &self.data[i * w..i * w + w];
            let jmax = kd.min(n - 1 - i);
            let mut acc = row[0] * x[i];
            let xi = alpha * x[i];
            for j in 1..=jmax {
                acc += row[j] * x[i + j];
                // The lower triangle, by symmetry.
                y[i + j] += row[j] * xi;
            }
            y[i] += alpha * acc;
        }
    }

    /// Row `i` of `A` times `x`.
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let lo = i.saturating_sub(self.kd);
        let hi = (i + self.kd).min(self.n - 1);
        (lo..=hi).map(|j| self.get(i, j) * x[j]).sum()
    }

    /// `x^T A y`, one pass over the band.
    pub fn bilinear(&self, x: &[f64], y: &[f64]) -> f64 {
        let (n, kd) = (self.n, self.kd);
        assert!(x.len() == n && y.len() == n);
        if kd == 3 {
            // The beam's half-bandwidth: a fixed-width kernel, called every step for the
            // kinetic energy.
            return self.bilinear_fixed::<3, 4>(x, y);
        }
        self.bilinear_generic(x, y)
    }

    fn bilinear_fixed<const KD: usize, const W: usize>(&self, x: &[f64], y: &[f64]) -> f64 {
        let n = self.n;
        if n <= KD {
            return self.bilinear_generic(x, y);
        }
        // The rows' sums spread over several accumulators (see `reduce`).
        let [mut s] = sum_terms(n - KD, |i| {
            let row: &[f64; W] = self.data[i * W..i * W + W].try_into().expect("W entries");
            let xs: &[f64; W] = x[i..i + W].try_into().expect("W entries");
            let ys: &[f64; W] = y[i..i + W].try_into().expect("W entries");
            let mut acc = row[0] * xs[0] * ys[0];
            for j in 1..W {
                acc += row[j] * (xs[0] * ys[j] + xs[j] * ys[0]);
            }
            [acc]
        });
        for i in n - KD..n {
            let row = &self.data[i * W..i * W + W];
            let mut acc = row[0] * x[i] * y[i];
            for j in 1..n - i {
                acc += row[j] * (x[i] * y[i + j] + x[i + j] * y[i]);
            }
            s += acc;
        }
        s
    }

    fn bilinear_generic(&self, x: &[f64], y: &[f64]) -> f64 {
        let (n, kd) = (self.n, self.kd);
        let w = kd + 1;
        let mut s = 0.0;
        for i in 0..n {
            let row = &self.data[i * w..i * w + w];
            let jmax = kd.min(n - 1 - i);
            let mut acc = row[0] * x[i] * y[i];
            for j in 1..=jmax {
                acc += row[j] * (x[i] * y[i + j] + x[i + j] * y[i]);
            }
            s += acc;
        }
        s
    }

    /// `x^T A x`: the kinetic energy, every step.
    pub fn quad(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.n);
        if self.kd != 3 || self.n <= 3 {
            return self.bilinear(x, x);
        }
        const W: usize = 4;
        let n = self.n;
        // Row i: x_i (a_ii x_i + 2 sum_j a_i,i+j x_i+j), half the products of `bilinear`.
        let mut s = 0.0;
        for (row, xs) in self.data.chunks_exact(W).zip(x.windows(W)) {
            let off = row[1] * xs[1] + row[2] * xs[2] + row[3] * xs[3];
            s += xs[0] * (row[0] * xs[0] + 2.0 * off);
        }
        for i in n - 3..n {
            let row = &self.data[i * W..i * W + W];
            let off: f64 = (1..n - i).map(|j| row[j] * x[i + j]).sum();
            s += x[i] * (row[0] * x[i] + 2.0 * off);
        }
        s
    }

    /// Upper-triangle entries `(i, j, value)` with `i <= j`, for assembling other formats.
    pub fn upper_entries(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let w = self.kd + 1;
        (0..self.n).flat_map(move |i| {
            (0..w)
                .filter(move |&j| i + j < self.n)
                .map(move |j| (i, i + j, self.data[i * w + j]))
        })
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn fixed_width_bilinear_equals_the_generic_one() {
        for n in [1usize, 3, 4, 5, 17] {
            let mut a = SymBand::zeros(n, 3);
            for i in 0..n {
                for j in i..(i + 4).min(n) {
                    a.add(i, j, 1.0 + ((i * 7 + j * 3) % 5) as f64);
                }
            }
            let x: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
            let y: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin() + 0.1).collect();
            let (f, g) = (a.bilinear(&x, &y), a.bilinear_generic(&x, &y));
            assert!(
                (f - g).abs() <= 1e-13 * (1.0 + g.abs()),
                "n {n}: {f} vs {g}"
            );
            let (f, g) = (a.quad(&x), a.bilinear_generic(&x, &x));
            assert!(
                (f - g).abs() <= 1e-13 * (1.0 + g.abs()),
                "quad, n {n}: {f} vs {g}"
            );
        }
    }

    use super::*;
    use proptest::prelude::*;

    fn dense(a: &SymBand) -> Vec<Vec<f64>> {
        (0..a.n())
            .map(|i| (0..a.n()).map(|j| a.get(i, j)).collect())
            .collect()
    }

    proptest! {
        #[test]
        fn band_products_match_dense(vals in proptest::collection::vec(-2.0f64..2.0, 40),
                                     x in proptest::collection::vec(-1.0f64..1.0, 10),
                                     y in proptest::collection::vec(-1.0f64..1.0, 10)) {
            let mut a = SymBand::zeros(10, 3);
            let mut k = 0;
            for i in 0..10 { for j in i..(i + 4).min(10) { a.add(i, j, vals[k]); k += 1; } }
            let d = dense(&a);
            let mut out = vec![0.5; 10];
            a.mul_add(2.0, &x, &mut out);
            for i in 0..10 {
                let e: f64 = 0.5 + 2.0 * (0..10).map(|j| d[i][j] * x[j]).sum::<f64>();
                prop_assert!((out[i] - e).abs() < 1e-12);
                prop_assert!((a.row_dot(i, &x) - (e - 0.5) / 2.0).abs() < 1e-12);
            }
            let b: f64 = (0..10).map(|i| (0..10).map(|j| x[i] * d[i][j] * y[j]).sum::<f64>()).sum();
            prop_assert!((a.bilinear(&x, &y) - b).abs() < 1e-12);
        }
    }

    #[test]
    fn negative_count_is_the_number_of_eigenvalues_below_the_shift() {
        // The second-difference matrix, eigenvalues 2 - 2 cos(k pi / (n + 1)), shifted;
        // stored with kd = 3 so that the band's structural zeros are crossed too.
        let n = 40;
        for sigma in [0.001, 0.5, 1.3, 2.0 + 1e-3, 3.9, 4.5] {
            let mut a = SymBand::zeros(n, 3);
            for i in 0..n {
                a.add(i, i, 2.0 - sigma);
                if i + 1 < n {
                    a.add(i, i + 1, -1.0);
                }
            }
            let want = (1..=n)
                .filter(|&k| {
                    2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos() < sigma
                })
                .count();
            assert_eq!(a.negative_count().unwrap(), want, "sigma {sigma}");
        }
    }
}
