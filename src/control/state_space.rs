//! The general laws of Sec. III for the hub, with every block given as a state-space
//! system: a positive-real filter on the (estimated) rate (Eqs. 8-16), a Luenberger
//! observer (Eqs. 17-37), a command prefilter (Eqs. 42-51), and any combination of them
//! (Sec. III.D, Eqs. 52-55).
//!
//! One type, [`StateSpaceLaw`], covers all of them: the static rate gain `k` of Eq. 71 is the
//! filter with no states and `D_f = k`. The law is
//!
//! ```text
//! tau = -(1/a) [ y + c (theta - q_r) + (b - a)(l0 S0 - M0) ]      (Eqs. 6, 8, 47)
//! y   = C_f x_f + D_f v,   dx_f/dt = A_f x_f + B_f v              (Eqs. 9-10)
//! v   = thetadot, or the estimate L1[0] z + L2[0] theta           (Eqs. 22, 28)
//! dz/dt = D z + E theta + G (tau - T) / I_r                       (Eq. 21, u = (tau - T)/I_r)
//! dx_r/dt = A_r x_r + B_r r,   q_r = C_r x_r + D_r r              (Eqs. 42-43)
//! ```
//!
//! Sign convention: Eq. 47 is used as `f~ = -K qdot + Q (q_r - qbar_r)`, the sign with which
//! `qbar_r` cancels and `e_r = q - q_r` remains in the law, as the paper's text says.
//! Without a prefilter `q_r = 0`.
//!
//! The monitored function is `M_rof` (Eq. 52), which reduces to `M_f`, `M_o` or `M_r` when
//! only one block is present. Its rate is `-(1/2) w^T Pi w - b D_beam` with
//! `w = (x_f, thetadot, e, e_r)` and `Pi` the matrix of Eq. 53 (Eq. 15, 31 or 50 for a
//! single block), built from `P_f` itself: `L^T L = -(A_f^T P_f + P_f A_f)`,
//! `L^T J = C_f^T - P_f B_f`, `J^T J = 2 D_f`. That makes the discrete identity exact for the
//! `P_f` that is used, and `Pi >= 0` is exactly what the certificate checks. `R_o` and `R_r`
//! are twice the Appendix's completion `C = (sigma_max(B)^2 / lambda_p) I` for the blocks of
//! Eq. 54; with one block this is `R_o = K` (Eq. 33) and `R_r = c^2 / k`.

mod blocks;
mod design;

use super::controller::{Certificate, Controller, LinearLaw, Midpoint, Verdict};
pub use blocks::{CommandPrefilter, LuenbergerObserver, PositiveRealFilter, StateSpaceSpec};
use design::{design, Design};
use nalgebra::DMatrix;

/// The general state-space law (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceLaw {
    pub spec: StateSpaceSpec,
    design: Design,
}

impl StateSpaceLaw {
    /// Designs the law: solves Eqs. 11-13, 23, 30 and 49 and checks the conditions.
    /// Never fails: what does not hold is recorded, and the certificate reports it.
    pub fn new(spec: StateSpaceSpec) -> Self {
        let design = design(&spec);
        Self { spec, design }
    }

    /// `P_f` (empty without a filter).
    pub fn p_f(&self) -> &DMatrix<f64> {
        &self.design.p_f
    }
    /// `S` of Eq. 30 (empty without an observer).
    pub fn s(&self) -> &DMatrix<f64> {
        &self.design.s
    }
    /// `P_r` of Eq. 49 (empty without a prefilter).
    pub fn p_r(&self) -> &DMatrix<f64> {
        &self.design.p_r
    }
    /// `N` of Eq. 23 (empty without an observer).
    pub fn n_obs(&self) -> &DMatrix<f64> {
        &self.design.n_obs
    }
    /// `(R_o, R_r)`.
    pub fn weights_r(&self) -> (f64, f64) {
        (self.design.r_o, self.design.r_r)
    }
    /// The conditions that fail, each with what failed.
    pub fn failures(&self) -> &[String] {
        &self.design.failures
    }

    fn parts(&self) -> (bool, bool, bool) {
        (
            self.spec.filter.is_some(),
            self.spec.observer.is_some(),
            self.spec.prefilter.is_some(),
        )
    }

