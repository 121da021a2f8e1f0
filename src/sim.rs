//! The simulation loop: one monolithic implicit linear solve per step.
//!
//! # Unknowns and equations
//! Each step solves for `z = (qddot_free, thetaddot, tau, xidot)` at `t_{n+1}`:
//!
//! ```text
//! beam rows, free DOFs:  M (r thetaddot + qddot) + s (C V + K q - F)_{n+1} - alpha (...)_n = 0
//! hub + beam (theta):    I_r thetaddot + r^T [same]                                 = tau
//! law (Eq. 71, ...):     tau = d_theta theta + d_rate thetadot + d_T T + c.xi + u(t),  T = tau - I_r thetaddot
//! law states:            xidot = A xi + b_theta theta + b_rate thetadot + b_T T + e(t)
//! ```
//!
//! with `s = 1 + alpha` (HHT; `alpha = 0` for Newmark), the Newmark correctors
//! `u = u~ + beta dt^2 a`, `v = v~ + gamma dt a` for the mechanical unknowns and the
//! trapezoidal rule `xi = xi_n + dt/2 (xidot_n + xidot)` for the law's states. Because
//! `T = tau - I_r thetaddot` is written with the unknowns of the same step, the algebraic
//! loop of Eq. 71 through `S0` and `M0` is solved exactly, not lagged.
//!
//! The unknowns are accelerations and rates, not total displacements: the step matrix is
//! `M + gamma dt C + beta dt^2 K`, mass-dominated and well conditioned although `K` alone
//! has a condition number of order N^4. The matrix is constant for a fixed `dt`, so it is
//! factored once (plus once more for the consistent initial accelerations at `t = 0`), as a
//! banded Cholesky of the beam block with a dense Schur complement for the border (hub,
//! torque, law states), and each step then costs O(N) with no allocation.
//!
//! # Output
//! Output is an observer ([`Observer`]): the HDF5 writer, an in-memory recorder for tests
//! and the CLI summary all watch the same loop. [`SIGNALS`] lists the recorded signals once.

use crate::control::{Controller, LinearLaw, Midpoint};
use crate::lyapunov::{LyapunovViolation, Monitor};
use crate::plant::{dot, Plant, FIRST_FREE};
use slewlab_solvers::bordered::BorderedBand;
use slewlab_solvers::newmark::NewmarkParams;
use slewlab_solvers::SolverError;
use std::time::Instant;

/// Time-stepping settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Fixed time step (s).
    pub dt: f64,
    /// End time (s); the run takes `round(t_end / dt)` steps.
    pub t_end: f64,
    /// Newmark family member.
    pub integrator: NewmarkParams,
    /// Turn a Lyapunov increase into an error (ignored under HHT).
    pub strict_lyapunov: bool,
    /// Tolerance on one step's increase, relative to `|M(0)|`.
    pub lyapunov_rel_tol: f64,
}

impl SimConfig {
    /// Average acceleration with the default tolerance 1e-12.
    pub fn new(dt: f64, t_end: f64) -> Self {
        Self {
            dt,
            t_end,
            integrator: NewmarkParams::average_acceleration(),
            strict_lyapunov: false,
            lyapunov_rel_tol: 1e-12,
        }
    }

    /// Number of steps.
    pub fn steps(&self) -> u64 {
        ((self.t_end / self.dt).round() as u64).max(1)
    }
}

/// Initial hub state; the beam starts undeformed and at rest in the hub frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    pub theta: f64,
    pub theta_dot: f64,
}

