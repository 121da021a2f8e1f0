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
//! banded LU without pivoting of the beam block with a dense Schur complement for the border
//! (hub, torque, law states), and each step then costs O(N) with no allocation.
//!
//! A Newmark step without HHT's history, drag or the shape-derivative ablation (a *direct*
//! step) makes one pass over the beam besides the solve's two sweeps: after the solve,
//! [`Plant::newmark_correct_end_and_forces`] corrects the state, sums the monitor's energies
//! and writes the next step's beam forces. The right-hand side has the DOFs' layout, so the
//! solution becomes `qdd` as it is, and the old `qdd` the next right-hand side.
//!
//! The two-stage collocation schemes (Gauss-Legendre, Radau IIA; see
//! `slewlab_solvers::collocation`) solve the same equations at both stages at once. Their
//! stages couple through the tableau `A` alone, and `A` has complex eigenvalues, so the
//! coupled system reduces to one complex symmetric system of the beam's size and
//! half-bandwidth ([`StageSolve::Complex`], `slewlab_solvers::csym`), with the border along.
//! The real system of both stages, interleaved per DOF so that it keeps a band, is kept as
//! the reference ([`StageSolve::Real`]). Radau IIA is stiffly accurate: its end-point torque
//! and root forces are stage 2's. Gauss-Legendre's come from the instantaneous (dt = 0)
//! system at the new state.
//!
//! # Output
//! Output is an observer ([`Observer`]): the HDF5 writer, an in-memory recorder for tests
//! and the CLI summary all watch the same loop. [`SIGNALS`] lists the recorded signals once.

use crate::control::{Certificate, Controller, LinearLaw, Midpoint};
use crate::lyapunov::{LyapunovViolation, Monitor};
use crate::plant::{dot, EndOfStep, Plant, FIRST_FREE};
use slewlab_solvers::bordered::{BorderedBand, BorderedBuilder};
use slewlab_solvers::collocation::Tableau;
use slewlab_solvers::csym::{CsymBordered, CsymBuilder, StagePairs, C64};
use slewlab_solvers::newmark::NewmarkParams;
use slewlab_solvers::wide::wide;
use slewlab_solvers::SolverError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The time integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// A Newmark-family member: average acceleration (the default) or HHT-alpha.
    Newmark(NewmarkParams),
    /// Two-stage Gauss-Legendre collocation, order 4, for the mechanical unknowns and the
    /// law's states alike. Like average acceleration it keeps the exact discrete Lyapunov
    /// identity, with the rate evaluated at the two Gauss points, but at fourth order.
    GaussLegendre2,
    /// Two-stage Radau IIA collocation, order 3, L-stable: it damps the stiff, overdamped
    /// Kelvin-Voigt components that the trapezoidal and Gauss rules leave ringing. `M`
    /// never increases; each step loses a further non-negative numerical dissipation.
    RadauIIA2,
}

impl Integrator {
    /// Average acceleration.
    pub fn average_acceleration() -> Self {
        Integrator::Newmark(NewmarkParams::average_acceleration())
    }

    /// Whether the scheme keeps the discrete Lyapunov identity exactly (so the monitor may
    /// hold every step to round-off).
    pub fn keeps_identity(&self) -> bool {
        match self {
            Integrator::Newmark(p) => p.is_average_acceleration(),
            Integrator::GaussLegendre2 => true,
            Integrator::RadauIIA2 => false,
        }
    }

    /// A human-readable name with its parameters.
    pub fn describe(&self) -> String {
        match self {
            Integrator::Newmark(p) if p.is_average_acceleration() => {
                "Newmark average acceleration (beta = 1/4, gamma = 1/2)".into()
            }
            Integrator::Newmark(p) => format!(
                "HHT alpha = {} (beta = {}, gamma = {})",
                p.alpha, p.beta, p.gamma
            ),
            Integrator::GaussLegendre2 => "Gauss-Legendre collocation, 2 stages (order 4)".into(),
            Integrator::RadauIIA2 => "Radau IIA collocation, 2 stages (order 3, L-stable)".into(),
        }
    }

    /// Whether the scheme guarantees that a certified law's `M` never increases.
    pub fn keeps_decrease(&self) -> bool {
        self.keeps_identity() || matches!(self, Integrator::RadauIIA2)
    }

    /// The tableau of a collocation scheme.
    pub fn tableau(&self) -> Option<Tableau> {
        match self {
            Integrator::Newmark(_) => None,
            Integrator::GaussLegendre2 => Some(Tableau::gauss_legendre()),
            Integrator::RadauIIA2 => Some(Tableau::radau_iia()),
        }
    }
}

/// How the root forces that the law feeds back are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootForces {
    /// Consistent reaction recovery from the root rows of the FE equations (the method).
    #[default]
    Reaction,
    /// Ablation (issue 4): differentiated shape functions of the first element.
    ShapeDerivatives,
}

/// How the algebraic loop of Eq. 71 through `T = l0 S0 - M0` is closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlgebraicLoop {
    /// Solved in the same linear solve as the step (the method).
    #[default]
    Implicit,
    /// Ablation (issue 4): the law uses the previous step's `T`.
    Lagged,
}

/// The two design choices that the ablations of issue 4 undo, to show why they matter.
/// Both run only with the Newmark family, whose exact identity makes their effect visible
/// in the monitor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Ablation {
    pub root_forces: RootForces,
    pub algebraic_loop: AlgebraicLoop,
}

