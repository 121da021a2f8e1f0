//! A digital implementation of any law: sampled sensors, a held torque with a computation
//! delay, saturation, a quantized encoder and noisy sensors ([`Digital`]).
//!
//! # Semantics
//! At `t_k = k Ts` the controller reads `theta`, `thetadot` and `T = l0 S0 - M0` at `t_k-`,
//! while the torque of the interval before is still applied. So sampling breaks Eq. 71's
//! algebraic loop, as hardware does. It then
//! 1. quantizes `theta` to the nearest multiple of `angle_resolution` and adds Gaussian
//!    noise to `thetadot` (`rate_noise`) and `T` (`force_noise`);
//! 2. computes the law's output `tau_k = u + d_theta theta_k + d_rate thetadot_k + d_T T_k
//!    + c . xi_k` from the held states `xi_k`, and saturates it at `torque_limit`;
//! 3. advances its states over the period, `xi_{k+1} = Ad xi_k + ...`, by the exact
//!    zero-order hold (`zoh`, inputs held) or by the trapezoidal rule on the states with
//!    the inputs held (`tustin`), feeding an observer the torque actually applied over the
//!    period ([`Controller::torque_input`]): the old one on `[t_k, t_k + delay)`, the new
//!    one after;
//! 4. applies the new torque at `t_k + delay` until the next one takes effect.
//!
//! Events at one instant go in this order: sample first, then apply the pending torque
//! (it matters when `delay = Ts`). On `[0, delay)` the torque is 0, and the torque of the
//! sample before `t_0` counts as 0.
//!
//! # Noise
//! ChaCha20 (`rand_chacha`) seeded with `seed_from_u64(seed)`. Sample `k` reads the words
//! from `8 k` on: two 64-bit draws make `thetadot`'s standard normal and the next two `T`'s
//! (Box-Muller, cosine branch), always both, so the stream of one does not depend on the
//! other's level, and a resumed run finds its place from `k` alone.
//!
//! # The monitored function
//! `M` is the law's, with the states the controller holds: from the sample at `t_k` on, the
//! `xi_{k+1}` it computed there, until the next sample. Between samples `M` changes at
//! `thetadot (a tau + (b - a) T) - b D + dV/dt` (the weighted Hamiltonians' power plus the
//! potential's rate along the motion, `xi` fixed), which is what [`Controller::rate`]
//! returns, so the discrete identity still holds on every step; at a sample `V` jumps with
//! `xi`. Nothing makes `M` decrease: a rise is a finding about the sampled loop.

use super::controller::{Certificate, Controller, LinearLaw, Midpoint, Sensors, Verdict};
pub use super::implementation::{Discretization, Implementation};
use nalgebra::{DMatrix, DVector};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// A law's state update over one period:
/// `xi_{k+1} = ad xi_k + gy (b_y y_k + e_0) + old tau_old + new tau_new`, with
/// `y = (theta, thetadot, T)` and `tau_old`, `tau_new` the torques applied on
/// `[t_k, t_k + d)` and `[t_k + d, t_{k+1})`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteLaw {
    pub ad: DMatrix<f64>,
    pub gy: DMatrix<f64>,
    /// `b_y`: the state rates' dependence on `y` with the torque not substituted.
    pub by: DMatrix<f64>,
    pub old: DVector<f64>,
    pub new: DVector<f64>,
    /// `b_tau`.
    pub b_tau: DVector<f64>,
}

/// `(e^{A t}, int_0^t e^{A s} ds)`, from the exponential of `[[A, I], [0, 0]] t`.
pub fn zoh_pair(a: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    if n == 0 {
        return (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    }
    let mut aug = DMatrix::zeros(2 * n, 2 * n);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    for i in 0..n {
        aug[(i, n + i)] = t;
    }
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, n)).into_owned(),
    )
}

