//! Two-stage collocation (Gauss-Legendre, Radau IIA; see `slewlab_solvers::collocation`)
//! for the mechanical unknowns and the law's states alike.
//!
//! Each step solves the equations of [`super::newmark`] at both stages at once, with stage
//! positions `x_n + h c_i v_n + h^2 (A^2 a)_i` and velocities `v_n + h (A a)_i`. The stages
//! couple through the tableau `A` alone, and `A` has complex eigenvalues, so the coupled
//! system reduces to one complex symmetric system of the beam's size and half-bandwidth
//! ([`StageSolve::Complex`], `slewlab_solvers::csym`), with the border along. The real
//! system of both stages, interleaved per DOF so that it keeps a band, is kept as the
//! reference ([`StageSolve::Real`]).
//!
//! Radau IIA is stiffly accurate: its end-point torque and root forces are stage 2's, and
//! without drag one pass at the step's end gives the energies, both stage dissipations and
//! the next step's stage forces. Gauss-Legendre's end point comes from the instantaneous
//! (dt = 0) system at the new state. Gauss-Legendre keeps the discrete Lyapunov identity
//! with the rate at the two Gauss points, `dM = h sum_i b_i rate(Y_i)`; Radau IIA loses a
//! further non-negative numerical dissipation each step.

use super::config::{RootForces, SimConfig, StageSolve};
use super::error::SimError;
use super::stepper::{
    energies_at, recover_root_forces, rhs_len, History, Instantaneous, Model, State, Stepper,
};
use crate::control::{LinearLaw, Midpoint};
use crate::plant::{dot, EndOfStep, Plant, FIRST_FREE};
use slewlab_solvers::bordered::{BorderedBand, BorderedBuilder};
use slewlab_solvers::collocation::Tableau;
use slewlab_solvers::csym::{CsymBordered, CsymBuilder, StagePairs, C64};

/// A two-stage collocation stepper: its factored stage system, the instantaneous system
/// and the workspace.
pub struct Collocation {
    tab: Tableau,
    dt: f64,
    lu: StepMatrix,
    inst: Instantaneous,
    /// The stages' right-hand side and then their solution, each unknown as its two stages.
    rhs_stages: Vec<f64>,
    /// The instantaneous solve's right-hand side, in the DOFs' layout ([`rhs_len`]).
    rhs: Vec<f64>,
    fint: Vec<f64>,
    /// Scratch of the beam's size: the dissipation's, with drag.
    qbuf: Vec<f64>,
    /// Both stages interleaved, `2 j + i` (DOF j, stage i), clamped DOFs zero.
    pair: Vec<f64>,
    /// The step whose stage forces `pair` already holds, from the end pass of the step
    /// before; `None` when it must compute them.
    pair_for: Option<u64>,
    /// The energies of the state at a step, from the step's own passes.
    end_of_step: Option<(u64, EndOfStep)>,
    /// The internal part of the root rows at the last instantaneous solve, which a
    /// checkpoint carries as it carries the Newmark family's history. The rest of that
    /// history the collocation schemes do not use: it stays as it came (zero in the runs
    /// they write).
    hist: History,
    xi_buf: Vec<f64>,
    e: Vec<f64>,
}

impl Collocation {
    /// Assembles and factors the stage system (one complex system or, with
    /// [`StageSolve::Real`], both real stages) and the instantaneous one.
    pub fn new(m: &Model, tab: Tableau, cfg: &SimConfig) -> Result<Self, SimError> {
        let p = &m.plant;
        let ns = m.law.n_states();
        let (n, nf) = (p.dofs(), p.free_dofs());
        let nb = 2 + ns;
        let kd = p.mass.kd();
        let inst = Instantaneous::new(m, cfg.ablation, cfg.dt)?;
        let lu = match StagePairs::from_tableau(tab.a) {
            Some(pairs) if cfg.stage_solve == StageSolve::Complex => {
                let mut bld = CsymBuilder::new(nf, nb, kd);
                let coupling = Coupling::complex(cfg.dt, &pairs);
                assemble_collocation(p, &m.law, &coupling, &mut |r, c, v| bld.add(r, c, v));
                StepMatrix::Pairs(bld.factor()?, pairs)
            }
            _ => {
                // Stages interleaved per DOF keep the band: half-bandwidth 2 kd + 1.
                let mut bld = BorderedBuilder::new(2 * nf, 2 * nb, 2 * kd + 1);
                let coupling = Coupling::real(cfg.dt, &tab);
                assemble_collocation(p, &m.law, &coupling, &mut |r, c, v| bld.add(r, c, v));
                StepMatrix::Band(bld.factor()?)
            }
        };
        Ok(Self {
            tab,
            dt: cfg.dt,
            lu,
            inst,
            rhs_stages: vec![0.0; 2 * (nf + nb)],
            rhs: vec![0.0; rhs_len(p, ns)],
            fint: vec![0.0; n],
            qbuf: vec![0.0; n],
            pair: vec![0.0; 2 * n],
            pair_for: None,
            end_of_step: None,
            hist: History::new(n),
            xi_buf: vec![0.0; ns],
            e: vec![0.0; ns],
        })
    }