impl Ablation {
    /// Whether anything is ablated.
    pub fn any(&self) -> bool {
        *self != Ablation::default()
    }

    /// A description for logs and output attributes.
    pub fn describe(&self) -> String {
        let mut v = Vec::new();
        if self.root_forces == RootForces::ShapeDerivatives {
            v.push("root forces from shape-function derivatives");
        }
        if self.algebraic_loop == AlgebraicLoop::Lagged {
            v.push("algebraic loop lagged by one step");
        }
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    }
}

/// Time-stepping settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Fixed time step (s).
    pub dt: f64,
    /// End time (s); the run takes `round(t_end / dt)` steps.
    pub t_end: f64,
    /// The time integrator.
    pub integrator: Integrator,
    /// Turn a Lyapunov increase into an error (ignored under HHT).
    pub strict_lyapunov: bool,
    /// Tolerance on one step's increase, relative to `|M(0)|`.
    pub lyapunov_rel_tol: f64,
    /// Ablations (default: none).
    pub ablation: Ablation,
    /// Offer observers a [`Checkpoint`] every this many steps (0: never; an interrupted run
    /// always offers one).
    pub checkpoint_every: u64,
    /// How the collocation schemes solve their stages (default: one complex system).
    pub stage_solve: StageSolve,
}

/// How a two-stage collocation step solves for its stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StageSolve {
    /// Through the tableau's complex eigenvalues: one complex symmetric band of the beam's
    /// half-bandwidth, a third of the factor bytes of the real system
    /// ([`slewlab_solvers::csym`]).
    #[default]
    Complex,
    /// Both stages as one real system, interleaved per DOF at twice the half-bandwidth: the
    /// reference the complex solve is checked against, with less round-off on fine meshes.
    Real,
}

impl StageSolve {
    /// `complex` or `real`, as the scenario key and the HDF5 attribute spell it.
    pub fn word(&self) -> &'static str {
        match self {
            Self::Complex => "complex",
            Self::Real => "real",
        }
    }
}

