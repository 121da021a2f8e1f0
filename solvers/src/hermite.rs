//! Euler-Bernoulli beam elements with Hermite-cubic shape functions.
//!
//! Each node carries two degrees of freedom, the deflection `w` and the slope `w'`, so
//! a mesh of `n` elements has `2 (n + 1)` DOFs, ordered `(w_0, w'_0, w_1, w'_1, ...)`.
//! The element matrices are the exact integrals of the cubic interpolation (consistent
//! mass), which gives frequency errors of O(h^4) and nodally exact static deflections
//! under point loads.

mod element;
mod mesh;
#[cfg(target_arch = "x86_64")]
mod x4;

use element::{
    add_energy, curvature_mu, damped_node, element_force_mu, energy_of, mass_form, predict_node,
};
pub use mesh::Mesh;

/// Hermite-cubic shape functions at local coordinate `xi` in [0, 1] of an element of
/// length `h`, for the element DOFs `(w_a, w'_a, w_b, w'_b)`.
pub fn shape(xi: f64, h: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        h * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        h * (x3 - x2),
    ]
}

/// Consistent element mass matrix, `rho_a h / 420 [...]`.
pub fn element_mass(rho_a: f64, h: f64) -> [[f64; 4]; 4] {
    let c = rho_a * h / 420.0;
    let h2 = h * h;
    [
        [156.0 * c, 22.0 * h * c, 54.0 * c, -13.0 * h * c],
        [22.0 * h * c, 4.0 * h2 * c, 13.0 * h * c, -3.0 * h2 * c],
        [54.0 * c, 13.0 * h * c, 156.0 * c, -22.0 * h * c],
        [-13.0 * h * c, -3.0 * h2 * c, -22.0 * h * c, 4.0 * h2 * c],
    ]
}

/// Element bending stiffness matrix, `EI / h^3 [...]`.
pub fn element_stiffness(ei: f64, h: f64) -> [[f64; 4]; 4] {
    let c = ei / (h * h * h);
    let h2 = h * h;
    [
        [12.0 * c, 6.0 * h * c, -12.0 * c, 6.0 * h * c],
        [6.0 * h * c, 4.0 * h2 * c, -6.0 * h * c, 2.0 * h2 * c],
        [-12.0 * c, -6.0 * h * c, 12.0 * c, -6.0 * h * c],
        [6.0 * h * c, 2.0 * h2 * c, -6.0 * h * c, 4.0 * h2 * c],
    ]
}

/// The global DOF indices and shape-function values that evaluate `w(x)` as `sum N_j q_j`.
/// A point load `f` at `x` has the consistent load vector `f N(x)^T`.
pub fn point_interpolation(mesh: &Mesh, x: f64) -> ([usize; 4], [f64; 4]) {
    let (e, xi) = mesh.locate(x);
    let n = shape(xi, mesh.h(e));
    let d = 2 * e;
    ([d, d + 1, d + 2, d + 3], n)
}

/// End curvatures `(w''(0), w''(h))` of an element from its DOFs `(w_a, w'_a, w_b, w'_b)`.
///
/// Written with the chord slope `(w_b - w_a) / h`, so that for a smooth field the
/// cancellation costs a relative error of order `eps / h`, not the `eps / h^4` that a
/// product with the assembled stiffness matrix costs.
#[inline]
pub fn element_curvatures(h: f64, d: [f64; 4]) -> (f64, f64) {
    let chord = (d[2] - d[0]) / h;
    (
        (6.0 * chord - 4.0 * d[1] - 2.0 * d[3]) / h,
        (-6.0 * chord + 2.0 * d[1] + 4.0 * d[3]) / h,
    )
}

