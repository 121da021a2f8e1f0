//! Analyses of a scenario's model beyond one run: each takes plain option structs or
//! scenarios, returns result structs and prints nothing. The CLI ([`crate::cli`]) formats
//! the results and the HDF5 table writer ([`crate::io::TableFile`]) stores them.
//!
//! - [`modes`]: natural frequencies and closed-loop poles of the FE model, from the
//!   matrices and pencils of [`pencil`];
//! - [`exact`]: the exact roots of the continuum model's Laplace-domain boundary value
//!   problem, and the refinement of FE values to them;
//! - [`modal`]: the paper's truncated exact-modes model, simulated, and [`compare`]: it
//!   against the converged FE model;
//! - [`study`]: mesh and time-step convergence studies, with observed orders and the floor;
//! - [`decay`]: the measured and predicted decay of the monitored function;
//! - [`gains`]: gain sweeps;
//! - [`design`]: certified law design, a search over gains with the decay rate certified by
//!   counting and an active-set polish at coalescing poles;
//! - [`montecarlo`]: Monte Carlo robustness over the scenario's `[uncertainty]`;
//! - [`bench`](mod@bench): the cost of a step at a mesh size;
//! - [`models`]: the three plant models on one scenario, and how their differences scale;
//! - [`export`]: the FE model's open-loop state space and the law's blocks, for other tools;
//! - [`margins`]: the loop broken at the torque input, its transfers and margins;
//! - [`sampled`]: the sampled closed loop's exact poles and its largest stable period;
//! - [`spin`]: the frequencies of a spinning beam about its steady state (models with
//!   centrifugal effects).

pub mod bench;
pub mod budget;
pub mod compare;
pub mod decay;
pub mod design;
pub mod exact;
pub mod export;
pub mod gains;
pub mod margins;
pub mod modal;
pub mod models;
pub mod modes;
pub mod montecarlo;
pub mod pencil;
pub mod sampled;
pub mod spin;
pub mod study;

use crate::scenario::ScenarioError;
use crate::sim::SimError;
use slewlab_solvers::SolverError;

/// What can stop an analysis.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A request the analysis cannot serve (too large for a dense path, a key the scenario
    /// lacks, ...), with the key, the value and the rule.
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A numerical failure of an eigenvalue or linear solve.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// Another numerical failure (a root search that did not converge, ...).
    #[error("{0}")]
    Failed(String),
}
