//! The energy-consistent step of the geometrically exact model: a discrete-gradient form of
//! the midpoint rule, solved by Newton's method on the bordered banded structure.
//!
//! # The step
//! The state is `(theta, thetadot, q, V, xi)`, with `V` the beam's absolute velocity in hub
//! components ([`crate::plant::ExactPlant`]). With `(.)_m` the mean of the two ends and
//! `r = X + q`:
//!
//! ```text
//! theta1 - theta0 = dt w_m                         q1 - q0 = dt (V_m - w_m J r_m)
//! M (V1 - V0)/dt + w_m M J V_m + f(q0, q1) + alpha M V_m - F = g,   g = 0 on the free DOFs
//! I_r (w1 - w0)/dt = tau - T,                      T = (J r_m)^T g  (over the held DOFs)
//! tau = u + d_theta theta_m + d_rate w_m + d_T T + c . xi_m      (the law at the midpoint)
//! xi1 - xi0 = dt (A xi_m + b_theta theta_m + b_rate w_m + b_T T + e)
//! ```
//!
//! For the clamp `T = l0 g[w_0] + (1 + u'_0m) g[w'_0]`; the softening model, which holds
//! every `u` and `u'`, adds those rows' reactions with their levers `-w_m`.
//! `f` is the discrete gradient of the strain energy with its Kelvin-Voigt part
//! ([`slewlab_solvers::planar`]). The kinematic equation holds on every DOF, the clamped
//! ones included: there it makes `V` follow the hub, `V_m[w'_0] = w_m (1 + u'_0m)`. Taking
//! `V_m` as the test vector then gives, exactly, `dH = dt (w_m tau - D + f w_m u_m(x_f))`:
//! `V_m^T M J V_m = 0`, and `f` does no work in the rigid rotation `w_m J r_m`. The law at
//! the midpoint makes `dM = dt (rate - b D)` as in the linear model, to the Newton
//! tolerance; the point force's extra power `f w_m u_m(x_f)` is added to the prediction and
//! recorded apart (`lyapunov/force_power`).
//!
//! `tau`, `T`, `S0`, `M0` and the axial root force are the step's mid-step values: a
//! step's row `n` holds those of `[t_{n-1}, t_n]`. The mid-step reaction `g` at the root is
//! what the hub balances, so `T = tau - I_r (w1 - w0)/dt` holds to the Newton tolerance.
//!
//! # Newton's method
//! The unknowns are `(q1 - q0 on the free DOFs, w1, tau, xi1)`; `theta1` and `V1` follow.
//! The Jacobian is exact but for the discrete gradient's, which is replaced by half the
//! tangent of `W` at `q_m` (the two agree to first order in the step): each iteration costs
//! a pass over the beam and a banded solve, O(N). The iteration stops at the first iterate
//! whose correction is below [`NEWTON_TOL`] times the step's motion, `|q| + dt |V|`, or, on
//! fine meshes, when the corrections stop shrinking at their round-off floor (below 1e-9 of
//! the motion). That iterate is kept, uncorrected: the recorded forces and the predicted
//! change are its own, from the residual just evaluated.

use super::error::SimError;
use super::stepper::{energies_at, History, Model, State, Stepper};
use crate::control::Midpoint;
use crate::plant::{dot, quarter_turn, turned_from, EndOfStep, ExactPlant};
use slewlab_solvers::bordered::{BorderedBand, BorderedBuilder};
use slewlab_solvers::planar::Invariants;

mod outputs;
mod tips;
use outputs::{border, free_hub_rows, free_rows, root_forces, tip_rows, HUB_SIGNALS};
pub use outputs::{signals_for, SIGNALS};

/// Newton's tolerance on the correction, relative to the step's motion `|q| + dt |V|`
/// (plus `1e-6 L`, for a start at rest). The identity's residual it leaves, about 5e-15
/// M(0) on fig4_nonlinear, is 200 times below the strict monitor's 1e-12 M(0); 1e-13 left
/// 2.8e-13 M(0), too near it.
pub const NEWTON_TOL: f64 = 1e-14;

/// Iterations before a step is declared not converged.
pub const MAX_ITERATIONS: usize = 40;

