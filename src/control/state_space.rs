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

use super::{Certificate, Controller, LinearLaw, Midpoint, Verdict};
use nalgebra::{DMatrix, DVector};
use slewlab_solvers::lti::{self, Kyp};
use slewlab_solvers::theorem1::{null_space_inclusion, Inclusion};

/// A SISO filter on the rate (Eqs. 9-10), required to be positive real.
#[derive(Debug, Clone, PartialEq)]
pub struct PositiveRealFilter {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: f64,
    /// Eq. 16: run the strictly proper filter on `theta - theta(0)` through
    /// `(A_f, B_f, C_f A_f, C_f B_f)`, so that no rate sensor is needed.
    pub position_only: bool,
}

impl PositiveRealFilter {
    /// Eq. 72, `k1 / (1 + s T)`.
    pub fn low_pass(k1: f64, t: f64) -> Self {
        Self {
            a: DMatrix::from_element(1, 1, -1.0 / t),
            b: DMatrix::from_element(1, 1, k1 / t),
            c: DMatrix::from_element(1, 1, 1.0),
            d: 0.0,
            position_only: false,
        }
    }
    fn n(&self) -> usize {
        self.a.nrows()
    }
}

/// A Luenberger observer (Eqs. 21-22) of `x = (thetadot, theta)` for the hub model
/// `thetaddot = u`, `u = (tau - T) / I_r` (Eq. 17 with `A_o = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct LuenbergerObserver {
    pub d: DMatrix<f64>,
    pub e: DMatrix<f64>,
    pub g: DMatrix<f64>,
    /// 2 x nz; its first row gives the rate estimate.
    pub l1: DMatrix<f64>,
    /// 2 x 1.
    pub l2: DMatrix<f64>,
    pub z0: Vec<f64>,
}

impl LuenbergerObserver {
    /// The minimal-order observer of Eqs. 38-41 with gain `L_o`.
    ///
    /// Eq. 41 prints `L2 = [L_o; 0]`, which breaks Eq. 24 in its second row
    /// (`L1 N + L2 C = diag(1, 0)`); the measured angle passes through as `L2 = [L_o; 1]`.
    pub fn minimal(lo: f64, z0: f64) -> Self {
        Self {
            d: DMatrix::from_element(1, 1, -lo),
            e: DMatrix::from_element(1, 1, -lo * lo),
            g: DMatrix::from_element(1, 1, 1.0),
            l1: DMatrix::from_column_slice(2, 1, &[1.0, 0.0]),
            l2: DMatrix::from_column_slice(2, 1, &[lo, 1.0]),
            z0: vec![z0],
        }
    }
    fn n(&self) -> usize {
        self.d.nrows()
    }
}

/// A stable prefilter of a constant command `r` (Eqs. 42-43).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandPrefilter {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: f64,
    /// The command (its units make `q_r` an angle).
    pub r: f64,
    /// Initial state; `None` starts at rest with `q_r(0) = theta(0)`.
    pub x0: Option<Vec<f64>>,
}

impl CommandPrefilter {
    /// Eqs. 79-80: `omega^2 / (s^2 + 2 zeta omega s + omega^2)` driven by
    /// `theta(0) + step`, starting at rest at `theta(0)`.
    pub fn second_order(zeta: f64, omega: f64, step: f64, theta0: f64) -> Self {
        Self {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, -2.0 * zeta * omega]),
            b: DMatrix::from_column_slice(2, 1, &[0.0, omega * omega]),
            c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            d: 0.0,
            r: theta0 + step,
            x0: Some(vec![theta0, 0.0]),
        }
    }
    fn n(&self) -> usize {
        self.a.nrows()
    }
}

/// The parameters of a [`StateSpaceLaw`].
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceSpec {
    pub a: f64,
    pub b: f64,
    /// `Q` of Eq. 46, the angle gain.
    pub c: f64,
    /// The static rate gain `K`, used when there is no filter.
    pub k: f64,
    pub filter: Option<PositiveRealFilter>,
    pub observer: Option<LuenbergerObserver>,
    pub prefilter: Option<CommandPrefilter>,
    /// The hub inertia the observer is designed with (kg m^2).
    pub ir: f64,
    /// `theta(0)`, where Eq. 16's position form and a resting prefilter start.
    pub theta0: f64,
}