/// Everything an observer sees after a step (or at `t = 0`).
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    pub step: u64,
    pub time: f64,
    pub theta: f64,
    pub theta_dot: f64,
    pub theta_ddot: f64,
    pub tau: f64,
    pub root_shear: f64,
    pub root_moment: f64,
    pub tip_deflection: f64,
    pub h_hub: f64,
    pub h_beam: f64,
    /// The law's part of the Lyapunov function (`(c/2) theta^2` for Eq. 71).
    pub potential: f64,
    /// The monitored Lyapunov function.
    pub lyapunov: f64,
    /// `M(n) - M(n-1)` (0 at `t = 0`).
    pub lyapunov_change: f64,
    /// The change the theory predicts, `dt * rate(midpoint)`.
    pub lyapunov_predicted: f64,
    pub angular_momentum: f64,
    /// Controller states.
    pub xi: &'a [f64],
    /// Beam DOFs, all nodes (root included, held at zero).
    pub q: &'a [f64],
    pub qd: &'a [f64],
}

impl Snapshot<'_> {
    /// Total energy `H = H_hub + H_beam` (Eq. 66's Hamiltonian, with the force potential).
    pub fn total_energy(&self) -> f64 {
        self.h_hub + self.h_beam
    }
}

/// A recorded scalar signal: where it goes in the HDF5 file, its units and how to read it.
#[derive(Clone, Copy)]
pub struct Signal {
    pub path: &'static str,
    pub units: &'static str,
    pub description: &'static str,
    pub get: fn(&Snapshot) -> f64,
}

/// The scalar signals that every run records, in HDF5 order.
pub const SIGNALS: &[Signal] = &[
    Signal {
        path: "time",
        units: "s",
        description: "time",
        get: |s| s.time,
    },
    Signal {
        path: "hub/theta",
        units: "rad",
        description: "hub angle",
        get: |s| s.theta,
    },
    Signal {
        path: "hub/theta_dot",
        units: "rad/s",
        description: "hub angular rate",
        get: |s| s.theta_dot,
    },
    Signal {
        path: "hub/theta_ddot",
        units: "rad/s^2",
        description: "hub angular acceleration",
        get: |s| s.theta_ddot,
    },
    Signal {
        path: "hub/torque",
        units: "N m",
        description: "control torque tau",
        get: |s| s.tau,
    },
    Signal {
        path: "beam/root_shear",
        units: "N",
        description: "root shear S0 = EI (w''' + eta w'''_t) at x = l0, by reaction recovery",
        get: |s| s.root_shear,
    },
    Signal {
        path: "beam/root_moment",
        units: "N m",
        description: "root moment M0 = EI (w'' + eta w''_t) at x = l0, by reaction recovery",
        get: |s| s.root_moment,
    },
    Signal {
        path: "beam/tip_deflection",
        units: "m",
        description: "w(l0 + l) in the hub frame",
        get: |s| s.tip_deflection,
    },
    Signal {
        path: "lyapunov/M",
        units: "J",
        description: "monitored Lyapunov function",
        get: |s| s.lyapunov,
    },
    Signal {
        path: "lyapunov/H_hub",
        units: "J",
        description: "hub Hamiltonian 1/2 I_r thetadot^2",
        get: |s| s.h_hub,
    },
    Signal {
        path: "lyapunov/H_beam",
        units: "J",
        description: "beam Hamiltonian incl. point-force potential",
        get: |s| s.h_beam,
    },
    Signal {
        path: "lyapunov/potential",
        units: "J",
        description: "the law's potential and state terms",
        get: |s| s.potential,
    },
    Signal {
        path: "lyapunov/dM",
        units: "J",
        description: "M(n) - M(n-1)",
        get: |s| s.lyapunov_change,
    },
    Signal {
        path: "lyapunov/dM_predicted",
        units: "J",
        description: "dt times the predicted midpoint rate",
        get: |s| s.lyapunov_predicted,
    },
    Signal {
        path: "diagnostics/angular_momentum",
        units: "kg m^2/s",
        description: "angular momentum about O",
        get: |s| s.angular_momentum,
    },
];

/// An observer of the simulation loop.
pub trait Observer {
    /// Called once with the state at `t = 0`.
    fn observe_init(&mut self, info: &RunInfo, snap: &Snapshot) -> Result<(), ObserverError>;
    /// Called after every step.
    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError>;
    /// Called once at the end, whatever the outcome.
    fn observe_final(&mut self, summary: &RunSummary) -> Result<(), ObserverError>;
}