/// What a step's mid-step residual gives besides the residual itself.
#[derive(Debug, Clone, Copy, Default)]
struct Mid {
    /// `T` from the root reaction.
    t_root: f64,
    /// Dissipation rate `D` (W).
    dissipation: f64,
    /// The point force's extra power.
    power: f64,
}

/// The energy-momentum stepper of [`crate::plant::ExactPlant`].
pub struct EnergyMomentum {
    dt: f64,
    /// Band index -> DOF: the model's free DOFs.
    free: Vec<usize>,
    /// DOF -> band index, `None` for the constrained DOFs.
    band_of: Vec<Option<usize>>,
    /// The constrained DOFs, whose rows `g` are the reactions that make up `T`.
    constrained: Vec<usize>,
    ns: usize,
    inv0: Vec<Invariants>,
    inv1: Vec<Invariants>,
    /// The step whose start `inv0` describes.
    inv_for: Option<u64>,
    dq: Vec<f64>,
    q1: Vec<f64>,
    qm: Vec<f64>,
    vm: Vec<f64>,
    y: Vec<f64>,
    g: Vec<f64>,
    jr: Vec<f64>,
    tmp: Vec<f64>,
    z: Vec<f64>,
    lu: Option<BorderedBand>,
    /// Where the Newton matrix was frozen: `q_m`, `V_m`, `w_m`, `g[w'_0]`, and 1 once set.
    freeze: Vec<f64>,
    xi1: Vec<f64>,
    xim: Vec<f64>,
    e: Vec<f64>,
    end_of_step: Option<(u64, EndOfStep)>,
    /// Tip axial displacement, axial root force, force power, iterations.
    signals: [f64; 4],
    /// A free hub's position and translational energy, then beams 2, 3, ...'s tip axial
    /// displacement and axial root force.
    more_signals: Vec<f64>,
    free_hub: bool,
    /// The tip bodies' multipliers `(lambda_1, lambda_2)` each ([`crate::plant::TipBody`]):
    /// the last step's, the next one's guess.
    lambda: Vec<f64>,
    /// Where the tip bodies' constraint rows start in the unknowns: after the frozen
    /// matrix's, which they are kept out of ([`tips::TipSchur`]).
    tip_rows: usize,
    tip_schur: tips::TipSchur,
    factorizations: usize,
    /// A step that did not converge, reported by the loop as a divergence.
    pub failure: Option<String>,
}

impl EnergyMomentum {
    pub fn new(m: &Model, dt: f64) -> Result<Self, SimError> {
        let p = exact(m);
        let n = p.dofs();
        let ns = m.law.n_states();
        let free = p.free.clone();
        let mut band_of = vec![None; n];
        for (k, &i) in free.iter().enumerate() {
            band_of[i] = Some(k);
        }
        let constrained = p.constrained.clone();
        let nc = constrained.len();
        let tip_schur = tips::TipSchur::new(p, &band_of, p.free.len() + border(p, ns));
        let pts = p.points();
        Ok(Self {
            dt,
            free,
            band_of,
            constrained,
            ns,
            inv0: vec![Invariants::default(); pts],
            inv1: vec![Invariants::default(); pts],
            inv_for: None,
            dq: vec![0.0; n],
            q1: vec![0.0; n],
            qm: vec![0.0; n],
            vm: vec![0.0; n],
            y: vec![0.0; n],
            g: vec![0.0; n],
            jr: vec![0.0; n],
            tmp: vec![0.0; n],
            z: vec![0.0; p.free.len() + border(p, ns) + 2 * p.tips.len()],
            lu: None,
            freeze: vec![0.0; 2 * n + nc + 2 + 2 * p.tips.len()],
            xi1: vec![0.0; ns],
            xim: vec![0.0; ns],
            e: vec![0.0; ns],
            end_of_step: None,
            signals: [0.0; 4],
            more_signals: vec![0.0; 2 * p.more.len() + 5 * free_rows(p) / 2],
            free_hub: p.free_hub.is_some(),
            lambda: vec![0.0; 2 * p.tips.len()],
            tip_rows: p.free.len() + border(p, ns),
            tip_schur,
            factorizations: 0,
            failure: None,
        })
    }