/// An affine function of `(theta, thetadot, T, xi, 1)`.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    th: f64,
    v: f64,
    t: f64,
    xi: Vec<f64>,
    one: f64,
}

impl Row {
    fn zero(n: usize) -> Self {
        Self {
            th: 0.0,
            v: 0.0,
            t: 0.0,
            xi: vec![0.0; n],
            one: 0.0,
        }
    }
    fn axpy(&mut self, s: f64, o: &Row) {
        self.th += s * o.th;
        self.v += s * o.v;
        self.t += s * o.t;
        self.one += s * o.one;
        for (x, y) in self.xi.iter_mut().zip(&o.xi) {
            *x += s * y;
        }
    }
    fn eval(&self, theta: f64, theta_dot: f64, t_root: f64, xi: &[f64]) -> f64 {
        self.th * theta
            + self.v * theta_dot
            + self.t * t_root
            + self.one
            + self.xi.iter().zip(xi).map(|(a, b)| a * b).sum::<f64>()
    }
}

/// What the design computed, and what it found wrong.
#[derive(Debug, Clone, PartialEq)]
struct Design {
    /// Offsets of the filter, observer and prefilter states in `xi`.
    of: usize,
    oz: usize,
    or: usize,
    n: usize,
    tau: Row,
    dxi: Vec<Row>,
    /// The rate fed to the filter, `v`.
    rate: Row,
    /// `x_f` as a function of the states (and `theta`, for Eq. 16's form).
    xf: Vec<Row>,
    p_f: DMatrix<f64>,
    kyp: Option<Kyp>,
    /// Observer: `N` (nz x 2) and `S`.
    n_obs: DMatrix<f64>,
    s: DMatrix<f64>,
    r_o: f64,
    /// Prefilter: steady state and `P_r`.
    xbar: DVector<f64>,
    qbar: f64,
    /// Steady state and output for a unit command.
    x_unit: DVector<f64>,
    g_unit: f64,
    p_r: DMatrix<f64>,
    r_r: f64,
    /// Eq. 53's matrix over `w = (x_f, thetadot, [e], [e_r])`.
    pi: DMatrix<f64>,
    pi_min_eig: f64,
    inclusion: Option<Inclusion>,
    /// One line per check, with its numbers.
    checks: Vec<String>,
    /// Conditions that fail, each saying what failed.
    failures: Vec<String>,
}

/// The general state-space law (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceLaw {
    pub spec: StateSpaceSpec,
    design: Design,
}

/// Relative tolerance of the equality checks of Eqs. 23-25 and the PSD test of `Pi`.
const CHECK_TOL: f64 = 1e-9;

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