/// Bending energy `1/2 int EI (w'')^2 dx = 1/2 q^T K q` of a nodal vector over the mesh,
/// summed element by element from curvatures (each term non-negative, no cancellation).
pub fn bending_energy(mesh: &Mesh, ei: f64, q: &[f64]) -> f64 {
    // Node by node, each element's near node carried over from the one before: no
    // per-element slicing, and each DOF loaded once.
    let mut nodes = q.chunks_exact(2);
    let Some(first) = nodes.next() else {
        return 0.0;
    };
    let mut prev = [first[0], first[1]];
    let mut s = [0.0; 2];
    for ((cur, &h), &ih) in nodes.zip(&mesh.lengths).zip(&mesh.inv_lengths) {
        let (m, u) = curvature_mu(ih, &[prev[0], prev[1], cur[0], cur[1]]);
        add_energy(&mut s, h, m, u);
        prev = [cur[0], cur[1]];
    }
    energy_of(ei, s)
}

/// The bending energies of two nodal vectors, `[E(x), E(y)]`, in one pass over the elements
/// (the two sums of [`bending_energy`] side by side).
pub fn bending_energy_two(mesh: &Mesh, ei: f64, x: &[f64], y: &[f64]) -> [f64; 2] {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe { x4::bending_energy_two(mesh, ei, x, y) };
    }
    bending_energy_two_portable(mesh, ei, x, y)
}

// [`bending_energy_two`] one element at a time, on any CPU.
fn bending_energy_two_portable(mesh: &Mesh, ei: f64, x: &[f64], y: &[f64]) -> [f64; 2] {
    let mut nodes = x.chunks_exact(2).zip(y.chunks_exact(2));
    let Some((x0, y0)) = nodes.next() else {
        return [0.0; 2];
    };
    let (mut px, mut py) = ([x0[0], x0[1]], [y0[0], y0[1]]);
    let mut s = [[0.0; 2]; 2];
    for (((xn, yn), &h), &ih) in nodes.zip(&mesh.lengths).zip(&mesh.inv_lengths) {
        let (cx, cy) = ([xn[0], xn[1]], [yn[0], yn[1]]);
        let (xm, xu) = curvature_mu(ih, &[px[0], px[1], cx[0], cx[1]]);
        let (ym, yu) = curvature_mu(ih, &[py[0], py[1], cy[0], cy[1]]);
        add_energy(&mut s[0], h, xm, xu);
        add_energy(&mut s[1], h, ym, yu);
        (px, py) = (cx, cy);
    }
    s.map(|s| energy_of(ei, s))
}

/// Element bending force `K_e d` from the end curvatures:
/// `EI [(k_b - k_a)/h, -k_a, -(k_b - k_a)/h, k_b]` (the integral of `B^T EI w''`).
///
/// Equal to the product with the element stiffness in exact arithmetic, but its round-off
/// scales with `EI |w''| / h` instead of `EI |w| / h^3`: a factor N^2 smaller.
#[inline]
pub fn element_bending_force(ei: f64, h: f64, d: [f64; 4]) -> [f64; 4] {
    let (ka, kb) = element_curvatures(h, d);
    let shear = ei * (kb - ka) / h;
    [shear, -ei * ka, -shear, ei * kb]
}

/// The bending forces of two collocation stages in one pass over the elements:
/// `out[2 j + i] += scale K (q + (c + shift_i) qd)` at DOF j, for i = 0, 1.
///
/// Curvatures are linear in the DOFs, so each element forms those of `q` and of `qd` once
/// and combines them per stage; this fuses the stage predictors `q + h c_i qd` with the
/// force product, with the round-off of [`bending_force_add`], and gives the same forces,
/// to the bit, as [`end_pass`] (a resumed run repeats the uninterrupted one).
#[allow(clippy::too_many_arguments)]
pub fn bending_force_pair_add(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    shift: [f64; 2],
    out: &mut [f64],
) {
    bending_force_pair::<false>(mesh, ei, scale, q, c, qd, shift, out);
}

/// [`bending_force_pair_add`] written, not added, into the free DOFs' rows `out_free`
/// (`out_free[2 (j - 1) + i]` at DOF j >= 2; the clamped first node's rows are dropped):
/// the stage forces straight into a step's right-hand side, with no zeroed buffer and no
/// copy, the same numbers.
#[allow(clippy::too_many_arguments)]
pub fn bending_force_pair_set_free(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    shift: [f64; 2],
    out_free: &mut [f64],
) {
    bending_force_pair::<true>(mesh, ei, scale, q, c, qd, shift, out_free);
}