impl SimConfig {
    /// Average acceleration with the default tolerance 1e-12.
    pub fn new(dt: f64, t_end: f64) -> Self {
        Self {
            dt,
            t_end,
            integrator: Integrator::average_acceleration(),
            strict_lyapunov: false,
            lyapunov_rel_tol: 1e-12,
            ablation: Ablation::default(),
            checkpoint_every: 0,
            stage_solve: StageSolve::Complex,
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
    /// The controller-state terms within `potential` ([`Controller::state_terms`]).
    pub state_terms: f64,
    /// The monitored Lyapunov function.
    pub lyapunov: f64,
    /// `dV/dt` at fixed coordinates (the multiplier method's Eq. 63; 0 otherwise).
    pub dv_dt: f64,
    /// `M(n) - M(n-1)` (0 at `t = 0`).
    pub lyapunov_change: f64,
    /// The change the theory predicts, `dt * rate(midpoint)`.
    pub lyapunov_predicted: f64,
    pub angular_momentum: f64,
    /// Controller states.
    pub xi: &'a [f64],
    /// The law's named signals ([`Controller::signals`]).
    pub law_signals: &'a [f64],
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
        description: "the law's part: V(q) plus the controller-state terms",
        get: |s| s.potential,
    },
    Signal {
        path: "lyapunov/state_terms",
        units: "J",
        description: "the controller-state terms within potential (0 for static laws)",
        get: |s| s.state_terms,
    },
    Signal {
        path: "lyapunov/dM",
        units: "J",
        description: "M(n) - M(n-1)",
        get: |s| s.lyapunov_change,
    },
    Signal {
        path: "lyapunov/dV_dt",
        units: "W",
        description: "partial dV/dt of the law's potential (Eq. 63; 0 without integral action)",
        get: |s| s.dv_dt,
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

/// The full state of a run between two steps, enough to continue it bit for bit: the
/// mechanical and controller states with their rates, the HHT history, the law's own
/// parameters and the monitor's record.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Steps taken.
    pub step: u64,
    /// Named vectors (`q`, `qd`, `qdd`, `xi`, `xid`, `hub`, `fint_prev`, `history`,
    /// `controller`, `monitor`).
    pub values: Vec<(String, Vec<f64>)>,
}

impl Checkpoint {
    /// The vector called `name`.
    pub fn get(&self, name: &str) -> Result<&[f64], SimError> {
        self.values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| SimError::Resume(format!("the checkpoint has no `{name}`")))
    }
}

/// An observer of the simulation loop.
pub trait Observer {
    /// Called once with the state at `t = 0`.
    fn observe_init(&mut self, info: &RunInfo, snap: &Snapshot) -> Result<(), ObserverError>;
    /// Called after every step.
    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError>;
    /// Called once at the end, whatever the outcome.
    fn observe_final(&mut self, summary: &RunSummary) -> Result<(), ObserverError>;
    /// A checkpoint, every `checkpoint_every` steps and when the run is interrupted.
    fn observe_checkpoint(&mut self, _c: &Checkpoint) -> Result<(), ObserverError> {
        Ok(())
    }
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
    /// The weights `(a, b)` of `H_hub` and `H_beam` in the monitored function.
    pub weights: (f64, f64),
    pub state_count: usize,
    pub integrator: Integrator,
    /// The law's stability condition, checked.
    pub certificate: Certificate,
    /// The law's named signals and their units.
    pub law_signals: Vec<(&'static str, &'static str, &'static str)>,
    /// Ablations in effect.
    pub ablation: Ablation,
    /// How a collocation scheme solved its stages (`None` for the Newmark family).
    pub stage_solve: Option<StageSolve>,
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
    /// Stopped on request (SIGINT or SIGTERM) after the step that was under way.
    Interrupted {
        step: u64,
        time: f64,
    },
}

impl Status {
    /// The word written to the HDF5 `status` attribute.
    pub fn word(&self) -> &'static str {
        match self {
            Status::Complete => "complete",
            Status::Diverged { .. } | Status::LyapunovViolation(_) => "diverged",
            Status::Interrupted { .. } => "interrupted",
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
    /// Times the law changed its own parameters (discrete multiplier updates).
    pub law_updates: u64,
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
    #[error("unsupported configuration: {0}")]
    Unsupported(String),
    /// A checkpoint that does not fit the model it should continue.
    #[error("cannot resume: {0}")]
    Resume(String),
}

/// The energies that make up the monitored function at one time level.
#[derive(Debug, Clone, Copy)]
struct Energies {
    h_hub: f64,
    h_beam: f64,
    potential: f64,
    state_terms: f64,
    m: f64,
    scale: f64,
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
    /// The accelerations in `[..n]`; past them scratch, the border's unknowns of a solve:
    /// the vector has `rhs`'s layout, so that a direct Newmark step can trade the two.
    qdd: Vec<f64>,
    s0: f64,
    m0: f64,
}

/// A simulation: the plant, a law, and the factored step matrices.
pub struct Simulation {
    plant: Plant,
    controller: Box<dyn Controller>,
    law: LinearLaw,
    cfg: SimConfig,
    /// The step matrix (Newmark: one time level; the collocation schemes: both stages).
    lu: StepMatrix,
    /// The instantaneous (dt = 0) matrix: consistent accelerations, torque and root
    /// forces for a given state, at t = 0 and, under Gauss-Legendre, at every step's end.
    lu0: BorderedBand,
    factorizations: usize,
    st: State,
    /// Set from outside (a signal handler) to stop after the current step.
    stop: Option<Arc<AtomicBool>>,
    // Workspace, made once.
    /// A step's right-hand side and then its solution, in the DOFs' layout: the clamped
    /// DOFs `[..FIRST_FREE]`, always zero, then the free DOFs and the border's unknowns,
    /// which the solver sees as `[FIRST_FREE..]`.
    rhs: Vec<f64>,
    rhs_stages: Vec<f64>,
    fint: Vec<f64>,
    fint_prev: Vec<f64>,
    moment_prev: f64,
    root_prev: [f64; 2],
    /// Scratch of the beam's size: a Newmark step's stored predictions of `q` (`qd_prev`
    /// holds those of `qd`) when it is not direct; the collocation schemes' dissipation.
    qbuf: Vec<f64>,
    /// Both collocation stages interleaved, `2 j + i` (DOF j, stage i), clamped DOFs zero.
    pair: Vec<f64>,
    /// The step whose stage forces `pair` already holds, from the end pass of the step
    /// before; `None` when it must compute them.
    pair_for: Option<u64>,
    /// The step whose beam forces the free rows of `rhs` already hold, from the corrector's
    /// pass of a direct Newmark step before; `None` when it must form them.
    forces_for: Option<u64>,
    /// The energies of the state at a step, from the same pass.
    end_of_step: Option<(u64, EndOfStep)>,
    /// A Newmark step that is not direct: the predictions of `qd`, then the midpoint
    /// velocity.
    qd_prev: Vec<f64>,
    xi_prev: Vec<f64>,
    xi_buf: Vec<f64>,
    e: Vec<f64>,
    sig_buf: Vec<f64>,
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
        if let Integrator::Newmark(p) = cfg.integrator {
            p.validate()?;
        } else if cfg.ablation.any() {
            return Err(SimError::Unsupported(format!(
                "the ablations ({}) run with the Newmark family only",
                cfg.ablation.describe()
            )));
        }
        let law = controller.law();
        let ns = law.n_states();
        let n = plant.dofs();
        let nf = plant.free_dofs();
        let nsys = nf + 2 + ns;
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
            qdd: vec![0.0; FIRST_FREE + nsys],
            s0: 0.0,
            m0: 0.0,
        };
        let kd = plant.mass.kd();
        let mut b0 = BorderedBuilder::new(nf, nsys - nf, kd);
        // At t = 0 a lagged loop has no previous T: start consistent, as the method does.
        let consistent = Ablation {
            algebraic_loop: AlgebraicLoop::Implicit,
            ..cfg.ablation
        };
        assemble(
            &plant,
            &law,
            0.0,
            0.0,
            0.0,
            1.0,
            consistent,
            &mut |r, c, v| b0.add(r, c, v),
        );
        let lu0 = b0.factor()?;
        let (lu, rhs_stages) = match cfg.integrator {
            Integrator::Newmark(p) => {
                let (cv, cu) = p.corrector(cfg.dt);
                let mut bld = BorderedBuilder::new(nf, nsys - nf, kd);
                let (dt, s) = (cfg.dt, 1.0 + p.alpha);
                assemble(
                    &plant,
                    &law,
                    cv,
                    cu,
                    0.5 * dt,
                    s,
                    cfg.ablation,
                    &mut |r, c, v| bld.add(r, c, v),
                );
                (StepMatrix::Band(bld.factor()?), Vec::new())
            }
            Integrator::GaussLegendre2 | Integrator::RadauIIA2 => {
                let tab = cfg.integrator.tableau().expect("a collocation scheme");
                let lu = match StagePairs::from_tableau(tab.a) {
                    Some(pairs) if cfg.stage_solve == StageSolve::Complex => {
                        let mut bld = CsymBuilder::new(nf, nsys - nf, kd);
                        let coupling = Coupling::complex(cfg.dt, &pairs);
                        assemble_collocation(&plant, &law, &coupling, &mut |r, c, v| {
                            bld.add(r, c, v)
                        });
                        StepMatrix::Pairs(bld.factor()?, pairs)
                    }
                    _ => {
                        // Stages interleaved per DOF keep the band: half-bandwidth 2 kd + 1.
                        let mut bld = BorderedBuilder::new(2 * nf, 2 * (nsys - nf), 2 * kd + 1);
                        let coupling = Coupling::real(cfg.dt, &tab);
                        assemble_collocation(&plant, &law, &coupling, &mut |r, c, v| {
                            bld.add(r, c, v)
                        });
                        StepMatrix::Band(bld.factor()?)
                    }
                };
                (lu, vec![0.0; 2 * nsys])
            }
        };
        let mut sim = Self {
            plant,
            controller,
            law,
            cfg,
            lu,
            lu0,
            factorizations: 2,
            st,
            rhs: vec![0.0; FIRST_FREE + nsys],
            rhs_stages,
            fint: vec![0.0; n],
            fint_prev: vec![0.0; n],
            moment_prev: 0.0,
            root_prev: [0.0; 2],
            qbuf: vec![0.0; n],
            pair: vec![0.0; 2 * n],
            pair_for: None,
            forces_for: None,
            end_of_step: None,
            qd_prev: vec![0.0; n],
            xi_prev: vec![0.0; ns],
            xi_buf: vec![0.0; ns],
            e: vec![0.0; ns],
            sig_buf: Vec::new(),
            stop: None,
        };
        sim.sig_buf = vec![0.0; sim.controller.signals().len()];
        sim.solve_instantaneous();
        if matches!(sim.cfg.integrator, Integrator::Newmark(p) if p.alpha != 0.0) {
            sim.refresh_hht_history();
        }
        Ok(sim)
    }

