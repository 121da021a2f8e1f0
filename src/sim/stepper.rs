//! The interface between the loop and a time integrator, and what the integrators share.
//!
//! A [`Stepper`] advances the [`State`] of a [`Model`] by one step. It owns its factored
//! step matrix, its workspace and the bookkeeping of its fused passes; the loop in
//! [`super::Simulation`] calls it through this trait and holds nothing specific to a scheme.
//!
//! Every scheme also needs the *instantaneous* system, the step equations with `dt -> 0`:
//! it gives consistent accelerations, torque, law rates and root forces for a given state,
//! at `t = 0`, after a law changes its parameters and, under Gauss-Legendre, at every step's
//! end. [`Instantaneous`] holds it, with [`assemble`], which builds the one-time-level
//! matrix for the Newmark family and for the instantaneous system alike.

use super::config::{Ablation, AlgebraicLoop, RootForces};
use super::error::SimError;
use crate::control::{Controller, LinearLaw};
use crate::plant::{dot, EndOfStep, ExactPlant, Plant, FIRST_FREE};
use slewlab_solvers::bordered::{BorderedBand, BorderedBuilder};

/// What a stepper advances: the discretized plant and the law, with the law's linear
/// coefficients (Eq. 71 and its dynamic extensions), fixed for the run.
pub struct Model {
    pub plant: Plant,
    /// The geometrically exact model, when the scenario asks for it: then it is the one
    /// that moves, and `plant` its linearization on the same mesh (for the analyses).
    pub exact: Option<ExactPlant>,
    pub controller: Box<dyn Controller>,
    pub law: LinearLaw,
}

/// The state at the current time level.
#[derive(Debug, Clone)]
pub struct State {
    pub step: u64,
    pub theta: f64,
    pub theta_dot: f64,
    pub theta_ddot: f64,
    pub tau: f64,
    pub xi: Vec<f64>,
    pub xid: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The accelerations in `[..n]`; past them scratch, the border's unknowns of a solve:
    /// the vector has a right-hand side's layout ([`Instantaneous::solve`]), so that a solve
    /// can trade the two.
    pub qdd: Vec<f64>,
    pub s0: f64,
    pub m0: f64,
    /// `(S0, M0)` of beams 2, 3, ... (`s0`, `m0` are beam 1's).
    pub more_roots: Vec<(f64, f64)>,
}

impl State {
    /// The geometrically exact plant at rest in the hub frame, spinning with the hub:
    /// `V = theta_dot J X`; `qdd` holds the last step's mean rate of `V`.
    pub fn at_rest_exact(
        p: &ExactPlant,
        ns: usize,
        theta: f64,
        theta_dot: f64,
        xi: Vec<f64>,
    ) -> Self {
        let n = p.dofs();
        Self {
            qd: p.rigid_velocity(theta_dot),
            qdd: vec![0.0; n],
            more_roots: vec![(0.0, 0.0); p.more.len()],
            ..Self::resting(n, ns, theta, theta_dot, xi)
        }
    }

    fn resting(n: usize, ns: usize, theta: f64, theta_dot: f64, xi: Vec<f64>) -> Self {
        Self {
            step: 0,
            theta,
            theta_dot,
            theta_ddot: 0.0,
            tau: 0.0,
            xi,
            xid: vec![0.0; ns],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: Vec::new(),
            s0: 0.0,
            m0: 0.0,
            more_roots: Vec::new(),
        }
    }

    /// The plant at rest in the hub frame with the hub at `theta`, `theta_dot`, and the
    /// law's states `xi`.
    pub fn at_rest(p: &Plant, ns: usize, theta: f64, theta_dot: f64, xi: Vec<f64>) -> Self {
        Self {
            qdd: vec![0.0; rhs_len(p, ns)],
            more_roots: vec![(0.0, 0.0); p.more.len()],
            ..Self::resting(p.dofs(), ns, theta, theta_dot, xi)
        }
    }
}

/// The length of a one-level right-hand side in the DOFs' layout: the clamped DOFs
/// `[..FIRST_FREE]`, always zero, then the free DOFs and the border's unknowns
/// (`thetaddot`, `tau`, the law's `xidot`), which the solver sees as `[FIRST_FREE..]`.
pub fn rhs_len(p: &Plant, ns: usize) -> usize {
    FIRST_FREE + p.free_dofs() + 2 + ns
}

