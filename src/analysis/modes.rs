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
//! same equations in energy coordinates ([`energy_pencil`]), whose entries scale as
//! `N^2`. The first pole of fig4 then converges at order 4 to 4e-14 at N = 512. The
//! undamped frequencies keep the stiffness factored too (element curvatures), likewise
//! `eps N^2`. The shape-derivative ablation, which needs nodal displacements, uses the
//! assembled pencil ([`pencil_triplets`]).
//!
//! Two solvers ([`Method`]):
//! - below [`BAND_ELEMENTS`], dense: shift-invert near `s = 0` with faer's eigensolver
//!   for the poles, the singular values of the stiffness factor for the frequencies. Every
//!   eigenvalue, at O(N^3) (17 s for the poles at 256 elements).
//! - from there, shift-invert Arnoldi ([`shift_invert_slowest`]) on a pencil ordered into a
//!   band of half-width 7 and a border of the hub's and the law's unknowns, factored by a
//!   pivoted band LU ([`PivotedBordered`]): O(N) a factorization and a solve, no dense or
//!   fill-in path. It returns the slowest eigenvalues, at least the number asked where they
//!   converge. fig4's 20 poles at 4096 elements take 0.3 s, at 65536 elements 6 s
//!   (`benches/modes.rs`), and agree with the dense path to 4e-12.

use super::pencil::{assembled_layout, dense};
pub use super::pencil::{
    closed_loop_pencil, closed_loop_pencil_with, energy_pencil, pencil_triplets, stiffness_factor,
    stiffness_factor_entries, FeMatrices, Layout, LoopT, Pencil, PencilKind, Triplets,
};
use crate::control::LinearLaw;
use crate::plant::{Plant, PlantParams};
use nalgebra::Complex;
use slewlab_solvers::arnoldi::{arnoldi_converge, Converge};
use slewlab_solvers::eigen::{
    factored_symmetric, pencil_shift_invert, pencil_shift_invert_vectors,
};
use slewlab_solvers::gband::PivotedBordered;
use slewlab_solvers::sparse::SparseLu;
use slewlab_solvers::SolverError;

/// The shift of the shift-invert pole solver (1/s): near the slow poles, which verification
/// needs most accurately, and clear of the open loop's rigid pole at `s = 0`.
const SHIFT: f64 = 0.0371;

/// A natural mode: frequency and shape.
#[derive(Debug, Clone)]
pub struct Mode {
    pub hz: f64,
    /// Hub rotation of the mass-normalized shape (rad).
    pub theta: f64,
    /// Deflection `w` at every node in the hub frame, root included (m).
    pub w: Vec<f64>,
}

/// Undamped free-hub (vehicle) modes, the rigid rotation excluded, ascending: all of them
/// below [`BAND_ELEMENTS`], at least the `SLOWEST / 2` lowest from there.
pub fn vehicle_modes(plant: &Plant) -> Result<Vec<Mode>, SolverError> {
    vehicle_modes_by(plant, Method::Auto, SLOWEST / 2, &mut |_| {})
}

/// [`vehicle_modes`] by a chosen method, with at least `want` modes from Arnoldi. Shapes
/// are mass-normalized, with the tip deflection positive.
pub fn vehicle_modes_by(
    plant: &Plant,
    method: Method,
    want: usize,
    progress: &mut dyn FnMut(usize),
) -> Result<Vec<Mode>, SolverError> {
    let nodes = plant.dofs() / 2;
    let mode = |omega: f64, x: &[f64]| {
        let mut w = vec![0.0; nodes];
        for (node, wn) in w.iter_mut().enumerate() {
            if let Some(c) = plant.compact(2 * node) {
                *wn = x[1 + c];
            }
        }
        let sign = if w[nodes - 1] < 0.0 { -1.0 } else { 1.0 };
        w.iter_mut().for_each(|v| *v *= sign);
        Mode {
            hz: omega / (2.0 * std::f64::consts::PI),
            theta: sign * x[0],
            w,
        }
    };
    if method.resolve(plant.elements()) == Method::Dense {
        // From the stiffness factor: eps N^2, not eps N^4, relative round-off in the low
        // modes.
        let mass = FeMatrices::new(plant).mass();
        let (vals, vecs) = factored_symmetric(&stiffness_factor(plant, true), &mass)?;
        // The rigid mode has lambda ~ 0: skip the one smallest eigenvalue.
        return Ok(vals
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, &lam)| mode(lam.max(0.0).sqrt(), vecs.column(i).as_slice()))
            .collect());
    }
    let (omegas, shapes) = undamped_band(plant, PencilKind::FreeHub, want, true, method, progress)?;
    Ok(omegas
        .iter()
        .zip(&shapes)
        .map(|(&omega, x)| mode(omega, x))
        .collect())
}