    /// Advances `steps` steps with no observer and no monitor: the bare cost of stepping,
    /// for benchmarks. A run goes through [`Simulation::run`].
    pub fn advance(&mut self, steps: u64) {
        for _ in 0..steps {
            self.step();
        }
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
            weights: self.controller.weights(),
            state_count: self.law.n_states(),
            integrator: self.cfg.integrator,
            certificate: self.controller.certificate(),
            law_signals: self.controller.signals(),
            ablation: self.cfg.ablation,
            stage_solve: match (&self.lu, self.cfg.integrator.tableau()) {
                (StepMatrix::Pairs(..), _) => Some(StageSolve::Complex),
                (StepMatrix::Band(_), Some(_)) => Some(StageSolve::Real),
                (StepMatrix::Band(_), None) => None,
            },
        }
    }

    // The same equations with dt -> 0, at the current state: M a = F - C v - K u with the
    // law and its loop. Gives consistent accelerations, torque, law rates and root forces.
    fn solve_instantaneous(&mut self) {
        self.forces_for = None;
        let p = &self.plant;
        let t = self.st.step as f64 * self.cfg.dt;
        let st = &self.st;
        let (n, nf) = (p.dofs(), p.free_dofs());
        // Without drag, the forces go straight into the right-hand side (the same numbers).
        if p.damp_mass() == 0.0 {
            p.internal_force_set_free(-1.0, &st.q, &st.qd, &mut self.rhs[FIRST_FREE..n]);
        } else {
            self.fint.iter_mut().for_each(|v| *v = 0.0);
            p.internal_force_add(-1.0, st.theta_dot, &st.q, &st.qd, &mut self.fint);
            self.rhs[FIRST_FREE..n].copy_from_slice(&self.fint[FIRST_FREE..]);
        }
        let moment = -p.internal_moment(st.theta_dot, &st.qd);
        let known_t = match self.cfg.ablation.root_forces {
            RootForces::Reaction => 0.0,
            RootForces::ShapeDerivatives => derivative_torque(p, &st.q, &st.qd),
        };
        fill_border_rhs(
            &mut self.rhs[FIRST_FREE..],
            nf,
            moment,
            &self.law,
            self.controller.as_ref(),
            t,
            st.theta,
            st.theta_dot,
            &st.xi,
            &mut self.e,
            known_t,
        );
        self.lu0.solve_in_place(&mut self.rhs[FIRST_FREE..]);
        // The solution is `qdd` as it is: the two vectors trade places.
        let st = &mut self.st;
        std::mem::swap(&mut st.qdd, &mut self.rhs);
        st.theta_ddot = st.qdd[n];
        st.tau = st.qdd[n + 1];
        st.xid.copy_from_slice(&st.qdd[n + 2..]);
        self.root_prev = self.recover_root_forces();
    }