/// A stepper's own history, which a checkpoint must carry for the run to continue to the
/// bit: HHT's weighted internal forces and moment, and the internal part of the root rows
/// at the last time level.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    pub fint_prev: Vec<f64>,
    pub moment_prev: f64,
    pub root_prev: [f64; 2],
    /// A scheme's own further history, empty for the linear model's: the energy-momentum
    /// step keeps the point its frozen Newton matrix was built at.
    pub extra: Vec<f64>,
}

impl History {
    /// No history yet, for a beam of `n` DOFs.
    pub fn new(n: usize) -> Self {
        Self {
            fint_prev: vec![0.0; n],
            moment_prev: 0.0,
            root_prev: [0.0; 2],
            extra: Vec::new(),
        }
    }

    /// Takes `h`'s values, keeping this history's storage.
    pub fn restore(&mut self, h: History) {
        self.fint_prev.copy_from_slice(&h.fint_prev);
        self.moment_prev = h.moment_prev;
        self.root_prev = h.root_prev;
        self.extra = h.extra;
    }
}

/// The energies a step's own passes formed for the state at `step`, if `end` is of that step.
pub fn energies_at(end: Option<(u64, EndOfStep)>, step: u64) -> Option<EndOfStep> {
    match end {
        Some((s, e)) if s == step => Some(e),
        _ => None,
    }
}

/// A time integrator for the [`Model`]'s equations (see the module docs of [`super`]).
pub trait Stepper {
    /// Makes the state consistent at `t = 0`: accelerations, torque, law rates and root
    /// forces, and whatever history the scheme keeps.
    fn start(&mut self, m: &Model, st: &mut State) {
        self.restart(m, st);
    }

    /// Makes the accelerations, torque, law rates and root forces consistent with the
    /// state as it is (after a law changed its parameters).
    fn restart(&mut self, m: &Model, st: &mut State);

    /// Advances one step and returns the change of the Lyapunov function that the theory
    /// predicts for it. Allocates nothing.
    fn step(&mut self, m: &Model, st: &mut State) -> f64;

    /// The end state's energies, when the step that ended at `step` formed them in its own
    /// passes.
    fn end_energies(&self, step: u64) -> Option<EndOfStep>;

    /// Forgets what the passes of earlier steps left ready: the state was set from outside.
    fn forget(&mut self);

    /// The history a checkpoint carries.
    fn history(&self) -> History;

    /// Restores the history of a checkpoint (sizes checked by the caller).
    fn set_history(&mut self, h: History);

    /// Factorizations made (the step matrix and the instantaneous one).
    fn factorizations(&self) -> usize {
        2
    }

    /// How a collocation scheme solves its stages (`None` for the Newmark family).
    fn stage_solve(&self) -> Option<super::config::StageSolve> {
        None
    }

    /// Signals the scheme records beside the common ones, `(path, units, description)`.
    fn signals(&self) -> &'static [(&'static str, &'static str, &'static str)] {
        &[]
    }

    /// Their values after the last step (or the start), in the same order.
    fn signal_values(&self, _out: &mut [f64]) {}

    /// The scheme in words, when it is not the integrator's own ([`super::Integrator::describe`]).
    fn describe(&self) -> Option<&'static str> {
        None
    }

    /// Why the last step failed, if it did (a Newton iteration that did not converge).
    fn failure(&self) -> Option<&str> {
        None
    }
}

/// The instantaneous (dt = 0) system, factored: `M a = F - C v - K u` with the law and its
/// loop, at the current state.
pub struct Instantaneous {
    lu: BorderedBand,
    ablation: Ablation,
    dt: f64,
}

impl Instantaneous {
    /// Assembles and factors the instantaneous matrix.
    pub fn new(m: &Model, ablation: Ablation, dt: f64) -> Result<Self, SimError> {
        let p = &m.plant;
        let nf = p.free_dofs();
        let mut b0 = BorderedBuilder::new(nf, 2 + m.law.n_states(), p.mass.kd());
        // At t = 0 a lagged loop has no previous T: start consistent, as the method does.
        let consistent = Ablation {
            algebraic_loop: AlgebraicLoop::Implicit,
            ..ablation
        };
        assemble(p, &m.law, 0.0, 0.0, 0.0, 1.0, consistent, &mut |r, c, v| {
            b0.add(r, c, v)
        });
        Ok(Self {
            lu: b0.factor()?,
            ablation,
            dt,
        })
    }

