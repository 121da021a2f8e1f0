//! Block-tridiagonal solves from both ends at once: a twisted factorization.
//!
//! The sweeps of a banded LU are serial chains: each unknown waits for the one before, so
//! a solve takes a multiply-add's latency per row and sweep whatever the CPU's width. The
//! Newmark step matrix `M + gamma dt C + beta dt^2 K` of a Hermite beam is block
//! tridiagonal in 2 x 2 blocks (a node's deflection and slope), and such a matrix can be
//! eliminated from the top and from the bottom at the same time, meeting at a twist block
//! `k` (van der Vorst 1987, "Large tridiagonal and block tridiagonal linear systems on vector
//! and parallel computers"):
//!
//! ```text
//! top,    g < k:  T_g = A_g - P_g U_{g-1},  P_g = L_g T_{g-1}^{-1}
//! bottom, g > k:  Q_g = A_g - R_g L_{g+1},  R_g = U_g Q_{g+1}^{-1}
//! twist:          Z   = A_k - P_k U_{k-1} - R_k L_{k+1}
//! ```
//!
//! with `A_g`, `L_g = B[g, g-1]` and `U_g = B[g, g+1]` the diagonal, lower and upper blocks.
//! A solve runs two independent chains, `y_g = b_g - P_g y_{g-1}` down from the top and
//! `z_g = b_g - R_g z_{g+1}` up from the bottom, then `x_k = Z^{-1}(b_k - P_k y_{k-1} - R_k
//! z_{k+1})`, then `x_g = T_g^{-1} y_g - H_g x_{g+1}` (`H_g = T_g^{-1} U_g`) and
//! `x_g = Q_g^{-1} z_g - J_g x_{g-1}` (`J_g = Q_g^{-1} L_g`) outwards again. The two chains
//! share the two lanes of one SSE2 register, top in lane 0 and bottom in lane 1: the same
//! instructions do twice the rows, and each chain's latency hides the other's.
//!
//! The arithmetic is the block LU's, in another order; no pivoting, like the band LU it
//! replaces, and a block whose determinant cancels to below 1e-14 of its two products is
//! reported.

use crate::fma::{Fused, NegMulAdd, Separate};
use crate::SolverError;

type Block = [f64; 4];

fn mul(a: &Block, b: &Block) -> Block {
    [
        a[0] * b[0] + a[1] * b[2],
        a[0] * b[1] + a[1] * b[3],
        a[2] * b[0] + a[3] * b[2],
        a[2] * b[1] + a[3] * b[3],
    ]
}

