//! The Newmark family (average acceleration, HHT-alpha): one time level a step.
//!
//! Each step solves for `z = (qddot_free, thetaddot, tau, xidot)` at `t_{n+1}` with the
//! Newmark correctors `u = u~ + beta dt^2 a`, `v = v~ + gamma dt a` for the mechanical
//! unknowns, the trapezoidal rule `xi = xi_n + dt/2 (xidot_n + xidot)` for the law's states,
//! and HHT's weight `s = 1 + alpha` on the internal forces (`alpha = 0` for Newmark). With
//! average acceleration and the trapezoidal rule, `M(n+1) - M(n)` is exactly `dt` times the
//! rate at the step's midpoint (the discrete Lyapunov identity).
//!
//! A step without HHT's history, drag or the shape-derivative ablation (a *direct* step)
//! makes one pass over the beam besides the solve's two sweeps: after the solve,
//! [`Plant::newmark_correct_end_and_forces`] corrects the state, sums the monitor's energies
//! and writes the next step's beam forces. The right-hand side has the DOFs' layout, so the
//! solution becomes `qdd` as it is, and the old `qdd` the next right-hand side.

use super::config::{Ablation, AlgebraicLoop, RootForces, SimConfig};
use super::error::SimError;
use super::stepper::{
    assemble, derivative_torque, energies_at, fill_border_rhs, rhs_len, History, Instantaneous,
    Model, State, Stepper,
};
use crate::control::Midpoint;
use crate::plant::{EndOfStep, Plant, FIRST_FREE};
use slewlab_solvers::bordered::{BorderedBand, BorderedBuilder};
use slewlab_solvers::newmark::NewmarkParams;
use slewlab_solvers::wide::wide;

/// A Newmark-family stepper: its factored step matrix `M + gamma dt C + beta dt^2 K` with
/// the border, the instantaneous system, HHT's history and the workspace.
pub struct Newmark {
    nm: NewmarkParams,
    dt: f64,
    ablation: Ablation,
    lu: BorderedBand,
    inst: Instantaneous,
    /// A step's right-hand side and then its solution, in the DOFs' layout ([`rhs_len`]).
    rhs: Vec<f64>,
    fint: Vec<f64>,
    /// HHT's history, and the root rows' internal part at the last time level.
    hist: History,
    /// A step that is not direct: the predictions of `q`; `qd_prev` holds those of `qd`,
    /// then the midpoint velocity.
    qbuf: Vec<f64>,
    qd_prev: Vec<f64>,
    /// The step whose beam forces the free rows of `rhs` already hold, from the corrector's
    /// pass of a direct step before; `None` when it must form them.
    forces_for: Option<u64>,
    /// The energies of the state at a step, from the same pass.
    end_of_step: Option<(u64, EndOfStep)>,
    xi_prev: Vec<f64>,
    e: Vec<f64>,
    /// A weight per beam ([`crate::control::LinearLaw::t_beams`]): its steps read the
    /// predicted root rows, so they are not direct.
    weighted: bool,
    /// With a weight per beam, the step's start velocities and then its midpoint ones, for
    /// each beam's dissipation; empty otherwise.
    qd_mid: Vec<f64>,
}

impl Newmark {
    /// Assembles and factors the step matrix and the instantaneous one.
    pub fn new(m: &Model, nm: NewmarkParams, cfg: &SimConfig) -> Result<Self, SimError> {
        nm.validate()?;
        let p = &m.plant;
        let ns = m.law.n_states();
        let (n, nf) = (p.dofs(), p.free_dofs());
        let inst = Instantaneous::new(m, cfg.ablation, cfg.dt)?;
        let (cv, cu) = nm.corrector(cfg.dt);
        let mut bld = BorderedBuilder::new(nf, 2 + ns, p.mass.kd());
        let (dt, s) = (cfg.dt, 1.0 + nm.alpha);
        assemble(
            p,
            &m.law,
            cv,
            cu,
            0.5 * dt,
            s,
            cfg.ablation,
            &mut |r, c, v| bld.add(r, c, v),
        );
        Ok(Self {
            nm,
            dt,
            ablation: cfg.ablation,
            lu: bld.factor()?,
            inst,
            rhs: vec![0.0; rhs_len(p, ns)],
            fint: vec![0.0; n],
            hist: History::new(n),
            qbuf: vec![0.0; n],
            qd_prev: vec![0.0; n],
            forces_for: None,
            end_of_step: None,
            xi_prev: vec![0.0; ns],
            e: vec![0.0; ns],
            weighted: !m.law.t_beams.is_empty(),
            qd_mid: if m.law.t_beams.is_empty() {
                Vec::new()
            } else {
                vec![0.0; n]
            },
        })
    }

