//! The FE model's matrices over `X = (theta, q_free)` and the pencils built from them,
//! for the modal analyses: the stiffness factor `C` (`K = C^T C`), the assembled closed-loop
//! pencil ([`pencil_triplets`]), the energy-coordinate pencils ([`energy_pencil`]) whose
//! entries scale as `N^2` rather than `N^4`, and their orderings into a band and a border
//! ([`Layout`]) for the pivoted band LU of `slewlab_solvers::gband`.

use crate::control::LinearLaw;
use crate::plant::{Plant, FIRST_FREE};
use nalgebra::DMatrix;

/// A sparse matrix as `(row, col, value)` entries; duplicates add up.
pub type Triplets = Vec<(usize, usize, f64)>;

pub(super) fn dense(n: usize, t: &[(usize, usize, f64)]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(n, n);
    for &(i, j, v) in t {
        m[(i, j)] += v;
    }
    m
}

/// Mass, damping and stiffness over `X = (theta, q_free)`, as sparse entries (both
/// triangles).
#[derive(Debug, Clone)]
pub struct FeMatrices {
    pub m: Triplets,
    pub c: Triplets,
    pub k: Triplets,
    pub ir: f64,
    n: usize,
}

impl FeMatrices {
    pub fn new(plant: &Plant) -> Self {
        // With several beams the other roots are left out: X holds every beam's free DOFs.
        let n = 2 * plant.elements() + 1;
        let x = |d: usize| 1 + plant.compact(d).expect("a free DOF");
        let (mut m, mut c, mut k) = (Vec::new(), Vec::new(), Vec::new());
        let am = plant.damp_mass();
        let both = |t: &mut Triplets, i: usize, j: usize, v: f64| {
            t.push((i, j, v));
            if i != j {
                t.push((j, i, v));
            }
        };
        for (i, j, v) in plant.mass.upper_entries() {
            if !plant.is_clamped(i) && !plant.is_clamped(j) {
                let bk = plant.damp_stiff_at(i);
                both(&mut m, x(i), x(j), v);
                both(&mut c, x(i), x(j), am * v);
                let kv = plant.stiffness.get(i, j);
                both(&mut k, x(i), x(j), kv);
                both(&mut c, x(i), x(j), bk * kv);
            }
        }
        for d in (FIRST_FREE..plant.dofs()).filter(|&d| !plant.is_clamped(d)) {
            both(&mut m, 0, x(d), plant.m_r[d]);
            both(&mut c, 0, x(d), am * plant.m_r[d]);
        }
        m.push((0, 0, plant.params.ir + plant.i_beam));
        // Rayleigh alpha acts on the beam's absolute velocity, not on the hub.
        c.push((0, 0, am * plant.i_beam));
        Self {
            m,
            c,
            k,
            ir: plant.params.ir,
            n,
        }
    }

    /// The dense mass matrix.
    pub fn mass(&self) -> DMatrix<f64> {
        dense(self.n, &self.m)
    }

    /// The number of coordinates `X`.
    pub fn n(&self) -> usize {
        self.n
    }
}

/// The factor `C` of the stiffness, `K = C^T C`, over `X = (theta, q_free)` (or over
/// `q_free` alone when `with_hub` is false): per element, the end curvatures weighted by
/// the Cholesky factor of `(EI h / 3) [[1, 1/2], [1/2, 1]]`, whose quadratic form is the
/// element's bending energy `(EI/2) int w''^2`. Two rows an element; sparse entries (no
/// duplicates), with the row and column counts.
pub fn stiffness_factor_entries(plant: &Plant, with_hub: bool) -> (usize, usize, Triplets) {
    let off = usize::from(with_hub);
    let elements = plant.elements();
    let mut c = Vec::with_capacity(8 * elements);
    // Element rows run over the beams in turn, as the compact columns do.
    let mut row = 0;
    for b in plant.parts() {
        let mesh = b.mesh;
        for e in 0..mesh.elements {
            let h = mesh.h(e);
            let ka = [-6.0 / (h * h), -4.0 / h, 6.0 / (h * h), -2.0 / h];
            let kb = [6.0 / (h * h), 2.0 / h, -6.0 / (h * h), 4.0 / h];
            let s = (b.params.ei * h / 3.0).sqrt();
            let r0 = [s, 0.5 * s];
            let r1 = [0.0, 0.5 * 3f64.sqrt() * s];
            for j in 0..4 {
                let Some(col) = plant.compact(b.offset + 2 * e + j) else {
                    continue;
                };
                let col = off + col;
                c.push((row, col, r0[0] * ka[j] + r0[1] * kb[j]));
                c.push((row + 1, col, r1[0] * ka[j] + r1[1] * kb[j]));
            }
            row += 2;
        }
    }
    (2 * elements, 2 * elements + off, c)
}

