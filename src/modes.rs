//! Modal analysis of the FE model: the free-hub (vehicle) and clamped-hub (cantilever)
//! natural frequencies, and the closed-loop poles of a law.
//!
//! The coordinates are `X = (theta, q_free)`. With `T = tau - I_r thetaddot` (Eq. 73, which
//! the FE model's reaction recovery satisfies exactly) a linear law
//! `tau = d_theta theta + d_rate thetadot + d_T T + c.xi` becomes
//! `tau = (d_theta theta + d_rate thetadot + c.xi - d_T I_r thetaddot) / (1 - d_T)`, so the
//! closed loop is the pencil `A z = s E z` in `z = (X, Xdot, xi)`, with the acceleration
//! feedback in `E`. Its finite eigenvalues are the poles, found by shift-invert near
//! `s = 0` (dense LU, then faer's eigensolver): the beam's stiffness spans `N^4` in scale,
//! and a plain QZ would cost the slow poles a relative `eps |s_max| / |s|`. The undamped
//! frequencies come from the singular values of the stiffness factor (element curvatures),
//! which keep `eps N^2` relative accuracy where the assembled stiffness keeps `eps N^4`.

use crate::control::LinearLaw;
use crate::plant::{Plant, FIRST_FREE};
use nalgebra::{Complex, DMatrix};
use slewlab_solvers::eigen::{
    factored_symmetric, pencil_shift_invert, pencil_shift_invert_vectors,
};
use slewlab_solvers::SolverError;

/// The shift of the shift-invert pole solver (1/s): near the slow poles, which verification
/// needs most accurately, and clear of the open loop's rigid pole at `s = 0`.
const SHIFT: f64 = 0.0371;

/// Dense mass, damping and stiffness over `X = (theta, q_free)`.
#[derive(Debug, Clone)]
pub struct FeMatrices {
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub ir: f64,
}

impl FeMatrices {
    pub fn new(plant: &Plant) -> Self {
        let nf = plant.free_dofs();
        let n = nf + 1;
        let at = |i: usize| {
            if i == 0 {
                None
            } else {
                Some(FIRST_FREE + i - 1)
            }
        };
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = match (at(i), at(j)) {
                    (None, None) => plant.params.ir + plant.i_beam,
                    (None, Some(b)) | (Some(b), None) => plant.m_r[b],
                    (Some(a), Some(b)) => plant.mass.get(a, b),
                };
                if let (Some(a), Some(b)) = (at(i), at(j)) {
                    k[(i, j)] = plant.stiffness.get(a, b);
                }
            }
        }
        // Rayleigh alpha acts on the beam's absolute velocity, not on the hub.
        let mut beam_m = m.clone();
        beam_m[(0, 0)] -= plant.params.ir;
        let c = beam_m * plant.damp_mass() + &k * plant.damp_stiff();
        Self {
            m,
            c,
            k,
            ir: plant.params.ir,
        }
    }

    fn n(&self) -> usize {
        self.m.nrows()
    }
}

/// The factor `C` of the stiffness, `K = C^T C`, over `X = (theta, q_free)` (or over
/// `q_free` alone when `with_hub` is false): per element, the end curvatures weighted by
/// the Cholesky factor of `(EI h / 3) [[1, 1/2], [1/2, 1]]`, whose quadratic form is the
/// element's bending energy `(EI/2) int w''^2`.
pub fn stiffness_factor(plant: &Plant, with_hub: bool) -> DMatrix<f64> {
    let mesh = &plant.mesh;
    let off = usize::from(with_hub);
    let n = plant.free_dofs() + off;
    let mut c = DMatrix::zeros(2 * mesh.elements, n);
    for e in 0..mesh.elements {
        let h = mesh.h(e);
        let ka = [-6.0 / (h * h), -4.0 / h, 6.0 / (h * h), -2.0 / h];
        let kb = [6.0 / (h * h), 2.0 / h, -6.0 / (h * h), 4.0 / h];
        let s = (plant.params.ei * h / 3.0).sqrt();
        let r0 = [s, 0.5 * s];
        let r1 = [0.0, 0.5 * 3f64.sqrt() * s];
        for j in 0..4 {
            let d = 2 * e + j;
            if d < FIRST_FREE {
                continue;
            }
            let col = off + d - FIRST_FREE;
            c[(2 * e, col)] += r0[0] * ka[j] + r0[1] * kb[j];
            c[(2 * e + 1, col)] += r1[0] * ka[j] + r1[1] * kb[j];
        }
    }
    c
}