/// An observer failed (for example, the output file could not be written).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ObserverError(pub String);

/// Static facts about a run, for observers.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub elements: usize,
    pub dofs: usize,
    pub dt: f64,
    pub steps: u64,
    pub node_x: Vec<f64>,
    pub law: String,
    pub equation: &'static str,
    pub lyapunov_kind: &'static str,
    pub state_count: usize,
    pub integrator: NewmarkParams,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Complete,
    /// NaN, Inf or a runaway Lyapunov function, at the step where it happened.
    Diverged {
        step: u64,
        time: f64,
        reason: String,
    },
    /// A strict-mode Lyapunov increase.
    LyapunovViolation(LyapunovViolation),
}

impl Status {
    /// The word written to the HDF5 `status` attribute.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Complete => "complete",
            Status::Diverged { .. } | Status::LyapunovViolation(_) => "diverged",
        }
    }
}

/// What a run reports at its end.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub status: Status,
    pub steps: u64,
    pub final_time: f64,
    pub final_theta: f64,
    pub peak_tau: f64,
    pub lyapunov_kind: &'static str,
    pub m0: f64,
    pub m_end: f64,
    pub max_increase: f64,
    pub violations: u64,
    pub tolerance: f64,
    pub max_identity_residual: f64,
    pub factorizations: usize,
    pub wall_seconds: f64,
}

impl RunSummary {
    /// Steps per wall-clock second.
    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.wall_seconds.max(1e-12)
    }
}

/// Errors that stop a simulation before or during the run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Solver(#[from] SolverError),
    #[error("output: {0}")]
    Observer(#[from] ObserverError),
}

/// The state at the current time level.
#[derive(Debug, Clone)]
struct State {
    step: u64,
    theta: f64,
    theta_dot: f64,
    theta_ddot: f64,
    tau: f64,
    xi: Vec<f64>,
    xid: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    s0: f64,
    m0: f64,
}

/// A simulation: the plant, a law, and the factored step matrix.
pub struct Simulation {
    plant: Plant,
    controller: Box<dyn Controller>,
    law: LinearLaw,
    cfg: SimConfig,
    lu: BorderedBand,
    factorizations: usize,
    st: State,
    // Workspace, made once.
    rhs: Vec<f64>,
    fint: Vec<f64>,
    fint_prev: Vec<f64>,
    moment_prev: f64,
    root_prev: [f64; 2],
    qd_prev: Vec<f64>,
    xi_prev: Vec<f64>,
    e: Vec<f64>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("elements", &self.plant.mesh.elements)
            .field("law", &self.controller.describe())
            .field("cfg", &self.cfg)
            .finish()
    }
}