/// Undamped clamped-hub (cantilever) frequencies, Hz, ascending: all of them below
/// [`BAND_ELEMENTS`], at least the `SLOWEST / 2` lowest from there.
pub fn cantilever_hz(plant: &Plant) -> Result<Vec<f64>, SolverError> {
    cantilever_hz_by(plant, Method::Auto, SLOWEST / 2, &mut |_| {})
}

/// [`cantilever_hz`] by a chosen method, with at least `want` frequencies from Arnoldi.
pub fn cantilever_hz_by(
    plant: &Plant,
    method: Method,
    want: usize,
    progress: &mut dyn FnMut(usize),
) -> Result<Vec<f64>, SolverError> {
    let hz = |omega: f64| omega / (2.0 * std::f64::consts::PI);
    if method.resolve(plant.elements()) == Method::Dense {
        let fe = FeMatrices::new(plant);
        let n = fe.n() - 1;
        let m = fe.mass().view((1, 1), (n, n)).into_owned();
        let (vals, _) = factored_symmetric(&stiffness_factor(plant, false), &m)?;
        return Ok(vals.iter().map(|l| hz(l.max(0.0).sqrt())).collect());
    }
    let (omegas, _) = undamped_band(plant, PencilKind::Clamped, want, false, method, progress)?;
    Ok(omegas.into_iter().map(hz).collect())
}

/// The shift of the band Arnoldi solves (1/s): 12 times the first frequency of the
/// uniform cantilever, near the geometric middle of the ten lowest modes' frequencies
/// (the tenth is about 250 times the first), so that the wanted eigenvalues' moduli after
/// the inversion span a small range and the solves' round-off spreads evenly over them.
/// Measured on fig4's poles against the dense path at 256 elements, before Arnoldi's
/// coordinates were mass-scaled: 5.5e-12 at this shift, 4.6e-11 at the dense path's
/// shift near 0.
fn band_shift(plant: &Plant) -> f64 {
    let p = &plant.params;
    12.0 * crate::reference::cantilever_omega(1, p.ei, p.rho_a, p.l)
}

