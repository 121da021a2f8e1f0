//! The element loops of the Newmark step four elements at a time, with AVX2 and FMA.
//!
//! The portable loops in [`super`] carry each element's near node over from the element
//! before, so they run one element at a time: an element's two end nodes are too few
//! numbers to fill a vector, and callgrind counted 27-37 instructions an element. Here four
//! consecutive elements `e0..e0 + 3` share the lanes of a 256-bit vector:
//!
//! - the DOFs of nodes `e0..e0 + 3`, two loads of `(w, w', w, w')`, deinterleave by
//!   `unpacklo`/`unpackhi` into the near ends' `w` and `w'` in the lane order
//!   `(e0, e0 + 2, e0 + 1, e0 + 3)`;
//! - the same two loads one node on give the far ends in the same order, and the element
//!   lengths are permuted to match;
//! - sums run in the lanes and are added once at the end. Forces are scattered back by the
//!   inverse interleave, which the lane order makes a plain `unpacklo`/`unpackhi`.
//!
//! Elements past the last full block go through the portable code. The energy sums are the
//! portable ones reassociated, so they differ from them in the last bits (tested below).
//! The forces are the same products and sums per node, rounded alike (the one fused
//! multiply-add, `(w'_a + w'_b) - 2 chord`, has an exact product), so they are the
//! portable forces to the bit: a run's step does not depend on the CPU.
//!
//! Everything here is `unsafe` because it needs AVX2 and FMA: callers check
//! [`available`] first.

use super::element;
use super::mesh::Mesh;
use std::arch::x86_64::*;

/// Whether the CPU has AVX2 and FMA.
#[inline]
pub(super) fn available() -> bool {
    crate::wide::avx2_fma()
}

// The lengths of elements `4 b..4 b + 3` in the lane order `(0, 2, 1, 3)`.
#[inline(always)]
unsafe fn lane_order(x: *const f64) -> __m256d {
    _mm256_permute4x64_pd::<0b11_01_10_00>(_mm256_loadu_pd(x))
}

// Near and far ends `(w, w')` of elements `4 b..4 b + 3` from the DOFs at `v`, which point
// at node `4 b`: `(w_near, w'_near, w_far, w'_far)`.
#[inline(always)]
unsafe fn ends(v: *const f64) -> [__m256d; 4] {
    let (a, b) = (_mm256_loadu_pd(v), _mm256_loadu_pd(v.add(4)));
    let (a1, b1) = (_mm256_loadu_pd(v.add(2)), _mm256_loadu_pd(v.add(6)));
    [
        _mm256_unpacklo_pd(a, b),
        _mm256_unpackhi_pd(a, b),
        _mm256_unpacklo_pd(a1, b1),
        _mm256_unpackhi_pd(a1, b1),
    ]
}

#[inline(always)]
fn splat(x: f64) -> __m256d {
    // SAFETY: only reached from the AVX2 functions below, which the CPU has been checked for.
    unsafe { _mm256_set1_pd(x) }
}

// `NewmarkParams::predict`'s coefficients: `u~ = (u + dt v) + k2 a`, `v~ = v + k3 a`, and the
// damping `c` of the force's `u~ + c v~`.
struct Predict {
    dt: __m256d,
    k2: __m256d,
    k3: __m256d,
    c: __m256d,
}

impl Predict {
    // The 4 DOFs from `o`, rounded as `NewmarkParams::predict` rounds them (no fused
    // multiply-add): `[u~, v~]`.
    #[inline(always)]
    unsafe fn predict(
        &self,
        o: usize,
        q: *const f64,
        v: *const f64,
        a: *const f64,
    ) -> [__m256d; 2] {
        self.predict_of(
            _mm256_loadu_pd(q.add(o)),
            _mm256_loadu_pd(v.add(o)),
            _mm256_loadu_pd(a.add(o)),
        )
    }

    // [`Predict::predict`] of a state in registers.
    #[inline(always)]
    unsafe fn predict_of(&self, u0: __m256d, v0: __m256d, a0: __m256d) -> [__m256d; 2] {
        let u1 = _mm256_add_pd(
            _mm256_add_pd(u0, _mm256_mul_pd(self.dt, v0)),
            _mm256_mul_pd(self.k2, a0),
        );
        [u1, _mm256_add_pd(v0, _mm256_mul_pd(self.k3, a0))]
    }

    // The damped `u~ + c v~` of the 4 DOFs from `o`.
    #[inline(always)]
    unsafe fn damped(&self, o: usize, q: *const f64, v: *const f64, a: *const f64) -> __m256d {
        let [u1, v1] = self.predict(o, q, v, a);
        _mm256_add_pd(u1, _mm256_mul_pd(self.c, v1))
    }