/// The Kelvin-Voigt time `eta + beta_R` of each row of [`stiffness_factor_entries`]: its
/// element's beam's.
fn factor_row_damping(plant: &Plant) -> Vec<f64> {
    plant
        .parts()
        .flat_map(|b| std::iter::repeat_n(b.damp_stiff(), 2 * b.mesh.elements))
        .collect()
}

/// [`stiffness_factor_entries`] as a dense matrix.
pub fn stiffness_factor(plant: &Plant, with_hub: bool) -> DMatrix<f64> {
    let (r, n, t) = stiffness_factor_entries(plant, with_hub);
    let mut c = DMatrix::zeros(r, n);
    for (i, j, v) in t {
        c[(i, j)] += v;
    }
    c
}

/// How the law's `T` is formed in the FE closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopT {
    /// `T = tau - I_r thetaddot`, as consistent reaction recovery gives it.
    Reaction,
    /// The ablation: `T = t . (q + bk qdot)` on the first free node, with the coefficients
    /// of [`Plant::derivative_torque_coefficients`] and `bk`.
    ShapeDerivatives([f64; 2], f64),
}

/// The closed-loop pencil `(A, E)` of a linear law (see the module docs), dense.
pub fn closed_loop_pencil(fe: &FeMatrices, law: &LinearLaw) -> (DMatrix<f64>, DMatrix<f64>) {
    closed_loop_pencil_with(fe, law, LoopT::Reaction)
}

/// [`closed_loop_pencil`] with a choice of `T`.
pub fn closed_loop_pencil_with(
    fe: &FeMatrices,
    law: &LinearLaw,
    loop_t: LoopT,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (a, e, dim) = pencil_triplets(fe, law, loop_t);
    (dense(dim, &a), dense(dim, &e))
}

/// The pencil as sparse entries, and its dimension.
pub fn pencil_triplets(
    fe: &FeMatrices,
    law: &LinearLaw,
    loop_t: LoopT,
) -> (Triplets, Triplets, usize) {
    let n = fe.n();
    let ns = law.n_states();
    let dim = 2 * n + ns;
    let (mut a, mut e) = (Vec::new(), Vec::new());
    for i in 0..n {
        e.push((i, i, 1.0));
        a.push((i, n + i, 1.0));
    }
    for &(i, j, v) in &fe.m {
        e.push((n + i, n + j, v));
    }
    for &(i, j, v) in &fe.k {
        a.push((n + i, j, -v));
    }
    for &(i, j, v) in &fe.c {
        a.push((n + i, n + j, -v));
    }
    // How T enters: T = tau - I_r thetaddot (reaction recovery), or T = t . (q + bk qdot)
    // on the first free node (the shape-derivative ablation), which feeds back no
    // acceleration.
    let (d_t, b_t): (f64, Vec<f64>) = match loop_t {
        LoopT::Reaction => (law.d_t, law.b_t.clone()),
        LoopT::ShapeDerivatives(..) => (0.0, vec![0.0; ns]),
    };
    let g = 1.0 / (1.0 - d_t);
    // Hub row: tau moved to the left with its acceleration term.
    e.push((n, n, d_t * fe.ir * g));
    a.push((n, 0, law.d_theta * g));
    a.push((n, n, law.d_rate * g));
    for j in 0..ns {
        a.push((n, 2 * n + j, law.c[j] * g));
    }
    // Controller rows: xi' = A xi + b_theta theta + b_rate thetadot + b_T T,
    // T = (d_theta theta + d_rate thetadot + c.xi - I_r thetaddot) g.
    for i in 0..ns {
        let r = 2 * n + i;
        e.push((r, r, 1.0));
        e.push((r, n, b_t[i] * fe.ir * g));
        for j in 0..ns {
            a.push((r, 2 * n + j, law.a[i * ns + j] + b_t[i] * law.c[j] * g));
        }
        a.push((r, 0, law.b_theta[i] + b_t[i] * law.d_theta * g));
        a.push((r, n, law.b_rate[i] + b_t[i] * law.d_rate * g));
    }
    if let LoopT::ShapeDerivatives(tc, bk) = loop_t {
        let rows = std::iter::once((n, law.d_t)).chain((0..ns).map(|i| (2 * n + i, law.b_t[i])));
        for (row, gain) in rows {
            for j in 0..2 {
                a.push((row, 1 + j, gain * tc[j]));
                a.push((row, n + 1 + j, gain * tc[j] * bk));
            }
        }
    }
    (a, e, dim)
}