// `SET_FREE`: write into the free DOFs' rows instead of adding into all.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bending_force_pair<const SET_FREE: bool>(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    shift: [f64; 2],
    out: &mut [f64],
) {
    let se = scale * ei;
    // Node by node, as in `bending_force_add`; the far node's share of element e stays in
    // registers for element e + 1.
    let mut nodes = q.chunks_exact(2).zip(qd.chunks_exact(2));
    let Some((q0, v0)) = nodes.next() else {
        return;
    };
    let (mut pq, mut pv) = ([q0[0], q0[1]], [v0[0], v0[1]]);
    let mut carry = [0.0; 4];
    let mut ihs = mesh.inv_lengths.iter();
    if SET_FREE {
        // The first element's far end starts the carry; its near end would be the first
        // node's rows.
        let (Some((qn, vn)), Some(&ih)) = (nodes.next(), ihs.next()) else {
            return;
        };
        let (cq, cv) = ([qn[0], qn[1]], [vn[0], vn[1]]);
        let kq = curvature_mu(ih, &[pq[0], pq[1], cq[0], cq[1]]);
        let kv = curvature_mu(ih, &[pv[0], pv[1], cv[0], cv[1]]);
        let f = stage_forces(se, ih, kq, kv, c, shift);
        carry = [f[0][2], f[1][2], f[0][3], f[1][3]];
        (pq, pv) = (cq, cv);
    }
    let mut outs = out.chunks_exact_mut(4);
    for (((qn, vn), &ih), o) in nodes.zip(ihs).zip(&mut outs) {
        let (cq, cv) = ([qn[0], qn[1]], [vn[0], vn[1]]);
        let kq = curvature_mu(ih, &[pq[0], pq[1], cq[0], cq[1]]);
        let kv = curvature_mu(ih, &[pv[0], pv[1], cv[0], cv[1]]);
        let f = stage_forces(se, ih, kq, kv, c, shift);
        let sums = [
            f[0][0] + carry[0],
            f[1][0] + carry[1],
            f[0][1] + carry[2],
            f[1][1] + carry[3],
        ];
        for (o, x) in o.iter_mut().zip(sums) {
            if SET_FREE {
                *o = x;
            } else {
                *o += x;
            }
        }
        carry = [f[0][2], f[1][2], f[0][3], f[1][3]];
        (pq, pv) = (cq, cv);
    }
    if let Some(o) = outs.next() {
        for (o, c) in o.iter_mut().zip(carry) {
            if SET_FREE {
                *o = c;
            } else {
                *o += c;
            }
        }
    }
}

/// The bending energies of two DOF vectors `v + coef_i0 a_0 + coef_i1 a_1`, i = 0, 1, in one
/// pass, with `a` interleaved (`a[2 j + k]` is DOF j of `a_k`). Used for the dissipation at
/// both collocation stages, whose velocities are formed on the fly.
pub fn bending_energy_pair(
    mesh: &Mesh,
    ei: f64,
    v: &[f64],
    a: &[f64],
    coef: [[f64; 2]; 2],
) -> [f64; 2] {
    bending_energy_pair_of(mesh, ei, v.chunks_exact(2).zip(a.chunks_exact(4)), coef)
}

/// [`bending_energy_pair`] with the free DOFs' interleaved accelerations `a_free` (`4 (j - 1)
/// + 2 d + i`: node j's DOF d at stage i), the clamped first node's being zero: the numbers
/// of [`bending_energy_pair`] with those zeros in front, to the bit, without the copy.
pub fn bending_energy_pair_free(
    mesh: &Mesh,
    ei: f64,
    v: &[f64],
    a_free: &[f64],
    coef: [[f64; 2]; 2],
) -> [f64; 2] {
    let a = std::iter::once(&[0.0; 4][..]).chain(a_free.chunks_exact(4));
    bending_energy_pair_of(mesh, ei, v.chunks_exact(2).zip(a), coef)
}

