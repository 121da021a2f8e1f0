//! # slewlab
//!
//! A workbench for verifying Lyapunov-based control laws of flexible mechanical systems
//! against converged distributed-parameter simulations. Its example is the paper's slew
//! of a rigid hub carrying a flexible Euler-Bernoulli beam (Sec. IV; the benchmark plant
//! and conventions are in `BENCHMARK.md`).
//!
//! The principal types, one per concept:
//! - [`plant::Plant`]: the hub and the beam in Hermite-cubic finite elements, with their
//!   energies and the root forces by consistent reaction recovery (the linear model; a
//!   second model is a sibling file of [`plant`]);
//! - [`control::Controller`]: a control law of the paper (Eq. 71 and its dynamic and
//!   state-space extensions), linear in the measured signals, with its Lyapunov function;
//!   [`control::Digital`] runs any of them on a sampled controller (hold, delay,
//!   saturation, quantization, noise);
//! - [`sim::Simulation`]: owns the loop and steps the plant and the law through a
//!   [`sim::Stepper`], one monolithic implicit linear solve per time step
//!   ([`sim::newmark::Newmark`] for Newmark and HHT, [`sim::collocation::Collocation`]
//!   for Gauss-Legendre and Radau IIA), the algebraic loop through the root forces included;
//! - [`lyapunov::Monitor`]: holds every step to the discrete Lyapunov identity;
//! - [`sim::Observer`]: output, as observers of the loop ([`sim::record::Recorder`] in
//!   memory, [`io::Hdf5Writer`] to a file, the CLI's progress bar);
//! - [`scenario::Scenario`]: a TOML scenario file, validated with errors that name the
//!   key, the value and the rule;
//! - [`analysis`]: modes, exact roots, the modal model, convergence, decay and gain
//!   studies, the sampled loop's exact analysis and the state-space export, each
//!   returning plain results; [`cli`] formats them.
//!
//! The layers depend one way: `cli -> analysis -> sim -> plant, control -> solvers` (see
//! the README's "Architecture"). Numerics that know nothing of slewing live in the
//! `slewlab-solvers` crate.

// Index loops mirror the equations they implement; negated comparisons such as
// `!(x > 0.0)` are deliberate: they also catch NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod animate;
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

/// A number as messages show it: the shortest form that reads back to the same value, in
/// exponent notation outside [1e-4, 1e15), so that `1e-300` is not printed with 300 digits
/// (`1e-300`, `1.5e303`, `0.001`, `30`).
pub fn short(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod short_tests {
    #[test]
    fn short_numbers() {
        assert_eq!(super::short(1e-300), "1e-300");
        assert_eq!(super::short(1.5e303), "1.5e303");
        assert_eq!(super::short(-2.5e-7), "-2.5e-7");
        assert_eq!(super::short(0.001), "0.001");
        assert_eq!(super::short(30.0), "30");
        assert_eq!(super::short(0.0), "0");
        assert_eq!(super::short(f64::NAN), "NaN");
    }
}