impl Simulation {
    /// Assembles and factors the step matrix and solves for consistent initial accelerations.
    pub fn new(
        plant: Plant,
        controller: Box<dyn Controller>,
        init: InitialState,
        cfg: SimConfig,
    ) -> Result<Self, SimError> {
        cfg.integrator.validate()?;
        let law = controller.law();
        let ns = law.n_states();
        let n = plant.dofs();
        let nsys = plant.free_dofs() + 2 + ns;
        let xi = controller.initial_states(init.theta, init.theta_dot);
        assert_eq!(
            xi.len(),
            ns,
            "a law's initial states must match its state count"
        );
        let st = State {
            step: 0,
            theta: init.theta,
            theta_dot: init.theta_dot,
            theta_ddot: 0.0,
            tau: 0.0,
            xi,
            xid: vec![0.0; ns],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            s0: 0.0,
            m0: 0.0,
        };
        let (cv, cu) = cfg.integrator.corrector(cfg.dt);
        let s = 1.0 + cfg.integrator.alpha;
        let nf = plant.free_dofs();
        let lu = BorderedBand::from_triplets(
            nf,
            nsys - nf,
            plant.mass.kd(),
            &assemble(&plant, &law, cv, cu, 0.5 * cfg.dt, s),
        )?;
        let mut sim = Self {
            plant,
            controller,
            law,
            cfg,
            lu,
            factorizations: 1,
            st,
            rhs: vec![0.0; nsys],
            fint: vec![0.0; n],
            fint_prev: vec![0.0; n],
            moment_prev: 0.0,
            root_prev: [0.0; 2],
            qd_prev: vec![0.0; n],
            xi_prev: vec![0.0; ns],
            e: vec![0.0; ns],
        };
        sim.initial_accelerations()?;
        Ok(sim)
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The law.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Static facts for observers.
    pub fn info(&self) -> RunInfo {
        RunInfo {
            elements: self.plant.mesh.elements,
            dofs: self.plant.dofs(),
            dt: self.cfg.dt,
            steps: self.cfg.steps(),
            node_x: self.plant.mesh.node_positions(),
            law: self.controller.describe(),
            equation: self.controller.equation(),
            lyapunov_kind: self.controller.lyapunov_kind(),
            state_count: self.law.n_states(),
            integrator: self.cfg.integrator,
        }
    }

    // Solves the same equations with dt -> 0: M a_0 = F - C v_0 - K u_0, with the law and
    // its loop at t = 0. A separate factorization, used once.
    fn initial_accelerations(&mut self) -> Result<(), SimError> {
        let p = &self.plant;
        let nf = p.free_dofs();
        let mut lu0 = BorderedBand::from_triplets(
            nf,
            self.rhs.len() - nf,
            p.mass.kd(),
            &assemble(p, &self.law, 0.0, 0.0, 0.0, 1.0),
        )?;
        self.factorizations += 1;
        let st = &self.st;
        self.fint.iter_mut().for_each(|v| *v = 0.0);
        p.internal_force_add(-1.0, st.theta_dot, &st.q, &st.qd, &mut self.fint);
        let moment = -p.internal_moment(st.theta_dot, &st.qd);
        fill_rhs(
            &mut self.rhs,
            &self.fint,
            moment,
            &self.law,
            self.controller.as_ref(),
            0.0,
            st.theta,
            st.theta_dot,
            &st.xi,
            &mut self.e,
        );
        lu0.solve_in_place(&mut self.rhs);
        let st = &mut self.st;
        for i in 0..nf {
            st.qdd[FIRST_FREE + i] = self.rhs[i];
        }
        st.theta_ddot = self.rhs[nf];
        st.tau = self.rhs[nf + 1];
        st.xid.copy_from_slice(&self.rhs[nf + 2..]);
        let ri = p.root_internal(st.theta_dot, &st.q, &st.qd);
        let rm = p.root_inertial(st.theta_ddot, &st.qdd);
        let (s0, m0) = p.root_forces([rm[0] + ri[0], rm[1] + ri[1]]);
        st.s0 = s0;
        st.m0 = m0;
        self.root_prev = ri;
        if self.cfg.integrator.alpha != 0.0 {
            self.fint_prev.iter_mut().for_each(|v| *v = 0.0);
            p.internal_force_add(1.0, st.theta_dot, &st.q, &st.qd, &mut self.fint_prev);
            self.moment_prev = p.internal_moment(st.theta_dot, &st.qd);
        }
        Ok(())
    }

    /// Advances one step. Allocates nothing.
    fn step(&mut self) {
        let p = &self.plant;
        let nm = self.cfg.integrator;
        let dt = self.cfg.dt;
        let (cv, cu) = nm.corrector(dt);
        let alpha = nm.alpha;
        let s = 1.0 + alpha;
        let hs = 0.5 * dt;
        let nf = p.free_dofs();
        let st = &mut self.st;
        self.qd_prev.copy_from_slice(&st.qd);
        self.xi_prev.copy_from_slice(&st.xi);

        // Predictors; q, qd and xi hold them until the corrector.
        let (th_p, rate_p) = nm.predict(dt, st.theta, st.theta_dot, st.theta_ddot);
        for i in FIRST_FREE..p.dofs() {
            let (u, v) = nm.predict(dt, st.q[i], st.qd[i], st.qdd[i]);
            st.q[i] = u;
            st.qd[i] = v;
        }
        for (x, xd) in st.xi.iter_mut().zip(&st.xid) {
            *x += hs * xd;
        }

        self.fint.iter_mut().for_each(|v| *v = 0.0);
        p.internal_force_add(-s, rate_p, &st.q, &st.qd, &mut self.fint);
        let mut moment = -s * p.internal_moment(rate_p, &st.qd);
        if alpha != 0.0 {
            for (f, fp) in self.fint.iter_mut().zip(&self.fint_prev) {
                *f += alpha * fp;
            }
            moment += alpha * self.moment_prev;
        }
        let t1 = (st.step + 1) as f64 * dt;
        fill_rhs(
            &mut self.rhs,
            &self.fint,
            moment,
            &self.law,
            self.controller.as_ref(),
            t1,
            th_p,
            rate_p,
            &st.xi,
            &mut self.e,
        );
        self.lu.solve_in_place(&mut self.rhs);

        // Correctors.
        for i in 0..nf {
            let a = self.rhs[i];
            let d = FIRST_FREE + i;
            st.qdd[d] = a;
            st.q[d] += cu * a;
            st.qd[d] += cv * a;
        }
        st.theta_ddot = self.rhs[nf];
        st.theta = th_p + cu * st.theta_ddot;
        st.theta_dot = rate_p + cv * st.theta_ddot;
        st.tau = self.rhs[nf + 1];
        for k in 0..st.xid.len() {
            st.xid[k] = self.rhs[nf + 2 + k];
            st.xi[k] += hs * st.xid[k];
        }
        st.step += 1;

        // Consistent reaction recovery from the root rows of the same (HHT-weighted) equations.
        let ri = p.root_internal(st.theta_dot, &st.q, &st.qd);
        let rm = p.root_inertial(st.theta_ddot, &st.qdd);
        let g = [
            rm[0] + s * ri[0] - alpha * self.root_prev[0],
            rm[1] + s * ri[1] - alpha * self.root_prev[1],
        ];
        let (s0, m0) = p.root_forces(g);
        st.s0 = s0;
        st.m0 = m0;
        self.root_prev = ri;
        if alpha != 0.0 {
            self.fint_prev.iter_mut().for_each(|v| *v = 0.0);
            p.internal_force_add(1.0, st.theta_dot, &st.q, &st.qd, &mut self.fint_prev);
            self.moment_prev = p.internal_moment(st.theta_dot, &st.qd);
        }
    }

    fn snapshot(&self, lyap: f64, change: f64, predicted: f64) -> Snapshot<'_> {
        let p = &self.plant;
        let st = &self.st;
        Snapshot {
            step: st.step,
            time: st.step as f64 * self.cfg.dt,
            theta: st.theta,
            theta_dot: st.theta_dot,
            theta_ddot: st.theta_ddot,
            tau: st.tau,
            root_shear: st.s0,
            root_moment: st.m0,
            tip_deflection: p.tip_deflection(&st.q),
            h_hub: p.h_hub(st.theta_dot),
            h_beam: p.h_beam(st.theta, st.theta_dot, &st.q, &st.qd),
            potential: self
                .controller
                .potential(st.step as f64 * self.cfg.dt, st.theta, &st.xi),
            lyapunov: lyap,
            lyapunov_change: change,
            lyapunov_predicted: predicted,
            angular_momentum: p.angular_momentum(st.theta_dot, &st.qd),
            xi: &st.xi,
            q: &st.q,
            qd: &st.qd,
        }
    }