// `bending_energy_pair` over the nodes' `(v, a)`.
#[inline(always)]
fn bending_energy_pair_of<'a>(
    mesh: &Mesh,
    ei: f64,
    mut nodes: impl Iterator<Item = (&'a [f64], &'a [f64])>,
    coef: [[f64; 2]; 2],
) -> [f64; 2] {
    // The stage velocities are formed once per node, and each element's near node is
    // carried over from the one before (as in `bending_energy`).
    let Some((v0, a0)) = nodes.next() else {
        return [0.0; 2];
    };
    let mut prev = stage_nodes(v0, a0, coef);
    let mut s = [[0.0; 2]; 2];
    for (((vn, an), &h), &ih) in nodes.zip(&mesh.lengths).zip(&mesh.inv_lengths) {
        let cur = stage_nodes(vn, an, coef);
        for st in 0..2 {
            let d = [prev[st][0], prev[st][1], cur[st][0], cur[st][1]];
            let (m, u) = curvature_mu(ih, &d);
            add_energy(&mut s[st], h, m, u);
        }
        prev = cur;
    }
    s.map(|s| energy_of(ei, s))
}

/// The coefficients of [`end_pass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndPass {
    /// Bending stiffness `EI` and mass per unit length `rho A`.
    pub ei: f64,
    pub rho_a: f64,
    /// The stage forces are `scale K (q + (c + shift_i) v)`.
    pub scale: f64,
    pub c: f64,
    pub shift: [f64; 2],
    /// The stage-1 velocity is `v + coef_0 a_0 + coef_1 a_1`.
    pub coef: [f64; 2],
}

/// The sums of [`end_pass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndSums {
    /// Bending energies `E(u) = 1/2 u^T K u` of `q`, of `v` and of the stage-1 velocity.
    pub bending: [f64; 3],
    /// `1/2 v^T M v` with the consistent element masses alone (no lumped masses).
    pub kinetic: f64,
    /// `w . v`.
    pub dot: f64,
}

/// Everything a stiffly accurate two-stage collocation step needs of the beam after its
/// solve, for the end state `(q, v)` and the step's stage accelerations `a`:
/// - the sums of [`EndSums`]: the strain energy, the bending energies of both stage
///   velocities (stage 2's is `v`, stage 1's is `v + d`, `d = coef_0 a_0 + coef_1 a_1`), the
///   kinetic energy of the element masses and the product `w . v`;
/// - `out2[2 j + i] = scale K (q + (c + shift_i) v)` at DOF j, the next step's stage forces,
///   as [`bending_force_pair_add`] adds them.
///
/// `a` is interleaved as in [`bending_energy_pair`] but starts at the second node: the first
/// is clamped, so its accelerations are zero. Curvatures are linear in the DOFs, so each
/// element forms those of `q`, `v` and `d` once: three pairs where the separate passes for
/// the strain energy, the stage dissipations and the next stage forces formed five. The
/// kinetic energy and the product follow in a short loop over `v` and `w`
/// ([`kinetic_and_dot`]), from the element masses instead of the assembled mass band.
pub fn end_pass(
    mesh: &Mesh,
    k: &EndPass,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    w: &[f64],
    out2: &mut [f64],
) -> EndSums {
    debug_assert_eq!(a.len() + 4, 2 * q.len());
    debug_assert_eq!(w.len(), v.len());
    let (se, c, shift, coef) = (k.scale * k.ei, k.c, k.shift, k.coef);
    let mut nodes = q.chunks_exact(2).zip(v.chunks_exact(2));
    let mut outs = out2.chunks_exact_mut(4);
    let Some((q0, v0)) = nodes.next() else {
        return EndSums {
            bending: [0.0; 3],
            kinetic: 0.0,
            dot: 0.0,
        };
    };
    let (mut pq, mut pv, mut pd) = ([q0[0], q0[1]], [v0[0], v0[1]], [0.0; 2]);
    let mut carry = [0.0; 4];
    let mut s = [[0.0; 2]; 3];
    let elements = nodes
        .zip(a.chunks_exact(4))
        .zip(mesh.lengths.iter().zip(&mesh.inv_lengths));
    for ((((qn, vn), an), (&h, &ih)), o) in elements.zip(&mut outs) {
        let (cq, cv) = ([qn[0], qn[1]], [vn[0], vn[1]]);
        let cd = [
            coef[0] * an[0] + coef[1] * an[1],
            coef[0] * an[2] + coef[1] * an[3],
        ];
        let (qm, qu) = curvature_mu(ih, &[pq[0], pq[1], cq[0], cq[1]]);
        let (vm, vu) = curvature_mu(ih, &[pv[0], pv[1], cv[0], cv[1]]);
        let (dm, du) = curvature_mu(ih, &[pd[0], pd[1], cd[0], cd[1]]);
        add_energy(&mut s[0], h, qm, qu);
        add_energy(&mut s[1], h, vm, vu);
        add_energy(&mut s[2], h, vm + dm, vu + du);
        let f = stage_forces(se, ih, (qm, qu), (vm, vu), c, shift);
        o[0] = f[0][0] + carry[0];
        o[1] = f[1][0] + carry[1];
        o[2] = f[0][1] + carry[2];
        o[3] = f[1][1] + carry[3];
        carry = [f[0][2], f[1][2], f[0][3], f[1][3]];
        (pq, pv, pd) = (cq, cv, cd);
    }
    if let Some(o) = outs.next() {
        o.copy_from_slice(&carry);
    }
    // The kinetic energy and the product in a loop of their own: in the one above they
    // made it run out of registers (161 instructions an element instead of 98, callgrind).
    let (kinetic, dot) = kinetic_and_dot(mesh, k.rho_a, v, w);
    EndSums {
        bending: s.map(|s| energy_of(k.ei, s)),
        kinetic,
        dot,
    }
}

