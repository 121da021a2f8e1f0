//! The FE model as a state space, for other tools (`slewlab export-ss`): the open loop
//! `x' = A x + B tau`, `y = C x + D tau`, and the law's blocks.
//!
//! The state is `x = (X, X')` with `X = (theta, q_free)`, so `A = [[0, I], [-M^-1 K,
//! -M^-1 C]]` and `B = [0; M^-1 e_theta]`, from the same mass, damping and stiffness as the
//! runs ([`super::modes::FeMatrices`]). The outputs are `theta`, `thetadot`, `S0`, `M0`
//! and the tip deflection. `S0` and `M0` are the reactions of the clamped root rows
//! ([`crate::plant::Plant::root_reaction`]), evaluated with the accelerations the model
//! gives: they depend on the torque directly, through the consistent mass of the root
//! element, so their `D` entries are nonzero, O(h). The continuum does not jump (`D -> 0`
//! as the mesh is refined): `D` is a discretization artifact, kept so that the export
//! closes loops exactly as the runs do.
//!
//! The law's blocks: `tau = D_law y_law + C_law xi`, `xi' = A_law xi + B_law y_law`, with
//! `y_law = (theta, thetadot, T)` and `T = l0 S0 - M0`; `b_tau` is how its states see the
//! torque (an observer's hub model), already substituted into `A_law` and `B_law`.
//!
//! Several beams (`[[beam]]`): `q_free` holds every beam's free DOFs in turn (beam 1 first,
//! the other roots left out, as [`super::modes`] orders them), and each beam `k >= 2` adds
//! three outputs after the five, `S0_k`, `M0_k` and `tip_deflection_k` in its own frame. The
//! law's `T` is then `sum_k (l0_k S0_k - M0_k)`.

use super::modes::FeMatrices;
use super::AnalysisError;
use crate::control::Controller;
use crate::plant::{Plant, FIRST_FREE};
use nalgebra::{DMatrix, DVector};

/// Largest mesh exported: `A` is dense (21 s and 400 MB at 1024 elements, mostly the
/// Cholesky solves for `M^-1 K` and `M^-1 C`).
pub const MAX_ELEMENTS: usize = 1024;

/// The output names and units, in the rows of `C` and `D`.
pub const OUTPUTS: [(&str, &str); 5] = [
    ("theta", "rad"),
    ("theta_dot", "rad/s"),
    ("S0", "N"),
    ("M0", "N m"),
    ("tip_deflection", "m"),
];

/// The open loop.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DMatrix<f64>,
    pub d: DVector<f64>,
    /// Each beam's `l0` (beam 1 first), which weigh its `S0` in `T`.
    pub l0: Vec<f64>,
}

impl StateSpace {
    /// The rows of `C` and `D` of beam `k`'s (0-based) `S0` and `M0`.
    pub fn root_rows(k: usize) -> (usize, usize) {
        if k == 0 {
            (2, 3)
        } else {
            (OUTPUTS.len() + 3 * (k - 1), OUTPUTS.len() + 3 * (k - 1) + 1)
        }
    }
}

/// The names and units of the rows of `C` and `D` for `beams` beams: [`OUTPUTS`], then
/// `S0_k`, `M0_k` and `tip_deflection_k` of each beam `k >= 2`.
pub fn output_names(beams: usize) -> Vec<(String, &'static str)> {
    let mut out: Vec<_> = OUTPUTS.iter().map(|&(n, u)| (n.to_string(), u)).collect();
    for k in 2..=beams {
        for (n, u) in OUTPUTS[2..].iter() {
            out.push((format!("{n}_{k}"), *u));
        }
    }
    out
}

/// The law's blocks (see the module docs).
#[derive(Debug, Clone)]
pub struct LawBlocks {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub b_tau: DVector<f64>,
}

