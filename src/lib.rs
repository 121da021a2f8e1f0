//! # slewlab
//!
//! A workbench for verifying Lyapunov-based control laws of flexible mechanical systems
//! against converged distributed-parameter simulations. Its example is the paper's slew
//! of a rigid hub carrying a flexible Euler-Bernoulli beam (Sec. IV; the benchmark plant
//! and conventions are in `BENCHMARK.md`).
//!
//! The principal types, one per concept:
//! - [`plant::Plant`]: the hub and the beam in Hermite-cubic finite elements, with their
//!   energies and the root forces by consistent reaction recovery;
//! - [`control::Controller`]: a control law of the paper (Eq. 71 today), linear in the
//!   measured signals, with its Lyapunov function;
//! - [`sim::Simulation`]: owns the loop, one monolithic implicit linear solve per time
//!   step (Newmark, HHT, Gauss-Legendre or Radau IIA, see [`sim::Integrator`]), the
//!   algebraic loop through the root forces included;
//! - [`lyapunov::Monitor`]: holds every step to the discrete Lyapunov identity;
//! - [`sim::Observer`]: output, as observers of the loop ([`record::Recorder`] in memory,
//!   [`io::Hdf5Writer`] to a file);
//! - [`scenario::Scenario`]: a TOML scenario file, validated with errors that name the
//!   key, the value and the rule.
//!
//! Numerics that know nothing of slewing live in the `slewlab-solvers` crate.

// Index loops mirror the equations they implement; negated comparisons such as
// `!(x > 0.0)` are deliberate: they also catch NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod cli;
pub mod control;
pub mod io;
pub mod lyapunov;
pub mod plant;
pub mod plot;
pub mod reference;
pub mod scenario;
pub mod sim;

pub use slewlab_solvers as solvers;