/// The lowest `want` undamped frequencies (rad/s) of the free-hub or clamped problem by
/// band Arnoldi on `K X = lambda M X` ([`PencilKind::FreeHub`]), and with `shapes` the
/// mass-normalized shapes over `X` (the hub's angle first, for the free hub; the clamped
/// problem's have no hub entry). The shift is negative, `-band_shift^2`, so that
/// `K - sigma M` is definite. Each `lambda` is then the Rayleigh quotient
/// `|C x|^2 / x^T M x` of its Ritz vector, whose error is the square of the vector's.
fn undamped_band(
    plant: &Plant,
    kind: PencilKind,
    want: usize,
    shapes: bool,
    method: Method,
    progress: &mut dyn FnMut(usize),
) -> Result<(Vec<f64>, Vec<Vec<f64>>), SolverError> {
    let p = energy_pencil(plant, kind);
    let free = matches!(kind, PencilKind::FreeHub);
    let scale = band_shift(plant).powi(2);
    let ask = ShiftInvert {
        shift: -scale,
        solver: method.shift_solver(),
        want: want + usize::from(free),
        vectors: true,
    };
    let (lam, z) = shift_invert_slowest(&p, &ask, progress)?;
    let (_, n, ct) = stiffness_factor_entries(plant, free);
    let (x0, _) = p.motion;
    let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
    for (l, zk) in lam.iter().zip(&z) {
        // The rigid rotation: lambda = 0, against a first flexible one near scale / 144.
        if free && l.re.abs() < 1e-9 * scale {
            continue;
        }
        // The Ritz vector is real up to a phase: turn it by its largest entry's.
        let xc = &zk[x0..x0 + n];
        let big = xc
            .iter()
            .copied()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap_or_default();
        let phase = big.conj() / big.norm();
        let mut x: Vec<f64> = xc.iter().map(|v| (v * phase).re).collect();
        let mut mm = 0.0;
        for &(i, j, v) in &p.e {
            mm += x[i - x0] * v * x[j - x0];
        }
        let mut y = vec![0.0; 2 * plant.elements()];
        for &(k, j, v) in &ct {
            y[k] += v * x[j];
        }
        let kk: f64 = y.iter().map(|v| v * v).sum();
        let norm = mm.sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
        found.push((
            (kk / mm).max(0.0).sqrt(),
            if shapes { x } else { Vec::new() },
        ));
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(found.into_iter().unzip())
}

/// The largest pencil the dense eigenvector paths accept ([`closed_loop_modes`]).
pub const DENSE_LIMIT: usize = 1200;

/// From this many elements on, the poles and frequencies come from shift-invert Arnoldi on
/// the pivoted band ([`PivotedBordered`]), which returns only the slowest ones, instead of
/// a dense solve (O(N^3), 17 s at 256 elements); no dense or fill-in path is used there.
pub const BAND_ELEMENTS: usize = 200;

/// How many of the slowest eigenvalues shift-invert Arnoldi converges at least, when the
/// caller does not say.
pub const SLOWEST: usize = 20;

/// How shift-invert solves `(A - sigma E) x = b` on a large pencil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShiftSolver {
    /// The pivoted band and its border, in the pencil's [`Layout`]: O(n) a factorization
    /// and a solve.
    Band,
    /// faer's general sparse LU: the reference, which fills from the border (15 s to factor
    /// at 4096 elements).
    SparseLu,
}

/// What [`shift_invert_slowest`] is asked.
#[derive(Debug, Clone, Copy)]
pub struct ShiftInvert {
    pub shift: f64,
    pub solver: ShiftSolver,
    /// At least this many eigenvalues, where they converge.
    pub want: usize,
    /// With their eigenvectors.
    pub vectors: bool,
}

/// Eigenvalues, and eigenvectors when asked.
pub type Eigenpairs = (Vec<Complex<f64>>, Vec<Vec<Complex<f64>>>);

type Solve = Box<dyn FnMut(&mut [f64])>;