/// The open-loop state space of `plant`.
pub fn open_loop(plant: &Plant) -> Result<StateSpace, AnalysisError> {
    if plant.elements() > MAX_ELEMENTS {
        return Err(AnalysisError::Input(format!(
            "{}: the export is dense; at most {MAX_ELEMENTS} elements{}",
            plant.elements_setting(),
            if plant.more.is_empty() {
                ""
            } else {
                " over all beams"
            }
        )));
    }
    if plant.parts().any(|b| b.params.force.is_some()) {
        return Err(AnalysisError::Input(
            "[force]: the export has the torque as its one input; remove the point force".into(),
        ));
    }
    let fe = FeMatrices::new(plant);
    let m = fe.mass();
    let n = m.nrows();
    let dense = |t: &[(usize, usize, f64)]| {
        let mut x = DMatrix::zeros(n, n);
        for &(i, j, v) in t {
            x[(i, j)] += v;
        }
        x
    };
    let (k, c) = (dense(&fe.k), dense(&fe.c));
    let chol = m
        .cholesky()
        .ok_or_else(|| AnalysisError::Input("the mass matrix is not positive definite".into()))?;
    let mk = chol.solve(&k);
    let mc = chol.solve(&c);
    let mut e0 = DVector::zeros(n);
    e0[0] = 1.0;
    let me = chol.solve(&e0);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    a.view_mut((n, 0), (n, n)).copy_from(&(-&mk));
    a.view_mut((n, n), (n, n)).copy_from(&(-&mc));
    let mut b = DVector::zeros(2 * n);
    b.rows_mut(n, n).copy_from(&me);
    // The outputs of a state x and a torque, through the accelerations x' gives.
    let dofs = plant.dofs();
    let nb = plant.parts().count();
    let ny = output_names(nb).len();
    let free: Vec<(usize, usize)> = (FIRST_FREE..dofs)
        .filter_map(|d| plant.compact(d).map(|c| (d, 1 + c)))
        .collect();
    let mut more = vec![(0.0, 0.0); nb - 1];
    let mut outputs = |x: &DVector<f64>, xd: &DVector<f64>| -> Vec<f64> {
        let full = |v: &[f64]| {
            let mut q = vec![0.0; dofs];
            for &(d, c) in &free {
                q[d] = v[c];
            }
            q
        };
        let (q, qd, qdd) = (
            full(&x.as_slice()[..n]),
            full(&x.as_slice()[n..]),
            full(&xd.as_slice()[n..]),
        );
        let ((s0, m0), _) = plant.root_reaction(xd[n], &qdd, x[n], &q, &qd, 1.0, 0.0, [0.0; 2]);
        let mut y = vec![x[0], x[n], s0, m0, plant.tip_deflection(&q)];
        plant.more_root_forces(xd[n], &qdd, x[n], &q, &qd, &mut more);
        for (k, &(s, m)) in more.iter().enumerate() {
            y.extend([s, m, plant.tip_deflection_of(k + 1, &q)]);
        }
        y
    };
    let mut cm = DMatrix::zeros(ny, 2 * n);
    for j in 0..2 * n {
        let mut x = DVector::zeros(2 * n);
        x[j] = 1.0;
        // A e_j is A's column j.
        let xd = a.column(j).into_owned();
        let y = outputs(&x, &xd);
        for (r, v) in y.into_iter().enumerate() {
            cm[(r, j)] = v;
        }
    }
    let yd = outputs(&DVector::zeros(2 * n), &b);
    Ok(StateSpace {
        a,
        b,
        c: cm,
        d: DVector::from_column_slice(&yd),
        l0: plant.parts().map(|b| b.params.l0).collect(),
    })
}

/// The law's blocks.
pub fn law_blocks(ctrl: &dyn Controller) -> LawBlocks {
    let law = ctrl.law();
    let ns = law.n_states();
    let mut b = DMatrix::zeros(ns, 3);
    for k in 0..ns {
        b[(k, 0)] = law.b_theta[k];
        b[(k, 1)] = law.b_rate[k];
        b[(k, 2)] = law.b_t[k];
    }
    LawBlocks {
        a: DMatrix::from_row_slice(ns, ns, &law.a),
        b,
        c: DMatrix::from_row_slice(1, ns, &law.c),
        d: DMatrix::from_row_slice(1, 3, &[law.d_theta, law.d_rate, law.d_t]),
        b_tau: DVector::from_vec(ctrl.torque_input()),
    }
}

/// `ss` closed with `law` (its `T = sum_k (l0_k S0_k - M0_k)` formed from the outputs): the
/// closed-loop state matrix over `(x, xi)`.
pub fn close(ss: &StateSpace, law: &LawBlocks) -> DMatrix<f64> {
    let nx = ss.a.nrows();
    let ns = law.a.nrows();
    // y_law = Cy x + Dy tau, with rows theta, thetadot, T.
    let mut cy = DMatrix::zeros(3, nx);
    cy.row_mut(0).copy_from(&ss.c.row(0));
    cy.row_mut(1).copy_from(&ss.c.row(1));
    let mut dy = DVector::from_column_slice(&[ss.d[0], ss.d[1], 0.0]);
    for (k, &l0) in ss.l0.iter().enumerate() {
        let (rs, rm) = StateSpace::root_rows(k);
        let t = ss.c.row(rs) * l0 - ss.c.row(rm);
        cy.set_row(2, &(cy.row(2) + t));
        dy[2] += l0 * ss.d[rs] - ss.d[rm];
    }
    // tau = Dl (Cy x + Dy tau) + Cl xi  =>  tau = (Dl Cy x + Cl xi) / (1 - Dl Dy).
    let s = 1.0 / (1.0 - (law.d.row(0) * &dy)[0]);
    let kx = (law.d.row(0) * &cy) * s;
    let kxi = law.c.row(0) * s;
    let mut f = DMatrix::zeros(nx + ns, nx + ns);
    f.view_mut((0, 0), (nx, nx))
        .copy_from(&(&ss.a + &ss.b * &kx));
    f.view_mut((0, nx), (nx, ns)).copy_from(&(&ss.b * &kxi));
    // xi' = A xi + B (Cy x + Dy tau).
    let byt = &law.b * &dy;
    f.view_mut((nx, 0), (ns, nx))
        .copy_from(&(&law.b * &cy + &byt * &kx));
    f.view_mut((nx, nx), (ns, ns))
        .copy_from(&(&law.a + &byt * &kxi));
    f
}