/// `1/2 v^T M v` with the consistent element masses (no lumped masses), and `w . v`, in one
/// pass over the elements.
pub fn kinetic_and_dot(mesh: &Mesh, rho_a: f64, v: &[f64], w: &[f64]) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe { x4::kinetic_and_dot(mesh, rho_a, v, w) };
    }
    kinetic_and_dot_portable(mesh, rho_a, v, w)
}

// [`kinetic_and_dot`] one element at a time, on any CPU.
fn kinetic_and_dot_portable(mesh: &Mesh, rho_a: f64, v: &[f64], w: &[f64]) -> (f64, f64) {
    let mut nodes = v.chunks_exact(2).zip(w.chunks_exact(2));
    let Some((v0, w0)) = nodes.next() else {
        return (0.0, 0.0);
    };
    let mut pv = [v0[0], v0[1]];
    let (mut t, mut dot) = (0.0, [w0[0] * v0[0], w0[1] * v0[1]]);
    for ((vn, wn), &h) in nodes.zip(&mesh.lengths) {
        let cv = [vn[0], vn[1]];
        t += h * mass_form(h, &[pv[0], pv[1], cv[0], cv[1]]);
        dot[0] += wn[0] * cv[0];
        dot[1] += wn[1] * cv[1];
        pv = cv;
    }
    (rho_a / 1680.0 * t, dot[0] + dot[1])
}

// A node's `(w, w')` of `v + coef_i0 a_0 + coef_i1 a_1` for both stages i, from its 2 DOFs
// of `v` and 4 interleaved entries of `a`. A function, not a closure: LLVM left the
// closure as a call per node.
#[inline(always)]
fn stage_nodes(vn: &[f64], an: &[f64], coef: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let vn: &[f64; 2] = vn.try_into().expect("2 node DOFs");
    let an: &[f64; 4] = an.try_into().expect("4 interleaved entries");
    coef.map(|c| {
        [
            vn[0] + c[0] * an[0] + c[1] * an[1],
            vn[1] + c[0] * an[2] + c[1] * an[3],
        ]
    })
}