    // Two-stage collocation: unknowns (qddot, thetaddot, tau, xidot) at both stages,
    // stage positions x_n + h c_i v_n + h^2 (A^2 a)_i, velocities v_n + h (A a)_i.
    fn step_collocation(&mut self, m: &Model, st: &mut State) -> f64 {
        let tab = self.tab;
        let p = &m.plant;
        let h = self.dt;
        let nf = p.free_dofs();
        let ns = m.law.n_states();
        let nb = 2 + ns;
        let (ga, gc, gb) = (tab.a, tab.c, tab.b);
        let a2 = tab.a_squared();
        let ba = tab.b_a();
        let t0 = st.step as f64 * h;
        let rs = &mut self.rhs_stages;
        let border = 2 * nf;
        let shift = [h * gc[0], h * gc[1]];
        // Without drag, a stiffly accurate step ends with one pass that gives the energies,
        // both stage dissipations and the next step's stage forces.
        let end_pass = tab.is_stiffly_accurate() && p.damp_mass() == 0.0;
        // Both stages' forces at the stage predictors q + h c_i qd, in one pass; Radau IIA's
        // end pass of the step before formed them already.
        let ready = self.pair_for == Some(st.step);
        self.pair_for = None;
        if p.damp_mass() == 0.0 {
            // No drag: the forces go straight into the right-hand side, and the stages share
            // only the point load, at most 4 entries.
            if ready {
                rs[..border].copy_from_slice(&self.pair[2 * FIRST_FREE..]);
            } else {
                p.stiffness_force_pair_set_free(-1.0, &st.q, &st.qd, shift, &mut rs[..border]);
            }
            for &(i, f) in &p.load {
                if !p.is_clamped(i) {
                    rs[2 * (i - FIRST_FREE)] += f;
                    rs[2 * (i - FIRST_FREE) + 1] += f;
                }
            }
        } else {
            if !ready {
                self.pair.iter_mut().for_each(|v| *v = 0.0);
                p.stiffness_force_pair_add(-1.0, &st.q, &st.qd, shift, &mut self.pair);
            }
            self.fint.iter_mut().for_each(|v| *v = 0.0);
            p.drag_and_load_add(-1.0, st.theta_dot, &st.qd, &mut self.fint);
            for ((r, f2), f) in rs[..border]
                .chunks_exact_mut(2)
                .zip(self.pair[2 * FIRST_FREE..].chunks_exact(2))
                .zip(&self.fint[FIRST_FREE..])
            {
                r[0] = f2[0] + f;
                r[1] = f2[1] + f;
            }
            p.clear_inner_roots(&mut rs[..border], 2);
        }
        let moment = -p.internal_moment(st.theta_dot, &st.qd);
        for i in 0..2 {
            rs[border + i] = moment;
            let th_i = st.theta + h * gc[i] * st.theta_dot;
            let u = m.controller.exogenous(t0 + gc[i] * h, &mut self.e);
            let law = &m.law;
            rs[border + 2 + i] =
                u + law.d_theta * th_i + law.d_rate * st.theta_dot + dot(&law.c, &st.xi);
            if !law.t_beams.is_empty() {
                // A weight per beam: each beam's known torque at the stage's predictor.
                rs[border + 2 + i] +=
                    p.torques_known(&law.t_beams, st.theta_dot, &st.q, &st.qd, shift[i]);
            }
            for k in 0..ns {
                rs[border + 4 + 2 * k + i] = self.e[k]
                    + dot(&law.a[k * ns..(k + 1) * ns], &st.xi)
                    + law.b_theta[k] * th_i
                    + law.b_rate[k] * st.theta_dot;
            }
        }
        self.lu.solve_in_place(rs);
        let rs = &self.rhs_stages;
        let thdd = [rs[border], rs[border + 1]];
        let tau = [rs[border + 2], rs[border + 3]];
        let xid = |j: usize, k: usize| rs[border + 4 + 2 * k + j];
        debug_assert_eq!(rs.len(), 2 * (nf + nb));

        // The rate of M at each stage: dM = h sum_i b_i rate(Y_i), exactly for Gauss-Legendre,
        // minus a non-negative numerical dissipation for Radau IIA. The law's part here, the
        // beam's dissipation (from the stage velocities) once it is known.
        let (_, bw) = m.controller.weights();
        let rates = [0, 1].map(|i| st.theta_dot + h * (ga[i][0] * thdd[0] + ga[i][1] * thdd[1]));
        let coef = [0, 1].map(|i| [h * ga[i][0], h * ga[i][1]]);
        let diss = if end_pass {
            None
        } else if p.damp_mass() == 0.0 {
            Some(p.dissipation_pair_free(&st.qd, &rs[..border], coef))
        } else {
            self.pair[2 * FIRST_FREE..].copy_from_slice(&rs[..border]);
            self.pair[..2 * FIRST_FREE]
                .iter_mut()
                .for_each(|v| *v = 0.0);
            Some(p.dissipation_pair(rates, &st.qd, &self.pair, coef, &mut self.qbuf))
        };
        // A weight per beam: what it adds to b D_beam at each stage, from the step's start.
        let extra = m
            .controller
            .beam_weights()
            .map(|bw| p.extra_dissipation_pair(bw, &st.qd, &rs[..border], coef));
        let mut predicted = 0.0;
        for i in 0..2 {
            for k in 0..ns {
                self.xi_buf[k] = st.xi[k] + h * (ga[i][0] * xid(0, k) + ga[i][1] * xid(1, k));
            }
            let th_i = st.theta
                + h * gc[i] * st.theta_dot
                + h * h * (a2[i][0] * thdd[0] + a2[i][1] * thdd[1]);
            let rate_i = rates[i];
            let pt = Midpoint {
                t: t0 + gc[i] * h,
                theta: th_i,
                theta_dot: rate_i,
                tau: tau[i],
                t_root: tau[i] - p.params.ir * thdd[i],
                xi: &self.xi_buf,
            };
            predicted += h * gb[i] * m.controller.rate(&pt);
        }

        let (cq, cv) = ([h * h * ba[0], h * h * ba[1]], [h * gb[0], h * gb[1]]);
        for ((q, qd), a) in st.q[FIRST_FREE..]
            .iter_mut()
            .zip(&mut st.qd[FIRST_FREE..])
            .zip(rs[..border].chunks_exact(2))
        {
            *q += h * *qd + cq[0] * a[0] + cq[1] * a[1];
            *qd += cv[0] * a[0] + cv[1] * a[1];
        }
        st.theta += h * st.theta_dot + h * h * (ba[0] * thdd[0] + ba[1] * thdd[1]);
        st.theta_dot += h * (gb[0] * thdd[0] + gb[1] * thdd[1]);
        for k in 0..ns {
            st.xi[k] += h * (gb[0] * xid(0, k) + gb[1] * xid(1, k));
        }
        st.step += 1;
        if tab.is_stiffly_accurate() {
            // The end state is stage 2, whose accelerations, torque and law rates already
            // satisfy the equations at t_{n+1}: no further solve.
            let rs = &self.rhs_stages;
            for (qdd, a) in st.qdd[FIRST_FREE..st.q.len()]
                .iter_mut()
                .zip(rs[..border].chunks_exact(2))
            {
                *qdd = a[1];
            }
            st.theta_ddot = thdd[1];
            st.tau = tau[1];
            for k in 0..ns {
                st.xid[k] = rs[border + 4 + 2 * k + 1];
            }
            recover_root_forces(p, RootForces::Reaction, st);
        } else {
            // Accelerations, torque and root forces at t_{n+1} from the end state.
            self.restart(m, st);
        }
        let diss = match diss {
            Some(d) => {
                // The monitor's energies and the angular momentum from one pass.
                let e = m.plant.state_energies(st.theta_dot, &st.q, &st.qd);
                self.end_of_step = Some((st.step, e));
                d
            }
            None => {
                // Stage 2 is the end state; stage 1's velocity differs from it by
                // h sum_j (a_1j - b_j) a_j.
                let coef = [h * (ga[0][0] - gb[0]), h * (ga[0][1] - gb[1])];
                let (e, d) = m.plant.end_pass(
                    st.theta_dot,
                    &st.q,
                    &st.qd,
                    shift,
                    &self.rhs_stages[..border],
                    coef,
                    &mut self.pair,
                );
                self.pair_for = Some(st.step);
                self.end_of_step = Some((st.step, e));
                d
            }
        };
        let extra = extra.map_or(0.0, |x| h * (gb[0] * x[0] + gb[1] * x[1]));
        predicted - bw * h * (gb[0] * diss[0] + gb[1] * diss[1]) - extra
    }
}

