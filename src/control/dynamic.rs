//! The paper's dynamic laws for the slew example (Sec. IV.A.2-5), each with the augmented
//! Lyapunov function of Sec. III in the closed form that the scalar hub allows.
//!
//! Each states its rate as the theory gives it. Under the trapezoidal rule and
//! Gauss-Legendre that rate, evaluated at the midpoint or the stages, is the exact step
//! change of the monitored function, because the function is quadratic and the closed loop
//! is linear.

use super::controller::{Certificate, Controller, LinearLaw, Midpoint, Verdict};
use nalgebra::DMatrix;
use slewlab_solvers::theorem1::null_space_inclusion;

/// Eq. 71 with the rate gain replaced by the positive-real low-pass filter of Eq. 72,
/// `k(s) = k1 / (1 + s T)`: `dx_f/dt = (-x_f + k1 thetadot) / T`,
/// `tau = -(1/a) [c theta + x_f + (b - a)(l0 S0 - M0)]` (Eqs. 8-10).
///
/// The positive-real lemma (Eqs. 11-13) with `D_f = 0` gives `J = 0`, `P_f = T / k1` and
/// `L^2 = 2 / k1`, so `M_f = M + (T / (2 k1)) x_f^2` (Eq. 14) changes at the rate
/// `-x_f^2 / k1 - b D_beam`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPassRate {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub k1: f64,
    pub t: f64,
}

impl Controller for LowPassRate {
    fn kind(&self) -> &'static str {
        "pr_filter"
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        vec![("filter_state", "N m", "the state of the Eq. 72 filter")]
    }
    fn signal_values(&self, theta: f64, _theta_dot: f64, xi: &[f64], out: &mut [f64]) {
        let _ = theta;
        out[0] = xi[0];
    }
    fn equation(&self) -> &'static str {
        "Eqs. 8-16, 72"
    }
    fn law(&self) -> LinearLaw {
        LinearLaw {
            c: vec![-1.0 / self.a],
            a: vec![-1.0 / self.t],
            b_theta: vec![0.0],
            b_rate: vec![self.k1 / self.t],
            b_t: vec![0.0],
            // The rate reaches tau only through the filter: Eq. 71 with k = 0.
            ..LinearLaw::eq71(self.a, self.b, self.c, 0.0)
        }
    }
    fn initial_states(&self, _theta: f64, _theta_dot: f64) -> Vec<f64> {
        vec![0.0]
    }
    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }
    fn lyapunov_kind(&self) -> &'static str {
        "M_f"
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        0.5 * self.c * theta * theta + self.state_terms(t, theta, theta_dot, xi)
    }
    fn state_terms(&self, _t: f64, _theta: f64, _theta_dot: f64, xi: &[f64]) -> f64 {
        // Without k1 > 0 there is no P_f; the state then stays 0 (k1 = 0) or M_f is indefinite.
        let pf = if self.k1 != 0.0 {
            self.t / self.k1
        } else {
            0.0
        };
        0.5 * pf * xi[0] * xi[0]
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        if self.k1 != 0.0 {
            -mid.xi[0] * mid.xi[0] / self.k1
        } else {
            0.0
        }
    }
    fn certifies_decrease(&self) -> bool {
        self.k1 > 0.0 && self.t > 0.0
    }
    fn certificate(&self) -> Certificate {
        // A_f = -1/T, B_f = k1/T, C_f = 1, D_f = 0; P_f = T/k1, L^2 = 2/k1, J = 0.
        let (af, bf, cf) = (-1.0 / self.t, self.k1 / self.t, 1.0);
        if !(self.k1 > 0.0) {
            let why = if self.k1 == 0.0 {
                "B_f = k1/T = 0, so (A_f, B_f) is not a minimal realization".to_string()
            } else {
                format!(
                    "Re G(jw) = k1/(1 + w^2 T^2) < 0 for every w (k1 = {})",
                    self.k1
                )
            };
            return Certificate {
                condition: "Eqs. 11-13 (positive real)",
                verdict: Verdict::Fails,
                detail: format!("the filter k1/(1 + sT) is not positive real: {why}"),
            };
        }
        let (p, l2) = (self.t / self.k1, 2.0 / self.k1);
        let r11 = (2.0 * af * p + l2).abs();
        let r12 = (bf * p - cf).abs();
        Certificate {
            condition: "Eqs. 11-13 (positive real)",
            verdict: if af < 0.0 { Verdict::Holds } else { Verdict::Fails },
            detail: format!(
                "A_f = {af:.6} < 0 (Hurwitz); Re G(jw) = k1/(1 + w^2 T^2) >= 0 for all w and 0 at infinity; \
                 P_f = {p:.6}, L^2 = {l2:.6}, J = 0; residuals of Eqs. 11, 12, 13: {r11:.1e}, {r12:.1e}, 0"
            ),
        }
    }

    fn describe(&self) -> String {
        format!(
            "PR low-pass filter on the rate (Eq. 72): a = {}, b = {}, c = {}, k1 = {}, T = {} s",
            self.a, self.b, self.c, self.k1, self.t
        )
    }
}