/// `out += scale * K (q + c qd)`, assembled element by element from curvatures.
pub fn bending_force_add(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    out: &mut [f64],
) {
    bending_forces::<false, false>(mesh, ei, scale, q, c, qd, out);
}

/// `out[j - 2] = scale (K (q + c qd))_j` for the DOFs `j >= 2` of all but the first node,
/// which is clamped: the forces go straight into a step's right-hand side, with no zeroed
/// buffer and no copy. The same sums as [`bending_force_add`], to the bit, also in the
/// four-lane copy used where the CPU has AVX2.
pub fn bending_force_set_free(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    out: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe { x4::bending_force_set_free(mesh, ei, scale, q, c, qd, out) };
    }
    bending_forces::<true, true>(mesh, ei, scale, q, c, qd, out);
}

/// The Newmark predictor of the free DOFs followed by [`bending_force_set_free`] at the
/// predicted state, in one pass where the CPU has AVX2: `out` gets the forces
/// (`force = [ei, scale, c]`) at the predictions `(q + dt qd) + k2 qdd` and `qd + k3 qdd`
/// (`pred = [dt, k2, k3]`, as [`crate::newmark::NewmarkParams::predict`] forms and rounds
/// them). The predictions are not stored: [`correct_and_energies`] forms them again from the
/// same state, to the bit, which costs a few operations a DOF where storing them and reading
/// them back cost four vectors' traffic. The forces are those of the two passes to the bit.
pub fn predict_and_force_set_free(
    mesh: &Mesh,
    force: [f64; 3],
    pred: [f64; 3],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe { x4::predict_and_force_set_free(mesh, force, pred, q, qd, qdd, out) };
    }
    predict_and_force_set_free_portable(mesh, force, pred, q, qd, qdd, out)
}

// [`predict_and_force_set_free`] one element at a time, on any CPU.
fn predict_and_force_set_free_portable(
    mesh: &Mesh,
    force: [f64; 3],
    pred: [f64; 3],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) {
    let [ei, scale, c] = force;
    let nodes = q
        .chunks_exact(2)
        .zip(qd.chunks_exact(2))
        .zip(qdd.chunks_exact(2))
        .map(|((u, v), a)| {
            let p = predict_node(pred, u, v, a);
            damped_node(&p[0], &p[1], c)
        });
    bending_forces_of::<true, true>(mesh, scale * ei, nodes, out);
}

/// The end of a Newmark step after its solve, in one pass where the CPU has AVX2: from the
/// step's start `(q, qd, qdd)`, the predictions of [`predict_and_force_set_free`] formed again
/// and corrected, `q = q~ + cu a`, `qd = qd~ + cv a`, `qdd = a` with `a = acc[i]` (all DOFs:
/// the clamped first node's accelerations are zero, as its states are), and the
/// energies of the end state: [`bending_energy_two`] of `(q, qd_mid)` and [`kinetic_and_dot`]
/// of `(qd, w)`, where `qd_mid = (qd_n + qd) / 2` is the midpoint velocity. The midpoint is
/// formed in registers, never stored. The states are those of the portable code to the bit;
/// the energies are the four-lane sums, which differ from the portable ones in the last bits.
#[allow(clippy::too_many_arguments)]
pub fn correct_and_energies(
    mesh: &Mesh,
    ei: f64,
    rho_a: f64,
    pred: [f64; 3],
    corr: [f64; 2],
    acc: &[f64],
    qdd: &mut [f64],
    q: &mut [f64],
    qd: &mut [f64],
    w: &[f64],
) -> ([f64; 2], f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe {
            x4::corrector::<false>(mesh, ei, rho_a, pred, corr, [0.0; 3], acc, qdd, q, qd, w)
        };
    }
    correct_and_energies_portable(mesh, ei, rho_a, pred, corr, acc, qdd, q, qd, w)
}