    fn nb(&self) -> usize {
        self.free.len()
    }

    /// Minus the residual at the iterate `(self.dq, w1, tau, self.xi1)` into `self.z`. Its
    /// streaming loops run four wide where the CPU has AVX2 (`wide`), rounded alike.
    fn residual(&mut self, m: &Model, st: &State, w1: f64, tau: f64) -> Mid {
        slewlab_solvers::wide::wide(
            #[inline(always)]
            || self.residual_here(m, st, w1, tau),
        )
    }

    #[inline(always)]
    fn residual_here(&mut self, m: &Model, st: &State, w1: f64, tau: f64) -> Mid {
        let p = exact(m);
        let (dt, pp) = (self.dt, &p.params);
        let wm = 0.5 * (st.theta_dot + w1);
        let thm = st.theta + 0.5 * dt * wm;
        for i in 0..self.dq.len() {
            self.q1[i] = st.q[i] + self.dq[i];
            self.qm[i] = st.q[i] + 0.5 * self.dq[i];
        }
        p.turned_line(&self.qm, &mut self.jr);
        for i in 0..self.vm.len() {
            self.vm[i] = self.dq[i] / dt + wm * self.jr[i];
        }
        quarter_turn(&self.vm, &mut self.tmp);
        let alpha = pp.rayleigh_alpha;
        for i in 0..self.y.len() {
            self.y[i] = 2.0 * (self.vm[i] - st.qd[i]) / dt + wm * self.tmp[i] + alpha * self.vm[i];
        }
        self.g.iter_mut().for_each(|v| *v = 0.0);
        p.mass_mul_add(&self.y, &mut self.g);
        for &(i, f) in &p.load {
            self.g[i] -= f;
        }
        let diss = p.step_force(&st.q, &self.dq, &self.inv0, &mut self.inv1, dt, &mut self.g);
        // The tip bodies' constraint forces G(q_m)^T lambda: no work over the step.
        for (j, t) in p.tips.iter().enumerate() {
            let gr = t.gradients(&self.qm);
            for (c, row) in gr.iter().enumerate() {
                for (&i, gi) in t.dofs().iter().zip(row) {
                    self.g[i] += self.lambda[2 * j + c] * gi;
                }
            }
        }
        // T = (J r_m)^T g over the constrained rows: the free rows vanish at the solution.
        let t_root: f64 = self
            .constrained
            .iter()
            .map(|&c| self.jr[c] * self.g[c])
            .sum();
        let nb = self.nb();
        for (k, &i) in self.free.iter().enumerate() {
            self.z[k] = -self.g[i];
        }
        let w_dot = (w1 - st.theta_dot) / dt;
        self.z[nb] = -(pp.ir * w_dot + t_root - tau);
        // The free hub's rows are linear in the correction, with no residual of their own.
        let aux = nb + 2 + self.ns;
        self.z[aux..].iter_mut().for_each(|v| *v = 0.0);
        for (j, t) in p.tips.iter().enumerate() {
            let g1 = t.constraints(&self.q1);
            self.z[self.tip_rows + 2 * j] = -g1[0];
            self.z[self.tip_rows + 2 * j + 1] = -g1[1];
        }
        let t_law = tau - pp.ir * w_dot;
        let t_mid = st.step as f64 * dt + 0.5 * dt;
        let law = &m.law;
        for k in 0..self.ns {
            self.xim[k] = 0.5 * (st.xi[k] + self.xi1[k]);
        }
        match m.controller.hub_motion() {
            Some(h) => self.z[nb + 1] = -(w1 - h.at(t_mid + 0.5 * dt).1),
            None => {
                let u = m.controller.exogenous(t_mid, &mut self.e);
                self.z[nb + 1] = -(tau
                    - (u + law.d_theta * thm
                        + law.d_rate * wm
                        + law.d_t * t_law
                        + dot(&law.c, &self.xim)));
                for k in 0..self.ns {
                    let rate = dot(&law.a[k * self.ns..(k + 1) * self.ns], &self.xim)
                        + law.b_theta[k] * thm
                        + law.b_rate[k] * wm
                        + law.b_t[k] * t_law
                        + self.e[k];
                    self.z[nb + 2 + k] = -(self.xi1[k] - st.xi[k] - dt * rate);
                }
            }
        }
        Mid {
            t_root,
            dissipation: diss / dt
                + if alpha != 0.0 {
                    alpha * p.mass.quad(&self.vm)
                } else {
                    0.0
                },
            power: wm * ExactPlant::load_dot(&p.load_u, &self.qm),
        }
    }