impl Stepper for Collocation {
    fn restart(&mut self, m: &Model, st: &mut State) {
        self.hist.root_prev = self
            .inst
            .solve(m, st, &mut self.rhs, &mut self.fint, &mut self.e);
    }

    fn step(&mut self, m: &Model, st: &mut State) -> f64 {
        self.step_collocation(m, st)
    }

    fn end_energies(&self, step: u64) -> Option<EndOfStep> {
        energies_at(self.end_of_step, step)
    }

    fn forget(&mut self) {
        self.pair_for = None;
        self.end_of_step = None;
    }

    fn history(&self) -> History {
        self.hist.clone()
    }

    fn set_history(&mut self, h: History) {
        self.hist.restore(h);
    }

    fn stage_solve(&self) -> Option<StageSolve> {
        Some(match self.lu {
            StepMatrix::Pairs(..) => StageSolve::Complex,
            StepMatrix::Band(_) => StageSolve::Real,
        })
    }
}

/// A factored step matrix.
enum StepMatrix {
    Band(BorderedBand),
    /// A collocation step's stages as one complex system, with the map of its real pairs.
    Pairs(CsymBordered, StagePairs),
}

impl StepMatrix {
    fn solve_in_place(&mut self, rhs: &mut [f64]) {
        match self {
            Self::Band(b) => b.solve_in_place(rhs),
            Self::Pairs(c, pairs) => c.solve_pairs_in_place(pairs, rhs),
        }
    }
}