    /// Whether a step writes the forces straight into its right-hand side, from
    /// predictions it does not store: without HHT's history, drag or the shape-derivative
    /// ablation, which read the predicted state.
    fn direct(&self, p: &Plant) -> bool {
        self.nm.alpha == 0.0
            && p.damp_mass() == 0.0
            && !self.weighted
            && self.ablation.root_forces != RootForces::ShapeDerivatives
    }

    // HHT weights the previous step's internal forces: keep them for the next step.
    fn refresh_hht_history(&mut self, p: &Plant, st: &State) {
        self.hist.fint_prev.iter_mut().for_each(|v| *v = 0.0);
        p.internal_force_add(1.0, st.theta_dot, &st.q, &st.qd, &mut self.hist.fint_prev);
        self.hist.moment_prev = p.internal_moment(st.theta_dot, &st.qd);
    }

    fn step_newmark(&mut self, m: &Model, st: &mut State) -> f64 {
        let p = &m.plant;
        let nm = self.nm;
        let dt = self.dt;
        let (cv, cu) = nm.corrector(dt);
        let alpha = nm.alpha;
        let s = 1.0 + alpha;
        let hs = 0.5 * dt;
        let (n, nf) = (p.dofs(), p.free_dofs());
        let direct = self.direct(p);
        self.xi_prev.copy_from_slice(&st.xi);
        let (th0, rate0, tau0) = (st.theta, st.theta_dot, st.tau);
        let troot0 = p.hub_torque(st.s0, st.m0, &st.more_roots);

        // The beam's state stays the step's start until the corrector; xi holds its
        // predictor.
        let (th_p, rate_p) = nm.predict(dt, st.theta, st.theta_dot, st.theta_ddot);
        let pred = nm.predictor_coefficients(dt);
        // Without HHT's history, drag or the shape-derivative ablation, the forces go
        // straight into the right-hand side, from the predictions formed in the same pass
        // and not stored: the corrector forms them again. With them, the predictions are
        // stored, in `qbuf` and `qd_prev`. The step before, if direct, formed them already.
        if direct {
            if self.forces_for != Some(st.step) {
                p.predict_and_internal_force_set_free(
                    -s,
                    pred,
                    &st.q,
                    &st.qd,
                    &st.qdd[..n],
                    &mut self.rhs[FIRST_FREE..n],
                );
            }
        } else {
            // Zipped slices, not indices: no bounds checks, and the loop vectorizes (at
            // N = 4096 the indexed loops took a fifth of the step's instructions). `wide`:
            // four to a vector where the CPU has AVX2.
            wide(
                #[inline(always)]
                || {
                    for ((((q, qd), &qdd), u), v) in
                        st.q.iter()
                            .zip(&st.qd)
                            .zip(&st.qdd[..n])
                            .zip(&mut self.qbuf)
                            .zip(&mut self.qd_prev)
                    {
                        (*u, *v) = nm.predict(dt, *q, *qd, qdd);
                    }
                },
            );
            self.fint.iter_mut().for_each(|v| *v = 0.0);
            p.internal_force_add(-s, rate_p, &self.qbuf, &self.qd_prev, &mut self.fint);
        }
        for (x, xd) in st.xi.iter_mut().zip(&st.xid) {
            *x += hs * xd;
        }
        let mut moment = -s * p.internal_moment(rate_p, &self.qd_prev);
        if alpha != 0.0 {
            for (f, fp) in self.fint.iter_mut().zip(&self.hist.fint_prev) {
                *f += alpha * fp;
            }
            moment += alpha * self.hist.moment_prev;
        }
        let t1 = (st.step + 1) as f64 * dt;
        // The T that the law sees, as far as it is known before the solve.
        let known_t = match self.ablation {
            Ablation {
                algebraic_loop: AlgebraicLoop::Lagged,
                ..
            } => troot0,
            Ablation {
                root_forces: RootForces::ShapeDerivatives,
                ..
            } => derivative_torque(p, &self.qbuf, &self.qd_prev),
            _ => 0.0,
        };
        // A weight per beam: each beam's known torque from its root rows of the right-hand
        // side, -(s g(pred) - alpha g(n)), before they become rows of the identity.
        let known_beams: f64 = (0..m.law.t_beams.len())
            .map(|k| {
                let b = p.part(k + 1);
                let o = b.offset;
                -m.law.t_beams[k] * (b.params.l0 * self.fint[o] + self.fint[o + 1])
            })
            .sum();
        if self.weighted {
            self.qd_mid.copy_from_slice(&st.qd);
        }
        if !direct {
            self.rhs[FIRST_FREE..n].copy_from_slice(&self.fint[FIRST_FREE..]);
            // The other beams' roots are rows of the identity: nothing on the right.
            p.clear_inner_roots(&mut self.rhs[FIRST_FREE..n], 1);
        }
        fill_border_rhs(
            &mut self.rhs[FIRST_FREE..],
            nf,
            moment,
            &m.law,
            m.controller.as_ref(),
            t1,
            th_p,
            rate_p,
            &st.xi,
            &mut self.e,
            known_t,
        );
        if self.weighted {
            self.rhs[n + 1] += known_beams;
        }
        self.lu.solve_in_place(&mut self.rhs[FIRST_FREE..]);

        st.theta_ddot = self.rhs[n];
        st.theta = th_p + cu * st.theta_ddot;
        st.theta_dot = rate_p + cv * st.theta_ddot;
        st.tau = self.rhs[n + 1];
        for k in 0..st.xid.len() {
            st.xid[k] = self.rhs[n + 2 + k];
            st.xi[k] += hs * st.xid[k];
        }
        // Correctors, and the midpoint velocity that the trapezoidal identity needs
        // (dM = dt * rate at the midpoint of the step). Without drag the end state's
        // energies come from the same pass, which forms the predictions again from the
        // step's start, to the bit those of the pass before the solve. A direct step's
        // solution becomes `qdd` as it is, the two vectors trading places, and its pass
        // writes the next step's forces over the old `qdd` once it has read it.
        self.forces_for = None;
        let end = if direct {
            std::mem::swap(&mut st.qdd, &mut self.rhs);
            let end = p.newmark_correct_end_and_forces(
                -s,
                pred,
                [cu, cv],
                &st.qdd[..n],
                st.theta_dot,
                &mut self.rhs[..n],
                &mut st.q,
                &mut st.qd,
            );
            self.forces_for = Some(st.step + 1);
            Some(end)
        } else if p.damp_mass() == 0.0 {
            Some(p.newmark_correct_and_end(
                pred,
                [cu, cv],
                &self.rhs[..n],
                st.theta_dot,
                &mut st.qdd[..n],
                &mut st.q,
                &mut st.qd,
            ))
        } else {
            // From the stored predictions; `qd_prev` becomes the midpoint velocity.
            wide(
                #[inline(always)]
                || {
                    for (((((qdd, q), qd), v), &u), &a) in st.qdd[FIRST_FREE..n]
                        .iter_mut()
                        .zip(&mut st.q[FIRST_FREE..])
                        .zip(&mut st.qd[FIRST_FREE..])
                        .zip(&mut self.qd_prev[FIRST_FREE..])
                        .zip(&self.qbuf[FIRST_FREE..])
                        .zip(&self.rhs[FIRST_FREE..n])
                    {
                        let qd1 = *v + cv * a;
                        *v = 0.5 * (*qd + qd1);
                        (*qdd, *q, *qd) = (a, u + cu * a, qd1);
                    }
                },
            );
            // The clamped DOFs take their predictions, uncorrected.
            for ((v, qd), (q, &u)) in self.qd_prev[..FIRST_FREE]
                .iter_mut()
                .zip(&mut st.qd[..FIRST_FREE])
                .zip(st.q[..FIRST_FREE].iter_mut().zip(&self.qbuf))
            {
                let qd1 = *v;
                *v = 0.5 * (*qd + qd1);
                (*qd, *q) = (qd1, u);
            }
            None
        };
        st.step += 1;

        // Consistent reaction recovery from the root rows of the same (HHT-weighted) equations.
        let ((s0, m0), ri) = p.root_reaction(
            st.theta_ddot,
            &st.qdd[..n],
            st.theta_dot,
            &st.q,
            &st.qd,
            s,
            alpha,
            self.hist.root_prev,
        );
        st.s0 = s0;
        st.m0 = m0;
        if !p.more.is_empty() {
            // HHT's history holds the last level's internal forces at every root's rows.
            p.more_root_forces_hht(
                st.theta_ddot,
                &st.qdd[..n],
                st.theta_dot,
                &st.q,
                &st.qd,
                (s, alpha),
                &self.hist.fint_prev,
                &mut st.more_roots,
            );
        }
        if self.ablation.root_forces == RootForces::ShapeDerivatives {
            (st.s0, st.m0) = p.root_forces_by_derivatives(&st.q, &st.qd);
        }
        self.hist.root_prev = ri;

        // The trapezoidal identity: dM = dt * rate at the midpoint of the step.
        for (x, b) in self.xi_prev.iter_mut().zip(&st.xi) {
            *x = 0.5 * (*x + b);
        }
        let rate_mid = 0.5 * (rate0 + st.theta_dot);
        let mid = Midpoint {
            t: t1 - hs,
            theta: 0.5 * (th0 + st.theta),
            theta_dot: rate_mid,
            tau: 0.5 * (tau0 + st.tau),
            t_root: 0.5 * (troot0 + p.hub_torque(st.s0, st.m0, &st.more_roots)),
            xi: &self.xi_prev,
        };
        let (_, b) = m.controller.weights();
        let dissipation = match end {
            // With the end state's energies, for the monitor, from the corrector's pass.
            Some((e, d)) => {
                self.end_of_step = Some((st.step, e));
                d
            }
            None => {
                // The monitor's energies and the angular momentum from one pass.
                let e = p.state_energies(st.theta_dot, &st.q, &st.qd);
                self.end_of_step = Some((st.step, e));
                p.dissipation(rate_mid, &self.qd_prev)
            }
        };
        let extra = match m.controller.beam_weights() {
            Some(bw) => {
                for (v, qd) in self.qd_mid.iter_mut().zip(&st.qd) {
                    *v = 0.5 * (*v + qd);
                }
                p.extra_dissipation(bw, &self.qd_mid)
            }
            None => 0.0,
        };
        dt * (m.controller.rate(&mid) - b * dissipation - extra)
    }
}

impl Stepper for Newmark {
    fn start(&mut self, m: &Model, st: &mut State) {
        self.restart(m, st);
        if self.nm.alpha != 0.0 {
            self.refresh_hht_history(&m.plant, st);
        }
    }

    fn restart(&mut self, m: &Model, st: &mut State) {
        self.forces_for = None;
        self.hist.root_prev = self
            .inst
            .solve(m, st, &mut self.rhs, &mut self.fint, &mut self.e);
    }

    fn step(&mut self, m: &Model, st: &mut State) -> f64 {
        let predicted = self.step_newmark(m, st);
        if self.nm.alpha != 0.0 {
            self.refresh_hht_history(&m.plant, st);
        }
        predicted
    }

    fn end_energies(&self, step: u64) -> Option<EndOfStep> {
        energies_at(self.end_of_step, step)
    }

    fn forget(&mut self) {
        self.forces_for = None;
        self.end_of_step = None;
    }

    fn history(&self) -> History {
        self.hist.clone()
    }

    fn set_history(&mut self, h: History) {
        self.hist.restore(h);
    }
}
