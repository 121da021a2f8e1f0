//! The design of a state-space law: from its blocks (filter, observer, prefilter) to the
//! closed-loop rows it feeds back and the checks of Theorem 1 (Eqs. 23-25, 53) with their
//! numbers.

use super::blocks::{StateSpaceSpec, CHECK_TOL};
use nalgebra::{DMatrix, DVector};
use slewlab_solvers::lti::{self, Kyp};
use slewlab_solvers::theorem1::{null_space_inclusion, Inclusion};

/// An affine function of `(theta, thetadot, T, xi, 1)`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Row {
    pub(super) th: f64,
    pub(super) v: f64,
    pub(super) t: f64,
    pub(super) xi: Vec<f64>,
    pub(super) one: f64,
}

impl Row {
    pub(super) fn zero(n: usize) -> Self {
        Self {
            th: 0.0,
            v: 0.0,
            t: 0.0,
            xi: vec![0.0; n],
            one: 0.0,
        }
    }
    pub(super) fn axpy(&mut self, s: f64, o: &Row) {
        self.th += s * o.th;
        self.v += s * o.v;
        self.t += s * o.t;
        self.one += s * o.one;
        for (x, y) in self.xi.iter_mut().zip(&o.xi) {
            *x += s * y;
        }
    }
    pub(super) fn eval(&self, theta: f64, theta_dot: f64, t_root: f64, xi: &[f64]) -> f64 {
        self.th * theta
            + self.v * theta_dot
            + self.t * t_root
            + self.one
            + self.xi.iter().zip(xi).map(|(a, b)| a * b).sum::<f64>()
    }
}

/// What the design computed, and what it found wrong.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Design {
    /// Offsets of the filter, observer and prefilter states in `xi`.
    pub(super) of: usize,
    pub(super) oz: usize,
    pub(super) or: usize,
    pub(super) n: usize,
    pub(super) tau: Row,
    pub(super) dxi: Vec<Row>,
    /// The rate fed to the filter, `v`.
    pub(super) rate: Row,
    /// `x_f` as a function of the states (and `theta`, for Eq. 16's form).
    pub(super) xf: Vec<Row>,
    pub(super) p_f: DMatrix<f64>,
    pub(super) kyp: Option<Kyp>,
    /// Observer: `N` (nz x 2) and `S`.
    pub(super) n_obs: DMatrix<f64>,
    pub(super) s: DMatrix<f64>,
    pub(super) r_o: f64,
    /// Prefilter: steady state and `P_r`.
    pub(super) xbar: DVector<f64>,
    pub(super) qbar: f64,
    /// Steady state and output for a unit command.
    pub(super) x_unit: DVector<f64>,
    pub(super) g_unit: f64,
    pub(super) p_r: DMatrix<f64>,
    pub(super) r_r: f64,
    /// Eq. 53's matrix over `w = (x_f, thetadot, [e], [e_r])`.
    pub(super) pi: DMatrix<f64>,
    pub(super) pi_min_eig: f64,
    pub(super) inclusion: Option<Inclusion>,
    /// One line per check, with its numbers.
    pub(super) checks: Vec<String>,
    /// Conditions that fail, each saying what failed.
    pub(super) failures: Vec<String>,
}

pub(super) fn design(sp: &StateSpaceSpec) -> Design {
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