/// [`correct_and_energies`] followed by the next step's [`predict_and_force_set_free`] at the
/// corrected state, in one pass where the CPU has AVX2. `acc` is the end state's `qdd`
/// already (a buffer that trades places with `qdd`, so the accelerations are not copied),
/// and `qdd_forces` holds the step's start `qdd` on entry and, in its free DOFs `2..`, the
/// next step's forces (`force = [ei, scale, c]`) on return. The end state is read once for
/// both, where the two passes read it twice; the forces are those of
/// [`predict_and_force_set_free`] from the stored end state, to the bit, so that a step
/// whose forces came from here and one that formed them itself (the first, or one resumed
/// from a checkpoint) agree exactly.
#[allow(clippy::too_many_arguments)]
pub fn correct_energies_and_forces(
    mesh: &Mesh,
    ei: f64,
    rho_a: f64,
    pred: [f64; 3],
    corr: [f64; 2],
    force: [f64; 3],
    acc: &[f64],
    qdd_forces: &mut [f64],
    q: &mut [f64],
    qd: &mut [f64],
    w: &[f64],
) -> ([f64; 2], f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if x4::available() {
        // SAFETY: the CPU has AVX2 and FMA, as just checked.
        return unsafe {
            x4::corrector::<true>(
                mesh, ei, rho_a, pred, corr, force, acc, qdd_forces, q, qd, w,
            )
        };
    }
    correct_energies_and_forces_portable(
        mesh, ei, rho_a, pred, corr, force, acc, qdd_forces, q, qd, w,
    )
}

// [`correct_energies_and_forces`] on any CPU: the two portable passes.
#[allow(clippy::too_many_arguments)]
fn correct_energies_and_forces_portable(
    mesh: &Mesh,
    ei: f64,
    rho_a: f64,
    pred: [f64; 3],
    corr: [f64; 2],
    force: [f64; 3],
    acc: &[f64],
    qdd_forces: &mut [f64],
    q: &mut [f64],
    qd: &mut [f64],
    w: &[f64],
) -> ([f64; 2], f64, f64) {
    let end = correct_and_energies_portable(mesh, ei, rho_a, pred, corr, acc, qdd_forces, q, qd, w);
    predict_and_force_set_free_portable(mesh, force, pred, q, qd, acc, &mut qdd_forces[2..]);
    end
}

// [`correct_and_energies`] one element at a time, on any CPU: the sums of
// `bending_energy_two_portable` and `kinetic_and_dot_portable`, in their order.
#[allow(clippy::too_many_arguments)]
fn correct_and_energies_portable(
    mesh: &Mesh,
    ei: f64,
    rho_a: f64,
    pred: [f64; 3],
    corr: [f64; 2],
    acc: &[f64],
    qdd: &mut [f64],
    q: &mut [f64],
    qd: &mut [f64],
    w: &[f64],
) -> ([f64; 2], f64, f64) {
    let accs = acc.chunks_exact(2);
    let nodes = q
        .chunks_exact_mut(2)
        .zip(qd.chunks_exact_mut(2))
        .zip(qdd.chunks_exact_mut(2))
        .zip(accs)
        .zip(w.chunks_exact(2));
    let mut s = [[0.0; 2]; 2];
    let (mut t, mut dot) = (0.0, [0.0; 2]);
    // (q, qd, qd_mid) of the node before.
    let mut prev: Option<[[f64; 2]; 3]> = None;
    let mut lengths = mesh.lengths.iter().zip(&mesh.inv_lengths);
    for ((((u, v), a), x), wn) in nodes {
        let [up, vp] = predict_node(pred, u, v, a);
        let mut cur = [[0.0; 2]; 3];
        for k in 0..2 {
            let (u1, v1) = (up[k] + corr[0] * x[k], vp[k] + corr[1] * x[k]);
            cur[2][k] = 0.5 * (v[k] + v1);
            (u[k], v[k], a[k]) = (u1, v1, x[k]);
            (cur[0][k], cur[1][k]) = (u1, v1);
        }
        dot[0] += wn[0] * cur[1][0];
        dot[1] += wn[1] * cur[1][1];
        if let Some([pu, pv, pm]) = prev {
            let (&h, &ih) = lengths
                .next()
                .expect("an element for each node after the first");
            let ends = |p: [f64; 2], c: [f64; 2]| [p[0], p[1], c[0], c[1]];
            let (m, uu) = curvature_mu(ih, &ends(pu, cur[0]));
            add_energy(&mut s[0], h, m, uu);
            let (m, uu) = curvature_mu(ih, &ends(pm, cur[2]));
            add_energy(&mut s[1], h, m, uu);
            t += h * mass_form(h, &ends(pv, cur[1]));
        }
        prev = Some(cur);
    }
    (
        s.map(|s| energy_of(ei, s)),
        rho_a / 1680.0 * t,
        dot[0] + dot[1],
    )
}