    /// Freezes the Newton matrix at the iterate of the last residual: records the point
    /// and factors there.
    fn freeze_here(&mut self, m: &Model, w1: f64, w0: f64) -> Result<(), SimError> {
        let n = self.qm.len();
        self.freeze[..n].copy_from_slice(&self.qm);
        self.freeze[n..2 * n].copy_from_slice(&self.vm);
        self.freeze[2 * n] = 0.5 * (w0 + w1);
        for (k, &c) in self.constrained.iter().enumerate() {
            self.freeze[2 * n + 1 + k] = self.g[c];
        }
        let at = 2 * n + 1 + self.constrained.len();
        self.freeze[at..at + self.lambda.len()].copy_from_slice(&self.lambda);
        *self.freeze.last_mut().expect("sized") = 1.0;
        self.factor_frozen(m)
    }

    /// Assembles and factors the Newton matrix at the frozen point `self.freeze`
    /// (`q_m`, `V_m`, `w_m`, the constrained rows of `g`): a resumed run rebuilds the same
    /// matrix from its checkpoint, and so takes the same iterates.
    fn factor_frozen(&mut self, m: &Model) -> Result<(), SimError> {
        let p = exact(m);
        let (dt, pp) = (self.dt, &p.params);
        let (nb, ns) = (self.nb(), self.ns);
        let (hub, itau) = (nb, nb + 1);
        let n = self.qm.len();
        let (qm, vm) = (&self.freeze[..n], &self.freeze[n..2 * n]);
        let wm = self.freeze[2 * n];
        let nc = self.constrained.len();
        let gc = &self.freeze[2 * n + 1..2 * n + 1 + nc];
        let lambda = &self.freeze[2 * n + 1 + nc..2 * n + 1 + nc + self.lambda.len()];
        let mut jr = vec![0.0; n];
        p.turned_line(qm, &mut jr);
        let alpha = pp.rayleigh_alpha;
        let c1 = 2.0 / (dt * dt) + alpha / dt - 0.5 * wm * wm;
        let c2 = 2.0 * wm / dt + 0.5 * alpha * wm;
        let band_of = &self.band_of;
        let mut b = BorderedBuilder::new(nb, border(p, ns), 7);
        {
            // A constrained row enters the hub row with its lever (J r_m)_c.
            let mut full = |i: usize, j: usize, v: f64| {
                let Some(bj) = band_of[j] else { return };
                match band_of[i] {
                    Some(bi) => b.add(bi, bj, v),
                    None => b.add(hub, bj, jr[i] * v),
                }
            };
            p.mass_entries(&mut |r, c, v| {
                full(r, c, c1 * v);
                let (j, s) = turned_from(c);
                full(r, j, c2 * s * v);
            });
            p.tangent(qm, dt, &mut full);
            // The constraint forces' own dependence on the step: lambda . H / 2 at q_m.
            for (j, t) in p.tips.iter().enumerate() {
                let l = [lambda[2 * j], lambda[2 * j + 1]];
                t.hessian_entries(l, &mut |i, k, v| full(i, k, 0.5 * v));
            }
        }
        // The levers' own dependence on the step: d (J r_m)_c / d dq_j = J_cj / 2.
        for (k, &c) in self.constrained.iter().enumerate() {
            let (j, sign) = turned_from(c);
            if let Some(bj) = self.band_of[j] {
                b.add(hub, bj, 0.5 * sign * gc[k]);
            }
        }
        // The hub rate's column: d y / d w1, then M times it.
        let (mut jv, mut jjr) = (vec![0.0; n], vec![0.0; n]);
        quarter_turn(vm, &mut jv);
        quarter_turn(&jr, &mut jjr);
        let dy: Vec<f64> = (0..n)
            .map(|i| (1.0 / dt + 0.5 * alpha) * jr[i] + 0.5 * jv[i] + 0.5 * wm * jjr[i])
            .collect();
        // The band's part of M dy; the free hub's rank-2 part goes through its rows.
        let mut col = vec![0.0; dy.len()];
        p.mass.mul_add(1.0, &dy, &mut col);
        free_hub_rows(
            p,
            &mut b,
            &self.free,
            &self.band_of,
            &self.constrained,
            &jr,
            (nb + 2 + ns, hub),
            |i| c1 * i.0 - c2 * i.1,
            &dy,
        );
        for (k, &i) in self.free.iter().enumerate() {
            b.add(k, hub, col[i]);
        }
        let lever: f64 = self.constrained.iter().map(|&c| jr[c] * col[c]).sum();
        b.add(hub, hub, pp.ir / dt + lever);
        b.add(hub, itau, -1.0);
        let law = &m.law;
        if m.controller.hub_motion().is_some() {
            b.add(itau, hub, 1.0);
        } else {
            let ir_dt = pp.ir / dt;
            b.add(
                itau,
                hub,
                -law.d_theta * 0.25 * dt - law.d_rate * 0.5 + law.d_t * ir_dt,
            );
            b.add(itau, itau, 1.0 - law.d_t);
            for k in 0..ns {
                b.add(itau, itau + 1 + k, -0.5 * law.c[k]);
                let row = itau + 1 + k;
                for j in 0..ns {
                    let d = if j == k { 1.0 } else { 0.0 };
                    b.add(row, itau + 1 + j, d - 0.5 * dt * law.a[k * ns + j]);
                }
                b.add(
                    row,
                    hub,
                    -dt * (law.b_theta[k] * 0.25 * dt + law.b_rate[k] * 0.5 - law.b_t[k] * ir_dt),
                );
                b.add(row, itau, -dt * law.b_t[k]);
            }
        }
        self.lu = Some(b.factor()?);
        self.factorizations += 1;
        Ok(())
    }