/// The eigenvalues of a large pencil nearest `shift`, by Arnoldi on `(A - sigma E)^-1 E`:
/// at least `want` of them where Arnoldi converges them (to 1e-12 relative residual in
/// `1/(s - sigma)`) within its step budget, with their eigenvectors if asked. Only the
/// leading run is returned: the slowest, down to the first that has not converged, so
/// that none is missing in between (a cluster stops it, see [`Converge::stall_checks`]).
///
/// Arnoldi runs on the unknowns where `E` has columns: the operator vanishes on the
/// others (the algebraic stresses), so its nonzero eigenvalues are those of the block on
/// these, a third fewer unknowns to orthogonalize. They are scaled by `sqrt(E_jj)`. Each solve takes one step of
/// iterative refinement, which brings the pivoted LU's result to the accuracy the
/// pencil's conditioning allows. `progress` hears the Arnoldi steps.
pub fn shift_invert_slowest(
    p: &Pencil,
    ask: &ShiftInvert,
    progress: &mut dyn FnMut(usize),
) -> Result<Eigenpairs, SolverError> {
    let ShiftInvert {
        shift,
        solver,
        want,
        vectors,
    } = *ask;
    let (e, dim) = (&p.e, p.dim);
    let mut shifted = p.a.clone();
    shifted.extend(e.iter().map(|&(i, j, v)| (i, j, -shift * v)));
    let mut solve: Solve = match solver {
        ShiftSolver::Band => {
            let (band, border) = (&p.layout.band, &p.layout.border);
            let mut lu = PivotedBordered::from_triplets(dim, &shifted, band, border)?;
            Box::new(move |x: &mut [f64]| lu.solve_in_place(x))
        }
        ShiftSolver::SparseLu => {
            let mut lu = SparseLu::from_triplets(dim, &shifted)?;
            Box::new(move |x: &mut [f64]| lu.solve_in_place(x))
        }
    };
    // The dynamic unknowns (E's columns), and E over them.
    let mut slot = vec![usize::MAX; dim];
    let mut dynamic = Vec::new();
    for &(_, j, v) in e {
        if v != 0.0 && slot[j] == usize::MAX {
            slot[j] = 0;
            dynamic.push(j);
        }
    }
    dynamic.sort_unstable();
    for (k, &j) in dynamic.iter().enumerate() {
        slot[j] = k;
    }
    let ed: Triplets = e
        .iter()
        .filter(|t| t.2 != 0.0)
        .map(|&(i, j, v)| (i, slot[j], v))
        .collect();
    let nd = dynamic.len();
    let start: Vec<f64> = (0..nd)
        .map(|i| 1.0 + ((i * 7919) % 97) as f64 / 97.0)
        .collect();
    let opts = Converge {
        want,
        max_steps: arnoldi_budget(want),
        check_every: 5,
        stall_checks: 4,
        leading_only: true,
        tol: 1e-12,
        vectors,
    };
    let (mut full, mut b, mut r) = (vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]);
    // Arnoldi's coordinates scaled by E's diagonal, w = sqrt(E_jj) z: the velocities
    // weighted by their mass (O(h)) beside the curvatures (O(1)), so that the Euclidean
    // inner product is close to the energy's. Unscaled, the mass-light velocities carried
    // little weight and fig4's first flexible pole lost 1e-8 at 16384 elements; scaled,
    // 2e-11.
    let mut scale = vec![1.0; nd];
    for &(i, j, v) in &ed {
        if i == dynamic[j] && v > 0.0 {
            scale[j] = 1.0 / v.sqrt();
        }
    }
    let found = arnoldi_converge(
        nd,
        &opts,
        &start,
        |x, y| {
            b.iter_mut().for_each(|v| *v = 0.0);
            for &(i, j, v) in &ed {
                b[i] += v * x[j] * scale[j];
            }
            full.copy_from_slice(&b);
            solve(&mut full);
            r.copy_from_slice(&b);
            for &(i, j, v) in &shifted {
                r[i] -= v * full[j];
            }
            solve(&mut r);
            for (k, &j) in dynamic.iter().enumerate() {
                y[k] = (full[j] + r[j]) / scale[k];
            }
        },
        progress,
    );
    let s = found
        .ritz
        .iter()
        .map(|r| Complex::new(shift, 0.0) + Complex::new(1.0, 0.0) / r.value)
        .collect();
    // Eigenvectors over the dynamic unknowns, scattered back (the others are left 0:
    // callers read the motion, `Pencil::motion`, which is dynamic).
    let vecs = found
        .vectors
        .into_iter()
        .map(|v| {
            let mut z = vec![Complex::new(0.0, 0.0); dim];
            for (k, &j) in dynamic.iter().enumerate() {
                z[j] = v[k] * scale[k];
            }
            z
        })
        .collect();
    Ok((s, vecs))
}

/// The most Arnoldi steps [`shift_invert_slowest`] takes for `want` eigenvalues: a bound
/// on the basis' memory, `(steps + 1)` vectors; the wanted ones converge well before it
/// here (fig4: 55-60 steps for the 16 poles below the Kelvin-Voigt cluster).
pub fn arnoldi_budget(want: usize) -> usize {
    4 * want + 40
}

/// Closed-loop poles of a law on the FE model, sorted by `|s|`: all of them below
/// [`BAND_ELEMENTS`], the slowest (at least [`SLOWEST`] where they converge) from there.
pub fn closed_loop_poles(plant: &Plant, law: &LinearLaw) -> Result<Vec<Complex<f64>>, SolverError> {
    closed_loop_poles_with(plant, law, LoopT::Reaction)
}

/// [`closed_loop_poles`] with a choice of `T`.
pub fn closed_loop_poles_with(
    plant: &Plant,
    law: &LinearLaw,
    loop_t: LoopT,
) -> Result<Vec<Complex<f64>>, SolverError> {
    closed_loop_poles_by(plant, law, loop_t, Method::Auto, SLOWEST, &mut |_| {})
}