impl DiscreteLaw {
    /// Discretizes `law` (with its states' torque input `b_tau`) over `ts` with the delay
    /// `d`.
    pub fn new(law: &LinearLaw, b_tau: &[f64], ts: f64, d: f64, how: Discretization) -> Self {
        let ns = law.n_states();
        let bt = DVector::from_column_slice(b_tau);
        let c = DVector::from_column_slice(&law.c);
        let a = DMatrix::from_row_slice(ns, ns, &law.a);
        // Undo the substitution of tau = d.y + c.xi into the state rates.
        let a0 = &a - &bt * c.transpose();
        let mut by = DMatrix::zeros(ns, 3);
        for k in 0..ns {
            by[(k, 0)] = law.b_theta[k] - b_tau[k] * law.d_theta;
            by[(k, 1)] = law.b_rate[k] - b_tau[k] * law.d_rate;
            by[(k, 2)] = law.b_t[k] - b_tau[k] * law.d_t;
        }
        let (ad, gy, old, new) = match how {
            Discretization::Zoh => {
                let (phi, gam) = zoh_pair(&a0, ts);
                let (phi_rest, gam_rest) = zoh_pair(&a0, ts - d);
                let (_, gam_d) = zoh_pair(&a0, d);
                let old = &phi_rest * &gam_d * &bt;
                let new = &gam_rest * &bt;
                (phi, gam, old, new)
            }
            Discretization::Tustin => {
                let id = DMatrix::<f64>::identity(ns, ns);
                let w = (&id - &a0 * (0.5 * ts))
                    .try_inverse()
                    .unwrap_or_else(|| DMatrix::from_element(ns, ns, f64::NAN));
                let ad = &w * (&id + &a0 * (0.5 * ts));
                let gy = &w * ts;
                let old = &w * &bt * d;
                let new = &w * &bt * (ts - d);
                (ad, gy, old, new)
            }
        };
        Self {
            ad,
            gy,
            by,
            old,
            new,
            b_tau: bt,
        }
    }
}

/// A law run by a digital controller (see the module docs). To the plant it is a torque
/// held between updates; it keeps the law's states itself.
#[derive(Debug)]
pub struct Digital {
    inner: Box<dyn Controller>,
    imp: Implementation,
    law: LinearLaw,
    disc: DiscreteLaw,
    ir: f64,
    /// `Ts` and the delay in steps.
    ks: u64,
    kd: u64,
    xi: Vec<f64>,
    /// The torque applied now.
    applied: f64,
    /// The last output of the law, before saturation.
    command: f64,
    /// Torques waiting for their step, oldest first.
    pending: Vec<(u64, f64)>,
    e: Vec<f64>,
    /// Workspace of a state update (2 states).
    w: Vec<f64>,
}

impl Digital {
    /// Wraps `inner` with the steps of `dt`; `ir` is the plant's hub inertia (the rate of
    /// `V` along the motion needs `thetaddot = (tau - T)/I_r`), `(theta0, rate0)` the
    /// initial hub state.
    pub fn new(
        inner: Box<dyn Controller>,
        imp: Implementation,
        dt: f64,
        ir: f64,
        theta0: f64,
        rate0: f64,
    ) -> Self {
        let law = inner.law();
        let ns = law.n_states();
        let b_tau = inner.torque_input();
        let (ks, kd) = imp.steps(dt);
        let disc = DiscreteLaw::new(
            &law,
            &b_tau,
            ks as f64 * dt,
            kd as f64 * dt,
            imp.discretization,
        );
        let xi = inner.initial_states(theta0, rate0);
        Self {
            inner,
            imp,
            law,
            disc,
            ir,
            ks,
            kd,
            xi,
            applied: 0.0,
            command: 0.0,
            pending: Vec::with_capacity(2),
            e: vec![0.0; ns],
            w: vec![0.0; 2 * ns],
        }
    }

    /// The law it runs.
    pub fn inner(&self) -> &dyn Controller {
        self.inner.as_ref()
    }

    /// Standard normals for sample `k`: `thetadot`'s, then `T`'s.
    fn normals(&self, k: u64) -> (f64, f64) {
        if self.imp.rate_noise == 0.0 && self.imp.force_noise == 0.0 {
            return (0.0, 0.0);
        }
        let mut rng = ChaCha20Rng::seed_from_u64(self.imp.seed);
        rng.set_word_pos(8 * k as u128);
        let mut normal = || {
            // Uniforms in (0, 1] and [0, 1) from the top 53 bits.
            let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64);
            let u2 = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let a = normal();
        let b = normal();
        (a, b)
    }

    fn saturate(&self, tau: f64) -> f64 {
        match self.imp.torque_limit {
            Some(l) => tau.clamp(-l, l),
            None => tau,
        }
    }
}