    fn lyapunov_now(&self) -> (f64, f64) {
        let p = &self.plant;
        let st = &self.st;
        let (a, b) = self.controller.weights();
        let hh = p.h_hub(st.theta_dot);
        let ke = p.kinetic(st.theta_dot, &st.qd);
        let se = p.strain(&st.q);
        let u = p.load_potential(st.theta, &st.q);
        let v = self
            .controller
            .potential(st.step as f64 * self.cfg.dt, st.theta, &st.xi);
        let m = a * hh + b * (ke + se + u) + v;
        // Size of the terms, for a tolerance when M(0) = 0.
        let scale = a * hh + b * (ke + se + u.abs()) + v.abs();
        (m, scale)
    }

    /// Runs to `t_end`, feeding every observer. Returns the summary; a divergence or a
    /// strict Lyapunov violation ends the run early with that status.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunSummary, SimError> {
        let start = Instant::now();
        let info = self.info();
        let (m0, scale) = self.lyapunov_now();
        let strict = self.cfg.strict_lyapunov
            && self.cfg.integrator.is_average_acceleration()
            && self.controller.certifies_decrease();
        let mut mon = Monitor::new(
            self.controller.lyapunov_kind(),
            m0,
            scale,
            self.cfg.lyapunov_rel_tol,
            strict,
        );
        {
            let snap = self.snapshot(m0, 0.0, 0.0);
            for o in observers.iter_mut() {
                o.observe_init(&info, &snap)?;
            }
        }
        let (_, b) = self.controller.weights();
        let l0 = self.plant.params.l0;
        let dt = self.cfg.dt;
        let nsteps = self.cfg.steps();
        let mut peak_tau = self.st.tau.abs();
        let mut status = Status::Complete;
        let mut m_last = m0;
        // A certified law cannot let M grow, so a huge M is divergence; other laws (open
        // loop, HHT) are judged by NaN and Inf only.
        let runaway = if self.controller.certifies_decrease() && m0.abs().max(scale) > 0.0 {
            1e8 * m0.abs().max(scale)
        } else {
            f64::INFINITY
        };
        let mut qd_mid = vec![0.0; self.plant.dofs()];
        let mut xi_mid = vec![0.0; self.law.n_states()];
        for _ in 0..nsteps {
            let (th0, rate0, tau0) = (self.st.theta, self.st.theta_dot, self.st.tau);
            let troot0 = l0 * self.st.s0 - self.st.m0;
            self.step();
            let st = &self.st;
            let t1 = st.step as f64 * dt;
            for ((m, a), b) in qd_mid.iter_mut().zip(&self.qd_prev).zip(&st.qd) {
                *m = 0.5 * (a + b);
            }
            for ((m, a), b) in xi_mid.iter_mut().zip(&self.xi_prev).zip(&st.xi) {
                *m = 0.5 * (a + b);
            }
            let rate_mid = 0.5 * (rate0 + st.theta_dot);
            let mid = Midpoint {
                t: t1 - 0.5 * dt,
                theta: 0.5 * (th0 + st.theta),
                theta_dot: rate_mid,
                tau: 0.5 * (tau0 + st.tau),
                t_root: 0.5 * (troot0 + l0 * st.s0 - st.m0),
                xi: &xi_mid,
            };
            let predicted =
                dt * (self.controller.rate(&mid) - b * self.plant.dissipation(rate_mid, &qd_mid));
            let (m, _) = self.lyapunov_now();
            peak_tau = peak_tau.max(self.st.tau.abs());
            if !m.is_finite()
                || !self.st.theta.is_finite()
                || !self.st.tau.is_finite()
                || m.abs() > runaway
            {
                status = Status::Diverged {
                    step: self.st.step,
                    time: t1,
                    reason: if m.is_finite() {
                        format!("the Lyapunov function grew to {m:.3e}, 1e8 times its initial size")
                    } else {
                        "the state became NaN or infinite".into()
                    },
                };
                break;
            }
            let check = mon.check(self.st.step, t1, m, predicted);
            let snap = self.snapshot(m, m - m_last, predicted);
            m_last = m;
            for o in observers.iter_mut() {
                o.observe_step(&snap)?;
            }
            if let Err(v) = check {
                status = Status::LyapunovViolation(v);
                break;
            }
        }
        let summary = RunSummary {
            status,
            steps: self.st.step,
            final_time: self.st.step as f64 * dt,
            final_theta: self.st.theta,
            peak_tau,
            lyapunov_kind: mon.kind(),
            m0,
            m_end: m_last,
            max_increase: mon.max_increase,
            violations: mon.violations,
            tolerance: mon.tolerance(),
            max_identity_residual: mon.max_identity_residual,
            factorizations: self.factorizations,
            wall_seconds: start.elapsed().as_secs_f64(),
        };
        for o in observers.iter_mut() {
            o.observe_final(&summary)?;
        }
        Ok(summary)
    }
}