/// Which solver finds the eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Dense below [`BAND_ELEMENTS`], Arnoldi on the pivoted band from there.
    Auto,
    /// Dense shift-invert (faer's eigensolver): every eigenvalue.
    Dense,
    /// Arnoldi on the pivoted band: the slowest.
    Band,
    /// Arnoldi with faer's sparse LU (the reference for `Band`).
    SparseLu,
}

impl Method {
    fn shift_solver(self) -> ShiftSolver {
        match self {
            Method::SparseLu => ShiftSolver::SparseLu,
            _ => ShiftSolver::Band,
        }
    }

    fn resolve(self, elements: usize) -> Self {
        match self {
            Method::Auto if elements >= BAND_ELEMENTS => Method::Band,
            Method::Auto => Method::Dense,
            m => m,
        }
    }
}

/// [`closed_loop_poles_with`] by a chosen method, with at least `want` poles from Arnoldi.
pub fn closed_loop_poles_by(
    plant: &Plant,
    law: &LinearLaw,
    loop_t: LoopT,
    method: Method,
    want: usize,
    progress: &mut dyn FnMut(usize),
) -> Result<Vec<Complex<f64>>, SolverError> {
    let p = match loop_t {
        LoopT::Reaction => energy_pencil(plant, PencilKind::ClosedLoop(law)),
        LoopT::ShapeDerivatives(..) => {
            let fe = FeMatrices::new(plant);
            let (a, e, dim) = pencil_triplets(&fe, law, loop_t);
            Pencil {
                a,
                e,
                dim,
                finite: dim,
                motion: (fe.n(), fe.n()),
                layout: assembled_layout(fe.n(), law.n_states()),
            }
        }
    };
    let mut s = match method.resolve(plant.elements()) {
        Method::Dense => {
            let (a, e) = (dense(p.dim, &p.a), dense(p.dim, &p.e));
            // A shift that is no pole: a rigid mode sits at 0 in open loop.
            pencil_shift_invert(&a, &e, SHIFT)
                .or_else(|_| pencil_shift_invert(&a, &e, 2.7 * SHIFT))?
        }
        m => {
            let ask = ShiftInvert {
                shift: band_shift(plant),
                solver: m.shift_solver(),
                want,
                vectors: false,
            };
            let again = ShiftInvert {
                shift: 2.7 * ask.shift,
                ..ask
            };
            shift_invert_slowest(&p, &ask, progress)
                .or_else(|_| shift_invert_slowest(&p, &again, progress))?
                .0
        }
    };
    sort_by_magnitude(&mut s);
    // The algebraic rows' infinite eigenvalues come out huge: keep the finite ones.
    s.truncate(p.finite);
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

/// A stage of [`spectrum`], as its progress reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    Vehicle,
    Cantilever,
    Poles,
}

impl Stage {
    pub fn label(self) -> &'static str {
        match self {
            Stage::Vehicle => "modes: vehicle frequencies",
            Stage::Cantilever => "modes: cantilever frequencies",
            Stage::Poles => "modes: closed-loop poles",
        }
    }
}