/// The minimal-order observer of the hub rate as a first-order compensator (Eqs. 77-78):
///
/// ```text
/// dz/dt = -(L_o + k/(a I_r)) z - ((c + k L_o)/(a I_r) + L_o^2) theta - (b/(a I_r)) (l0 S0 - M0)
/// tau   = -(1/a) [(c + k L_o) theta + k z + (b - a)(l0 S0 - M0)]
/// ```
///
/// with the estimate `thetadot^ = z + L_o theta` (Eq. 75). The estimation error
/// `e = thetadot^ - thetadot` obeys `de/dt = -L_o e` (Eq. 26 with D = -L_o). With
/// `R_o = K = k` (Eq. 33, K symmetric) the Lyapunov equation (Eq. 30) gives
/// `S = k / (2 L_o)`, and `M_o = M + (S/2) e^2` (Eq. 29) changes at the rate
/// `-k (thetadot + e/2)^2 - (k/4) e^2 - b D_beam` (Eq. 31).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimalObserver {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub k: f64,
    /// Observer gain L_o (1/s), > 0.
    pub lo: f64,
    /// Initial observer state z(0) (rad/s).
    pub z0: f64,
    /// The hub inertia the observer is designed with (kg m^2).
    pub ir: f64,
}

impl MinimalObserver {
    /// The estimation error `e = z + L_o theta - thetadot`.
    pub fn error(&self, theta: f64, theta_dot: f64, z: f64) -> f64 {
        z + self.lo * theta - theta_dot
    }
}