fn design(sp: &StateSpaceSpec) -> Design {
    let nf = sp.filter.as_ref().map_or(0, |f| f.n());
    let nz = sp.observer.as_ref().map_or(0, |o| o.n());
    let nr = sp.prefilter.as_ref().map_or(0, |p| p.n());
    let (of, oz, or) = (0, nf, nf + nz);
    let n = nf + nz + nr;
    let mut checks = Vec::new();
    let mut failures = Vec::new();
    let unit = |i: usize| {
        let mut r = Row::zero(n);
        r.xi[i] = 1.0;
        r
    };

    // The rate the filter (or the static gain) sees.
    let mut rate = Row::zero(n);
    match &sp.observer {
        Some(o) => {
            rate.th = o.l2[(0, 0)];
            for j in 0..nz {
                rate.xi[oz + j] = o.l1[(0, j)];
            }
        }
        None => rate.v = 1.0,
    }
    // y, and x_f in terms of the states.
    let mut y = Row::zero(n);
    let mut xf = Vec::new();
    let mut dxi = vec![Row::zero(n); n];
    match &sp.filter {
        Some(f) if f.position_only => {
            // Eq. 16: x_f = A_f psi + B_f (theta - theta0).
            for i in 0..nf {
                let mut r = Row::zero(n);
                for j in 0..nf {
                    r.xi[of + j] = f.a[(i, j)];
                }
                r.th = f.b[(i, 0)];
                r.one = -f.b[(i, 0)] * sp.theta0;
                dxi[of + i] = r.clone();
                xf.push(r);
            }
        }
        Some(f) => {
            for i in 0..nf {
                xf.push(unit(of + i));
                for j in 0..nf {
                    dxi[of + i].xi[of + j] = f.a[(i, j)];
                }
                dxi[of + i].axpy(f.b[(i, 0)], &rate);
            }
        }
        None => {}
    }
    match &sp.filter {
        Some(f) => {
            for (i, r) in xf.iter().enumerate() {
                y.axpy(f.c[(0, i)], r);
            }
            y.axpy(f.d, &rate);
        }
        None => y.axpy(sp.k, &rate),
    }
    // q_r.
    let mut qr = Row::zero(n);
    if let Some(p) = &sp.prefilter {
        for i in 0..nr {
            qr.xi[or + i] = p.c[(0, i)];
            for j in 0..nr {
                dxi[or + i].xi[or + j] = p.a[(i, j)];
            }
            dxi[or + i].one = p.b[(i, 0)] * p.r;
        }
        qr.one = p.d * p.r;
    }
    // Eqs. 6, 8 and 47: a tau + (b - a) T + c (theta - qbar) = -y + c (q_r - qbar).
    let mut tau = Row::zero(n);
    tau.axpy(-1.0 / sp.a, &y);
    tau.th -= sp.c / sp.a;
    tau.axpy(sp.c / sp.a, &qr);
    tau.t -= (sp.b - sp.a) / sp.a;
    if let Some(o) = &sp.observer {
        for i in 0..nz {
            let mut r = Row::zero(n);
            for j in 0..nz {
                r.xi[oz + j] = o.d[(i, j)];
            }
            r.th = o.e[(i, 0)];
            r.axpy(o.g[(i, 0)] / sp.ir, &tau);
            r.t -= o.g[(i, 0)] / sp.ir;
            dxi[oz + i] = r;
        }
    }

    // Eqs. 11-13, or the static gain as a filter without states.
    let (p_f, kyp, kblk, pb) = match &sp.filter {
        Some(f) => {
            let abs = lti::spectral_abscissa(&f.a);
            let (rc, ro) = (
                lti::controllability_rank(&f.a, &f.b),
                lti::observability_rank(&f.a, &f.c),
            );
            let (re, w) = lti::min_real_part_on_axis(&f.a, &f.b, &f.c, f.d, 400);
            let scale = lti::siso_response(&f.a, &f.b, &f.c, f.d, 0.0)
                .norm()
                .max(f.d.abs());
            checks.push(format!(
                "filter: max Re eig(A_f) = {abs:.6}; ranks of controllability, observability = {rc}, {ro} of {nf}; min Re G(jw) = {re:.6e} at w = {w:.4e} rad/s"
            ));
            if !(abs < 0.0) {
                failures.push(format!(
                    "the filter is not positive real: A_f is not Hurwitz (max Re eig = {abs:.6})"
                ));
            }
            if rc < nf || ro < nf {
                failures.push(format!("the filter is not a minimal realization (controllability rank {rc}, observability rank {ro}, {nf} states)"));
            }
            if re < -1e-12 * scale.max(f64::MIN_POSITIVE) {
                failures.push(format!(
                    "the filter is not positive real: Re G(jw) = {re:.6e} < 0 at w = {w:.4e} rad/s"
                ));
            }
            if f.position_only && sp.observer.is_some() {
                failures.push("Eq. 16's position-only form replaces the rate sensor and cannot take an observer's estimate".into());
            }
            if f.position_only && f.d != 0.0 {
                failures.push(format!(
                    "Eq. 16's position-only form needs a strictly proper filter, but D_f = {}",
                    f.d
                ));
            }
            let (p, kyp) = if failures.is_empty() {
                match lti::kyp(&f.a, &f.b, &f.c, &DMatrix::from_element(1, 1, f.d)) {
                    Ok(k) => {
                        checks.push(format!(
                            "Eqs. 11-13 by {}: P_f > 0 (least eigenvalue {:.6e}), [L J] of rank {}; relative residuals {:.1e}, {:.1e}, {:.1e}",
                            k.method, k.p_min_eig, k.l.nrows(), k.residuals[0], k.residuals[1], k.residuals[2]
                        ));
                        (k.p.clone(), Some(k))
                    }
                    Err(e) => {
                        failures.push(format!("the filter is not positive real: {e}"));
                        (DMatrix::zeros(nf, nf), None)
                    }
                }
            } else {
                (DMatrix::zeros(nf, nf), None)
            };
            let k = lti::kyp_block(&f.a, &f.b, &f.c, f.d, &p);
            let pb = &p * &f.b;
            (p, kyp, k, pb)
        }
        None => {
            if sp.k < 0.0 {
                failures.push(format!("K = k = {} < 0", sp.k));
            }
            (
                DMatrix::zeros(0, 0),
                None,
                DMatrix::from_element(1, 1, 2.0 * sp.k),
                DMatrix::zeros(0, 1),
            )
        }
    };
    let dff = sp.filter.as_ref().map_or(sp.k, |f| f.d);

    // Observer: Eqs. 23-25 with A = [[0, 0], [1, 0]], B = [1; 0], C = [0, 1].
    let mut n_obs = DMatrix::zeros(nz, 2);
    if let Some(o) = &sp.observer {
        let ax = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 0.0]);
        let bx = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
        let cx = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
        let abs = lti::spectral_abscissa(&o.d);
        if !(abs < 0.0) {
            failures.push(format!(
                "the observer's D is not stable (max Re eig = {abs:.6})"
            ));
        }
        match lti::sylvester(&(-&o.d), &ax, &(&o.e * &cx)) {
            Ok(nm) => {
                let r24 = (&o.l1 * &nm + &o.l2 * &cx - DMatrix::identity(2, 2)).norm();
                let r25 = (&o.g - &nm * &bx).norm();
                let scale = 1.0 + nm.norm();
                checks.push(format!(
                    "observer: max Re eig(D) = {abs:.6}; N = {:?} solves Eq. 23; residuals of Eqs. 24, 25: {r24:.1e}, {r25:.1e}",
                    nm.as_slice()
                ));
                if r24 > CHECK_TOL * scale * (1.0 + o.l1.norm() + o.l2.norm()) {
                    failures.push(format!(
                        "the observer violates Eq. 24, L1 N + L2 C = I (residual {r24:.3e})"
                    ));
                }
                if r25 > CHECK_TOL * scale * (1.0 + o.g.norm()) {
                    failures.push(format!(
                        "the observer violates Eq. 25, G = N B (residual {r25:.3e})"
                    ));
                }
                n_obs = nm;
            }
            Err(e) => failures.push(format!("Eq. 23 has no unique N: {e}")),
        }
    }

    // Prefilter: Eqs. 44-45.
    let (mut xbar, mut qbar) = (DVector::zeros(nr), 0.0);
    let (mut x_unit, mut g_unit) = (DVector::zeros(nr), 0.0);
    if let Some(p) = &sp.prefilter {
        let abs = lti::spectral_abscissa(&p.a);
        if !(abs < 0.0) {
            failures.push(format!(
                "the prefilter is not stable (max Re eig(A_r) = {abs:.6})"
            ));
        } else if let Some(ai) = p.a.clone().try_inverse() {
            x_unit = -(ai * &p.b).column(0).into_owned();
            g_unit = (&p.c * &x_unit)[0] + p.d;
            xbar = &x_unit * p.r;
            qbar = g_unit * p.r;
        }
        checks.push(format!(
            "prefilter: max Re eig(A_r) = {abs:.6}; steady state qbar_r = {qbar:.6} rad (Eqs. 44-45)"
        ));
    }

    // Eq. 54: Theorem 1 on A = [[L^T L, L^T J], [J^T L, J^T J]] and the coupling rows.
    let rows = usize::from(sp.observer.is_some()) + usize::from(sp.prefilter.is_some());
    let mut bblk = DMatrix::zeros(rows, nf + 1);
    let mut row = 0;
    if sp.observer.is_some() {
        for i in 0..nf {
            bblk[(row, i)] = -pb[(i, 0)];
        }
        bblk[(row, nf)] = dff;
        row += 1;
    }
    if sp.prefilter.is_some() {
        bblk[(row, nf)] = -sp.c;
    }
    if !kblk.iter().chain(bblk.iter()).all(|v| v.is_finite()) {
        failures.push(
            "the design overflowed: the blocks of Eq. 53 are not finite (entries too large for f64)"
                .into(),
        );
    }
    let (inclusion, rr) = if rows > 0 {
        let inc = null_space_inclusion(&kblk, &bblk);
        let s = if inc.lambda_p > 0.0 {
            inc.sigma_max_b * inc.sigma_max_b / inc.lambda_p
        } else {
            0.0
        };
        if !inc.holds {
            failures.push(format!(
                "condition 54 fails: N([L J]) is not inside the null space of the coupling (rank [A B^T] = {} > rank A = {}){}",
                inc.rank_ab,
                inc.rank_a,
                if dff == 0.0 && sp.prefilter.is_some() {
                    "; a strictly proper filter (D_f = 0) with a prefilter leaves thetadot unweighted"
                } else {
                    ""
                }
            ));
        }
        (Some(inc), 2.0 * s)
    } else {
        (None, 0.0)
    };
    let r_o = if sp.observer.is_some() { rr } else { 0.0 };
    let r_r = if sp.prefilter.is_some() { rr } else { 0.0 };

    // Eq. 30 and Eq. 49.
    let mut s_mat = DMatrix::zeros(nz, nz);
    if let Some(o) = &sp.observer {
        let l1 = o.l1.row(0).into_owned();
        if let Ok(s) = lti::lyapunov(&o.d, &(l1.transpose() * &l1 * r_o)) {
            let res = (o.d.transpose() * &s + &s * &o.d + l1.transpose() * &l1 * r_o).norm();
            checks.push(format!(
                "Eq. 30: R_o = {r_o:.6}, S least eigenvalue {:.6e}, residual {res:.1e}",
                lti::min_eigenvalue(&s)
            ));
            s_mat = s;
        }
    }
    let mut p_r = DMatrix::zeros(nr, nr);
    if let Some(p) = &sp.prefilter {
        if let Ok(x) = lti::lyapunov(&p.a, &(p.c.transpose() * &p.c * r_r)) {
            let res = (p.a.transpose() * &x + &x * &p.a + p.c.transpose() * &p.c * r_r).norm();
            checks.push(format!(
                "Eq. 49: R_r = {r_r:.6}, P_r least eigenvalue {:.6e}, residual {res:.1e}",
                lti::min_eigenvalue(&x)
            ));
            p_r = x;
        }
    }

    // Eq. 53.
    let m = nf + 1 + rows;
    let mut pi = DMatrix::zeros(m, m);
    pi.view_mut((0, 0), (nf + 1, nf + 1)).copy_from(&kblk);
    pi.view_mut((nf + 1, 0), (rows, nf + 1)).copy_from(&bblk);
    pi.view_mut((0, nf + 1), (nf + 1, rows))
        .copy_from(&bblk.transpose());
    let mut row = nf + 1;
    if sp.observer.is_some() {
        pi[(row, row)] = r_o;
        row += 1;
    }
    if sp.prefilter.is_some() {
        pi[(row, row)] = r_r;
    }
    let pi_min_eig = lti::min_eigenvalue(&pi);
    let pi_scale = pi.norm().max(f64::MIN_POSITIVE);
    checks.push(format!(
        "the rate's quadratic form (Eq. {}) has least eigenvalue {pi_min_eig:.3e} (norm {pi_scale:.3e})",
        match (sp.filter.is_some(), sp.observer.is_some(), sp.prefilter.is_some()) {
            (_, false, false) => "15",
            (false, true, false) => "31",
            (false, false, true) => "50",
            _ => "53",
        }
    ));
    if failures.is_empty() && pi_min_eig < -CHECK_TOL * pi_scale {
        failures.push(format!(
            "the quadratic form of the rate is indefinite (least eigenvalue {pi_min_eig:.3e})"
        ));
    }
    Design {
        of,
        oz,
        or,
        n,
        tau,
        dxi,
        rate,
        xf,
        p_f,
        kyp,
        n_obs,
        s: s_mat,
        r_o,
        xbar,
        qbar,
        x_unit,
        g_unit,
        p_r,
        r_r,
        pi,
        pi_min_eig,
        inclusion,
        checks,
        failures,
    }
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
        }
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
mod tests {
    use super::*;

