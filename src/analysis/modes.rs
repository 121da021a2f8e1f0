//! Modal analysis of the FE model: the free-hub (vehicle) and clamped-hub (cantilever)
//! natural frequencies, and the closed-loop poles of a law.
//!
//! The coordinates are `X = (theta, q_free)`. With `T = tau - I_r thetaddot` (Eq. 73, which
//! the FE model's reaction recovery satisfies exactly) a linear law
//! `tau = d_theta theta + d_rate thetadot + d_T T + c.xi` becomes
//! `tau = (d_theta theta + d_rate thetadot + c.xi - d_T I_r thetaddot) / (1 - d_T)`, so the
//! closed loop is the pencil `A z = s E z` in `z = (X, Xdot, xi)`, with the acceleration
//! feedback in `E`. Its finite eigenvalues are the poles.
//!
//! Round-off decides how far this can be verified. The assembled stiffness spans `N^4` in
//! scale and would cost the slow poles a relative `eps N^4`; so the poles come from the
//! same equations in energy coordinates ([`pencil_triplets_factored`]), whose entries scale
//! as `N^2`, by shift-invert near `s = 0`: dense LU and faer's eigensolver up to
//! [`DENSE_LIMIT`] unknowns, a sparse LU and Arnoldi above. The first pole of fig4 then
//! converges at order 4 to 4e-14 at N = 512. The undamped frequencies come from the
//! singular values of the stiffness factor (element curvatures), likewise `eps N^2`.
//! The shape-derivative ablation, which needs nodal displacements, uses the assembled
//! pencil ([`pencil_triplets`]).

use crate::control::LinearLaw;
use crate::plant::{Plant, FIRST_FREE};
use nalgebra::{Complex, DMatrix};
use slewlab_solvers::arnoldi::arnoldi;
use slewlab_solvers::eigen::{
    factored_symmetric, pencil_shift_invert, pencil_shift_invert_vectors,
};
use slewlab_solvers::sparse::SparseLu;
use slewlab_solvers::SolverError;

/// The shift of the shift-invert pole solver (1/s): near the slow poles, which verification
/// needs most accurately, and clear of the open loop's rigid pole at `s = 0`.
const SHIFT: f64 = 0.0371;

/// A sparse matrix as `(row, col, value)` entries; duplicates add up.
pub type Triplets = Vec<(usize, usize, f64)>;