/// How the stages of a two-stage collocation step couple: stage `i`'s equations take stage
/// `j`'s accelerations through `d_ij M + a_ij C + a2_ij K`. Either both real stages
/// (`d = I`, `a = h A`, `a2 = h^2 A^2`) or, through the tableau's complex eigenvalue
/// `lambda` ([`StagePairs`]), one complex stage (`d = 1`, `a = h lambda`, `a2 = a^2`).
struct Coupling<T> {
    stages: usize,
    d: [[T; 2]; 2],
    a: [[T; 2]; 2],
    a2: [[T; 2]; 2],
}

impl Coupling<f64> {
    fn real(h: f64, tab: &Tableau) -> Self {
        let a2 = tab.a_squared();
        Self {
            stages: 2,
            d: [[1.0, 0.0], [0.0, 1.0]],
            a: tab.a.map(|r| r.map(|v| h * v)),
            a2: a2.map(|r| r.map(|v| h * h * v)),
        }
    }
}

impl Coupling<C64> {
    fn complex(h: f64, pairs: &StagePairs) -> Self {
        let (one, mu, zero) = (C64::new(1.0, 0.0), pairs.lambda * h, C64::default());
        Self {
            stages: 1,
            d: [[one, zero], [zero, zero]],
            a: [[mu, zero], [zero, zero]],
            a2: [[mu * mu, zero], [zero, zero]],
        }
    }
}