impl Controller for MinimalObserver {
    fn kind(&self) -> &'static str {
        "observer"
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        vec![
            ("z", "rad/s", "the observer state z (Eq. 77)"),
            (
                "theta_dot_estimate",
                "rad/s",
                "the estimate of thetadot (Eq. 78)",
            ),
        ]
    }
    fn signal_values(&self, theta: f64, _theta_dot: f64, xi: &[f64], out: &mut [f64]) {
        let _ = theta;
        out[0] = xi[0];
        out[1] = xi[0] + self.lo * theta;
    }
    fn equation(&self) -> &'static str {
        "Eqs. 17-41, 77-78"
    }
    fn law(&self) -> LinearLaw {
        let (a, b, c, k, lo, ir) = (self.a, self.b, self.c, self.k, self.lo, self.ir);
        LinearLaw {
            c: vec![-k / a],
            a: vec![-(lo + k / (a * ir))],
            b_theta: vec![-((c + k * lo) / (a * ir) + lo * lo)],
            b_rate: vec![0.0],
            b_t: vec![-b / (a * ir)],
            // Eq. 78: the angle gain c + k L_o, and the rate only through z.
            ..LinearLaw::eq71(a, b, c + k * lo, 0.0)
        }
    }
    fn initial_states(&self, _theta: f64, _theta_dot: f64) -> Vec<f64> {
        vec![self.z0]
    }
    fn torque_input(&self) -> Vec<f64> {
        // dz/dt holds the hub model's tau/I_r (Eq. 77 before tau is substituted).
        vec![1.0 / self.ir]
    }
    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }
    fn lyapunov_kind(&self) -> &'static str {
        "M_o"
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        0.5 * self.c * theta * theta + self.state_terms(t, theta, theta_dot, xi)
    }
    fn state_terms(&self, _t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        let e = self.error(theta, theta_dot, xi[0]);
        0.5 * (self.k / (2.0 * self.lo)) * e * e
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        let e = self.error(mid.theta, mid.theta_dot, mid.xi[0]);
        let w = mid.theta_dot + 0.5 * e;
        -self.k * (w * w + 0.25 * e * e)
    }
    fn certifies_decrease(&self) -> bool {
        true
    }
    fn certificate(&self) -> Certificate {
        // Eq. 33 with R_o = K = k: [[2k, k], [k, k]] >= 0, by Theorem 1 on A = 2k, B = k.
        let inc = null_space_inclusion(
            &DMatrix::from_element(1, 1, 2.0 * self.k),
            &DMatrix::from_element(1, 1, self.k),
        );
        let bound = inc.completion(1).map_or(f64::INFINITY, |c| c[(0, 0)]);
        let ok = inc.holds && self.k >= bound && self.lo > 0.0;
        Certificate {
            condition: "Eq. 33/37",
            verdict: if ok { Verdict::Holds } else { Verdict::Fails },
            detail: format!(
                "D = -L_o = {} < 0; N(K^T + K) ⊂ N(K^T) (rank {} = {}); R_o = K = {} >= sigma^2/lambda_p = {bound:.6}; S = k/(2 L_o) = {:.6}",
                -self.lo,
                inc.rank_a,
                inc.rank_ab,
                self.k,
                self.k / (2.0 * self.lo)
            ),
        }
    }

    fn describe(&self) -> String {
        format!(
            "minimal-order observer (Eqs. 77-78): a = {}, b = {}, c = {}, k = {}, L_o = {} 1/s, z(0) = {}",
            self.a, self.b, self.c, self.k, self.lo, self.z0
        )
    }
}

/// The command prefilter of Eqs. 79-80: a second-order filter with unit DC gain,
/// `theta_r'' + 2 zeta omega theta_r' + omega^2 theta_r = omega^2 theta_bar`, started at rest
/// at `theta_r(0) = theta(0)`, where `theta_bar = theta(0) + r` for a step command of
/// size `r`; and `tau = -(1/a) [c (theta - theta_r) + k thetadot + (b - a)(l0 S0 - M0)]`.
///
/// With `V = (c/2)(theta - theta_bar)^2` (Eq. 46) and `R_r = c^2 / k`, twice the least
/// value that Theorem 1 allows in Eq. 50, the Lyapunov equation (Eq. 49) has the closed-form
/// solution below, and `M_r = M + (1/2) d^T P_r d` with `d = x_r - x_bar` (Eq. 48) changes
/// at the rate `-(k thetadot^2 - c thetadot eps + (R_r/2) eps^2) - b D_beam`, with
/// `eps = theta_r - theta_bar`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prefilter {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub k: f64,
    pub zeta: f64,
    /// omega_o (rad/s).
    pub omega: f64,
    /// Step command size (rad).
    pub r: f64,
    /// The initial hub angle, where the prefilter starts (rad).
    pub theta0: f64,
}

impl Prefilter {
    fn target(&self) -> f64 {
        self.theta0 + self.r
    }
    fn r_r(&self) -> f64 {
        self.c * self.c / self.k
    }
    /// `P_r` of Eq. 49 for `A_r = [[0, 1], [-w^2, -2 zeta w]]`, `C_r = [1, 0]`.
    pub fn p_r(&self) -> [f64; 3] {
        let (z, w, r) = (self.zeta, self.omega, self.r_r());
        let p12 = r / (2.0 * w * w);
        let p22 = r / (4.0 * z * w * w * w);
        let p11 = r * (1.0 / (4.0 * z * w) + z / w);
        [p11, p12, p22]
    }
}

