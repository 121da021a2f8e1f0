//! The tip bodies' constraints in Newton's method ([`crate::plant::TipBody`]): their rows
//! and multiplier columns are kept out of the frozen matrix and eliminated by a small Schur
//! complement that is rebuilt every step.
//!
//! A frozen matrix may serve tens of steps, and the beam's rows tolerate that: their tangent
//! moves little against the mass's `2/dt^2`. The constraints' gradients `G` have no such
//! ballast: a step turns them by the tip's rotation, and a frozen `G` slowed Newton's
//! contraction past the refresh threshold at nearly every step (2114 factorizations in 3000
//! steps of antenna_boom_nonlinear). With `A` the frozen matrix, the system of an iteration
//!
//! ```text
//! [ A  C ] [dx     ]   [z ]        C = G(q_m)^T  (the force rows' dependence on lambda)
//! [ R  0 ] [dlambda] = [zc]        R = G(q1)     (the constraints' on the step)
//! ```
//!
//! is solved as `y = A^{-1} z`, `dlambda = (R W)^{-1} (R y - zc)`, `dx = y - W dlambda`, with
//! `W = A^{-1} C`: two solves a tip body each step, none an iteration, and no allocation.

use crate::plant::ExactPlant;
use slewlab_solvers::bordered::BorderedBand;

/// The Schur complement of the tip bodies' constraints at one step.
pub(super) struct TipSchur {
    /// The frozen system's size (band and border without the constraints).
    m: usize,
    /// `W = A^{-1} C`, one column of `m` a constraint.
    w: Vec<f64>,
    /// `R` on each tip body's four DOFs' band indices.
    r: Vec<[f64; 4]>,
    idx: Vec<[usize; 4]>,
    /// `R W`, row-major, factored in place (partial pivoting), with its pivots.
    s: Vec<f64>,
    piv: Vec<usize>,
    rhs: Vec<f64>,
    /// The step (and factorization) it was built for.
    pub(super) built_for: Option<(u64, usize)>,
}

impl TipSchur {
    pub(super) fn new(p: &ExactPlant, band_of: &[Option<usize>], m: usize) -> Self {
        let nc = 2 * p.tips.len();
        let idx = p
            .tips
            .iter()
            .flat_map(|t| {
                let i = t
                    .dofs()
                    .map(|d| band_of[d].expect("a tip body's DOFs are free"));
                [i, i]
            })
            .collect();
        Self {
            m,
            w: vec![0.0; nc * m],
            r: vec![[0.0; 4]; nc],
            idx,
            s: vec![0.0; nc * nc],
            piv: vec![0; nc],
            rhs: vec![0.0; nc],
            built_for: None,
        }
    }

    fn count(&self) -> usize {
        self.r.len()
    }

    /// Builds `W`, `R` and `R W` with `C = G(qm)^T`, `R = G(q1)`, and factors `R W`.
    pub(super) fn build(&mut self, p: &ExactPlant, lu: &mut BorderedBand, qm: &[f64], q1: &[f64]) {
        let (m, nc) = (self.m, self.count());
        for (j, t) in p.tips.iter().enumerate() {
            let (gm, g1) = (t.gradients(qm), t.gradients(q1));
            for c in 0..2 {
                let k = 2 * j + c;
                let col = &mut self.w[k * m..(k + 1) * m];
                col.iter_mut().for_each(|v| *v = 0.0);
                for (&i, &g) in self.idx[k].iter().zip(&gm[c]) {
                    col[i] = g;
                }
                lu.solve_in_place(col);
                self.r[k] = g1[c];
            }
        }
        for a in 0..nc {
            for b in 0..nc {
                let col = &self.w[b * m..(b + 1) * m];
                self.s[a * nc + b] = self.idx[a]
                    .iter()
                    .zip(&self.r[a])
                    .map(|(&i, g)| g * col[i])
                    .sum();
            }
        }
        lu_in_place(&mut self.s, &mut self.piv, nc);
    }

    /// Completes a solve: `z[..m]` holds `y = A^{-1} z` and `z[m..m + nc]` the constraints'
    /// residual `zc`; on return `z[..m]` is `dx` and `z[m..]` is `dlambda`.
    pub(super) fn correct(&mut self, z: &mut [f64]) {
        let (m, nc) = (self.m, self.count());
        for a in 0..nc {
            let ry: f64 = self.idx[a]
                .iter()
                .zip(&self.r[a])
                .map(|(&i, g)| g * z[i])
                .sum();
            self.rhs[a] = ry - z[m + a];
        }
        lu_solve(&self.s, &self.piv, nc, &mut self.rhs);
        for (b, &dl) in self.rhs.iter().enumerate() {
            let col = &self.w[b * m..(b + 1) * m];
            for (zi, wi) in z[..m].iter_mut().zip(col) {
                *zi -= wi * dl;
            }
            z[m + b] = dl;
        }
    }
}

// A dense LU with partial pivoting of the `n x n` row-major `a`, in place.
fn lu_in_place(a: &mut [f64], piv: &mut [usize], n: usize) {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .unwrap_or(k);
        piv[k] = p;
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / d;
            a[i * n + k] = f;
            for c in k + 1..n {
                a[i * n + c] -= f * a[k * n + c];
            }
        }
    }
}

// Solves with the factors of [`lu_in_place`], in place.
fn lu_solve(a: &[f64], piv: &[usize], n: usize, x: &mut [f64]) {
    // The swaps moved whole rows, multipliers included: P A = L U, so P first.
    for (k, &p) in piv.iter().enumerate().take(n) {
        x.swap(k, p);
    }
    for k in 0..n {
        for i in k + 1..n {
            x[i] -= a[i * n + k] * x[k];
        }
    }
    for k in (0..n).rev() {
        for c in k + 1..n {
            x[k] -= a[k * n + c] * x[c];
        }
        x[k] /= a[k * n + k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The small LU solves a system that needs its pivoting.
    #[test]
    fn the_dense_lu_solves_with_pivoting() {
        // Zero and small leading pivots: every step swaps.
        let a0 = [
            0.0, 2.0, 1.0, 0.5, //
            1e-3, 1.0, 0.0, 2.0, //
            3.0, 0.0, 1.0, -1.0, //
            0.5, -4.0, 2.0, 1.0,
        ];
        let x0 = [1.0, -2.0, 0.5, 3.0];
        let mut b = [0.0; 4];
        for (i, bi) in b.iter_mut().enumerate() {
            *bi = (0..4).map(|j| a0[i * 4 + j] * x0[j]).sum();
        }
        let (mut a, mut piv) = (a0, [0; 4]);
        lu_in_place(&mut a, &mut piv, 4);
        lu_solve(&a, &piv, 4, &mut b);
        for i in 0..4 {
            assert!((b[i] - x0[i]).abs() < 1e-13, "{b:?}");
        }
    }
}