/// The two-stage collocation step matrix. Every unknown comes as its stages, `S u + i`
/// (unknown `u`, stage `i`, `S` stages of `coupling`): the beam DOFs first, which keeps a
/// band, then the border `thetaddot`, `tau` and the law's `xidot`.
///
/// ```text
/// stage i, beam and hub rows:  sum_j [d_ij M + a_ij C + a2_ij K] a_j - e_theta tau_i = rhs_i
/// stage i, law rows:           as in `assemble`, with theta_i, thetadot_i, xi_i the stage values
/// ```
fn assemble_collocation<T>(
    p: &Plant,
    law: &LinearLaw,
    coupling: &Coupling<T>,
    add: &mut dyn FnMut(usize, usize, T),
) where
    T: Copy
        + From<f64>
        + std::ops::Add<Output = T>
        + std::ops::Mul<f64, Output = T>
        + std::ops::Neg<Output = T>,
{
    let nf = p.free_dofs();
    let ns = law.n_states();
    let Coupling { stages, d, a, a2 } = *coupling;
    let am = p.damp_mass();
    let ir = p.params.ir;
    let at = |u: usize, i: usize| stages * u + i;
    let th = |i: usize| at(nf, i);
    let tau = |i: usize| at(nf + 1, i);
    let xi = |i: usize, k: usize| at(nf + 2 + k, i);
    // Mass and stiffness coefficients of the (i, j) stage coupling.
    let cm = |i: usize, j: usize| d[i][j] + a[i][j] * am;
    // Each beam's own Kelvin-Voigt time `bk`; the matrices are block diagonal.
    let ck = |i: usize, j: usize, bk: f64| a[i][j] * bk + a2[i][j];
    let one = T::from(1.0);
    for (r, c, mv) in p.mass.upper_entries() {
        if p.is_clamped(r) || p.is_clamped(c) {
            continue;
        }
        let (kv, bk) = (p.stiffness.get(r, c), p.damp_stiff_at(r));
        let (ra, cb) = (r - FIRST_FREE, c - FIRST_FREE);
        for i in 0..stages {
            for j in 0..stages {
                let v = cm(i, j) * mv + ck(i, j, bk) * kv;
                add(at(ra, i), at(cb, j), v);
                if ra != cb {
                    add(at(cb, i), at(ra, j), v);
                }
            }
        }
    }
    // The other beams' roots: rows of the identity, with zero right-hand sides.
    for dof in p.inner_roots() {
        for i in 0..stages {
            add(at(dof - FIRST_FREE, i), at(dof - FIRST_FREE, i), one);
        }
    }
    for dof in (FIRST_FREE..p.dofs()).filter(|&d| !p.is_clamped(d)) {
        let u = dof - FIRST_FREE;
        for i in 0..stages {
            for j in 0..stages {
                let v = cm(i, j) * p.m_r[dof];
                add(at(u, i), th(j), v);
                add(th(i), at(u, j), v);
            }
        }
    }
    for i in 0..stages {
        for j in 0..stages {
            add(th(i), th(j), d[i][j] * ir + cm(i, j) * p.i_beam);
            // Law output row at stage i, with T_i = tau_i - I_r thetaddot_i.
            let dth = -(a2[i][j] * law.d_theta + a[i][j] * law.d_rate) + d[i][j] * (law.d_t * ir);
            add(tau(i), th(j), dth);
            for k in 0..ns {
                add(tau(i), xi(j, k), a[i][j] * -law.c[k]);
                let bth = -(a2[i][j] * law.b_theta[k] + a[i][j] * law.b_rate[k])
                    + d[i][j] * (law.b_t[k] * ir);
                add(xi(i, k), th(j), bth);
                for l in 0..ns {
                    let id = if k == l { d[i][j] } else { d[i][j] * 0.0 };
                    add(xi(i, k), xi(j, l), id + a[i][j] * -law.a[k * ns + l]);
                }
            }
        }
        // A weight per beam: beams 2, 3, ... each feed their own T_k back at the stage, from
        // their root rows coupled across the stages as the beam's rows are.
        for (k, &w) in law.t_beams.iter().enumerate() {
            let r = p.torque_row(k + 1);
            for j in 0..stages {
                for c in 0..2 {
                    let v = cm(i, j) * r.mass[c] + ck(i, j, r.bk) * r.stiff[c];
                    add(tau(i), at(r.dofs[c] - FIRST_FREE, j), v * -w);
                }
                add(tau(i), th(j), cm(i, j) * (-w * r.hub));
            }
        }
        add(th(i), tau(i), -one);
        add(tau(i), tau(i), one * (1.0 - law.d_t));
        for k in 0..ns {
            add(xi(i, k), tau(i), one * -law.b_t[k]);
        }
    }
}