    /// `w = (x_f, thetadot, [e], [e_r])` at a state, written into `w` (its length is the
    /// order of Eq. 53's `Pi`).
    fn w(&self, theta: f64, theta_dot: f64, xi: &[f64], w: &mut [f64]) {
        let d = &self.design;
        let nf = d.xf.len();
        for (wi, r) in w.iter_mut().zip(&d.xf) {
            *wi = r.eval(theta, theta_dot, 0.0, xi);
        }
        let mut i = nf;
        w[i] = theta_dot;
        i += 1;
        if self.spec.observer.is_some() {
            w[i] = d.rate.eval(theta, theta_dot, 0.0, xi) - theta_dot;
            i += 1;
        }
        if let Some(p) = &self.spec.prefilter {
            w[i] = (0..p.n())
                .map(|j| p.c[(0, j)] * (xi[d.or + j] - d.xbar[j]))
                .sum();
        }
    }
}

/// Runs `f` on a zeroed scratch vector of length `n`: on the stack for the orders met in
/// practice, so the per-step energies and rates allocate nothing.
fn with_scratch<R>(n: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    const STACK: usize = 24;
    if n <= STACK {
        let mut buf = [0.0; STACK];
        f(&mut buf[..n])
    } else {
        f(&mut vec![0.0; n])
    }
}

/// `x^T m x` for `x_i = x(i)`, with `x` formed in scratch storage.
fn quad_of(m: &DMatrix<f64>, n: usize, x: impl Fn(usize) -> f64) -> f64 {
    with_scratch(n, |buf| {
        for (i, b) in buf.iter_mut().enumerate() {
            *b = x(i);
        }
        quad(m, buf)
    })
}

fn quad(m: &DMatrix<f64>, x: &[f64]) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += x[i] * m[(i, j)] * x[j];
        }
    }
    s
}