    fn try_step(&mut self, m: &Model, st: &mut State) -> Result<f64, SimError> {
        let p = exact(m);
        let dt = self.dt;
        let n = p.dofs();
        let nb = self.nb();
        if self.inv_for != Some(st.step) {
            p.invariants(&st.q, &mut self.inv0);
            self.inv_for = Some(st.step);
        }
        // The guess from the state alone, so that a resumed run takes the same iterates:
        // dq = dt q_t + dt^2/2 q_tt, with q_t = V - w J r and q_tt = V_t - wdot J r - w J q_t
        // (V_t from the last step's mean); third order in dt off the solution.
        p.turned_line(&st.q, &mut self.jr);
        let w = st.theta_dot;
        for i in 0..n {
            self.tmp[i] = st.qd[i] - w * self.jr[i];
        }
        quarter_turn(&self.tmp, &mut self.y);
        for i in 0..n {
            let qtt = st.qdd[i] - st.theta_ddot * self.jr[i] - w * self.y[i];
            self.dq[i] = dt * self.tmp[i] + 0.5 * dt * dt * qtt;
        }
        for &i in &self.constrained {
            self.dq[i] = 0.0;
        }
        let t1 = (st.step + 1) as f64 * dt;
        let mut w1 = match m.controller.hub_motion() {
            Some(h) => h.at(t1).1,
            None => st.theta_dot + dt * st.theta_ddot,
        };
        let mut tau = st.tau;
        for k in 0..self.ns {
            self.xi1[k] = st.xi[k] + dt * st.xid[k];
        }
        // The step's motion, with a floor of 1e-6 L for a start at rest.
        let motion = st.q.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            + dt * st.qd.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            + 1e-6 * p.longest();
        let mut iterations = 0;
        let mut last = f64::INFINITY;
        // A checkpoint's frozen matrix is rebuilt where it was frozen.
        let frozen_at = self.freeze.len() - 1;
        if self.lu.is_none() && self.freeze[frozen_at] == 1.0 {
            self.factor_frozen(m)?;
        }
        let mut refactor = self.lu.is_none();
        let mid = loop {
            let mid = self.residual(m, st, w1, tau);
            if iterations == MAX_ITERATIONS {
                return Err(SimError::Step(format!(
                    "Newton's method did not converge in {MAX_ITERATIONS} iterations at step {} \
                     (last correction {last:.3e} m against the tolerance {:.3e} m)",
                    st.step + 1,
                    NEWTON_TOL * motion
                )));
            }
            if refactor {
                self.freeze_here(m, w1, st.theta_dot)?;
                refactor = false;
            }
            let lu = self.lu.as_mut().expect("factored");
            let m = self.tip_rows;
            lu.solve_in_place(&mut self.z[..m]);
            if !p.tips.is_empty() {
                // The constraints by their Schur complement, built at the step's first
                // iterate (and again after a refactorization).
                let at = (st.step, self.factorizations);
                if self.tip_schur.built_for != Some(at) {
                    self.tip_schur.build(p, lu, &self.qm, &self.q1);
                    self.tip_schur.built_for = Some(at);
                }
                self.tip_schur.correct(&mut self.z);
            }
            let size = self.z[..nb].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            iterations += 1;
            // Converged: the iterate whose residual this is lies within the tolerance of the
            // solution, and it stays, so that the recorded forces and the predicted change
            // are its own. Or at the round-off floor of the corrections, which rises with the
            // stiffness's conditioning (about N^4): they stop shrinking, far below the step.
            let floor = iterations >= 3 && size > 0.5 * last && size <= 1e-9 * motion;
            if size <= NEWTON_TOL * motion || floor {
                break mid;
            }
            for (k, &i) in self.free.iter().enumerate() {
                self.dq[i] += self.z[k];
            }
            w1 += self.z[nb];
            tau += self.z[nb + 1];
            for k in 0..self.ns {
                self.xi1[k] += self.z[nb + 2 + k];
            }
            for (l, dl) in self.lambda.iter_mut().zip(&self.z[self.tip_rows..]) {
                *l += dl;
            }
            // The matrix stays frozen over steps while Newton contracts fast; a slow
            // contraction well above the round-off floor means the tangent has moved: take
            // it at the new iterate. Near the floor, slow contraction is round-off.
            let slow = iterations > 1 && size > 0.01 * last && size > 1e3 * NEWTON_TOL * motion;
            if slow || iterations >= 8 {
                refactor = true;
            }
            last = size;
        };

        // A beam displaced by more than ten lengths has left any model's validity: the
        // softening model does this once the spin passes its first bending frequency.
        let reach = self.q1.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if reach > 10.0 * p.longest() {
            return Err(SimError::Step(format!(
                "the beam diverged at step {}: a displacement of {reach:.3e} m, more than ten \
                 beam lengths",
                st.step + 1
            )));
        }

        // The end state.
        let (th0, w0) = (st.theta, st.theta_dot);
        let wm = 0.5 * (w0 + w1);
        for i in 0..n {
            let v1 = 2.0 * self.vm[i] - st.qd[i];
            st.qdd[i] = (v1 - st.qd[i]) / dt;
            st.qd[i] = v1;
        }
        st.q.copy_from_slice(&self.q1);
        st.theta = th0 + dt * wm;
        st.theta_dot = w1;
        st.theta_ddot = (w1 - w0) / dt;
        st.tau = tau;
        for k in 0..self.ns {
            st.xid[k] = (self.xi1[k] - st.xi[k]) / dt;
        }
        st.xi.copy_from_slice(&self.xi1);
        root_forces(p, &self.g, &self.jr, st, &mut self.more_signals);
        st.step += 1;
        std::mem::swap(&mut self.inv0, &mut self.inv1);
        self.inv_for = Some(st.step);
        // The end state's energies from one product M V: 1/2 V.MV and (J r).MV.
        p.turned_line(&st.q, &mut self.jr);
        self.y.iter_mut().for_each(|v| *v = 0.0);
        p.mass_mul_add(&st.qd, &mut self.y);
        self.end_of_step = Some((
            st.step,
            EndOfStep {
                strain: p.strain(&self.inv0),
                kinetic: 0.5 * dot(&st.qd, &self.y),
                mr_qd: dot(&self.jr, &self.y),
            },
        ));
        self.signals = [p.tip_axial(&st.q), -self.g[0], mid.power, iterations as f64];
        let midpoint = Midpoint {
            t: t1 - 0.5 * dt,
            theta: 0.5 * (th0 + st.theta),
            theta_dot: wm,
            tau,
            t_root: mid.t_root,
            xi: &self.xim,
        };
        let (_, b) = m.controller.weights();
        Ok(dt * (m.controller.rate(&midpoint) - b * mid.dissipation + b * mid.power))
    }

