//! The plant: a rigid hub carrying a flexible beam (the paper's Sec. IV, BENCHMARK.md),
//! and its discretizations.
//!
//! This file holds what every model of the plant shares: the physical parameters
//! ([`PlantParams`], [`PointForce`]), the root's clamped DOFs ([`FIRST_FREE`]) and the
//! energies a stepper's passes return ([`EndOfStep`]). Each model is a sibling file:
//! - `linear`: the paper's linear hybrid model in Hermite-cubic Euler-Bernoulli
//!   elements, [`Plant`]. Its public methods are the interface the steppers of
//!   [`crate::sim`] use: the matrices and the step matrix's blocks (`mass`, `stiffness`,
//!   `m_r`, `i_beam`), the beam forces and their fused passes, the energies and
//!   dissipations, and the root forces by consistent reaction recovery.

mod linear;
mod params;

pub use linear::Plant;
pub use params::{dot, EndOfStep, PlantParams, PointForce, FIRST_FREE};