    // [`Predict::damped`] of a state in registers.
    #[inline(always)]
    unsafe fn damped_of(&self, u0: __m256d, v0: __m256d, a0: __m256d) -> __m256d {
        let [u1, v1] = self.predict_of(u0, v0, a0);
        _mm256_add_pd(u1, _mm256_mul_pd(self.c, v1))
    }
}

#[inline(always)]
unsafe fn damped4(q: *const f64, v: *const f64, c: __m256d) -> __m256d {
    // Not fused: `damped_node` rounds the product and the sum apart.
    _mm256_add_pd(_mm256_loadu_pd(q), _mm256_mul_pd(c, _mm256_loadu_pd(v)))
}

#[inline(always)]
unsafe fn sum4(x: __m256d) -> f64 {
    let s = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd::<1>(x));
    _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
}

// `curvature_mu` in four lanes: `m = (w'_b - w'_a)/h`, `u = 3 (w'_a + w'_b - 2 chord)/h`.
#[inline(always)]
unsafe fn curvature_mu(ih: __m256d, e: &[__m256d; 4]) -> (__m256d, __m256d) {
    let [wa, sa, wb, sb] = *e;
    let chord = _mm256_mul_pd(_mm256_sub_pd(wb, wa), ih);
    let m = _mm256_mul_pd(_mm256_sub_pd(sb, sa), ih);
    let two = _mm256_set1_pd(2.0);
    let u = _mm256_mul_pd(
        _mm256_fnmadd_pd(two, chord, _mm256_add_pd(sa, sb)),
        _mm256_mul_pd(_mm256_set1_pd(3.0), ih),
    );
    (m, u)
}

// The forces of elements `4 b..4 b + 3` from their ends `e` (in the lane order
// (0, 2, 1, 3)) and reciprocal lengths `ih`, stored into the free DOFs' rows at `out` (node
// n's rows are `out[2 (n - 1)..]`; node 0's, clamped, are dropped). `carry` holds, in lane 0,
// the far end of the block before, and gets this block's.
#[inline(always)]
unsafe fn force_block(
    e: &[__m256d; 4],
    ih: __m256d,
    se: f64,
    carry: &mut [__m256d; 2],
    out: *mut f64,
    b: usize,
) {
    let (m, u) = curvature_mu(ih, e);
    // `element_force_mu`: `[shear, se (u - m), -shear, se (m + u)]`.
    let shear = _mm256_mul_pd(_mm256_mul_pd(splat(2.0 * se), ih), u);
    let sev = splat(se);
    let near = [shear, _mm256_mul_pd(sev, _mm256_sub_pd(u, m))];
    let far = [
        _mm256_sub_pd(_mm256_setzero_pd(), shear),
        _mm256_mul_pd(sev, _mm256_add_pd(m, u)),
    ];
    // Node 4 b + j takes the far end of element 4 b + j - 1. In the lane order (0, 2, 1, 3)
    // that is lanes (prev 3, 2, 0, 1); lane 0 of the permuted vector holds element 4 b + 3,
    // the next block's carry.
    let mut node = [_mm256_setzero_pd(); 2];
    for k in 0..2 {
        let r = _mm256_permute4x64_pd::<0b01_00_10_11>(far[k]);
        node[k] = _mm256_add_pd(near[k], _mm256_blend_pd::<0b0001>(r, carry[k]));
        carry[k] = r;
    }
    // Nodes (4 b, 4 b + 1) and (4 b + 2, 4 b + 3) as (w, w', w, w').
    let lo = _mm256_unpacklo_pd(node[0], node[1]);
    let hi = _mm256_unpackhi_pd(node[0], node[1]);
    let o = 8 * b;
    if b == 0 {
        _mm_storeu_pd(out, _mm256_extractf128_pd::<1>(lo));
    } else {
        _mm256_storeu_pd(out.add(o - 2), lo);
    }
    _mm256_storeu_pd(out.add(o + 2), hi);
}

// The forces of the elements from `start` on, as the portable loop forms them, from the
// carry of the last block (the far end of element `start - 1`, in lane 0).
// `node(i)` is node i's damped displacement.
#[inline(always)]
unsafe fn force_tail(
    mesh: &Mesh,
    se: f64,
    node: impl Fn(usize) -> [f64; 2],
    out: &mut [f64],
    start: usize,
    carry: [__m256d; 2],
) {
    let ne = mesh.lengths.len();
    let mut carry = carry.map(|x| _mm_cvtsd_f64(_mm256_castpd256_pd128(x)));
    let mut pd = node(start);
    for e in start..ne {
        let cd = node(e + 1);
        let ih = mesh.inv_lengths[e];
        let (m, u) = element::curvature_mu(ih, &[pd[0], pd[1], cd[0], cd[1]]);
        let f = element::element_force_mu(se, 2.0 * se * ih, m, u);
        if e > 0 {
            out[2 * e - 2] = f[0] + carry[0];
            out[2 * e - 1] = f[1] + carry[1];
        }
        carry = [f[2], f[3]];
        pd = cd;
    }
    out[2 * ne - 2] = carry[0];
    out[2 * ne - 1] = carry[1];
}