/// Right-hand side: mechanical rows from `fint` (free DOFs) and `moment` (theta row), the
/// law's output row and its state rows, all with the predictors of the step.
#[allow(clippy::too_many_arguments)]
fn fill_rhs(
    rhs: &mut [f64],
    fint: &[f64],
    moment: f64,
    law: &LinearLaw,
    ctrl: &dyn Controller,
    t: f64,
    theta: f64,
    rate: f64,
    xi: &[f64],
    e: &mut [f64],
) {
    let nf = fint.len() - FIRST_FREE;
    rhs[..nf].copy_from_slice(&fint[FIRST_FREE..]);
    rhs[nf] = moment;
    let u = ctrl.exogenous(t, e);
    rhs[nf + 1] = u + law.d_theta * theta + law.d_rate * rate + dot(&law.c, xi);
    let ns = law.n_states();
    for k in 0..ns {
        rhs[nf + 2 + k] = e[k]
            + dot(&law.a[k * ns..(k + 1) * ns], xi)
            + law.b_theta[k] * theta
            + law.b_rate[k] * rate;
    }
}

/// The step matrix for correctors `v = v~ + cv a`, `u = u~ + cu a`, states
/// `xi = xi~ + hs xidot`, and HHT weight `s = 1 + alpha`. `cv = cu = hs = 0` gives the
/// matrix of the initial-acceleration problem.
fn assemble(
    p: &Plant,
    law: &LinearLaw,
    cv: f64,
    cu: f64,
    hs: f64,
    s: f64,
) -> Vec<(usize, usize, f64)> {
    let nf = p.free_dofs();
    let (ith, itau) = (nf, nf + 1);
    let ns = law.n_states();
    let ir = p.params.ir;
    let coef_m = 1.0 + s * cv * p.damp_mass();
    let coef_k = s * (cv * p.damp_stiff() + cu);
    let mut t = Vec::with_capacity(7 * nf + 4 * nf + 8 + ns * (ns + 4));
    for (i, j, v) in p.mass.upper_entries() {
        if i >= FIRST_FREE && j >= FIRST_FREE {
            let val = coef_m * v + coef_k * p.stiffness.get(i, j);
            let (a, b) = (i - FIRST_FREE, j - FIRST_FREE);
            t.push((a, b, val));
            if a != b {
                t.push((b, a, val));
            }
        }
    }
    for i in FIRST_FREE..p.dofs() {
        let v = coef_m * p.m_r[i];
        t.push((i - FIRST_FREE, ith, v));
        t.push((ith, i - FIRST_FREE, v));
    }
    t.push((ith, ith, ir + coef_m * p.i_beam));
    t.push((ith, itau, -1.0));
    // Law output row, with T = tau - I_r thetaddot.
    t.push((itau, ith, law.d_t * ir - law.d_theta * cu - law.d_rate * cv));
    t.push((itau, itau, 1.0 - law.d_t));
    for k in 0..ns {
        t.push((itau, itau + 1 + k, -law.c[k] * hs));
    }
    for k in 0..ns {
        let row = itau + 1 + k;
        t.push((row, row, 1.0));
        for j in 0..ns {
            t.push((row, itau + 1 + j, -law.a[k * ns + j] * hs));
        }
        t.push((
            row,
            ith,
            law.b_t[k] * ir - law.b_theta[k] * cu - law.b_rate[k] * cv,
        ));
        t.push((row, itau, -law.b_t[k]));
    }
    t
}