fn dense(n: usize, t: &[(usize, usize, f64)]) -> DMatrix<f64> {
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
        let n = plant.free_dofs() + 1;
        let x = |d: usize| 1 + d - FIRST_FREE;
        let (mut m, mut c, mut k) = (Vec::new(), Vec::new(), Vec::new());
        let (am, bk) = (plant.damp_mass(), plant.damp_stiff());
        let both = |t: &mut Triplets, i: usize, j: usize, v: f64| {
            t.push((i, j, v));
            if i != j {
                t.push((j, i, v));
            }
        };
        for (i, j, v) in plant.mass.upper_entries() {
            if i >= FIRST_FREE && j >= FIRST_FREE {
                both(&mut m, x(i), x(j), v);
                both(&mut c, x(i), x(j), am * v);
                let kv = plant.stiffness.get(i, j);
                both(&mut k, x(i), x(j), kv);
                both(&mut c, x(i), x(j), bk * kv);
            }
        }
        for d in FIRST_FREE..plant.dofs() {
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

    fn n(&self) -> usize {
        self.n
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
    let (vals, vecs) = factored_symmetric(&stiffness_factor(plant, true), &fe.mass())?;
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
    let m = fe.mass().view((1, 1), (n, n)).into_owned();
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

/// Above this pencil dimension the poles come from sparse shift-invert Arnoldi, which
/// returns only the slowest ones (those it converges), instead of a dense solve.
pub const DENSE_LIMIT: usize = 1200;

/// The slowest poles of a large pencil: Arnoldi on `(A - sigma E)^-1 E` with a sparse LU.
fn sparse_slowest(
    a: &Triplets,
    e: &Triplets,
    dim: usize,
) -> Result<Vec<Complex<f64>>, SolverError> {
    let mut shifted = a.clone();
    shifted.extend(e.iter().map(|&(i, j, v)| (i, j, -SHIFT * v)));
    let mut lu = SparseLu::from_triplets(dim, &shifted)?;
    let mut ex = vec![0.0; dim];
    let start: Vec<f64> = (0..dim)
        .map(|i| 1.0 + ((i * 7919) % 97) as f64 / 97.0)
        .collect();
    let ritz = arnoldi(dim, 160, &start, 1e-11, |x, y| {
        ex.iter_mut().for_each(|v| *v = 0.0);
        for &(i, j, v) in e {
            ex[i] += v * x[j];
        }
        lu.solve_in_place(&mut ex);
        y.copy_from_slice(&ex);
    });
    Ok(ritz
        .iter()
        .map(|r| Complex::new(SHIFT, 0.0) + Complex::new(1.0, 0.0) / r.value)
        .collect())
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
    let (at, et, dim, finite) = match loop_t {
        LoopT::Reaction => pencil_triplets_factored(plant, law),
        LoopT::ShapeDerivatives(..) => {
            let (a, e, d) = pencil_triplets(&fe, law, loop_t);
            (a, e, d, d)
        }
    };
    let mut s = if dim > DENSE_LIMIT {
        sparse_slowest(&at, &et, dim)?
    } else {
        let (a, e) = (dense(dim, &at), dense(dim, &et));
        // A shift that is no pole: a rigid mode sits at 0 in open loop.
        pencil_shift_invert(&a, &e, SHIFT).or_else(|_| pencil_shift_invert(&a, &e, 2.7 * SHIFT))?
    };
    sort_by_magnitude(&mut s);
    // The algebraic rows' infinite eigenvalues come out huge: keep the finite ones.
    s.truncate(finite);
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
    let dim = 2 * fe.n() + law.n_states();
    if dim > DENSE_LIMIT {
        return Err(SolverError::Dense {
            what: "closed-loop eigenvectors",
            reason: format!(
                "{dim} unknowns exceed the dense limit {DENSE_LIMIT}: use at most {} elements",
                (DENSE_LIMIT - law.n_states() - 2) / 4
            ),
        });
    }
    let (a, e) = closed_loop_pencil(&fe, law);
    let n = fe.n();
    let vecs = pencil_shift_invert_vectors(&a, &e, SHIFT)?;
    let mass = fe.mass();
    let mut out: Vec<PoleMode> = vecs
        .into_iter()
        .map(|(s, v)| {
            // Velocities are the second block; kinetic energy of all DOFs and of the beam's.
            let vel: Vec<Complex<f64>> = (0..n).map(|i| v[n + i]).collect();
            let quad = |from: usize| {
                let mut q = 0.0;
                for i in from..n {
                    for j in from..n {
                        q += (vel[i].conj() * vel[j]).re * mass[(i, j)];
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

/// The pencil in energy coordinates, for the reaction-recovery loop: the unknowns are
/// `(theta, kappa, Xdot, sigma, xi)` with `kappa = C X` the weighted curvatures
/// ([`stiffness_factor`]) and the algebraic `sigma = kappa + bk C Xdot` the Kelvin-Voigt
/// stress, so that `K = C^T C` and `bk K` are never formed:
///
/// ```text
/// theta' = Xdot_0,  kappa' = C Xdot,  M Xdot' = -C^T sigma - alpha_R M_beam Xdot + e_0 tau,
/// 0 = sigma - kappa - bk C Xdot
/// ```
///
/// The entries then scale as `N^2` instead of `N^4`, and so does the round-off in the
/// slow poles. The algebraic rows add infinite eigenvalues, which are dropped. Returns the
/// entries, the dimension and the number of finite eigenvalues.
pub fn pencil_triplets_factored(
    plant: &Plant,
    law: &LinearLaw,
) -> (Triplets, Triplets, usize, usize) {
    let fe = FeMatrices::new(plant);
    let c = stiffness_factor(plant, true);
    let (r, n, ns) = (c.nrows(), fe.n(), law.n_states());
    let (ok, ov) = (1, 1 + r);
    let os = ov + n;
    let ox = os + r;
    let dim = ox + ns;
    let (am, bk) = (plant.damp_mass(), plant.damp_stiff());
    let (mut a, mut e) = (Vec::new(), Vec::new());
    e.push((0, 0, 1.0));
    a.push((0, ov, 1.0));
    for k in 0..r {
        e.push((ok + k, ok + k, 1.0));
        a.push((os + k, os + k, 1.0));
        a.push((os + k, ok + k, -1.0));
        for j in 0..n {
            let v = c[(k, j)];
            if v != 0.0 {
                a.push((ok + k, ov + j, v));
                a.push((ov + j, os + k, -v));
                a.push((os + k, ov + j, -bk * v));
            }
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
    (a, e, dim, dim - r)
}

/// A scenario's FE spectrum (`slewlab modes`), optionally with the exact roots of the
/// continuum model next to it.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Vehicle (free hub, undamped) modes, rigid rotation excluded.
    pub modes: Vec<Mode>,
    /// Cantilever (clamped hub, undamped) frequencies (Hz).
    pub cantilever_hz: Vec<f64>,
    /// Closed-loop poles, sorted by `|s|` (1/s), with the scenario's root forces.
    pub poles: Vec<Complex<f64>>,
    /// With `exact`: the first `count` of each refined to the exact roots (`None` where
    /// the refinement did not converge). Empty otherwise.
    pub exact_open_hz: Vec<Option<f64>>,
    pub exact_cantilever_hz: Vec<Option<f64>>,
    pub exact_poles: Vec<Option<Complex<f64>>>,
}

/// The FE spectrum of `sc`, and with `exact` its first `count` values refined to the exact
/// roots: undamped for the frequencies, with the scenario's damping for the poles.
pub fn spectrum(
    sc: &crate::scenario::Scenario,
    count: usize,
    exact: bool,
) -> Result<Spectrum, SolverError> {
    use super::exact::{refine_hz, ExactModel, Problem};
    use crate::sim::RootForces;
    let plant = sc.plant();
    let modes = vehicle_modes(&plant)?;
    let cant = cantilever_hz(&plant)?;
    let law = sc.law.controller().law();
    let loop_t = match sc.config.ablation.root_forces {
        RootForces::Reaction => LoopT::Reaction,
        RootForces::ShapeDerivatives => {
            LoopT::ShapeDerivatives(plant.derivative_torque_coefficients(), plant.damp_stiff())
        }
    };
    let poles = closed_loop_poles_with(&plant, &law, loop_t)?;
    let mut undamped = sc.plant.clone();
    undamped.eta = 0.0;
    undamped.rayleigh_alpha = 0.0;
    undamped.rayleigh_beta = 0.0;
    let (exact_open_hz, exact_cantilever_hz, exact_poles) = if exact {
        let free = ExactModel::new(&undamped, Problem::FreeHub);
        let clamped = ExactModel::new(&undamped, Problem::Clamped);
        let closed = ExactModel::new(&sc.plant, Problem::ClosedLoop(law.clone()));
        (
            modes
                .iter()
                .take(count)
                .map(|m| refine_hz(&free, m.hz))
                .collect(),
            cant.iter()
                .take(count)
                .map(|&f| refine_hz(&clamped, f))
                .collect(),
            poles
                .iter()
                .take(count)
                .map(|&s| closed.refine(s).map(|(r, _)| r))
                .collect(),
        )
    } else {
        (vec![], vec![], vec![])
    };
    Ok(Spectrum {
        modes,
        cantilever_hz: cant,
        poles,
        exact_open_hz,
        exact_cantilever_hz,
        exact_poles,
    })
}