// `mass_form` in four lanes: `7 (30 S0^2 + 10 S0 S1 + S1^2) + (102 A0^2 + 18 A0 A1 + A1^2)`
// of the symmetric and antisymmetric parts of the elements' ends `e`.
#[inline(always)]
unsafe fn mass_form4(h: __m256d, e: &[__m256d; 4]) -> __m256d {
    let [wa, sa, wb, sb] = *e;
    let s0 = _mm256_add_pd(wa, wb);
    let s1 = _mm256_mul_pd(h, _mm256_sub_pd(sa, sb));
    let a0 = _mm256_sub_pd(wa, wb);
    let a1 = _mm256_mul_pd(h, _mm256_add_pd(sa, sb));
    let sym = _mm256_fmadd_pd(
        s0,
        _mm256_fmadd_pd(splat(30.0), s0, _mm256_mul_pd(splat(10.0), s1)),
        _mm256_mul_pd(s1, s1),
    );
    let anti = _mm256_fmadd_pd(
        a0,
        _mm256_fmadd_pd(splat(102.0), a0, _mm256_mul_pd(splat(18.0), a1)),
        _mm256_mul_pd(a1, a1),
    );
    _mm256_fmadd_pd(splat(7.0), sym, anti)
}

// `add_energy` in four lanes: `s[0] += h m^2`, `s[1] += h u^2` from the ends `e`.
#[inline(always)]
unsafe fn add_energy4(h: __m256d, ih: __m256d, e: &[__m256d; 4], s: &mut [__m256d]) {
    let (m, u) = curvature_mu(ih, e);
    s[0] = _mm256_fmadd_pd(_mm256_mul_pd(h, m), m, s[0]);
    s[1] = _mm256_fmadd_pd(_mm256_mul_pd(h, u), u, s[1]);
}

/// [`super::kinetic_and_dot`].
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`available`]).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn kinetic_and_dot(mesh: &Mesh, rho_a: f64, v: &[f64], w: &[f64]) -> (f64, f64) {
    let ne = mesh.lengths.len();
    assert!(v.len() == 2 * (ne + 1) && w.len() == v.len());
    let blocks = ne / 4;
    let (vp, wp, hp) = (v.as_ptr(), w.as_ptr(), mesh.lengths.as_ptr());
    let (mut t, mut d) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    for b in 0..blocks {
        let o = 8 * b;
        // SAFETY: node 4 b + 4 <= ne exists, so every load stays inside `v`, `w` (length
        // 2 (ne + 1)) and the lengths.
        let h = lane_order(hp.add(4 * b));
        t = _mm256_fmadd_pd(h, mass_form4(h, &ends(vp.add(o))), t);
        d = _mm256_fmadd_pd(_mm256_loadu_pd(wp.add(o)), _mm256_loadu_pd(vp.add(o)), d);
        d = _mm256_fmadd_pd(
            _mm256_loadu_pd(wp.add(o + 4)),
            _mm256_loadu_pd(vp.add(o + 4)),
            d,
        );
    }
    let mut t = sum4(t);
    let mut dot = sum4(d);
    for e in 4 * blocks..ne {
        let h = mesh.lengths[e];
        t += h * element::mass_form(h, &[v[2 * e], v[2 * e + 1], v[2 * e + 2], v[2 * e + 3]]);
    }
    for i in 8 * blocks..v.len() {
        dot += w[i] * v[i];
    }
    (rho_a / 1680.0 * t, dot)
}