impl Controller for Prefilter {
    fn kind(&self) -> &'static str {
        "prefilter"
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        vec![
            ("theta_ref", "rad", "the prefilter output theta_r (Eq. 79)"),
            ("theta_ref_dot", "rad/s", "the rate of theta_r"),
        ]
    }
    fn signal_values(&self, theta: f64, _theta_dot: f64, xi: &[f64], out: &mut [f64]) {
        let _ = theta;
        out[0] = xi[0];
        out[1] = xi[1];
    }
    fn equation(&self) -> &'static str {
        "Eqs. 42-51, 79-80"
    }
    fn law(&self) -> LinearLaw {
        let w = self.omega;
        LinearLaw {
            c: vec![self.c / self.a, 0.0],
            a: vec![0.0, 1.0, -w * w, -2.0 * self.zeta * w],
            b_theta: vec![0.0, 0.0],
            b_rate: vec![0.0, 0.0],
            b_t: vec![0.0, 0.0],
            ..LinearLaw::eq71(self.a, self.b, self.c, self.k)
        }
    }
    fn exogenous(&self, _t: f64, e: &mut [f64]) -> f64 {
        e[0] = 0.0;
        e[1] = self.omega * self.omega * self.target();
        0.0
    }
    fn initial_states(&self, _theta: f64, _theta_dot: f64) -> Vec<f64> {
        vec![self.theta0, 0.0]
    }
    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }
    fn lyapunov_kind(&self) -> &'static str {
        "M_r"
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        let dth = theta - self.target();
        0.5 * self.c * dth * dth + self.state_terms(t, theta, theta_dot, xi)
    }
    fn state_terms(&self, _t: f64, _theta: f64, _theta_dot: f64, xi: &[f64]) -> f64 {
        let [p11, p12, p22] = self.p_r();
        let (d0, d1) = (xi[0] - self.target(), xi[1]);
        0.5 * (p11 * d0 * d0 + 2.0 * p12 * d0 * d1 + p22 * d1 * d1)
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        let eps = mid.xi[0] - self.target();
        let v = mid.theta_dot;
        -(self.k * v * v - self.c * v * eps + 0.5 * self.r_r() * eps * eps)
    }
    fn certifies_decrease(&self) -> bool {
        true
    }
    fn certificate(&self) -> Certificate {
        // Eq. 51: N(K^T + K) ⊂ N(Q) with K = k, Q = c; Theorem 1 then bounds R_r.
        let inc = null_space_inclusion(
            &DMatrix::from_element(1, 1, 2.0 * self.k),
            &DMatrix::from_element(1, 1, self.c),
        );
        let bound = inc.completion(1).map_or(f64::INFINITY, |c| c[(0, 0)]);
        let [p11, p12, p22] = self.p_r();
        let ok =
            inc.holds && self.zeta > 0.0 && self.omega > 0.0 && p11 > 0.0 && p11 * p22 > p12 * p12;
        Certificate {
            condition: "Eq. 51",
            verdict: if ok { Verdict::Holds } else { Verdict::Fails },
            detail: format!(
                "A_r Hurwitz (zeta = {}, omega = {}); N(2k) ⊂ N(Q) (rank {} = {}); R_r = c^2/k = {:.6} >= Theorem 1's {bound:.6}; P_r = [{p11:.6}, {p12:.6}; {p12:.6}, {p22:.6}] > 0",
                self.zeta,
                self.omega,
                inc.rank_a,
                inc.rank_ab,
                self.r_r()
            ),
        }
    }

    fn describe(&self) -> String {
        format!(
            "prefilter on the command (Eqs. 79-80): a = {}, b = {}, c = {}, k = {}, zeta = {}, omega = {} rad/s, r = {} rad",
            self.a, self.b, self.c, self.k, self.zeta, self.omega, self.r
        )
    }
}