    /// Consistent rates, torque and root forces at the present state (the continuous
    /// equations at one instant): `t = 0`, and after a law changes its parameters.
    fn instantaneous(&mut self, m: &Model, st: &mut State) -> Result<(), SimError> {
        let p = exact(m);
        let pp = &p.params;
        let n = p.dofs();
        let (nb, ns) = (self.nb(), self.ns);
        let (hub, itau) = (nb, nb + 1);
        let w = st.theta_dot;
        let t = st.step as f64 * self.dt;
        p.turned_line(&st.q, &mut self.jr);
        let qt: Vec<f64> = (0..n).map(|i| st.qd[i] - w * self.jr[i]).collect();
        let mut g0 = vec![0.0; n];
        p.force(&st.q, &qt, &mut g0);
        quarter_turn(&st.qd, &mut self.tmp);
        for i in 0..n {
            self.y[i] = w * self.tmp[i] + pp.rayleigh_alpha * st.qd[i];
        }
        p.mass_band_mul_add(&self.y, &mut g0);
        for &(i, f) in &p.load {
            g0[i] -= f;
        }
        // On a constrained DOF V = w (J r)_c, so its rate is wdot (J r)_c + w (J q_t)_c.
        let mut jqt = vec![0.0; n];
        quarter_turn(&qt, &mut jqt);
        let mut cw = vec![0.0; n];
        for &c in &self.constrained {
            cw[c] = self.jr[c];
        }
        let mut known = vec![0.0; n];
        for &c in &self.constrained {
            known[c] = w * jqt[c];
        }
        p.mass_band_mul_add(&known, &mut g0);
        let mut mcw = vec![0.0; n];
        p.mass.mul_add(1.0, &cw, &mut mcw);
        let band_of = &self.band_of;
        let jr = &self.jr;
        let mut b = BorderedBuilder::new(nb, border(p, ns) + 2 * p.tips.len(), 7);
        tip_rows(p, &mut b, &self.band_of, &st.q, self.tip_rows);
        free_hub_rows(
            p,
            &mut b,
            &self.free,
            &self.band_of,
            &self.constrained,
            jr,
            (nb + 2 + ns, hub),
            |i| i.0,
            &cw,
        );
        p.mass_entries(&mut |r, c, v| {
            let Some(bc) = band_of[c] else { return };
            match band_of[r] {
                Some(br) => b.add(br, bc, v),
                None => b.add(hub, bc, jr[r] * v),
            }
        });
        let mut rhs = vec![0.0; nb + border(p, ns) + 2 * p.tips.len()];
        // The tip bodies' constraints twice differentiated: G V_t = w G J q_t - q_t^T H q_t
        // (G J r = 0: they are invariant under rotation).
        for (j, t) in p.tips.iter().enumerate() {
            let gr = t.gradients(&st.q);
            for (c, row) in gr.iter().enumerate() {
                let turned: f64 = t.dofs().iter().zip(row).map(|(&i, gi)| gi * jqt[i]).sum();
                rhs[self.tip_rows + 2 * j + c] = w * turned - t.curvature(c, &qt);
            }
        }
        for (k, &i) in self.free.iter().enumerate() {
            b.add(k, hub, mcw[i]);
            rhs[k] = -g0[i];
        }
        let lever: f64 = self.constrained.iter().map(|&c| jr[c] * mcw[c]).sum();
        let t0: f64 = self.constrained.iter().map(|&c| jr[c] * g0[c]).sum();
        b.add(hub, hub, pp.ir + lever);
        b.add(hub, itau, -1.0);
        rhs[hub] = -t0;
        let law = &m.law;
        match m.controller.hub_motion() {
            Some(h) => {
                b.add(itau, hub, 1.0);
                rhs[itau] = h.at(t).2;
            }
            None => {
                let u = m.controller.exogenous(t, &mut self.e);
                b.add(itau, itau, 1.0 - law.d_t);
                b.add(itau, hub, law.d_t * pp.ir);
                rhs[itau] = u + law.d_theta * st.theta + law.d_rate * w + dot(&law.c, &st.xi);
                for k in 0..ns {
                    let row = itau + 1 + k;
                    b.add(row, row, 1.0);
                    b.add(row, itau, -law.b_t[k]);
                    b.add(row, hub, law.b_t[k] * pp.ir);
                    rhs[row] = dot(&law.a[k * ns..(k + 1) * ns], &st.xi)
                        + law.b_theta[k] * st.theta
                        + law.b_rate[k] * w
                        + self.e[k];
                }
            }
        }
        let mut lu = b.factor()?;
        lu.solve_in_place(&mut rhs);
        st.theta_ddot = rhs[hub];
        st.tau = rhs[itau];
        st.xid.copy_from_slice(&rhs[itau + 1..itau + 1 + ns]);
        let nl = self.lambda.len();
        self.lambda
            .copy_from_slice(&rhs[self.tip_rows..self.tip_rows + nl]);
        let mut acc = vec![0.0; n];
        for (k, &i) in self.free.iter().enumerate() {
            acc[i] = rhs[k];
        }
        for &c in &self.constrained {
            acc[c] = cw[c] * st.theta_ddot;
        }
        p.mass_band_mul_add(&acc, &mut g0);
        for &c in &self.constrained {
            acc[c] += known[c];
        }
        st.qdd.copy_from_slice(&acc);
        root_forces(p, &g0, &self.jr, st, &mut self.more_signals);
        self.signals = [
            p.tip_axial(&st.q),
            -g0[0],
            w * ExactPlant::load_dot(&p.load_u, &st.q),
            0.0,
        ];
        self.inv_for = None;
        Ok(())
    }
}