    fn spec() -> StateSpaceSpec {
        StateSpaceSpec {
            a: 1.0,
            b: 21.0,
            c: 0.3,
            k: 0.55,
            filter: None,
            observer: None,
            prefilter: None,
            ir: 0.25,
            theta0: -1.0,
        }
    }

    #[test]
    fn presets_reproduce_the_closed_forms() {
        // Eq. 72: P_f = T/k1. Eqs. 77-78: S = k/(2 L_o). Eqs. 79-80: R_r = c^2/k.
        let f = StateSpaceLaw::new(StateSpaceSpec {
            filter: Some(PositiveRealFilter::low_pass(0.55, 0.5)),
            ..spec()
        });
        assert!(f.certifies_decrease(), "{}", f.certificate());
        assert!((f.p_f()[(0, 0)] - 0.5 / 0.55).abs() < 1e-14);
        let o = StateSpaceLaw::new(StateSpaceSpec {
            observer: Some(LuenbergerObserver::minimal(1.3, 0.0)),
            ..spec()
        });
        assert!(o.certifies_decrease(), "{}", o.certificate());
        assert!((o.s()[(0, 0)] - 0.55 / 2.6).abs() < 1e-14, "{}", o.s());
        assert!((o.weights_r().0 - 0.55).abs() < 1e-14);
        let p = StateSpaceLaw::new(StateSpaceSpec {
            prefilter: Some(CommandPrefilter::second_order(0.7, 1.3, 1.0, -1.0)),
            ..spec()
        });
        assert!(p.certifies_decrease(), "{}", p.certificate());
        assert!((p.weights_r().1 - 0.09 / 0.55).abs() < 1e-14);
    }