/// Integral action by the continuous multiplier method (Eqs. 59-61, 83):
/// `tau = -(1/a) [c1 theta + c2 int theta + k thetadot + (b - a)(l0 S0 - M0)]`.
///
/// The monitored function is `M` with the time-dependent potential
/// `V = lambda theta + (c1/2) theta^2`, `lambda = c2 int theta` (Eq. 59). It changes at the
/// rate `-k thetadot^2 + c2 theta^2 - b D_beam`: `dV/dt = c2 theta^2 >= 0` (Eq. 63), so `M`
/// need not decrease, and the law certifies nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegralAction {
    pub a: f64,
    pub b: f64,
    pub c1: f64,
    pub c2: f64,
    pub k: f64,
}

impl Controller for IntegralAction {
    fn kind(&self) -> &'static str {
        "integral"
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        vec![
            ("theta_integral", "rad s", "the integral of theta (Eq. 83)"),
            (
                "multiplier",
                "N m",
                "the multiplier, c2 times the integral of theta (Eqs. 59-61)",
            ),
        ]
    }
    fn signal_values(&self, theta: f64, _theta_dot: f64, xi: &[f64], out: &mut [f64]) {
        let _ = theta;
        out[0] = xi[0];
        out[1] = self.c2 * xi[0];
    }
    fn equation(&self) -> &'static str {
        "Eqs. 59-61, 83"
    }
    fn law(&self) -> LinearLaw {
        LinearLaw {
            c: vec![-self.c2 / self.a],
            a: vec![0.0],
            b_theta: vec![1.0],
            b_rate: vec![0.0],
            b_t: vec![0.0],
            ..LinearLaw::eq71(self.a, self.b, self.c1, self.k)
        }
    }
    fn initial_states(&self, _theta: f64, _theta_dot: f64) -> Vec<f64> {
        vec![0.0]
    }
    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        0.5 * self.c1 * theta * theta + self.state_terms(t, theta, theta_dot, xi)
    }
    fn state_terms(&self, _t: f64, theta: f64, _theta_dot: f64, xi: &[f64]) -> f64 {
        self.c2 * xi[0] * theta
    }
    fn dv_dt(&self, theta: f64, _xi: &[f64]) -> f64 {
        self.c2 * theta * theta
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        -self.k * mid.theta_dot * mid.theta_dot + self.c2 * mid.theta * mid.theta
    }
    fn certifies_decrease(&self) -> bool {
        false
    }
    fn certificate(&self) -> Certificate {
        Certificate {
            condition: "Eq. 63",
            verdict: Verdict::NotCertified,
            detail: format!(
                "dV/dt = c2 theta^2 >= 0 (c2 = {}), so M may rise; the paper asks for c2 small enough (Sec. III.E)",
                self.c2
            ),
        }
    }

    fn describe(&self) -> String {
        format!(
            "integral action, multiplier method (Eq. 83): a = {}, b = {}, c1 = {}, c2 = {}, k = {}",
            self.a, self.b, self.c1, self.c2, self.k
        )
    }
}

/// The discrete multiplier method (Eqs. 57-58) for `h(q) = theta`:
/// `tau = -(1/a) [c1 theta + lambda_i + k thetadot + (b - a)(l0 S0 - M0)]`, and
/// `lambda_{i+1} = lambda_i + c1 theta` each time the response has settled.
///
/// Settling criterion: `|thetadot| <= settle_rate` continuously for `settle_time` seconds.
/// The timer restarts after each update. Between updates `V_i = lambda_i theta + (c1/2) theta^2`
/// is fixed, so `M` changes at the rate `-k thetadot^2 - b D_beam <= 0`. At an update `M`
/// jumps, by design, and the monitor rebases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteMultiplier {
    pub a: f64,
    pub b: f64,
    pub c1: f64,
    pub k: f64,
    /// The current multiplier estimate lambda_i (N m); lambda_1 = 0.
    pub lambda: f64,
    /// Rate below which the response counts as settled (rad/s).
    pub settle_rate: f64,
    /// How long it must stay below (s).
    pub settle_time: f64,
    /// Time settled so far (s).
    pub settled_for: f64,
    /// Updates so far.
    pub updates: u32,
}