impl Controller for Digital {
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }
    fn equation(&self) -> &'static str {
        self.inner.equation()
    }
    fn law(&self) -> LinearLaw {
        // To the plant, a torque held between updates.
        LinearLaw::default()
    }
    fn exogenous(&self, _t: f64, _e: &mut [f64]) -> f64 {
        self.applied
    }
    fn weights(&self) -> (f64, f64) {
        self.inner.weights()
    }
    fn beam_weights(&self) -> Option<&[f64]> {
        self.inner.beam_weights()
    }
    fn lyapunov_kind(&self) -> &'static str {
        self.inner.lyapunov_kind()
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, _xi: &[f64]) -> f64 {
        self.inner.potential(t, theta, theta_dot, &self.xi)
    }
    fn state_terms(&self, t: f64, theta: f64, theta_dot: f64, _xi: &[f64]) -> f64 {
        self.inner.state_terms(t, theta, theta_dot, &self.xi)
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        let (a, b) = self.inner.weights();
        let acc = (mid.tau - mid.t_root) / self.ir;
        // dV/dt along the step with xi held, by a central difference: exact for the
        // quadratic potentials of the paper's laws, up to round-off.
        let h = 1e-3;
        let v = |s: f64| {
            self.inner.potential(
                mid.t + s,
                mid.theta + s * mid.theta_dot,
                mid.theta_dot + s * acc,
                &self.xi,
            )
        };
        let dv = (v(h) - v(-h)) / (2.0 * h);
        mid.theta_dot * (a * mid.tau + (b - a) * mid.t_root) + dv
    }
    fn certifies_decrease(&self) -> bool {
        false
    }
    fn certificate(&self) -> Certificate {
        let c = self.inner.certificate();
        Certificate {
            condition: c.condition,
            verdict: Verdict::NotCertified,
            detail: format!(
                "the continuous condition ({}: {}) does not cover the sampled loop",
                match c.verdict {
                    Verdict::Holds => "holds",
                    Verdict::Fails => "fails",
                    Verdict::NotCertified => "not certified",
                },
                c.detail
            ),
        }
    }
    fn describe(&self) -> String {
        format!("{}; {}", self.inner.describe(), self.imp.describe())
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        let mut s = self.inner.signals();
        s.push((
            "torque_command",
            "N m",
            "the law's output at the last sample, before saturation and delay",
        ));
        s
    }
    fn signal_values(&self, theta: f64, theta_dot: f64, _xi: &[f64], out: &mut [f64]) {
        let n = out.len() - 1;
        self.inner
            .signal_values(theta, theta_dot, &self.xi, &mut out[..n]);
        out[n] = self.command;
    }
    fn save_state(&self) -> Vec<f64> {
        let mut s = vec![self.applied, self.command, self.pending.len() as f64];
        for &(due, v) in &self.pending {
            s.extend([due as f64, v]);
        }
        s.resize(7, 0.0);
        s.extend(&self.xi);
        s
    }
    fn load_state(&mut self, s: &[f64]) {
        if s.len() != 7 + self.xi.len() {
            return;
        }
        self.applied = s[0];
        self.command = s[1];
        self.pending.clear();
        for i in 0..(s[2] as usize).min(2) {
            self.pending.push((s[3 + 2 * i] as u64, s[4 + 2 * i]));
        }
        self.xi.copy_from_slice(&s[7..]);
    }
    fn sample(&mut self, s: &Sensors) -> bool {
        let n = s.step;
        let mut changed = false;
        if n.is_multiple_of(self.ks) {
            let (zr, zf) = self.normals(n / self.ks);
            let theta = match self.imp.angle_resolution {
                Some(q) => (s.theta / q).round() * q,
                None => s.theta,
            };
            let y = [
                theta,
                s.theta_dot + self.imp.rate_noise * zr,
                s.t_root + self.imp.force_noise * zf,
            ];
            let law = &self.law;
            let u = self.inner.exogenous(s.t, &mut self.e);
            let cmd = u
                + law.d_theta * y[0]
                + law.d_rate * y[1]
                + law.d_t * y[2]
                + law.c.iter().zip(&self.xi).map(|(c, x)| c * x).sum::<f64>();
            let tau_new = self.saturate(cmd);
            // The torque in effect on [t_k, t_k + delay): one pending now (delay = Ts)
            // takes effect at t_k, after this sample.
            let tau_old = self.pending.first().map_or(self.applied, |p| p.1);
            // xi <- Ad xi + Gy (By y + e0) + old tau_old + new tau_new, in place of
            // allocation: `w` holds By y + e0, the exogenous input less its torque part (u
            // enters through tau), then the new states.
            let ns = self.xi.len();
            let d = &self.disc;
            for k in 0..ns {
                self.w[k] =
                    (0..3).map(|j| d.by[(k, j)] * y[j]).sum::<f64>() + self.e[k] - d.b_tau[k] * u;
            }
            for k in 0..ns {
                let mut v = d.old[k] * tau_old + d.new[k] * tau_new;
                for j in 0..ns {
                    v += d.ad[(k, j)] * self.xi[j] + d.gy[(k, j)] * self.w[j];
                }
                self.w[ns + k] = v;
            }
            self.xi.copy_from_slice(&self.w[ns..]);
            self.command = cmd;
            self.pending.push((n + self.kd, tau_new));
            changed = true;
        }
        while let Some(&(due, v)) = self.pending.first() {
            if due > n {
                break;
            }
            self.applied = v;
            self.pending.remove(0);
            changed = true;
        }
        changed
    }
    fn implementation(&self) -> Option<&Implementation> {
        Some(&self.imp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-state law with inputs and a torque input.
    fn law() -> (LinearLaw, Vec<f64>) {
        (
            LinearLaw {
                d_theta: -0.3,
                d_rate: -0.2,
                d_t: -2.0,
                c: vec![0.7, -0.4],
                a: vec![-3.0, 1.0, -0.5, -1.5],
                b_theta: vec![0.2, -0.1],
                b_rate: vec![0.4, 0.3],
                b_t: vec![-0.6, 0.2],
                t_beams: Vec::new(),
                drive: false,
            },
            vec![0.8, -1.1],
        )
    }

    /// The ZOH update against RK4 on the states' equations with `y` held and the torque
    /// `tau_old` on `[0, d)`, `tau_new` after, from a random state.
    #[test]
    fn zoh_update_matches_integration() {
        let (l, bt) = law();
        let (ts, d) = (0.05, 0.02);
        let disc = DiscreteLaw::new(&l, &bt, ts, d, Discretization::Zoh);
        let (x0, y, e0, t_old, t_new) = ([0.3, -0.7], [0.1, -0.2, 0.05], [0.01, 0.02], 0.4, -0.9);
        // A0 = A - b_tau c^T, B0 = b - b_tau d.
        let a0 = |k: usize, j: usize| l.a[2 * k + j] - bt[k] * l.c[j];
        let rate = |x: [f64; 2], tau: f64| {
            let mut r = [0.0; 2];
            for k in 0..2 {
                r[k] = a0(k, 0) * x[0]
                    + a0(k, 1) * x[1]
                    + (l.b_theta[k] - bt[k] * l.d_theta) * y[0]
                    + (l.b_rate[k] - bt[k] * l.d_rate) * y[1]
                    + (l.b_t[k] - bt[k] * l.d_t) * y[2]
                    + e0[k]
                    + bt[k] * tau;
            }
            r
        };
        let steps = 50_000;
        let h = ts / steps as f64;
        let mut x = x0;
        for i in 0..steps {
            let tau = if (i as f64 + 0.5) * h < d {
                t_old
            } else {
                t_new
            };
            let add = |x: [f64; 2], k: [f64; 2], s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
            let k1 = rate(x, tau);
            let k2 = rate(add(x, k1, 0.5 * h), tau);
            let k3 = rate(add(x, k2, 0.5 * h), tau);
            let k4 = rate(add(x, k3, h), tau);
            for j in 0..2 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        let xv = DVector::from_column_slice(&x0);
        let yv = DVector::from_column_slice(&y);
        let ev = DVector::from_column_slice(&e0);
        let got =
            &disc.ad * xv + &disc.gy * (&disc.by * yv + ev) + &disc.old * t_old + &disc.new * t_new;
        for j in 0..2 {
            assert!(
                (got[j] - x[j]).abs() < 1e-12,
                "{j}: {} against {}",
                got[j],
                x[j]
            );
        }
    }

    /// Tustin: the trapezoidal rule on the states, the inputs held at their period means.
    #[test]
    fn tustin_update_is_the_trapezoidal_rule() {
        let (l, bt) = law();
        let (ts, d) = (0.05, 0.05);
        let disc = DiscreteLaw::new(&l, &bt, ts, d, Discretization::Tustin);
        let x0 = DVector::from_column_slice(&[0.3, -0.7]);
        let y = DVector::from_column_slice(&[0.1, -0.2, 0.05]);
        let (t_old, t_new) = (0.4, -0.9);
        let x1 =
            &disc.ad * &x0 + &disc.gy * (&disc.by * &y) + &disc.old * t_old + &disc.new * t_new;
        let a = DMatrix::from_row_slice(2, 2, &l.a);
        let c = DVector::from_column_slice(&l.c);
        let bv = DVector::from_column_slice(&bt);
        let a0 = &a - &bv * c.transpose();
        // delay = Ts: the old torque over the whole period.
        let resid = (&x1 - &x0) / ts - (&a0 * (&x0 + &x1) * 0.5 + &disc.by * &y + &bv * t_old);
        assert!(resid.norm() < 1e-13, "{resid}");
    }
}