/// The geometrically exact plant of a model that has one.
fn exact(m: &Model) -> &ExactPlant {
    m.exact
        .as_ref()
        .expect("the energy-momentum stepper runs the geometrically exact model")
}

impl Stepper for EnergyMomentum {
    fn restart(&mut self, m: &Model, st: &mut State) {
        if let Err(e) = self.instantaneous(m, st) {
            self.failure = Some(e.to_string());
        }
    }

    fn step(&mut self, m: &Model, st: &mut State) -> f64 {
        match self.try_step(m, st) {
            Ok(d) => d,
            Err(e) => {
                self.failure = Some(e.to_string());
                st.theta = f64::NAN;
                f64::NAN
            }
        }
    }

    fn end_energies(&self, step: u64) -> Option<EndOfStep> {
        energies_at(self.end_of_step, step)
    }

    fn forget(&mut self) {
        self.end_of_step = None;
        self.inv_for = None;
    }

    fn history(&self) -> History {
        // The guess and the invariants come from the state; the frozen matrix from its point.
        let mut h = History::new(self.dq.len());
        h.extra = self.freeze.clone();
        // The tip bodies' multipliers: the next step's guess.
        h.extra.extend_from_slice(&self.lambda);
        h
    }

    fn set_history(&mut self, h: History) {
        let (freeze, lambda) = h.extra.split_at(self.freeze.len());
        self.freeze.copy_from_slice(freeze);
        self.lambda.copy_from_slice(lambda);
        self.lu = None;
    }

    fn factorizations(&self) -> usize {
        self.factorizations
    }

    fn signals(&self) -> &'static [(&'static str, &'static str, &'static str)] {
        let hub = if self.free_hub { HUB_SIGNALS.len() } else { 0 };
        signals_for(1 + (self.more_signals.len() - hub) / 2, self.free_hub)
    }

    fn signal_values(&self, out: &mut [f64]) {
        out[..4].copy_from_slice(&self.signals);
        out[4..].copy_from_slice(&self.more_signals);
    }

    fn describe(&self) -> Option<&'static str> {
        Some("energy-consistent midpoint (discrete gradient), Newton to 1e-14 of the step's motion")
    }

    fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}