impl Controller for DiscreteMultiplier {
    fn kind(&self) -> &'static str {
        "multiplier"
    }
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        vec![("multiplier", "N m", "the multiplier lambda_i (Eqs. 57-58)")]
    }
    fn signal_values(&self, _theta: f64, _theta_dot: f64, _xi: &[f64], out: &mut [f64]) {
        out[0] = self.lambda;
    }
    fn equation(&self) -> &'static str {
        "Eqs. 56-58"
    }
    fn law(&self) -> LinearLaw {
        LinearLaw::eq71(self.a, self.b, self.c1, self.k)
    }
    fn exogenous(&self, _t: f64, _e: &mut [f64]) -> f64 {
        -self.lambda / self.a
    }
    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }
    fn potential(&self, _t: f64, theta: f64, _theta_dot: f64, _xi: &[f64]) -> f64 {
        self.lambda * theta + 0.5 * self.c1 * theta * theta
    }
    fn rate(&self, mid: &Midpoint) -> f64 {
        -self.k * mid.theta_dot * mid.theta_dot
    }
    fn certifies_decrease(&self) -> bool {
        self.k >= 0.0
    }
    fn certificate(&self) -> Certificate {
        Certificate {
            condition: "Eq. 7 between updates",
            verdict: if self.k >= 0.0 { Verdict::Holds } else { Verdict::Fails },
            detail: format!(
                "for fixed lambda_i, dM/dt = -k thetadot^2 - b D_beam <= 0 (k = {}); M jumps at each update of Eq. 58",
                self.k
            ),
        }
    }
    fn save_state(&self) -> Vec<f64> {
        vec![self.lambda, self.settled_for, self.updates as f64]
    }
    fn load_state(&mut self, s: &[f64]) {
        if let [lambda, settled, updates] = *s {
            self.lambda = lambda;
            self.settled_for = settled;
            self.updates = updates as u32;
        }
    }
    fn update(&mut self, _t: f64, dt: f64, theta: f64, theta_dot: f64) -> bool {
        if theta_dot.abs() <= self.settle_rate {
            self.settled_for += dt;
        } else {
            self.settled_for = 0.0;
        }
        // Half a step of slack, so that settle_time = n dt triggers after n steps.
        if self.settled_for >= self.settle_time - 0.5 * dt {
            self.lambda += self.c1 * theta;
            self.settled_for = 0.0;
            self.updates += 1;
            true
        } else {
            false
        }
    }
    fn describe(&self) -> String {
        format!(
            "discrete multiplier method (Eqs. 57-58): a = {}, b = {}, c1 = {}, k = {}, settled when |thetadot| <= {} rad/s for {} s",
            self.a, self.b, self.c1, self.k, self.settle_rate, self.settle_time
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefilter_p_solves_the_lyapunov_equation() {
        let p = Prefilter {
            a: 1.0,
            b: 21.0,
            c: 0.3,
            k: 0.55,
            zeta: 0.7,
            omega: 1.3,
            r: 1.0,
            theta0: -1.0,
        };
        let [p11, p12, p22] = p.p_r();
        let (w, z) = (p.omega, p.zeta);
        // A^T P + P A = -R_r e1 e1^T, entry by entry.
        let a = [[0.0, 1.0], [-w * w, -2.0 * z * w]];
        let pm = [[p11, p12], [p12, p22]];
        for i in 0..2 {
            for j in 0..2 {
                let s: f64 = (0..2)
                    .map(|m| a[m][i] * pm[m][j] + pm[i][m] * a[m][j])
                    .sum();
                let rhs = if i == 0 && j == 0 { -p.r_r() } else { 0.0 };
                assert!((s - rhs).abs() < 1e-14, "({i}, {j}): {s} vs {rhs}");
            }
        }
        assert!(p11 > 0.0 && p11 * p22 - p12 * p12 > 0.0);
    }
}