/// [`super::bending_energy_two`].
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`available`]).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn bending_energy_two(mesh: &Mesh, ei: f64, x: &[f64], y: &[f64]) -> [f64; 2] {
    let ne = mesh.lengths.len();
    assert!(x.len() == 2 * (ne + 1) && y.len() == x.len());
    let blocks = ne / 4;
    let (hp, ihp) = (mesh.lengths.as_ptr(), mesh.inv_lengths.as_ptr());
    let mut s = [_mm256_setzero_pd(); 4];
    for b in 0..blocks {
        let o = 8 * b;
        // SAFETY: as in `kinetic_and_dot`.
        let (h, ih) = (lane_order(hp.add(4 * b)), lane_order(ihp.add(4 * b)));
        for (k, v) in [x, y].into_iter().enumerate() {
            add_energy4(h, ih, &ends(v.as_ptr().add(o)), &mut s[2 * k..2 * k + 2]);
        }
    }
    let mut sums = [[sum4(s[0]), sum4(s[1])], [sum4(s[2]), sum4(s[3])]];
    for e in 4 * blocks..ne {
        let (h, ih) = (mesh.lengths[e], mesh.inv_lengths[e]);
        for (k, v) in [x, y].into_iter().enumerate() {
            let (m, u) =
                element::curvature_mu(ih, &[v[2 * e], v[2 * e + 1], v[2 * e + 2], v[2 * e + 3]]);
            element::add_energy(&mut sums[k], h, m, u);
        }
    }
    sums.map(|s| element::energy_of(ei, s))
}

/// [`super::bending_force_set_free`].
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`available`]).
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn bending_force_set_free(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    out: &mut [f64],
) {
    let ne = mesh.lengths.len();
    assert!(q.len() == 2 * (ne + 1) && qd.len() == q.len() && out.len() == q.len() - 2);
    let se = scale * ei;
    let blocks = ne / 4;
    let (qp, vp, ihp, op) = (
        q.as_ptr(),
        qd.as_ptr(),
        mesh.inv_lengths.as_ptr(),
        out.as_mut_ptr(),
    );
    let cv = _mm256_set1_pd(c);
    // The far ends of the block before, moved to lane 0 (see below).
    let mut carry = [_mm256_setzero_pd(); 2];
    for b in 0..blocks {
        let o = 8 * b;
        // `q + c qd` at the DOFs of nodes (4 b, 4 b + 1), (4 b + 2, 4 b + 3) and
        // (4 b + 3, 4 b + 4). SAFETY: as in `kinetic_and_dot`.
        let (a, bb) = (
            damped4(qp.add(o), vp.add(o), cv),
            damped4(qp.add(o + 4), vp.add(o + 4), cv),
        );
        let w = damped4(qp.add(o + 6), vp.add(o + 6), cv);
        force_block(
            &ends_of(a, bb, w),
            lane_order(ihp.add(4 * b)),
            se,
            &mut carry,
            op,
            b,
        );
    }
    // The rest as the portable loop does it, from the last block's carry.
    let node = |i: usize| element::damped_node(&q[2 * i..2 * i + 2], &qd[2 * i..2 * i + 2], c);
    force_tail(mesh, se, node, out, 4 * blocks, carry);
}

/// [`super::predict_and_force_set_free`].
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`available`]).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn predict_and_force_set_free(
    mesh: &Mesh,
    force: [f64; 3],
    pred: [f64; 3],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) {
    let ne = mesh.lengths.len();
    let n = 2 * (ne + 1);
    assert!(q.len() == n && qd.len() == n && qdd.len() == n && out.len() == n - 2);
    let [ei, scale, c] = force;
    let se = scale * ei;
    let blocks = ne / 4;
    let (qp, vp, ap) = (q.as_ptr(), qd.as_ptr(), qdd.as_ptr());
    let (ihp, op) = (mesh.inv_lengths.as_ptr(), out.as_mut_ptr());
    let k = Predict {
        dt: splat(pred[0]),
        k2: splat(pred[1]),
        k3: splat(pred[2]),
        c: splat(c),
    };
    let mut carry = [_mm256_setzero_pd(); 2];
    // Nodes (4 b, 4 b + 1) are predicted one block ahead, as the far end of the block
    // before, as in `correct_and_energies`; a last block whose far node is the last node
    // forms it in a window of nodes (4 b + 3, 4 b + 4).
    // SAFETY (all accesses): node 4 b + 4 <= ne exists, and node 4 b + 5 where it is read.
    let exact = blocks > 0 && 4 * blocks == ne;
    let mut cur = if blocks > 0 {
        k.damped(0, qp, vp, ap)
    } else {
        _mm256_setzero_pd()
    };
    for b in 0..blocks {
        let o = 8 * b;
        let bb = k.damped(o + 4, qp, vp, ap);
        let (w, next) = if exact && b == blocks - 1 {
            (k.damped(o + 6, qp, vp, ap), cur)
        } else {
            let next = k.damped(o + 8, qp, vp, ap);
            (_mm256_permute2f128_pd::<0x21>(bb, next), next)
        };
        force_block(
            &ends_of(cur, bb, w),
            lane_order(ihp.add(4 * b)),
            se,
            &mut carry,
            op,
            b,
        );
        cur = next;
    }
    // The rest as the portable code does it, from the carry.
    let node = |i: usize| {
        let r = 2 * i..2 * i + 2;
        let [u, v] = element::predict_node(pred, &q[r.clone()], &qd[r.clone()], &qdd[r]);
        element::damped_node(&u, &v, c)
    };
    force_tail(mesh, se, node, out, 4 * blocks, carry);
}