/// The FE spectrum of `sc`, and with `exact` its first `count` values refined to the exact
/// roots: undamped for the frequencies, with the scenario's damping for the poles. From
/// [`BAND_ELEMENTS`] on, the `count` lowest of each come from band Arnoldi (fewer where a
/// cluster stops it); `progress` hears each stage's Arnoldi steps and their budget
/// ([`arnoldi_budget`]).
pub fn spectrum(
    sc: &crate::scenario::Scenario,
    count: usize,
    exact: bool,
    progress: &mut dyn FnMut(Stage, usize, usize),
) -> Result<Spectrum, SolverError> {
    use super::exact::{refine_hz, refine_vehicle_omega, ExactModel, Problem};
    use crate::sim::RootForces;
    let plant = sc.plant();
    let auto = Method::Auto;
    let budget = arnoldi_budget(count + 1);
    let modes = vehicle_modes_by(&plant, auto, count, &mut |k| {
        progress(Stage::Vehicle, k, budget)
    })?;
    let budget = arnoldi_budget(count);
    let cant = cantilever_hz_by(&plant, auto, count, &mut |k| {
        progress(Stage::Cantilever, k, budget)
    })?;
    let law = sc.law.controller().law();
    let loop_t = match sc.config.ablation.root_forces {
        RootForces::Reaction => LoopT::Reaction,
        RootForces::ShapeDerivatives => {
            LoopT::ShapeDerivatives(plant.derivative_torque_coefficients(), plant.damp_stiff())
        }
    };
    let budget = arnoldi_budget(count);
    let poles = closed_loop_poles_by(&plant, &law, loop_t, auto, count, &mut |k| {
        progress(Stage::Poles, k, budget)
    })?;
    let mut undamped = sc.plant.clone();
    undamped.eta = 0.0;
    undamped.rayleigh_alpha = 0.0;
    undamped.rayleigh_beta = 0.0;
    let (exact_open_hz, exact_cantilever_hz, exact_poles) = if exact {
        let damped: Vec<_> = sc.more.iter().map(|b| b.params.clone()).collect();
        let more: Vec<_> = damped
            .iter()
            .map(|p| PlantParams {
                eta: 0.0,
                rayleigh_alpha: 0.0,
                rayleigh_beta: 0.0,
                ..p.clone()
            })
            .collect();
        let free = ExactModel::with_beams(&undamped, &more, Problem::FreeHub);
        // Clamped, the beams decouple: each root is refined on its own beam's determinant,
        // where it is simple (equal beams share theirs, a multiple root of the product).
        let clamped: Vec<_> = std::iter::once(&undamped)
            .chain(&more)
            .map(|p| ExactModel::new(p, Problem::Clamped))
            .collect();
        let closed = ExactModel::with_beams(&sc.plant, &damped, Problem::ClosedLoop(law.clone()));
        (
            modes
                .iter()
                .take(count)
                .map(|m| {
                    let tau = std::f64::consts::TAU;
                    if more.is_empty() {
                        refine_hz(&free, m.hz)
                    } else {
                        refine_vehicle_omega(&free, tau * m.hz).map(|w| w / tau)
                    }
                })
                .collect(),
            cant.iter()
                .take(count)
                .map(|&f| {
                    clamped
                        .iter()
                        .filter_map(|m| refine_hz(m, f))
                        .min_by(|a, b| (a - f).abs().total_cmp(&(b - f).abs()))
                })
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

/// Which of `poles` the hub does not see, with several beams: the poles of one beam clamped at
/// its root (the hub held), `s^2 + c omega^2 s + omega^2 = 0` with its Kelvin-Voigt time `c`,
/// to `1e-9` relative. Such a mode moves no hub angle and no torque on the hub (two equal
/// beams in antisymmetry): no law of theta, thetadot and T reaches it, and it decays only by
/// the beams' own damping (not at all with eta = 0: stable, not asymptotically). All false
/// for one beam.
pub fn hub_blind(plant: &Plant, poles: &[Complex<f64>]) -> Result<Vec<bool>, SolverError> {
    let mut blind = vec![false; poles.len()];
    if plant.more.is_empty() {
        return Ok(blind);
    }
    for b in plant.parts() {
        let one = Plant::with_mesh(b.params.clone(), b.mesh.clone());
        let c = b.damp_stiff();
        for f in cantilever_hz(&one)? {
            let w2 = (std::f64::consts::TAU * f).powi(2);
            // The roots of s^2 + c w^2 s + w^2, the upper one of an oscillatory pair.
            let disc = Complex::new(c * c * w2 * w2 - 4.0 * w2, 0.0).sqrt();
            for r in [(-c * w2 + disc) / 2.0, (-c * w2 - disc) / 2.0] {
                for (p, hit) in poles.iter().zip(&mut blind) {
                    let q = if p.im < 0.0 { p.conj() } else { *p };
                    let r = if r.im < 0.0 { r.conj() } else { r };
                    if (q - r).norm() <= 1e-9 * r.norm().max(1e-300) {
                        *hit = true;
                    }
                }
            }
        }
    }
    Ok(blind)
}