    /// Solves for consistent accelerations, torque, law rates and root forces at the
    /// current state, with `rhs` (of [`rhs_len`]) and `fint`, `e` as workspace. The
    /// solution becomes `st.qdd` as it is: `rhs` and `st.qdd` trade places. Returns the
    /// internal part of the root rows ([`Plant::root_reaction`]).
    pub fn solve(
        &mut self,
        m: &Model,
        st: &mut State,
        rhs: &mut Vec<f64>,
        fint: &mut [f64],
        e: &mut [f64],
    ) -> [f64; 2] {
        let p = &m.plant;
        let t = st.step as f64 * self.dt;
        let (n, nf) = (p.dofs(), p.free_dofs());
        // Without drag, the forces go straight into the right-hand side (the same numbers).
        if p.damp_mass() == 0.0 {
            p.internal_force_set_free(-1.0, &st.q, &st.qd, &mut rhs[FIRST_FREE..n]);
        } else {
            fint.iter_mut().for_each(|v| *v = 0.0);
            p.internal_force_add(-1.0, st.theta_dot, &st.q, &st.qd, fint);
            rhs[FIRST_FREE..n].copy_from_slice(&fint[FIRST_FREE..]);
            p.clear_inner_roots(&mut rhs[FIRST_FREE..n], 1);
        }
        let moment = -p.internal_moment(st.theta_dot, &st.qd);
        let known_t = match self.ablation.root_forces {
            RootForces::Reaction => 0.0,
            RootForces::ShapeDerivatives => derivative_torque(p, &st.q, &st.qd),
        };
        fill_border_rhs(
            &mut rhs[FIRST_FREE..],
            nf,
            moment,
            &m.law,
            m.controller.as_ref(),
            t,
            st.theta,
            st.theta_dot,
            &st.xi,
            e,
            known_t,
        );
        if !m.law.t_beams.is_empty() {
            rhs[n + 1] += p.torques_known(&m.law.t_beams, st.theta_dot, &st.q, &st.qd, 0.0);
        }
        self.lu.solve_in_place(&mut rhs[FIRST_FREE..]);
        std::mem::swap(&mut st.qdd, rhs);
        st.theta_ddot = st.qdd[n];
        st.tau = st.qdd[n + 1];
        st.xid.copy_from_slice(&st.qdd[n + 2..]);
        recover_root_forces(p, self.ablation.root_forces, st)
    }
}

/// S0 and M0 from the unweighted root rows at the current state and accelerations; returns
/// the internal part of those rows.
pub fn recover_root_forces(p: &Plant, rf: RootForces, st: &mut State) -> [f64; 2] {
    let ((s0, m0), ri) = p.root_reaction(
        st.theta_ddot,
        &st.qdd[..st.q.len()],
        st.theta_dot,
        &st.q,
        &st.qd,
        1.0,
        0.0,
        [0.0; 2],
    );
    st.s0 = s0;
    st.m0 = m0;
    if !p.more.is_empty() {
        p.more_root_forces(
            st.theta_ddot,
            &st.qdd[..st.q.len()],
            st.theta_dot,
            &st.q,
            &st.qd,
            &mut st.more_roots,
        );
    }
    if rf == RootForces::ShapeDerivatives {
        (st.s0, st.m0) = p.root_forces_by_derivatives(&st.q, &st.qd);
    }
    ri
}

/// The right-hand side's rows after the `nf` free DOFs' (which the caller fills): `moment`
/// (theta row), the law's output row and its state rows, all with the predictors of the step.
#[allow(clippy::too_many_arguments)]
pub fn fill_border_rhs(
    rhs: &mut [f64],
    nf: usize,
    moment: f64,
    law: &LinearLaw,
    ctrl: &dyn Controller,
    t: f64,
    theta: f64,
    rate: f64,
    xi: &[f64],
    e: &mut [f64],
    known_t: f64,
) {
    rhs[nf] = moment;
    let u = ctrl.exogenous(t, e);
    rhs[nf + 1] = u + law.d_theta * theta + law.d_rate * rate + dot(&law.c, xi) + law.d_t * known_t;
    let ns = law.n_states();
    for k in 0..ns {
        rhs[nf + 2 + k] = e[k]
            + dot(&law.a[k * ns..(k + 1) * ns], xi)
            + law.b_theta[k] * theta
            + law.b_rate[k] * rate
            + law.b_t[k] * known_t;
    }
}