fn sub(a: &Block, b: &Block) -> Block {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

fn inverse(a: &Block, n: usize, g: usize) -> Result<Block, SolverError> {
    let det = a[0] * a[3] - a[1] * a[2];
    // Relative to the products it is the difference of, so that a block of DOFs in
    // different units (w and w', whose entries scale as 1, h and h^2) is judged by its
    // cancellation, not by its size: at N = 2^20 an absolute test called a sound block
    // with determinant 1.8e-30 singular.
    let scale = (a[0] * a[3]).abs() + (a[1] * a[2]).abs();
    if !(det.abs() > 1e-14 * scale) || !det.is_finite() {
        return Err(SolverError::Factorization {
                what: "the twisted block factorization",
            n,
            reason: format!(
                "block {g} is singular: its determinant {det:e} is below 1e-14 of its products' size {scale:e}"
            ),
        });
    }
    let r = 1.0 / det;
    Ok([a[3] * r, -a[1] * r, -a[2] * r, a[0] * r])
}

/// A twisted factorization of a block-tridiagonal matrix of 2 x 2 blocks.
#[derive(Debug, Clone)]
pub(crate) struct Twisted {
    /// Number of blocks `G` (the matrix has `2 G` rows); the twist block is `k = G / 2`.
    g: usize,
    /// Whether the matrix is symmetric, entry for entry. Its `T^{-1}` and `Q^{-1}` are then
    /// symmetric and stored by 3 entries, and it is its own transpose.
    symmetric: bool,
    /// Forward factors of the packed steps `j = 0..G - 1 - k` (top block `j`, bottom block
    /// `G - 1 - j`): the entries of `P_j`, then of `T_j^{-1}` with its second column
    /// negated (symmetric: `t00, -t01, t11`), each entry as a (top, bottom) pair; 16
    /// numbers a step (symmetric: 14).
    fw: Vec<f64>,
    /// Backward factors of the same steps: `H_j` and `J_{G-1-j}`, as pairs; 8 numbers.
    bw: Vec<f64>,
    /// When `G` is even the top has one block more, `k - 1`, solved alone: `P`, `T^{-1}`
    /// and `H` of it.
    extra: Option<[Block; 3]>,
    /// `P_k`, `R_k` and `Z^{-1}`.
    twist: [Block; 3],
}

impl Twisted {
    /// Factors the matrix whose entry `(i, j)` is `at(i, j)`, for `|i/2 - j/2| <= 1`.
    pub(crate) fn factor(n: usize, at: impl Fn(usize, usize) -> f64) -> Result<Self, SolverError> {
        assert!(
            n.is_multiple_of(2) && n >= 6,
            "the twisted solve needs 3 or more 2 x 2 blocks"
        );
        let g_n = n / 2;
        let block = |g: usize, h: usize| -> Block {
            [
                at(2 * g, 2 * h),
                at(2 * g, 2 * h + 1),
                at(2 * g + 1, 2 * h),
                at(2 * g + 1, 2 * h + 1),
            ]
        };
        let symmetric = (0..n).all(|i| {
            let g = i / 2;
            (2 * g.saturating_sub(1)..(2 * g + 4).min(n)).all(|j| at(i, j) == at(j, i))
        });
        // A symmetric matrix's Schur complements are symmetric, but rounded apart: the mean
        // of the two off-diagonal entries makes their inverses symmetric to the bit.
        let sym = |t: Block| -> Block {
            if symmetric {
                let m = 0.5 * (t[1] + t[2]);
                [t[0], m, m, t[3]]
            } else {
                t
            }
        };
        let (a, l, u) = (
            |g| block(g, g),
            |g: usize| block(g, g - 1),
            |g: usize| block(g, g + 1),
        );
        let k = g_n / 2;
        // Top block g < k from T_{g-1}^{-1}: P_g, T_g^{-1}, H_g.
        let top = |g: usize, t_inv_prev: Option<Block>| -> Result<[Block; 3], SolverError> {
            let (p, t) = match t_inv_prev {
                Some(ti) => {
                    let p = mul(&l(g), &ti);
                    (p, sub(&a(g), &mul(&p, &u(g - 1))))
                }
                None => ([0.0; 4], a(g)),
            };
            let ti = inverse(&sym(t), n, g)?;
            Ok([p, ti, mul(&ti, &u(g))])
        };
        // Bottom block g > k from Q_{g+1}^{-1}: R_g, Q_g^{-1}, J_g.
        let bottom = |g: usize, q_inv_next: Option<Block>| -> Result<[Block; 3], SolverError> {
            let (r, q) = match q_inv_next {
                Some(qi) => {
                    let r = mul(&u(g), &qi);
                    (r, sub(&a(g), &mul(&r, &l(g + 1))))
                }
                None => ([0.0; 4], a(g)),
            };
            let qi = inverse(&sym(q), n, g)?;
            Ok([r, qi, mul(&qi, &l(g))])
        };
        // Both ends a step at a time, packed as the solve reads them: step j is top block j
        // and bottom block G - 1 - j.
        let steps = g_n - 1 - k;
        let neg2 = |b: &Block| [b[0], -b[1], b[2], -b[3]];
        let per_step = if symmetric { 14 } else { 16 };
        let mut fw = Vec::with_capacity(per_step * steps);
        let mut bw = Vec::with_capacity(8 * steps);
        let (mut t_inv, mut q_inv) = (None, None);
        for j in 0..steps {
            let (t, b) = (top(j, t_inv)?, bottom(g_n - 1 - j, q_inv)?);
            for e in 0..4 {
                fw.extend_from_slice(&[t[0][e], b[0][e]]);
            }
            // The inverses with their second column negated; symmetric, `t00, -t01, t11`.
            let (tti, bqi, count) = if symmetric {
                let half = |b: &Block| [b[0], -b[1], b[3], 0.0];
                (half(&t[1]), half(&b[1]), 3)
            } else {
                (neg2(&t[1]), neg2(&b[1]), 4)
            };
            for e in 0..count {
                fw.extend_from_slice(&[tti[e], bqi[e]]);
            }
            for e in 0..4 {
                bw.extend_from_slice(&[t[2][e], b[2][e]]);
            }
            (t_inv, q_inv) = (Some(t[1]), Some(b[1]));
        }
        // With G even the top has block k - 1 more.
        let extra = if k > steps {
            let t = top(steps, t_inv)?;
            t_inv = Some(t[1]);
            Some(t)
        } else {
            None
        };
        let pk = mul(&l(k), &t_inv.expect("k >= 1"));
        let rk = mul(&u(k), &q_inv.expect("k <= G - 2"));
        let z = sub(&sub(&a(k), &mul(&pk, &u(k - 1))), &mul(&rk, &l(k + 1)));
        let twist = [pk, rk, inverse(&z, n, k)?];
        Ok(Self {
            g: g_n,
            symmetric,
            fw,
            bw,
            extra,
            twist,
        })
    }

    /// Overwrites `b` (length `2 G`) with the solution.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        self.solve_with(b, None, |_| 0.0);
    }

    /// Whether the matrix is symmetric, so that it is its own transpose.
    pub(crate) fn is_symmetric(&self) -> bool {
        self.symmetric
    }

    /// The border of a bordered system with one coupling column `E` and one coupling row
    /// `F` (the Newmark steps' hub), folded into the sweeps (see [`Twisted::solve_bordered`]).
    /// `transposed` is the factorization of `B^T`, for `phi = B^{-T} F^T`; `None` when the
    /// matrix is symmetric.
    pub(crate) fn border(
        &self,
        transposed: Option<&Twisted>,
        e: &[f64],
        f: &[f64],
    ) -> FoldedBorder {
        let mut phi = f.to_vec();
        transposed.unwrap_or(self).solve(&mut phi);
        let mut e_hat = e.to_vec();
        self.phase(&mut e_hat, Phase::Forward);
        FoldedBorder { phi, e_hat }
    }

    /// Solves `B x1 = r1 - E x2`, where `x2 = border(F B^{-1} r1)` is the border's unknown
    /// that `E` multiplies: `F B^{-1} r1 = phi . r1` is summed as the forward phase reads
    /// `r1`, and `- x2 E` enters the backward phase as `- x2 e_hat`, `e_hat` being `E`
    /// through the forward phase. Each sweep then reads and writes `r1` once, with no pass
    /// of the border's own.
    pub(crate) fn solve_bordered(
        &self,
        r1: &mut [f64],
        fb: &FoldedBorder,
        border: impl FnOnce(f64) -> f64,
    ) {
        self.solve_with(r1, Some(fb), border);
    }

    fn solve_with(
        &self,
        b: &mut [f64],
        fb: Option<&FoldedBorder>,
        border: impl FnOnce(f64) -> f64,
    ) {
        assert_eq!(b.len(), 2 * self.g);
        // A copy compiled with FMA where the CPU has it, as for the band sweeps.
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "fma")]
            unsafe fn with_fma(
                f: &Twisted,
                b: &mut [f64],
                fb: Option<&FoldedBorder>,
                border: impl FnOnce(f64) -> f64,
            ) {
                both::<Fused>(f, b, fb, border)
            }
            if std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU has FMA, as just checked.
                return unsafe { with_fma(self, b, fb, border) };
            }
        }
        #[cfg(target_arch = "aarch64")]
        return both::<Fused>(self, b, fb, border);
        #[allow(unreachable_code)]
        both::<Separate>(self, b, fb, border)
    }

    fn phase(&self, b: &mut [f64], phase: Phase<'_>) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            #[target_feature(enable = "fma")]
            unsafe fn with_fma(f: &Twisted, b: &mut [f64], phase: Phase<'_>) -> f64 {
                run_any::<Fused>(f, b, phase)
            }
            // SAFETY: the CPU has FMA, as just checked.
            return unsafe { with_fma(self, b, phase) };
        }
        #[cfg(target_arch = "aarch64")]
        return run_any::<Fused>(self, b, phase);
        #[allow(unreachable_code)]
        run_any::<Separate>(self, b, phase)
    }
}