/// The band ordering of the assembled pencil ([`pencil_triplets`], `z = (X, Xdot, xi)`):
/// each node's free displacements then velocities, node after node; the hub's angle and
/// rate and the law's states form the border.
pub(super) fn assembled_layout(n: usize, ns: usize) -> Layout {
    let mut band = Vec::with_capacity(2 * n);
    for node in 0..(n - 1) / 2 {
        let q = 1 + 2 * node;
        band.extend([q, q + 1, n + q, n + q + 1]);
    }
    let mut border = vec![0, n];
    border.extend(2 * n..2 * n + ns);
    Layout { band, border }
}

/// The problem an energy-coordinate pencil ([`energy_pencil`]) describes.
#[derive(Debug, Clone, Copy)]
pub enum PencilKind<'a> {
    /// The closed loop of a law with the plant's damping and the reaction-recovery `T`:
    /// unknowns `(theta, kappa, Xdot, sigma, xi)`.
    ClosedLoop(&'a LinearLaw),
    /// The free hub, undamped and uncontrolled, as `K X = lambda M X` with `K = C^T C`
    /// kept factored: unknowns `(X, y)`, `C^T y = lambda M X`, `0 = C X - y`. Its
    /// eigenvalues are `lambda = omega^2`, one a mode, the rigid rotation's 0 among them.
    FreeHub,
    /// The clamped hub (cantilever), the same over `(q, y)`.
    Clamped,
}

/// A pencil `A z = s E z` as sparse entries, with its band layout.
#[derive(Debug, Clone)]
pub struct Pencil {
    pub a: Triplets,
    pub e: Triplets,
    pub dim: usize,
    /// How many eigenvalues are finite (the algebraic `sigma` rows add infinite ones).
    pub finite: usize,
    /// Where the velocities `Xdot` (closed loop) or the displacements `X` (the undamped
    /// kinds) start in `z`, and how many there are.
    pub motion: (usize, usize),
    /// The band ordering for [`PivotedBordered`], element after element (half bandwidth 7
    /// or less); the hub's unknowns and the law's states form the border.
    pub layout: Layout,
}

/// An ordering of a pencil's unknowns into a band and a border ([`PivotedBordered`]).
#[derive(Debug, Clone, Default)]
pub struct Layout {
    pub band: Vec<usize>,
    pub border: Vec<usize>,
}

