//! What the loop shows its observers: the [`Snapshot`] after each step, the recorded
//! [`SIGNALS`], the run's static [`RunInfo`], its [`RunSummary`] and [`Checkpoint`]s.
//! Output (the HDF5 writer, the progress bar, the in-memory recorder) implements
//! [`Observer`]; the loop knows none of them.

use super::config::{Ablation, Integrator, StageSolve};
use super::error::{ObserverError, SimError};
use crate::control::Certificate;
use crate::lyapunov::LyapunovViolation;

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
    /// The controller-state terms within `potential` ([`crate::control::Controller::state_terms`]).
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
    /// The law's named signals ([`crate::control::Controller::signals`]).
    pub law_signals: &'a [f64],
    /// The stepper's own signals ([`RunInfo::model_signals`]).
    pub model_signals: &'a [f64],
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

/// Static facts about a run, for observers.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub elements: usize,
    pub dofs: usize,
    pub dt: f64,
    pub steps: u64,
    pub node_x: Vec<f64>,
    /// Each beam's nodes in `node_x`, beam 1's first, and each beam's root angle (rad).
    pub beam_nodes: Vec<usize>,
    /// The DOF of each node's deflection in the state vector, in `node_x`'s order.
    pub shape_dofs: Vec<usize>,
    pub root_angles: Vec<f64>,
    pub law: String,
    pub equation: &'static str,
    pub lyapunov_kind: &'static str,
    /// The weights `(a, b)` of `H_hub` and `H_beam` in the monitored function.
    pub weights: (f64, f64),
    /// A weight per beam (beam 1's first), when the law has one.
    pub beam_weights: Option<Vec<f64>>,
    pub state_count: usize,
    pub integrator: Integrator,
    /// The law's stability condition, checked.
    pub certificate: Certificate,
    /// The law's named signals and their units.
    pub law_signals: Vec<(&'static str, &'static str, &'static str)>,
    /// The stepper's own signals, `(path, units, description)`, written at their paths
    /// (the geometrically exact model's `beam/tip_axial`, ...; none for the linear model).
    pub model_signals: Vec<(&'static str, &'static str, &'static str)>,
    /// The time-stepping scheme in words (the integrator's, or the model's own scheme).
    pub scheme: String,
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
    /// The first time `M` rose beyond the tolerance, and the sum of those rises.
    pub first_rise_time: Option<f64>,
    pub sum_of_rises: f64,
    /// The law ran as a sampled implementation: a rise of `M` is a finding, not a bug.
    pub sampled: bool,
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