impl Controller for StateSpaceLaw {
    fn kind(&self) -> &'static str {
        match self.parts() {
            (true, false, false) => "pr_filter",
            (false, true, false) => "observer",
            (false, false, true) => "prefilter",
            (false, false, false) => "constant_gain",
            _ => "combined",
        }
    }
    fn equation(&self) -> &'static str {
        match self.parts() {
            (true, false, false) => "Eqs. 8-16",
            (false, true, false) => "Eqs. 17-37",
            (false, false, true) => "Eqs. 42-51",
            (false, false, false) => "Eq. 7",
            _ => "Eqs. 52-55",
        }
    }
    fn law(&self) -> LinearLaw {
        let d = &self.design;
        let n = d.n;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n..(i + 1) * n].copy_from_slice(&d.dxi[i].xi);
        }
        LinearLaw {
            d_theta: d.tau.th,
            d_rate: d.tau.v,
            d_t: d.tau.t,
            c: d.tau.xi.clone(),
            a,
            b_theta: d.dxi.iter().map(|r| r.th).collect(),
            b_rate: d.dxi.iter().map(|r| r.v).collect(),
            b_t: d.dxi.iter().map(|r| r.t).collect(),
            t_beams: Vec::new(),
            drive: false,
        }
    }
    fn torque_input(&self) -> Vec<f64> {
        // The observer's model of the hub, G (tau - T) / I_r (Eq. 21).
        let d = &self.design;
        let mut b = vec![0.0; d.n];
        if let Some(o) = &self.spec.observer {
            for i in 0..o.n() {
                b[d.oz + i] = o.g[(i, 0)] / self.spec.ir;
            }
        }
        b
    }
    fn exogenous(&self, _t: f64, e: &mut [f64]) -> f64 {
        for (ei, r) in e.iter_mut().zip(&self.design.dxi) {
            *ei = r.one;
        }
        self.design.tau.one
    }
    fn initial_states(&self, theta: f64, _theta_dot: f64) -> Vec<f64> {
        let d = &self.design;
        let mut xi = vec![0.0; d.n];
        if let Some(o) = &self.spec.observer {
            xi[d.oz..d.oz + o.n()].copy_from_slice(&o.z0);
        }
        if let Some(p) = &self.spec.prefilter {
            let x0: Vec<f64> = match &p.x0 {
                Some(x) => x.clone(),
                // At rest with q_r = theta(0): the steady state of the command
                // theta(0) / DC gain. The scenario refuses a zero DC gain without x0.
                None if d.g_unit != 0.0 => d.x_unit.iter().map(|x| x * theta / d.g_unit).collect(),
                None => vec![0.0; p.n()],
            };
            xi[d.or..d.or + p.n()].copy_from_slice(&x0);
        }
        xi
    }
    fn weights(&self) -> (f64, f64) {
        (self.spec.a, self.spec.b)
    }
    fn lyapunov_kind(&self) -> &'static str {
        match self.parts() {
            (true, false, false) => "M_f",
            (false, true, false) => "M_o",
            (false, false, true) => "M_r",
            (false, false, false) => "M",
            _ => "M_rof",
        }
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        let dth = theta - self.design.qbar;
        0.5 * self.spec.c * dth * dth + self.state_terms(t, theta, theta_dot, xi)
    }
    fn state_terms(&self, _t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        let d = &self.design;
        let mut v = 0.0;
        if self.spec.filter.is_some() {
            v += 0.5
                * quad_of(&d.p_f, d.xf.len(), |i| {
                    d.xf[i].eval(theta, theta_dot, 0.0, xi)
                });
        }
        if let Some(o) = &self.spec.observer {
            v += 0.5
                * quad_of(&d.s, o.n(), |i| {
                    xi[d.oz + i] - d.n_obs[(i, 0)] * theta_dot - d.n_obs[(i, 1)] * theta
                });
        }
        if let Some(p) = &self.spec.prefilter {
            v += 0.5 * quad_of(&d.p_r, p.n(), |i| xi[d.or + i] - d.xbar[i]);
        }
        v
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        let pi = &self.design.pi;
        -0.5 * with_scratch(pi.nrows(), |w| {
            self.w(mid.theta, mid.theta_dot, mid.xi, w);
            quad(pi, w)
        })
    }
    fn certifies_decrease(&self) -> bool {
        self.design.failures.is_empty()
    }
    fn certificate(&self) -> Certificate {
        let d = &self.design;
        let condition = match self.parts() {
            (true, false, false) => "Eqs. 11-13 (positive real)",
            (false, true, false) => "Eq. 33/37",
            (false, false, true) => "Eq. 51",
            (false, false, false) => "Eq. 7",
            _ => "Eq. 54/55",
        };
        let mut detail = d.checks.join("; ");
        if let Some(inc) = &d.inclusion {
            detail.push_str(&format!(
                "; Theorem 1: rank A = {}, rank [A B^T] = {} (tolerance {:.1e}), lambda_p = {:.6}, sigma_max(B) = {:.6}",
                inc.rank_a, inc.rank_ab, inc.tolerance, inc.lambda_p, inc.sigma_max_b
            ));
        }
        if d.failures.is_empty() {
            Certificate {
                condition,
                verdict: Verdict::Holds,
                detail,
            }
        } else {
            Certificate {
                condition,
                verdict: Verdict::Fails,
                detail: format!("{}. Checks: {detail}", d.failures.join("; ")),
            }
        }
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        let mut s = Vec::new();
        if self.spec.filter.is_some() {
            s.push((
                "filter_output",
                "N m",
                "the PR filter output C_f x_f + D_f v (Eq. 10)",
            ));
        }
        if self.spec.observer.is_some() {
            s.push((
                "theta_dot_estimate",
                "rad/s",
                "the observer estimate of thetadot",
            ));
        }
        if self.spec.prefilter.is_some() {
            s.push(("theta_ref", "rad", "the prefilter output theta_r"));
        }
        s
    }
    fn signal_values(&self, theta: f64, theta_dot: f64, xi: &[f64], out: &mut [f64]) {
        let d = &self.design;
        let mut i = 0;
        if let Some(f) = &self.spec.filter {
            let v = d.rate.eval(theta, theta_dot, 0.0, xi);
            out[i] = (0..f.n())
                .map(|j| f.c[(0, j)] * d.xf[j].eval(theta, theta_dot, 0.0, xi))
                .sum::<f64>()
                + f.d * v;
            i += 1;
        }
        if self.spec.observer.is_some() {
            out[i] = d.rate.eval(theta, theta_dot, 0.0, xi);
            i += 1;
        }
        if let Some(p) = &self.spec.prefilter {
            out[i] = (0..p.n()).map(|j| p.c[(0, j)] * xi[d.or + j]).sum::<f64>() + p.d * p.r;
        }
    }
    fn describe(&self) -> String {
        let sp = &self.spec;
        let mut parts = vec![format!("a = {}, b = {}, c = {}", sp.a, sp.b, sp.c)];
        match &sp.filter {
            Some(f) => parts.push(format!(
                "PR filter of order {} (D_f = {}{})",
                f.n(),
                f.d,
                if f.position_only {
                    ", position-only form of Eq. 16"
                } else {
                    ""
                }
            )),
            None => parts.push(format!("k = {}", sp.k)),
        }
        if let Some(o) = &sp.observer {
            parts.push(format!("Luenberger observer of order {}", o.n()));
        }
        if let Some(p) = &sp.prefilter {
            parts.push(format!(
                "prefilter of order {} on the command r = {} (steady state qbar_r = {} rad)",
                p.n(),
                p.r,
                self.design.qbar
            ));
        }
        format!(
            "state-space law ({}): {}",
            self.equation(),
            parts.join(", ")
        )
    }
}

#[cfg(test)]
mod tests;