/// The pencil in energy coordinates: the unknowns hold `kappa = C X`, the weighted
/// curvatures ([`stiffness_factor_entries`]), and the algebraic `sigma = kappa + bk C Xdot`,
/// the Kelvin-Voigt stress, so that `K = C^T C` and `bk K` are never formed:
///
/// ```text
/// theta' = Xdot_0,  kappa' = C Xdot,  M Xdot' = -C^T sigma - alpha_R M_beam Xdot + e_0 tau,
/// 0 = sigma - kappa - bk C Xdot
/// ```
///
/// The entries then scale as `N^2` instead of `N^4`, and so does the round-off in the
/// slow eigenvalues. With a law, `tau` closes the loop as in [`pencil_triplets`]; see
/// [`PencilKind`] for the open-loop variants.
pub fn energy_pencil(plant: &Plant, kind: PencilKind) -> Pencil {
    let law = match kind {
        PencilKind::ClosedLoop(law) => law,
        PencilKind::FreeHub => return undamped_pencil(plant, false),
        PencilKind::Clamped => return undamped_pencil(plant, true),
    };
    let fe = FeMatrices::new(plant);
    let (r, n, ct) = stiffness_factor_entries(plant, true);
    let ns = law.n_states();
    let (ok, ov, os) = (1, 1 + r, 1 + r + n);
    let ox = os + r;
    let dim = ox + ns;
    let am = plant.damp_mass();
    let bk_rows = factor_row_damping(plant);
    let (mut a, mut e) = (Vec::new(), Vec::new());
    for k in 0..r {
        e.push((ok + k, ok + k, 1.0));
        a.push((os + k, os + k, 1.0));
        a.push((os + k, ok + k, -1.0));
    }
    for &(k, j, v) in &ct {
        a.push((ok + k, ov + j, v));
        a.push((ov + j, os + k, -v));
        let bk = bk_rows[k];
        if bk != 0.0 {
            a.push((os + k, ov + j, -bk * v));
        }
    }
    for &(i, j, v) in &fe.m {
        e.push((ov + i, ov + j, v));
        let hub = if i == 0 && j == 0 {
            plant.params.ir
        } else {
            0.0
        };
        if am != 0.0 {
            a.push((ov + i, ov + j, -am * (v - hub)));
        }
    }
    e.push((0, 0, 1.0));
    a.push((0, ov, 1.0));
    let g = 1.0 / (1.0 - law.d_t);
    e.push((ov, ov, law.d_t * fe.ir * g));
    a.push((ov, 0, law.d_theta * g));
    a.push((ov, ov, law.d_rate * g));
    for j in 0..ns {
        a.push((ov, ox + j, law.c[j] * g));
    }
    for i in 0..ns {
        let row = ox + i;
        e.push((row, row, 1.0));
        e.push((row, ov, law.b_t[i] * fe.ir * g));
        for j in 0..ns {
            a.push((row, ox + j, law.a[i * ns + j] + law.b_t[i] * law.c[j] * g));
        }
        a.push((row, 0, law.b_theta[i] + law.b_t[i] * law.d_theta * g));
        a.push((row, ov, law.b_rate[i] + law.b_t[i] * law.d_rate * g));
    }
    // Element e's curvatures, stresses and outer node's velocities (q_free starts at 1).
    let mut band = Vec::with_capacity(dim);
    for el in 0..plant.elements() {
        let k = 2 * el;
        let q = ov + 1 + k;
        band.extend([ok + k, ok + k + 1, os + k, os + k + 1, q, q + 1]);
    }
    let mut border = vec![0, ov];
    border.extend(ox..dim);
    Pencil {
        a,
        e,
        dim,
        finite: dim - r,
        motion: (ov, n),
        layout: Layout { band, border },
    }
}

/// The undamped pencils [`PencilKind::FreeHub`] and [`PencilKind::Clamped`]: unknowns
/// `(X, y)` with `y = C X` the weighted curvatures. Their finite eigenvalues are
/// `omega^2`; the `y` rows add infinite ones.
fn undamped_pencil(plant: &Plant, clamped: bool) -> Pencil {
    let fe = FeMatrices::new(plant);
    // X's index 0 is the hub; the clamped problem drops it.
    let skip = usize::from(clamped);
    let (r, n, ct) = stiffness_factor_entries(plant, !clamped);
    let dim = n + r;
    let (mut a, mut e) = (Vec::new(), Vec::new());
    for &(k, j, v) in &ct {
        a.push((j, n + k, v));
        a.push((n + k, j, v));
    }
    for k in 0..r {
        a.push((n + k, n + k, -1.0));
    }
    for &(i, j, v) in &fe.m {
        if i >= skip && j >= skip {
            e.push((i - skip, j - skip, v));
        }
    }
    // Element e's curvatures and its outer node's displacements.
    let q0 = 1 - skip;
    let mut band = Vec::with_capacity(dim);
    for el in 0..plant.elements() {
        let k = 2 * el;
        band.extend([n + k, n + k + 1, q0 + k, q0 + k + 1]);
    }
    Pencil {
        a,
        e,
        dim,
        finite: n,
        motion: (0, n),
        layout: Layout {
            band,
            border: (0..q0).collect(),
        },
    }
}