// The Newmark corrector: from the step's start, the predictions of `Predict` formed again,
// then `u = u~ + cu a`, `v = v~ + cv a` and the midpoint velocity `m = (v_n + v) / 2`,
// rounded as the portable loop rounds them.
struct Correct {
    pred: Predict,
    cu: __m256d,
    cv: __m256d,
}

impl Correct {
    // The 4 DOFs from `o`, with accelerations `a`; stored when `store`, `a` into `qdd` too
    // when `store_a`. Returns the corrected `(u, v, m)`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn run(
        &self,
        o: usize,
        a: __m256d,
        q: *mut f64,
        v: *mut f64,
        qdd: *mut f64,
        store: bool,
        store_a: bool,
    ) -> [__m256d; 3] {
        let v0 = _mm256_loadu_pd(v.add(o));
        let [up, vp] = self.pred.predict(o, q, v, qdd);
        let u1 = _mm256_add_pd(up, _mm256_mul_pd(self.cu, a));
        let v1 = _mm256_add_pd(vp, _mm256_mul_pd(self.cv, a));
        let m1 = _mm256_mul_pd(splat(0.5), _mm256_add_pd(v0, v1));
        if store {
            if store_a {
                _mm256_storeu_pd(qdd.add(o), a);
            }
            _mm256_storeu_pd(q.add(o), u1);
            _mm256_storeu_pd(v.add(o), v1);
        }
        [u1, v1, m1]
    }
}

// `(w, w', w, w')` pairs of 4 elements' ends from the DOF windows of nodes (4 b, 4 b + 1),
// (4 b + 2, 4 b + 3) and (4 b + 3, 4 b + 4): as `ends` loads them.
#[inline(always)]
unsafe fn ends_of(a: __m256d, b: __m256d, w: __m256d) -> [__m256d; 4] {
    let a1 = _mm256_permute2f128_pd::<0x21>(a, b);
    [
        _mm256_unpacklo_pd(a, b),
        _mm256_unpackhi_pd(a, b),
        _mm256_unpacklo_pd(a1, w),
        _mm256_unpackhi_pd(a1, w),
    ]
}