    // S0 and M0 from the unweighted root rows at the current state and accelerations; returns
    // the internal part of those rows.
    fn recover_root_forces(&mut self) -> [f64; 2] {
        let st = &mut self.st;
        let ((s0, m0), ri) = self.plant.root_reaction(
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
        if self.cfg.ablation.root_forces == RootForces::ShapeDerivatives {
            (st.s0, st.m0) = self.plant.root_forces_by_derivatives(&st.q, &st.qd);
        }
        ri
    }

    // HHT weights the previous step's internal forces: keep them for the next step.
    fn refresh_hht_history(&mut self) {
        let (p, st) = (&self.plant, &self.st);
        self.fint_prev.iter_mut().for_each(|v| *v = 0.0);
        p.internal_force_add(1.0, st.theta_dot, &st.q, &st.qd, &mut self.fint_prev);
        self.moment_prev = p.internal_moment(st.theta_dot, &st.qd);
    }

    /// Advances one step and returns the change of the Lyapunov function that the theory
    /// predicts for it. Allocates nothing.
    fn step(&mut self) -> f64 {
        match self.cfg.integrator {
            Integrator::Newmark(p) => {
                let predicted = self.step_newmark(p);
                if p.alpha != 0.0 {
                    self.refresh_hht_history();
                }
                predicted
            }
            Integrator::GaussLegendre2 | Integrator::RadauIIA2 => {
                self.step_collocation(self.cfg.integrator.tableau().expect("a collocation scheme"))
            }
        }
    }

    /// Whether a Newmark step writes the forces straight into its right-hand side, from
    /// predictions it does not store: without HHT's history, drag or the shape-derivative
    /// ablation, which read the predicted state.
    fn newmark_direct(&self, nm: NewmarkParams) -> bool {
        nm.alpha == 0.0
            && self.plant.damp_mass() == 0.0
            && self.cfg.ablation.root_forces != RootForces::ShapeDerivatives
    }

    fn step_newmark(&mut self, nm: NewmarkParams) -> f64 {
        let p = &self.plant;
        let dt = self.cfg.dt;
        let (cv, cu) = nm.corrector(dt);
        let alpha = nm.alpha;
        let s = 1.0 + alpha;
        let hs = 0.5 * dt;
        let (n, nf) = (p.dofs(), p.free_dofs());
        let direct = self.newmark_direct(nm);
        let st = &mut self.st;
        self.xi_prev.copy_from_slice(&st.xi);
        let (th0, rate0, tau0) = (st.theta, st.theta_dot, st.tau);
        let troot0 = p.hub_torque_on_beam(st.s0, st.m0);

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
            for (f, fp) in self.fint.iter_mut().zip(&self.fint_prev) {
                *f += alpha * fp;
            }
            moment += alpha * self.moment_prev;
        }
        let t1 = (st.step + 1) as f64 * dt;
        // The T that the law sees, as far as it is known before the solve.
        let known_t = match self.cfg.ablation {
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
        if !direct {
            self.rhs[FIRST_FREE..n].copy_from_slice(&self.fint[FIRST_FREE..]);
        }
        fill_border_rhs(
            &mut self.rhs[FIRST_FREE..],
            nf,
            moment,
            &self.law,
            self.controller.as_ref(),
            t1,
            th_p,
            rate_p,
            &st.xi,
            &mut self.e,
            known_t,
        );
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
            for ((m, qd), (q, &u)) in self.qd_prev[..FIRST_FREE]
                .iter_mut()
                .zip(&mut st.qd[..FIRST_FREE])
                .zip(st.q[..FIRST_FREE].iter_mut().zip(&self.qbuf))
            {
                let qd1 = *m;
                *m = 0.5 * (*qd + qd1);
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
            self.root_prev,
        );
        st.s0 = s0;
        st.m0 = m0;
        if self.cfg.ablation.root_forces == RootForces::ShapeDerivatives {
            (st.s0, st.m0) = p.root_forces_by_derivatives(&st.q, &st.qd);
        }
        self.root_prev = ri;

        // The trapezoidal identity: dM = dt * rate at the midpoint of the step.
        for (m, b) in self.xi_prev.iter_mut().zip(&st.xi) {
            *m = 0.5 * (*m + b);
        }
        let rate_mid = 0.5 * (rate0 + st.theta_dot);
        let mid = Midpoint {
            t: t1 - hs,
            theta: 0.5 * (th0 + st.theta),
            theta_dot: rate_mid,
            tau: 0.5 * (tau0 + st.tau),
            t_root: 0.5 * (troot0 + p.hub_torque_on_beam(st.s0, st.m0)),
            xi: &self.xi_prev,
        };
        let (_, b) = self.controller.weights();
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
        dt * (self.controller.rate(&mid) - b * dissipation)
    }

    // Two-stage collocation: unknowns (qddot, thetaddot, tau, xidot) at both stages,
    // stage positions x_n + h c_i v_n + h^2 (A^2 a)_i, velocities v_n + h (A a)_i.
    fn step_collocation(&mut self, tab: Tableau) -> f64 {
        let p = &self.plant;
        let h = self.cfg.dt;
        let nf = p.free_dofs();
        let ns = self.law.n_states();
        let nb = 2 + ns;
        let (ga, gc, gb) = (tab.a, tab.c, tab.b);
        let a2 = tab.a_squared();
        let ba = tab.b_a();
        let t0 = self.st.step as f64 * h;
        let st = &self.st;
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
                if i >= FIRST_FREE {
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
        }
        let moment = -p.internal_moment(st.theta_dot, &st.qd);
        for i in 0..2 {
            rs[border + i] = moment;
            let th_i = st.theta + h * gc[i] * st.theta_dot;
            let u = self.controller.exogenous(t0 + gc[i] * h, &mut self.e);
            let law = &self.law;
            rs[border + 2 + i] =
                u + law.d_theta * th_i + law.d_rate * st.theta_dot + dot(&law.c, &st.xi);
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
        let (_, bw) = self.controller.weights();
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
            predicted += h * gb[i] * self.controller.rate(&pt);
        }

        let st = &mut self.st;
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
            self.recover_root_forces();
        } else {
            // Accelerations, torque and root forces at t_{n+1} from the end state.
            self.solve_instantaneous();
        }
        let diss = match diss {
            Some(d) => {
                // The monitor's energies and the angular momentum from one pass.
                let st = &self.st;
                let e = self.plant.state_energies(st.theta_dot, &st.q, &st.qd);
                self.end_of_step = Some((st.step, e));
                d
            }
            None => {
                // Stage 2 is the end state; stage 1's velocity differs from it by
                // h sum_j (a_1j - b_j) a_j.
                let coef = [h * (ga[0][0] - gb[0]), h * (ga[0][1] - gb[1])];
                let st = &self.st;
                let (e, d) = self.plant.end_pass(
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
        predicted - bw * h * (gb[0] * diss[0] + gb[1] * diss[1])
    }

    fn update_law_signals(&mut self) {
        let st = &self.st;
        self.controller
            .signal_values(st.theta, st.theta_dot, &st.xi, &mut self.sig_buf);
    }

    // Energies once per step: the monitor and the observers share them.
    fn energies(&self) -> Energies {
        let p = &self.plant;
        let st = &self.st;
        let (a, b) = self.controller.weights();
        let h_hub = p.h_hub(st.theta_dot);
        let e = match self.end_of_step {
            Some((step, e)) if step == st.step => e,
            _ => p.state_energies(st.theta_dot, &st.q, &st.qd),
        };
        let (ke, se) = (e.kinetic, e.strain);
        let u = p.load_potential(st.theta, &st.q);
        let t = st.step as f64 * self.cfg.dt;
        let potential = self.controller.potential(t, st.theta, st.theta_dot, &st.xi);
        let state_terms = self
            .controller
            .state_terms(t, st.theta, st.theta_dot, &st.xi);
        Energies {
            h_hub,
            h_beam: ke + se + u,
            potential,
            state_terms,
            m: a * h_hub + b * (ke + se + u) + potential,
            // Size of the terms: M's round-off is relative to them, not to M.
            scale: a * h_hub + b * (ke + se + u.abs()) + potential.abs(),
        }
    }

    /// How far rounding the potential's absolute coordinates (`theta`, `theta_dot`, the law
    /// states) can move it, in units of their relative rounding: `sum_i |x_i| g_i`, with
    /// `g_i` bounding `|dV/dx_i|` over the run. For a positive semidefinite quadratic `V`,
    /// Cauchy-Schwarz in the `V`-norm gives `|dV/dx_i| <= sqrt(2 V_ii V)`, and a certified law
    /// keeps `V <= M <= M(0)`. Near an equilibrium the coordinates stay where they start, so
    /// their size at `t = 0` is the one that counts. Central differences are exact for a
    /// quadratic up to round-off, which the step `1e-3 max(|x_i|, 1)` keeps small.
    fn potential_rounding(&self, en: &Energies) -> f64 {
        let st = &self.st;
        let t = st.step as f64 * self.cfg.dt;
        let m_ref = en.m.abs().max(en.scale);
        let mut x = Vec::with_capacity(2 + st.xi.len());
        x.extend_from_slice(&[st.theta, st.theta_dot]);
        x.extend_from_slice(&st.xi);
        let v = |x: &[f64]| self.controller.potential(t, x[0], x[1], &x[2..]);
        let v0 = v(&x);
        let mut sum = 0.0;
        for i in 0..x.len() {
            let xi = x[i];
            let h = 1e-3 * xi.abs().max(1.0);
            x[i] = xi + h;
            let vp = v(&x);
            x[i] = xi - h;
            let vm = v(&x);
            x[i] = xi;
            let slope = ((vp - vm) / (2.0 * h)).abs();
            let curvature = ((vp - 2.0 * v0 + vm) / (h * h)).abs();
            sum += xi.abs() * slope.max((2.0 * curvature * m_ref).sqrt());
        }
        sum
    }

    fn snapshot(&self, en: &Energies, change: f64, predicted: f64) -> Snapshot<'_> {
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
            h_hub: en.h_hub,
            h_beam: en.h_beam,
            potential: en.potential,
            state_terms: en.state_terms,
            lyapunov: en.m,
            dv_dt: self.controller.dv_dt(st.theta, &st.xi),
            lyapunov_change: change,
            lyapunov_predicted: predicted,
            angular_momentum: match self.end_of_step {
                Some((step, e)) if step == st.step => {
                    p.angular_momentum_from(st.theta_dot, e.mr_qd)
                }
                _ => p.angular_momentum(st.theta_dot, &st.qd),
            },
            xi: &st.xi,
            law_signals: &self.sig_buf,
            q: &st.q,
            qd: &st.qd,
        }
    }

    /// Makes [`Simulation::run`] stop, with status `Interrupted`, after the first step that
    /// ends with `flag` set; the observers have seen that step.
    pub fn stop_when(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    fn checkpoint(
        &self,
        mon: &Monitor,
        m0: f64,
        scale: f64,
        peak_tau: f64,
        updates: u64,
    ) -> Checkpoint {
        let st = &self.st;
        let v = |n: &str, x: &[f64]| (n.to_string(), x.to_vec());
        let r = mon.record();
        Checkpoint {
            step: st.step,
            values: vec![
                v("q", &st.q),
                v("qd", &st.qd),
                v("qdd", &st.qdd[..st.q.len()]),
                v("xi", &st.xi),
                v("xid", &st.xid),
                v(
                    "hub",
                    &[st.theta, st.theta_dot, st.theta_ddot, st.tau, st.s0, st.m0],
                ),
                v("fint_prev", &self.fint_prev),
                v(
                    "history",
                    &[self.moment_prev, self.root_prev[0], self.root_prev[1]],
                ),
                v("controller", &self.controller.save_state()),
                v(
                    "monitor",
                    &[m0, scale, r[0], r[1], r[2], r[3], peak_tau, updates as f64],
                ),
            ],
        }
    }

    /// Checks that `c` fits this simulation: every vector there and of the model's size, and
    /// the clamped root at rest. It changes nothing, so a resume can refuse a checkpoint
    /// before it touches the file.
    pub fn check_checkpoint(&self, c: &Checkpoint) -> Result<(), SimError> {
        let (n, ns) = (self.st.q.len(), self.st.xi.len());
        let sizes = [
            ("q", n),
            ("qd", n),
            ("qdd", n),
            ("xi", ns),
            ("xid", ns),
            ("hub", 6),
            ("fint_prev", n),
            ("history", 3),
            ("controller", self.controller.save_state().len()),
            ("monitor", 8),
        ];
        for (name, len) in sizes {
            let x = c.get(name)?;
            if x.len() != len {
                return Err(SimError::Resume(format!(
                    "checkpoint `{name}` has {} values, the model needs {len}",
                    x.len()
                )));
            }
        }
        // The root is clamped: its DOFs are zero in every state a run writes, and the steps
        // rely on it (the accelerations' buffer serves as the next right-hand side).
        for name in ["q", "qd", "qdd"] {
            let x = c.get(name)?;
            if let Some(i) = (0..FIRST_FREE).find(|&i| x[i] != 0.0) {
                return Err(SimError::Resume(format!(
                    "checkpoint `{name}` has {} at clamped DOF {i}; the root's DOFs must be 0",
                    x[i]
                )));
            }
        }
        Ok(())
    }

    fn restore(&mut self, c: &Checkpoint) -> Result<(), SimError> {
        // Every vector is there and of its size from here.
        self.check_checkpoint(c)?;
        let n = self.st.q.len();
        let st = &mut self.st;
        st.q.copy_from_slice(c.get("q")?);
        st.qd.copy_from_slice(c.get("qd")?);
        st.qdd[..n].copy_from_slice(c.get("qdd")?);
        st.xi.copy_from_slice(c.get("xi")?);
        st.xid.copy_from_slice(c.get("xid")?);
        let h = c.get("hub")?;
        (st.theta, st.theta_dot, st.theta_ddot, st.tau, st.s0, st.m0) =
            (h[0], h[1], h[2], h[3], h[4], h[5]);
        st.step = c.step;
        self.pair_for = None;
        self.forces_for = None;
        self.end_of_step = None;
        self.fint_prev.copy_from_slice(c.get("fint_prev")?);
        let hist = c.get("history")?;
        self.moment_prev = hist[0];
        self.root_prev = [hist[1], hist[2]];
        self.controller.load_state(c.get("controller")?);
        Ok(())
    }

    /// Runs to `t_end`, feeding every observer. Returns the summary; a divergence or a
    /// strict Lyapunov violation ends the run early with that status.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunSummary, SimError> {
        self.run_from(observers, None)
    }

    /// Continues a run from `checkpoint` to `t_end`: the same steps, to the bit, as the run
    /// that wrote it would have taken. Observers get `observe_init` with the restored state.
    pub fn resume(
        &mut self,
        observers: &mut [&mut dyn Observer],
        checkpoint: &Checkpoint,
    ) -> Result<RunSummary, SimError> {
        self.restore(checkpoint)?;
        self.run_from(observers, Some(checkpoint))
    }

    fn run_from(
        &mut self,
        observers: &mut [&mut dyn Observer],
        resumed: Option<&Checkpoint>,
    ) -> Result<RunSummary, SimError> {
        let start = Instant::now();
        let info = self.info();
        self.update_law_signals();
        let en0 = self.energies();
        let (m0, scale) = match resumed {
            Some(c) => {
                let r = c.get("monitor")?;
                (r[0], r[1])
            }
            None => (en0.m, en0.scale.max(self.potential_rounding(&en0))),
        };
        let strict = self.cfg.strict_lyapunov
            && self.cfg.integrator.keeps_decrease()
            && self.controller.certifies_decrease();
        let mut mon = Monitor::new(
            self.controller.lyapunov_kind(),
            m0,
            scale,
            self.cfg.lyapunov_rel_tol,
            strict,
        );
        let mut peak_tau = self.st.tau.abs();
        let mut m_last = m0;
        let mut law_updates = 0u64;
        if let Some(c) = resumed {
            let r = c.get("monitor")?;
            mon.restore([r[2], r[3], r[4], r[5]]);
            m_last = r[2];
            peak_tau = r[6];
            law_updates = r[7] as u64;
        }
        {
            let snap = self.snapshot(&en0, 0.0, 0.0);
            for o in observers.iter_mut() {
                o.observe_init(&info, &snap)?;
            }
        }
        let dt = self.cfg.dt;
        let nsteps = self.cfg.steps();
        let mut status = Status::Complete;
        // A certified law cannot let M grow, so a huge M is divergence; other laws (open
        // loop, HHT) are judged by NaN and Inf only.
        let runaway = if self.controller.certifies_decrease() && m0.abs().max(scale) > 0.0 {
            1e8 * m0.abs().max(scale)
        } else {
            f64::INFINITY
        };
        while self.st.step < nsteps {
            let predicted = self.step();
            let t1 = self.st.step as f64 * dt;
            self.update_law_signals();
            let en = self.energies();
            let m = en.m;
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
            let snap = self.snapshot(&en, m - m_last, predicted);
            m_last = m;
            for o in observers.iter_mut() {
                o.observe_step(&snap)?;
            }
            if let Err(v) = check {
                status = Status::LyapunovViolation(v);
                break;
            }
            let st = &self.st;
            if self.controller.update(t1, dt, st.theta, st.theta_dot) {
                // A restart from the current state with the law's new parameters.
                self.solve_instantaneous();
                law_updates += 1;
                m_last = self.energies().m;
                mon.rebase(m_last);
            }
            // The step is complete, law update included: a checkpoint here continues it
            // exactly.
            let stop = self
                .stop
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed));
            let every = self.cfg.checkpoint_every;
            if stop || (every > 0 && self.st.step.is_multiple_of(every)) {
                let c = self.checkpoint(&mon, m0, scale, peak_tau, law_updates);
                for o in observers.iter_mut() {
                    o.observe_checkpoint(&c)?;
                }
            }
            if stop {
                status = Status::Interrupted {
                    step: self.st.step,
                    time: t1,
                };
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
            law_updates,
            wall_seconds: start.elapsed().as_secs_f64(),
        };
        for o in observers.iter_mut() {
            o.observe_final(&summary)?;
        }
        Ok(summary)
    }
}