/// [`Twisted::border`]'s vectors.
#[derive(Debug, Clone)]
pub(crate) struct FoldedBorder {
    phi: Vec<f64>,
    e_hat: Vec<f64>,
}

#[derive(Clone, Copy)]
enum Phase<'a> {
    Forward,
    ForwardDot(&'a [f64]),
    Backward,
    BackwardCorrected(f64, &'a [f64]),
}

#[inline(always)]
fn both<A: NegMulAdd>(
    f: &Twisted,
    b: &mut [f64],
    fb: Option<&FoldedBorder>,
    border: impl FnOnce(f64) -> f64,
) {
    // The layout chosen once, outside the loops: each copy is then the one kernel it was.
    if f.symmetric {
        both_in::<A, 14>(f, b, fb, border)
    } else {
        both_in::<A, 16>(f, b, fb, border)
    }
}

// `both` with `W` forward factors a step: 14 for a symmetric matrix, else 16.
#[inline(always)]
fn both_in<A: NegMulAdd, const W: usize>(
    f: &Twisted,
    b: &mut [f64],
    fb: Option<&FoldedBorder>,
    border: impl FnOnce(f64) -> f64,
) {
    match fb {
        None => {
            run::<A, W>(f, b, Phase::Forward);
            run::<A, W>(f, b, Phase::Backward);
        }
        Some(fb) => {
            let dot = run::<A, W>(f, b, Phase::ForwardDot(&fb.phi));
            let x2 = border(dot);
            run::<A, W>(f, b, Phase::BackwardCorrected(x2, &fb.e_hat));
        }
    }
}

// One phase in the matrix's layout.
#[inline(always)]
fn run_any<A: NegMulAdd>(f: &Twisted, b: &mut [f64], phase: Phase<'_>) -> f64 {
    if f.symmetric {
        run::<A, 14>(f, b, phase)
    } else {
        run::<A, 16>(f, b, phase)
    }
}

// The three parts of `b`: the top's blocks 0..steps, the middle (the extra block, if any,
// and the twist), and the bottom's last `steps` blocks, walked from the end, so that the
// loops have no index to check.
#[inline(always)]
fn parts(b: &[f64], steps: usize) -> (&[f64], &[f64], &[f64]) {
    let (top, rest) = b.split_at(2 * steps);
    let (mid, bottom) = rest.split_at(rest.len() - 2 * steps);
    (top, mid, bottom)
}

#[inline(always)]
fn parts_mut(b: &mut [f64], steps: usize) -> (&mut [f64], &mut [f64], &mut [f64]) {
    let (top, rest) = b.split_at_mut(2 * steps);
    let (mid, bottom) = rest.split_at_mut(rest.len() - 2 * steps);
    (top, mid, bottom)
}

// One phase of the solve. Forward: `b` becomes the forward phase's vector (`T^{-1} y`,
// `Q^{-1} z`, and `x_k` at the twist), and with `ForwardDot(phi)` the result is `phi . b` of
// the `b` it read. Backward: from that vector, the solution, with `BackwardCorrected(x2,
// e_hat)` of the vector minus `x2 e_hat`.
// `W` is the number of forward factors a step: 14 for a symmetric matrix, else 16.
#[inline(always)]
fn run<A: NegMulAdd, const W: usize>(f: &Twisted, b: &mut [f64], phase: Phase<'_>) -> f64 {
    let steps = f.bw.len() / 8;
    let pair = |s: &[f64], e: usize| [s[2 * e], s[2 * e + 1]];
    let (top, mid, bottom) = parts_mut(b, steps);
    match phase {
        Phase::Forward | Phase::ForwardDot(_) => {
            let zero = [0.0; 2];
            // phi . b, negated, in (top, bottom) lanes and in the middle.
            let (mut acc, mut acc_mid) = (zero, 0.0);
            let (pt, pm, pb) = match phase {
                Phase::ForwardDot(phi) => parts(phi, steps),
                _ => (&[][..], &[][..], &[][..]),
            };
            let dot = !pt.is_empty();
            // Chains in (top, bottom) lanes: y_{g-1} and z_{g+1}, by component.
            let (mut y0, mut y1) = (zero, zero);
            let fw = f.fw.chunks_exact(W);
            let rows = top.chunks_exact_mut(2).zip(bottom.rchunks_exact_mut(2));
            for (i, ((bt, bb), fw)) in rows.zip(fw).enumerate() {
                let fw: &[f64; W] = fw.try_into().expect("W factors a step");
                let (b0, b1) = ([bt[0], bb[0]], [bt[1], bb[1]]);
                if dot {
                    let d = pb.len() - 2 * i - 2;
                    acc = A::nma_pp([pt[2 * i], pb[d]], b0, acc);
                    acc = A::nma_pp([pt[2 * i + 1], pb[d + 1]], b1, acc);
                }
                let s0 = A::nma_pp(pair(fw, 1), y1, A::nma_pp(pair(fw, 0), y0, b0));
                let s1 = A::nma_pp(pair(fw, 3), y1, A::nma_pp(pair(fw, 2), y0, b1));
                // T^{-1} s, its second column stored negated: a product and a multiply-add.
                let (c0, c1) = if W == 14 {
                    // (t00 s0 + t01 s1, t01 s0 + t11 s1) from (t00, -t01, t11).
                    let nb = pair(fw, 5);
                    (
                        A::nma_pp(nb, s1, A::mul_pp(pair(fw, 4), s0)),
                        A::nma_pp(nb, s0, A::mul_pp(pair(fw, 6), s1)),
                    )
                } else {
                    (
                        A::nma_pp(pair(fw, 5), s1, A::mul_pp(pair(fw, 4), s0)),
                        A::nma_pp(pair(fw, 7), s1, A::mul_pp(pair(fw, 6), s0)),
                    )
                };
                (bt[0], bt[1], bb[0], bb[1]) = (c0[0], c1[0], c0[1], c1[1]);
                (y0, y1) = (s0, s1);
            }
            if dot {
                for (p, v) in pm.iter().zip(mid.iter()) {
                    acc_mid = A::nma(*p, *v, acc_mid);
                }
            }
            // The top's lane alone from here, then the twist.
            let (mut yt, zb) = ([y0[0], y1[0]], [y0[1], y1[1]]);
            let c = if let Some([p, ti, _]) = &f.extra {
                let s = [
                    A::nma(p[1], yt[1], A::nma(p[0], yt[0], mid[0])),
                    A::nma(p[3], yt[1], A::nma(p[2], yt[0], mid[1])),
                ];
                mid[0] = ti[0] * s[0] + ti[1] * s[1];
                mid[1] = ti[2] * s[0] + ti[3] * s[1];
                yt = s;
                2
            } else {
                0
            };
            let [pk, rk, zi] = &f.twist;
            let r = [
                A::nma(
                    rk[1],
                    zb[1],
                    A::nma(
                        rk[0],
                        zb[0],
                        A::nma(pk[1], yt[1], A::nma(pk[0], yt[0], mid[c])),
                    ),
                ),
                A::nma(
                    rk[3],
                    zb[1],
                    A::nma(
                        rk[2],
                        zb[0],
                        A::nma(pk[3], yt[1], A::nma(pk[2], yt[0], mid[c + 1])),
                    ),
                ),
            ];
            (mid[c], mid[c + 1]) = (zi[0] * r[0] + zi[1] * r[1], zi[2] * r[0] + zi[3] * r[1]);
            -(acc[0] + acc[1] + acc_mid)
        }
        Phase::Backward | Phase::BackwardCorrected(..) => {
            let (x2, et, em, eb) = match phase {
                Phase::BackwardCorrected(x2, e) => {
                    let (t, m, b) = parts(e, steps);
                    (x2, t, m, b)
                }
                _ => (0.0, &[][..], &[][..], &[][..]),
            };
            let fix = !et.is_empty() || !em.is_empty();
            if fix {
                for (v, e) in mid.iter_mut().zip(em) {
                    *v = A::nma(x2, *e, *v);
                }
            }
            let c = if f.extra.is_some() { 2 } else { 0 };
            let xk = [mid[c], mid[c + 1]];
            // Outwards: x_{g+1} in the top lane, x_{g-1} in the bottom one.
            let mut xt = xk;
            if let Some([_, _, h]) = &f.extra {
                let x = [
                    A::nma(h[1], xt[1], A::nma(h[0], xt[0], mid[0])),
                    A::nma(h[3], xt[1], A::nma(h[2], xt[0], mid[1])),
                ];
                (mid[0], mid[1]) = (x[0], x[1]);
                xt = x;
            }
            let (mut x0, mut x1) = ([xt[0], xk[0]], [xt[1], xk[1]]);
            let bw = f.bw.chunks_exact(8).rev();
            let rows = top
                .chunks_exact_mut(2)
                .rev()
                .zip(bottom.rchunks_exact_mut(2).rev());
            for (i, ((bt, bb), bw)) in rows.zip(bw).enumerate() {
                let bw: &[f64; 8] = bw.try_into().expect("8 factors a step");
                let (mut c0, mut c1) = ([bt[0], bb[0]], [bt[1], bb[1]]);
                if fix {
                    let (t, d) = (2 * (steps - 1 - i), 2 * i);
                    c0 = A::nma2(x2, [et[t], eb[d]], c0);
                    c1 = A::nma2(x2, [et[t + 1], eb[d + 1]], c1);
                }
                let n0 = A::nma_pp(pair(bw, 1), x1, A::nma_pp(pair(bw, 0), x0, c0));
                let n1 = A::nma_pp(pair(bw, 3), x1, A::nma_pp(pair(bw, 2), x0, c1));
                (bt[0], bt[1], bb[0], bb[1]) = (n0[0], n1[0], n0[1], n1[1]);
                (x0, x1) = (n0, n1);
            }
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    /// The singularity test is relative: a sound block in mixed units (entries 1, h, h^2 with
    /// h = 1e-7, determinant 1e-28) passes; a block whose products cancel fails, and the
    /// message names the factorization.
    #[test]
    fn singularity_is_judged_by_cancellation_not_size() {
        let h = 1e-7;
        let sound = [2.0, 0.5 * h, 0.5 * h, 0.3 * h * h];
        assert!(inverse(&sound, 2, 0).is_ok());
        let cancelling = [1.0, 2.0, 0.5, 1.0 + 1e-16];
        let e = inverse(&cancelling, 2, 3).unwrap_err().to_string();
        assert!(
            e.contains("twisted block factorization") && e.contains("block 3"),
            "{e}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        // Random diagonally dominant block-tridiagonal matrices of 3 to 40 blocks, even and
        // odd counts, unsymmetric and symmetric (the symmetric layout), against nalgebra's
        // dense LU.
        #[test]
        fn twisted_solve_matches_dense_lu(g in 3usize..40, seed in 0u64..1000, symmetric: bool) {
            let n = 2 * g;
            let v = |i: usize, j: usize| {
                let (i, j) = if symmetric { (i.min(j), i.max(j)) } else { (i, j) };
                let x = ((i * 7919 + j * 104729) as u64 ^ seed.wrapping_mul(2654435761)) % 1000;
                x as f64 / 1000.0 - 0.5
            };
            let at = |i: usize, j: usize| {
                if (i / 2).abs_diff(j / 2) > 1 {
                    0.0
                } else if i == j {
                    8.0 + v(i, j)
                } else {
                    v(i, j)
                }
            };
            let f = Twisted::factor(n, at).unwrap();
            prop_assert_eq!(f.is_symmetric(), symmetric);
            prop_assert_eq!(f.fw.len(), if symmetric { 14 } else { 16 } * (g - 1 - g / 2));
            let dense = DMatrix::from_fn(n, n, at);
            let rhs = DVector::from_fn(n, |i, _| (0.3 * i as f64 + seed as f64).sin());
            let want = dense.lu().solve(&rhs).unwrap();
            let mut got: Vec<f64> = rhs.iter().copied().collect();
            f.solve(&mut got);
            let size = want.amax();
            for i in 0..n {
                prop_assert!((got[i] - want[i]).abs() <= 1e-13 * size, "{i}: {} vs {}", got[i], want[i]);
            }
        }
    }

    // The portable kernel (what CPUs without FMA run; this one runs the FMA copy in the
    // proptest above), with and without a folded border, against the dense LU.
    #[test]
    fn portable_kernel_matches_dense_lu() {
        for (g, symmetric) in [3usize, 4, 7, 20]
            .into_iter()
            .flat_map(|g| [(g, false), (g, true)])
        {
            let n = 2 * g;
            let at = |i: usize, j: usize| {
                let (a, b) = if symmetric {
                    (i.min(j), i.max(j))
                } else {
                    (i, j)
                };
                if (i / 2).abs_diff(j / 2) > 1 {
                    0.0
                } else if i == j {
                    6.0 + (i % 3) as f64
                } else {
                    0.3 * ((a * 5 + b * 3) as f64).sin()
                }
            };
            let f = Twisted::factor(n, at).unwrap();
            assert_eq!(f.is_symmetric(), symmetric);
            let dense = DMatrix::from_fn(n, n, at);
            let rhs = DVector::from_fn(n, |i, _| (0.7 * i as f64).cos());
            let want = dense.clone().lu().solve(&rhs).unwrap();
            let mut got: Vec<f64> = rhs.iter().copied().collect();
            both::<Separate>(&f, &mut got, None, |_| 0.0);
            for i in 0..n {
                assert!((got[i] - want[i]).abs() <= 1e-13 * want.amax(), "{g}: {i}");
            }
            // A border: [B e; f^T 4] [x; y] = [rhs; 1], through the folded sweeps.
            let e: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64).sin()).collect();
            let fr: Vec<f64> = (0..n).map(|i| 0.2 * (i as f64).cos()).collect();
            let mut full = DMatrix::zeros(n + 1, n + 1);
            full.view_mut((0, 0), (n, n)).copy_from(&dense);
            for i in 0..n {
                full[(i, n)] = e[i];
                full[(n, i)] = fr[i];
            }
            full[(n, n)] = 4.0;
            let mut rhs1 = rhs.as_slice().to_vec();
            rhs1.push(1.0);
            let want = full.lu().solve(&DVector::from_vec(rhs1)).unwrap();
            let tt = Twisted::factor(n, |i, j| at(j, i)).unwrap();
            let fb = f.border((!symmetric).then_some(&tt), &e, &fr);
            // The Schur complement 4 - f^T B^{-1} e, from phi = B^{-T} f.
            let schur = 4.0 - fb.phi.iter().zip(&e).map(|(p, x)| p * x).sum::<f64>();
            let mut got: Vec<f64> = rhs.iter().copied().collect();
            let mut y = 0.0;
            both::<Separate>(&f, &mut got, Some(&fb), |f_y| {
                y = (1.0 - f_y) / schur;
                y
            });
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-13 * want.amax(),
                    "{g}: bordered {i}"
                );
            }
            assert!(
                (y - want[n]).abs() <= 1e-13 * want.amax(),
                "{g}: border unknown"
            );
        }
    }

    #[test]
    fn a_singular_block_is_reported() {
        let e = Twisted::factor(8, |i, j| if i == j && i != 4 { 1.0 } else { 0.0 }).unwrap_err();
        assert!(e.to_string().contains("singular"), "{e}");
    }
}