/// The shape-derivative `T` of the predictors (the ablation), from
/// [`Plant::derivative_torque_coefficients`].
pub fn derivative_torque(p: &Plant, q: &[f64], qd: &[f64]) -> f64 {
    let c = p.derivative_torque_coefficients();
    let bk = p.damp_stiff();
    c[0] * (q[2] + bk * qd[2]) + c[1] * (q[3] + bk * qd[3])
}

/// The one-time-level step matrix for correctors `v = v~ + cv a`, `u = u~ + cu a`, states
/// `xi = xi~ + hs xidot`, and HHT weight `s = 1 + alpha`. `cv = cu = hs = 0` gives the
/// matrix of the instantaneous problem.
#[allow(clippy::too_many_arguments)]
pub fn assemble(
    p: &Plant,
    law: &LinearLaw,
    cv: f64,
    cu: f64,
    hs: f64,
    s: f64,
    ab: Ablation,
    add: &mut dyn FnMut(usize, usize, f64),
) {
    let nf = p.free_dofs();
    let (ith, itau) = (nf, nf + 1);
    let ns = law.n_states();
    let ir = p.params.ir;
    let coef_m = 1.0 + s * cv * p.damp_mass();
    // Each beam's own Kelvin-Voigt time; the matrices are block diagonal.
    let coef_k = |i: usize| s * (cv * p.damp_stiff_at(i) + cu);
    for (i, j, v) in p.mass.upper_entries() {
        if !p.is_clamped(i) && !p.is_clamped(j) {
            let val = coef_m * v + coef_k(i) * p.stiffness.get(i, j);
            let (a, b) = (i - FIRST_FREE, j - FIRST_FREE);
            add(a, b, val);
            if a != b {
                add(b, a, val);
            }
        }
    }
    for i in (FIRST_FREE..p.dofs()).filter(|&i| !p.is_clamped(i)) {
        let v = coef_m * p.m_r[i];
        add(i - FIRST_FREE, ith, v);
        add(ith, i - FIRST_FREE, v);
    }
    // The other beams' roots: rows of the identity, with zero right-hand sides.
    for i in p.inner_roots() {
        add(i - FIRST_FREE, i - FIRST_FREE, 1.0);
    }
    add(ith, ith, ir + coef_m * p.i_beam);
    add(ith, itau, -1.0);
    // How T enters the law rows: implicitly as T = tau - I_r thetaddot (the method); as
    // the shape-derivative T of the new displacements (ablation a); or not at all, its
    // lagged value being on the right-hand side (ablation b).
    let implicit = ab == Ablation::default();
    let sd = ab.algebraic_loop == AlgebraicLoop::Implicit
        && ab.root_forces == RootForces::ShapeDerivatives;
    let tc = p.derivative_torque_coefficients();
    let sd_coef = cu + p.damp_stiff() * cv;
    let t_terms = |add: &mut dyn FnMut(usize, usize, f64), row: usize, g: f64| {
        if implicit {
            add(row, ith, g * ir);
            add(row, itau, -g);
        } else if sd {
            add(row, 0, -g * tc[0] * sd_coef);
            add(row, 1, -g * tc[1] * sd_coef);
        }
    };
    if law.drive {
        // A prescribed motion: thetaddot = u(t), and the hub row gives tau.
        add(itau, ith, 1.0);
        return;
    }
    add(itau, ith, -law.d_theta * cu - law.d_rate * cv);
    add(itau, itau, 1.0);
    t_terms(add, itau, law.d_t);
    // A weight per beam: beams 2, 3, ... each feed their own T_k back, from their root rows
    // with the coefficients of the beam's rows here (the scenario allows it only with the
    // method's loop).
    for (k, &w) in law.t_beams.iter().enumerate() {
        let r = p.torque_row(k + 1);
        let ck = s * (cv * r.bk + cu);
        for j in 0..2 {
            add(
                itau,
                r.dofs[j] - FIRST_FREE,
                -w * (coef_m * r.mass[j] + ck * r.stiff[j]),
            );
        }
        add(itau, ith, -w * coef_m * r.hub);
    }
    for k in 0..ns {
        add(itau, itau + 1 + k, -law.c[k] * hs);
    }
    for k in 0..ns {
        let row = itau + 1 + k;
        add(row, row, 1.0);
        for j in 0..ns {
            add(row, itau + 1 + j, -law.a[k * ns + j] * hs);
        }
        add(row, ith, -law.b_theta[k] * cu - law.b_rate[k] * cv);
        t_terms(add, row, law.b_t[k]);
    }
}