// The corrector and energies from the step's start `(q, qd, qdd)` and the accelerations
// `acc` (all DOFs, the clamped ones zero). Without `FORCES`, `acc` is stored into `qdd`.
// With `FORCES`, `acc` is the end state's `qdd` already, and `qdd`'s free DOFs get the next
// step's forces instead (`force = [ei, scale, c]`, as in `predict_and_force_set_free`): a
// block writes the forces of DOFs whose `qdd` it and the block before have read, so the
// one vector serves both, and the accelerations are neither copied nor written.
// [`super::correct_and_energies`] without `FORCES` (`force` unused), and
// [`super::correct_energies_and_forces`] with it.
// Not `inline(always)`: its closures take the target features of the function they are
// written in, and without them every intrinsic in them is a call.
//
// # Safety
// The CPU must have AVX2 and FMA ([`available`]).
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn corrector<const FORCES: bool>(
    mesh: &Mesh,
    ei: f64,
    rho_a: f64,
    pred: [f64; 3],
    corr: [f64; 2],
    force: [f64; 3],
    acc: &[f64],
    qdd: &mut [f64],
    q: &mut [f64],
    qd: &mut [f64],
    w: &[f64],
) -> ([f64; 2], f64, f64) {
    let ne = mesh.lengths.len();
    let n = 2 * (ne + 1);
    assert!(q.len() == n && qd.len() == n && qdd.len() == n && w.len() == n);
    assert!(acc.len() == n);
    let accp = acc.as_ptr();
    let blocks = ne / 4;
    let (qp, vp, ap) = (q.as_mut_ptr(), qd.as_mut_ptr(), qdd.as_mut_ptr());
    let (hp, ihp, wp) = (mesh.lengths.as_ptr(), mesh.inv_lengths.as_ptr(), w.as_ptr());
    let k = Correct {
        pred: Predict {
            dt: splat(pred[0]),
            k2: splat(pred[1]),
            k3: splat(pred[2]),
            c: _mm256_setzero_pd(),
        },
        cu: splat(corr[0]),
        cv: splat(corr[1]),
    };
    // The next step's predictor, with the damping of its forces.
    let next_pred = Predict {
        c: splat(force[2]),
        ..k.pred
    };
    let se = force[0] * force[1];
    let mut carry = [_mm256_setzero_pd(); 2];
    // The sums of `bending_energy_two` (q, then the midpoint velocity) and of
    // `kinetic_and_dot`, lane for lane as they form them.
    let mut s = [_mm256_setzero_pd(); 4];
    let (mut t, mut d) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    // SAFETY (all accesses below): `o + 4 <= n` wherever DOFs o..o + 4 are touched.
    let acc4 = |o: usize| -> __m256d { _mm256_loadu_pd(accp.add(o)) };
    // A window of 4 DOFs corrected: `(u, v, m)` and, with `FORCES`, the next step's damped
    // prediction of `(u, v, a)`, the values the next force pass would load.
    let window = |o: usize, store: bool| -> [__m256d; 4] {
        let a = acc4(o);
        let [u, v, m] = k.run(o, a, qp, vp, ap, store, !FORCES);
        let dn = if FORCES {
            next_pred.damped_of(u, v, a)
        } else {
            _mm256_setzero_pd()
        };
        [u, v, m, dn]
    };
    // Nodes (4 b, 4 b + 1) are corrected one block ahead, as the far end of the block
    // before, so each block corrects 2 windows, not 3. Only when the last block's far node
    // is the last node (ne a multiple of 4) is there no window ahead: that block forms its
    // far node in a window of nodes (4 b + 3, 4 b + 4) that it does not store.
    let exact = blocks > 0 && 4 * blocks == ne;
    let mut cur = if blocks > 0 {
        window(0, true)
    } else {
        [_mm256_setzero_pd(); 4]
    };
    for b in 0..blocks {
        let o = 8 * b;
        let last = if exact && b == blocks - 1 {
            // Before node 4 b + 3 is stored.
            Some(window(o + 6, false))
        } else {
            None
        };
        let hi = window(o + 4, true);
        let (w, next) = match last {
            Some(w) => (w, cur),
            None => {
                let next = window(o + 8, true);
                let w = [0, 1, 2, 3].map(|j| _mm256_permute2f128_pd::<0x21>(hi[j], next[j]));
                (w, next)
            }
        };
        let ([lu, lv, lm, ld], [hu, hv, hm, hd], [wu, wv, wm, wd]) = (cur, hi, w);
        let (h, ih) = (lane_order(hp.add(4 * b)), lane_order(ihp.add(4 * b)));
        for (j, e) in [ends_of(lu, hu, wu), ends_of(lm, hm, wm)]
            .iter()
            .enumerate()
        {
            add_energy4(h, ih, e, &mut s[2 * j..2 * j + 2]);
        }
        t = _mm256_fmadd_pd(h, mass_form4(h, &ends_of(lv, hv, wv)), t);
        d = _mm256_fmadd_pd(_mm256_loadu_pd(wp.add(o)), lv, d);
        d = _mm256_fmadd_pd(_mm256_loadu_pd(wp.add(o + 4)), hv, d);
        if FORCES {
            // DOFs o..o + 8, whose `qdd` this block and the one before have read.
            force_block(&ends_of(ld, hd, wd), ih, se, &mut carry, ap.add(2), b);
        }
        cur = next;
    }
    // The rest: the portable corrector after what the blocks stored, then the tails of the
    // two sums. `mid` holds the midpoint velocities of DOFs 8 blocks.. (at most 4 nodes).
    let base = 8 * blocks;
    let mut mid = [0.0; 8];
    let done = if blocks == 0 {
        0
    } else if exact {
        base
    } else {
        _mm256_storeu_pd(mid.as_mut_ptr(), cur[2]);
        base + 4
    };
    for i in done..n {
        let a = acc[i];
        let (u, v) = (
            q[i] + pred[0] * qd[i] + pred[1] * qdd[i],
            qd[i] + pred[2] * qdd[i],
        );
        let (u1, v1) = (u + corr[0] * a, v + corr[1] * a);
        mid[i - base] = 0.5 * (qd[i] + v1);
        (q[i], qd[i]) = (u1, v1);
        if !FORCES {
            qdd[i] = a;
        }
    }
    if FORCES {
        // Every `qdd` has been read: the rest of the forces, from the end state.
        let (q, qd) = (&*q, &*qd);
        let node = |i: usize| {
            let r = 2 * i..2 * i + 2;
            let [u, v] = element::predict_node(pred, &q[r.clone()], &qd[r.clone()], &acc[r]);
            element::damped_node(&u, &v, force[2])
        };
        force_tail(mesh, se, node, &mut qdd[2..], 4 * blocks, carry);
    }
    let mut sums = [[sum4(s[0]), sum4(s[1])], [sum4(s[2]), sum4(s[3])]];
    let (mut kin, mut dot) = (sum4(t), sum4(d));
    for e in 4 * blocks..ne {
        let (h, ih) = (mesh.lengths[e], mesh.inv_lengths[e]);
        let m = 2 * e - base;
        for (j, v) in [&q[2 * e..], &mid[m..]].into_iter().enumerate() {
            let (m, u) = element::curvature_mu(ih, &[v[0], v[1], v[2], v[3]]);
            element::add_energy(&mut sums[j], h, m, u);
        }
        kin += h * element::mass_form(h, &[qd[2 * e], qd[2 * e + 1], qd[2 * e + 2], qd[2 * e + 3]]);
    }
    for i in 8 * blocks..n {
        dot += w[i] * qd[i];
    }
    (
        sums.map(|s| element::energy_of(ei, s)),
        rho_a / 1680.0 * kin,
        dot,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    // Every block count and tail length up to 41 elements, on graded meshes, against the
    // portable loops. The sums are reassociated and FMA-contracted, so they agree to a few
    // eps per element of their terms' size, not to the bit.
    #[test]
    fn four_lane_loops_match_the_portable_ones() {
        if !available() {
            eprintln!("no AVX2 and FMA here: nothing to compare");
            return;
        }
        for ne in 1..=41 {
            let mesh = Mesh::graded(0.1, 1.0, ne, 0.3);
            let n = mesh.dofs();
            let f = |a: f64, b: f64| -> Vec<f64> {
                (0..n)
                    .map(|i| (a * i as f64 + b).sin() * (1.0 + 0.5 * (b * i as f64).cos()))
                    .collect()
            };
            let (q, v, w) = (f(0.7, 0.2), f(1.3, 0.5), f(0.9, 1.1));
            let tol = 1e-14 * ne as f64;

            // SAFETY: the CPU has AVX2 and FMA, as checked above.
            let (t, d) = unsafe { kinetic_and_dot(&mesh, 0.2, &v, &w) };
            let (t0, d0) = super::super::kinetic_and_dot_portable(&mesh, 0.2, &v, &w);
            assert!((t - t0).abs() <= tol * t0, "{ne}: kinetic {t} vs {t0}");
            let dot_size: f64 = v.iter().zip(&w).map(|(a, b)| (a * b).abs()).sum();
            assert!((d - d0).abs() <= tol * dot_size, "{ne}: dot {d} vs {d0}");

            // SAFETY: as above.
            let e = unsafe { bending_energy_two(&mesh, 0.045, &q, &v) };
            let e0 = super::super::bending_energy_two_portable(&mesh, 0.045, &q, &v);
            for k in 0..2 {
                assert!(
                    (e[k] - e0[k]).abs() <= tol * e0[k],
                    "{ne}: energy {k}: {} vs {}",
                    e[k],
                    e0[k]
                );
            }

            // The fused predictor and forces against the predictions stored and the
            // portable force pass, to the bit.
            let pred = [1e-3, 0.25e-6, 0.5e-3];
            let mut f1 = vec![f64::NAN; n - 2];
            // SAFETY: as above.
            unsafe {
                predict_and_force_set_free(&mesh, [0.045, -1.5, 0.02], pred, &q, &v, &w, &mut f1)
            };
            let predict = |q: &[f64], v: &[f64], a: &[f64]| -> (Vec<f64>, Vec<f64>) {
                (0..n)
                    .map(|i| {
                        (
                            q[i] + pred[0] * v[i] + pred[1] * a[i],
                            v[i] + pred[2] * a[i],
                        )
                    })
                    .unzip()
            };
            let (q2, v2) = predict(&q, &v, &w);
            let mut f2 = vec![f64::NAN; n - 2];
            super::super::bending_forces::<true, true>(&mesh, 0.045, -1.5, &q2, 0.02, &v2, &mut f2);
            assert_eq!(f1, f2, "{ne}: fused predictor");
            // The portable fused pass, which CPUs without AVX2 run, to the bit.
            let mut f3 = vec![f64::NAN; n - 2];
            super::super::predict_and_force_set_free_portable(
                &mesh,
                [0.045, -1.5, 0.02],
                pred,
                &q,
                &v,
                &w,
                &mut f3,
            );
            assert_eq!(f3, f1, "{ne}: portable predictor");

            // The fused corrector and energies against the predictor, the corrector loop
            // and the energy functions above, to the bit.
            let zero_root = |mut x: Vec<f64>| {
                x[0] = 0.0;
                x[1] = 0.0;
                x
            };
            let (q0, v0, a0) = (
                zero_root(q.clone()),
                zero_root(v.clone()),
                zero_root(f(0.4, 0.3)),
            );
            // All DOFs' accelerations, the clamped first node's zero.
            let acc = zero_root(f(0.6, 0.8));
            let corr = [2.5e-7, 5e-4];
            let (mut a1, mut q1, mut v1) = (a0.clone(), q0.clone(), v0.clone());
            // SAFETY: as above.
            let (e1, k1, d1) = unsafe {
                corrector::<false>(
                    &mesh, 0.045, 0.2, pred, corr, [0.0; 3], &acc, &mut a1, &mut q1, &mut v1, &w,
                )
            };
            let (mut q2, mut v2) = predict(&q0, &v0, &a0);
            let mut a2 = vec![0.0; n];
            for i in 2..n {
                let a = acc[i];
                a2[i] = a;
                q2[i] += corr[0] * a;
                v2[i] += corr[1] * a;
            }
            let mid2: Vec<f64> = v0.iter().zip(&v2).map(|(a, b)| 0.5 * (a + b)).collect();
            assert_eq!((&a1, &q1, &v1), (&a2, &q2, &v2), "{ne}: fused corrector");
            // SAFETY: as above.
            let (e2, (k2, d2)) = unsafe {
                (
                    bending_energy_two(&mesh, 0.045, &q2, &mid2),
                    kinetic_and_dot(&mesh, 0.2, &v2, &w),
                )
            };
            assert_eq!((e1, k1, d1), (e2, k2, d2), "{ne}: fused energies");
            // The portable one: the same states to the bit, the energies to the sums'
            // reassociation.
            let (mut a3, mut q3, mut v3) = (a0.clone(), q0.clone(), v0.clone());
            let (e3, k3, d3) = super::super::correct_and_energies_portable(
                &mesh, 0.045, 0.2, pred, corr, &acc, &mut a3, &mut q3, &mut v3, &w,
            );
            assert_eq!((&a3, &q3, &v3), (&a1, &q1, &v1), "{ne}: portable corrector");
            for (x, y) in [(e3[0], e1[0]), (e3[1], e1[1]), (k3, k1)] {
                assert!((x - y).abs() <= tol * y, "{ne}: portable energy {x} vs {y}");
            }
            let dot_size3: f64 = v3.iter().zip(&w).map(|(a, b)| (a * b).abs()).sum();
            assert!(
                (d3 - d1).abs() <= tol * dot_size3,
                "{ne}: portable dot {d3} vs {d1}"
            );
            // The portable energies are the separate portable passes' to the bit.
            let e4 = super::super::bending_energy_two_portable(&mesh, 0.045, &q2, &mid2);
            let (k4, d4) = super::super::kinetic_and_dot_portable(&mesh, 0.2, &v2, &w);
            assert_eq!((e3, k3, d3), (e4, k4, d4), "{ne}: portable energies");

            // The corrector with the next step's forces over the old `qdd`, from `acc` as
            // the new one: the corrector's states and energies, and the forces of the force
            // pass from the stored end state, to the bit; the portable pass likewise.
            let force = [0.045, -1.5, 0.02];
            let mut want = vec![f64::NAN; n - 2];
            // SAFETY: as above.
            unsafe { predict_and_force_set_free(&mesh, force, pred, &q1, &v1, &a1, &mut want) };
            for portable in [false, true] {
                let (mut f5, mut q5, mut v5) = (a0.clone(), q0.clone(), v0.clone());
                let end5 = if portable {
                    super::super::correct_energies_and_forces_portable(
                        &mesh, 0.045, 0.2, pred, corr, force, &acc, &mut f5, &mut q5, &mut v5, &w,
                    )
                } else {
                    // SAFETY: as above.
                    unsafe {
                        corrector::<true>(
                            &mesh, 0.045, 0.2, pred, corr, force, &acc, &mut f5, &mut q5, &mut v5,
                            &w,
                        )
                    }
                };
                let what = if portable { "portable" } else { "four-lane" };
                assert_eq!((&q5, &v5), (&q1, &v1), "{ne}: {what} corrector with forces");
                assert_eq!(f5[2..], want, "{ne}: {what} next forces");
                let end = if portable { (e3, k3, d3) } else { (e1, k1, d1) };
                assert_eq!(end5, end, "{ne}: {what} energies with forces");
            }

            let mut got = vec![f64::NAN; n - 2];
            // SAFETY: as above.
            unsafe { bending_force_set_free(&mesh, 0.045, -1.5, &q, 0.02, &v, &mut got) };
            let mut want = vec![0.0; n];
            super::super::bending_force_add(&mesh, 0.045, -1.5, &q, 0.02, &v, &mut want);
            assert_eq!(got, want[2..], "{ne}: forces");
        }
    }
}