/// A natural mode: frequency and shape.
#[derive(Debug, Clone)]
pub struct Mode {
    pub hz: f64,
    /// Hub rotation of the mass-normalized shape (rad).
    pub theta: f64,
    /// Deflection `w` at every node in the hub frame, root included (m).
    pub w: Vec<f64>,
}

/// Undamped free-hub (vehicle) modes, the rigid rotation excluded, ascending.
pub fn vehicle_modes(plant: &Plant) -> Result<Vec<Mode>, SolverError> {
    let fe = FeMatrices::new(plant);
    // From the stiffness factor: eps N^2, not eps N^4, relative round-off in the low modes.
    let (vals, vecs) = factored_symmetric(&stiffness_factor(plant, true), &fe.m)?;
    let nodes = plant.mesh.nodes();
    // The rigid mode has lambda ~ 0: skip the one smallest eigenvalue.
    Ok(vals
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, &lam)| {
            let col = vecs.column(i);
            let mut w = vec![0.0; nodes];
            for node in 1..nodes {
                w[node] = col[1 + 2 * node - FIRST_FREE];
            }
            Mode {
                hz: lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
                theta: col[0],
                w,
            }
        })
        .collect())
}

/// Undamped clamped-hub (cantilever) frequencies, Hz, ascending.
pub fn cantilever_hz(plant: &Plant) -> Result<Vec<f64>, SolverError> {
    let fe = FeMatrices::new(plant);
    let n = fe.n() - 1;
    let m = fe.m.view((1, 1), (n, n)).into_owned();
    let (vals, _) = factored_symmetric(&stiffness_factor(plant, false), &m)?;
    Ok(vals
        .iter()
        .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect())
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

/// The closed-loop pencil `(A, E)` of a linear law (see the module docs).
pub fn closed_loop_pencil(fe: &FeMatrices, law: &LinearLaw) -> (DMatrix<f64>, DMatrix<f64>) {
    closed_loop_pencil_with(fe, law, LoopT::Reaction)
}

/// [`closed_loop_pencil`] with a choice of `T`.
pub fn closed_loop_pencil_with(
    fe: &FeMatrices,
    law: &LinearLaw,
    loop_t: LoopT,
) -> (DMatrix<f64>, DMatrix<f64>) {
    if let LoopT::ShapeDerivatives(tc, bk) = loop_t {
        // tau = d_theta theta + d_rate thetadot + d_T T_sd + c.xi: no acceleration feedback.
        let plain = LinearLaw {
            d_t: 0.0,
            b_t: vec![0.0; law.n_states()],
            ..law.clone()
        };
        let (mut a, e) = closed_loop_pencil_with(fe, &plain, LoopT::Reaction);
        let n = fe.n();
        for (row, g) in std::iter::once((n, law.d_t))
            .chain((0..law.n_states()).map(|i| (2 * n + i, law.b_t[i])))
        {
            for j in 0..2 {
                a[(row, 1 + j)] += g * tc[j];
                a[(row, n + 1 + j)] += g * tc[j] * bk;
            }
        }
        return (a, e);
    }
    let n = fe.n();
    let ns = law.n_states();
    let dim = 2 * n + ns;
    let g = 1.0 / (1.0 - law.d_t);
    let mut a = DMatrix::zeros(dim, dim);
    let mut e = DMatrix::zeros(dim, dim);
    for i in 0..n {
        e[(i, i)] = 1.0;
        a[(i, n + i)] = 1.0;
    }
    for i in 0..n {
        for j in 0..n {
            e[(n + i, n + j)] = fe.m[(i, j)];
            a[(n + i, j)] = -fe.k[(i, j)];
            a[(n + i, n + j)] = -fe.c[(i, j)];
        }
    }
    // Hub row: tau moved to the left with its acceleration term.
    e[(n, n)] += law.d_t * fe.ir * g;
    a[(n, 0)] += law.d_theta * g;
    a[(n, n)] += law.d_rate * g;
    for j in 0..ns {
        a[(n, 2 * n + j)] += law.c[j] * g;
    }
    // Controller rows: xi' = A xi + b_theta theta + b_rate thetadot + b_T T,
    // T = (d_theta theta + d_rate thetadot + c.xi - I_r thetaddot) g.
    for i in 0..ns {
        let r = 2 * n + i;
        e[(r, r)] = 1.0;
        e[(r, n)] = law.b_t[i] * fe.ir * g;
        for j in 0..ns {
            a[(r, 2 * n + j)] = law.a[i * ns + j] + law.b_t[i] * law.c[j] * g;
        }
        a[(r, 0)] = law.b_theta[i] + law.b_t[i] * law.d_theta * g;
        a[(r, n)] = law.b_rate[i] + law.b_t[i] * law.d_rate * g;
    }
    (a, e)
}

/// Closed-loop poles of a law on the FE model, sorted by `|s|`.
pub fn closed_loop_poles(plant: &Plant, law: &LinearLaw) -> Result<Vec<Complex<f64>>, SolverError> {
    closed_loop_poles_with(plant, law, LoopT::Reaction)
}

/// [`closed_loop_poles`] with a choice of `T`.
pub fn closed_loop_poles_with(
    plant: &Plant,
    law: &LinearLaw,
    loop_t: LoopT,
) -> Result<Vec<Complex<f64>>, SolverError> {
    let fe = FeMatrices::new(plant);
    let (a, e) = closed_loop_pencil_with(&fe, law, loop_t);
    // A shift that is no pole: a rigid mode sits at 0 in open loop.
    let mut s =
        pencil_shift_invert(&a, &e, SHIFT).or_else(|_| pencil_shift_invert(&a, &e, 2.7 * SHIFT))?;
    sort_by_magnitude(&mut s);
    Ok(s)
}

/// Sorts by `|s|`, then puts the negative imaginary part of a pair first.
pub fn sort_by_magnitude(s: &mut [Complex<f64>]) {
    s.sort_by(|x, y| {
        let (a, b) = (x.norm(), y.norm());
        if (a - b).abs() <= 1e-12 * a.max(b) {
            x.im.total_cmp(&y.im)
        } else {
            a.total_cmp(&b)
        }
    });
}

/// A closed-loop pole with the share of its mode's kinetic energy, `Xdot^H M Xdot`, that
/// lies in the beam's elastic DOFs (0 for a rigid rotation, near 1 for a flexible mode
/// whose hub barely moves).
#[derive(Debug, Clone, Copy)]
pub struct PoleMode {
    pub s: Complex<f64>,
    pub elastic_share: f64,
}

/// Closed-loop poles with their elastic shares, sorted by `|s|`.
pub fn closed_loop_modes(plant: &Plant, law: &LinearLaw) -> Result<Vec<PoleMode>, SolverError> {
    let fe = FeMatrices::new(plant);
    let (a, e) = closed_loop_pencil(&fe, law);
    let n = fe.n();
    let vecs = pencil_shift_invert_vectors(&a, &e, SHIFT)?;
    let mut out: Vec<PoleMode> = vecs
        .into_iter()
        .map(|(s, v)| {
            // Velocities are the second block; kinetic energy of all DOFs and of the beam's.
            let vel: Vec<Complex<f64>> = (0..n).map(|i| v[n + i]).collect();
            let quad = |from: usize| {
                let mut q = 0.0;
                for i in from..n {
                    for j in from..n {
                        q += (vel[i].conj() * vel[j]).re * fe.m[(i, j)];
                    }
                }
                q
            };
            let total = quad(0);
            let elastic = quad(1);
            PoleMode {
                s,
                elastic_share: if total > 0.0 { elastic / total } else { 0.0 },
            }
        })
        .collect();
    out.sort_by(|x, y| x.s.norm().total_cmp(&y.s.norm()));
    Ok(out)
}

/// The first flexible mode: the slowest oscillatory pole (`Im s > 0`) whose kinetic energy
/// lies mostly (> 1/2) in the beam's elastic DOFs.
pub fn first_flexible(modes: &[PoleMode]) -> Option<PoleMode> {
    modes
        .iter()
        .copied()
        .find(|m| m.s.im > 0.0 && m.elastic_share > 0.5)
}