/// The right-hand side's rows after the `nf` free DOFs' (which the caller fills): `moment`
/// (theta row), the law's output row and its state rows, all with the predictors of the step.
#[allow(clippy::too_many_arguments)]
fn fill_border_rhs(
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
fn derivative_torque(p: &Plant, q: &[f64], qd: &[f64]) -> f64 {
    let c = p.derivative_torque_coefficients();
    let bk = p.damp_stiff();
    c[0] * (q[2] + bk * qd[2]) + c[1] * (q[3] + bk * qd[3])
}

/// The step matrix for correctors `v = v~ + cv a`, `u = u~ + cu a`, states
/// `xi = xi~ + hs xidot`, and HHT weight `s = 1 + alpha`. `cv = cu = hs = 0` gives the
/// matrix of the initial-acceleration problem.
#[allow(clippy::too_many_arguments)]
fn assemble(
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
    let coef_k = s * (cv * p.damp_stiff() + cu);
    for (i, j, v) in p.mass.upper_entries() {
        if i >= FIRST_FREE && j >= FIRST_FREE {
            let val = coef_m * v + coef_k * p.stiffness.get(i, j);
            let (a, b) = (i - FIRST_FREE, j - FIRST_FREE);
            add(a, b, val);
            if a != b {
                add(b, a, val);
            }
        }
    }
    for i in FIRST_FREE..p.dofs() {
        let v = coef_m * p.m_r[i];
        add(i - FIRST_FREE, ith, v);
        add(ith, i - FIRST_FREE, v);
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
    add(itau, ith, -law.d_theta * cu - law.d_rate * cv);
    add(itau, itau, 1.0);
    t_terms(add, itau, law.d_t);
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
    let (am, bk) = (p.damp_mass(), p.damp_stiff());
    let ir = p.params.ir;
    let at = |u: usize, i: usize| stages * u + i;
    let th = |i: usize| at(nf, i);
    let tau = |i: usize| at(nf + 1, i);
    let xi = |i: usize, k: usize| at(nf + 2 + k, i);
    // Mass and stiffness coefficients of the (i, j) stage coupling.
    let cm = |i: usize, j: usize| d[i][j] + a[i][j] * am;
    let ck = |i: usize, j: usize| a[i][j] * bk + a2[i][j];
    let one = T::from(1.0);
    for (r, c, mv) in p.mass.upper_entries() {
        if r < FIRST_FREE || c < FIRST_FREE {
            continue;
        }
        let kv = p.stiffness.get(r, c);
        let (ra, cb) = (r - FIRST_FREE, c - FIRST_FREE);
        for i in 0..stages {
            for j in 0..stages {
                let v = cm(i, j) * mv + ck(i, j) * kv;
                add(at(ra, i), at(cb, j), v);
                if ra != cb {
                    add(at(cb, i), at(ra, j), v);
                }
            }
        }
    }
    for dof in FIRST_FREE..p.dofs() {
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
        add(th(i), tau(i), -one);
        add(tau(i), tau(i), one * (1.0 - law.d_t));
        for k in 0..ns {
            add(xi(i, k), tau(i), one * -law.b_t[k]);
        }
    }
}