// `SET`: write the nodes' forces instead of adding them. `FREE`: `out` starts at the second
// node, and the first node's rows are dropped.
#[inline(always)]
fn bending_forces<const SET: bool, const FREE: bool>(
    mesh: &Mesh,
    ei: f64,
    scale: f64,
    q: &[f64],
    c: f64,
    qd: &[f64],
    out: &mut [f64],
) {
    let nodes = q
        .chunks_exact(2)
        .zip(qd.chunks_exact(2))
        .map(|(q, v)| damped_node(q, v, c));
    bending_forces_of::<SET, FREE>(mesh, scale * ei, nodes, out);
}

// `bending_forces` of the damped nodes `nodes` (`q + c qd`, node by node), `se = scale EI`.
#[inline(always)]
fn bending_forces_of<const SET: bool, const FREE: bool>(
    mesh: &Mesh,
    se: f64,
    mut nodes: impl Iterator<Item = [f64; 2]>,
    out: &mut [f64],
) {
    // Each node gets the far end of element e - 1 and the near end of element e. Carrying
    // the far end in registers, instead of adding it into `out` and reading it back for
    // the next element, keeps a store-to-load round trip per element off the loop's chain.
    // The loop runs over nodes, each loaded once, with no per-element slicing.
    let mut ihs = mesh.inv_lengths.iter();
    let Some(mut pd) = nodes.next() else {
        return;
    };
    let mut carry = [0.0; 2];
    if FREE {
        // The first element's far end starts the carry; its near end would be the first
        // node's rows.
        let (Some(cd), Some(&ih)) = (nodes.next(), ihs.next()) else {
            return;
        };
        let (m, u) = curvature_mu(ih, &[pd[0], pd[1], cd[0], cd[1]]);
        let f = element_force_mu(se, 2.0 * se * ih, m, u);
        carry = [f[2], f[3]];
        pd = cd;
    }
    let mut outs = out.chunks_exact_mut(2);
    for ((cd, &ih), o) in nodes.zip(ihs).zip(&mut outs) {
        let (m, u) = curvature_mu(ih, &[pd[0], pd[1], cd[0], cd[1]]);
        let f = element_force_mu(se, 2.0 * se * ih, m, u);
        if SET {
            o[0] = f[0] + carry[0];
            o[1] = f[1] + carry[1];
        } else {
            o[0] += f[0] + carry[0];
            o[1] += f[1] + carry[1];
        }
        carry = [f[2], f[3]];
        pd = cd;
    }
    if let Some(o) = outs.next() {
        if SET {
            o.copy_from_slice(&carry);
        } else {
            o[0] += carry[0];
            o[1] += carry[1];
        }
    }
}

// Both stages' element forces at `q + (c + shift_i) qd`, from the curvatures `kq` of `q` and
// `kv` of `qd`: one expression for `bending_force_pair_add` and `end_pass`, so that
// the two agree to the bit.
#[inline(always)]
fn stage_forces(
    se: f64,
    ih: f64,
    kq: (f64, f64),
    kv: (f64, f64),
    c: f64,
    shift: [f64; 2],
) -> [[f64; 4]; 2] {
    let (km, ku) = (kq.0 + c * kv.0, kq.1 + c * kv.1);
    let s2 = 2.0 * se * ih;
    shift.map(|sh| element_force_mu(se, s2, km + sh * kv.0, ku + sh * kv.1))
}

#[cfg(test)]
mod tests;