    #[test]
    fn strictly_proper_filter_with_prefilter_fails_condition_54() {
        let l = StateSpaceLaw::new(StateSpaceSpec {
            filter: Some(PositiveRealFilter::low_pass(0.55, 0.5)),
            prefilter: Some(CommandPrefilter::second_order(0.7, 1.0, 1.0, -1.0)),
            ..spec()
        });
        assert!(!l.certifies_decrease());
        let c = l.certificate();
        assert_eq!(c.condition, "Eq. 54/55");
        assert!(c.detail.contains("condition 54 fails"), "{c}");
    }

    #[test]
    fn non_pr_filter_is_refused_as_such() {
        let mut f = PositiveRealFilter::low_pass(0.55, 0.5);
        f.c[(0, 0)] = -1.0;
        let l = StateSpaceLaw::new(StateSpaceSpec {
            filter: Some(f),
            ..spec()
        });
        assert!(
            l.certificate().detail.contains("not positive real"),
            "{}",
            l.certificate()
        );
    }

    #[test]
    fn observer_that_breaks_eq_24_is_refused() {
        let mut o = LuenbergerObserver::minimal(1.0, 0.0);
        o.l2[(0, 0)] = 0.9;
        let l = StateSpaceLaw::new(StateSpaceSpec {
            observer: Some(o),
            ..spec()
        });
        assert!(
            l.failures().iter().any(|f| f.contains("Eq. 24")),
            "{:?}",
            l.failures()
        );
    }
}
