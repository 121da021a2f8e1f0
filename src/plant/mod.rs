//! The plant: a rigid hub carrying a flexible beam (the paper's Sec. IV, BENCHMARK.md),
//! and its discretizations.
//!
//! - `params`: what every model shares: the physical parameters ([`PlantParams`],
//!   [`PointForce`]), the root's clamped DOFs ([`FIRST_FREE`]) and the energies a
//!   stepper's passes return ([`EndOfStep`]);
//! - `mechanics`: [`Mechanics`], what the simulation loop and its observers read of any
//!   model: the monitor's energies, the recorded kinematics and the mesh. The steppers use
//!   a model's own API besides, which differs from model to model (a linear model's fixed
//!   matrices, a nonlinear one's tangents);
//! - `linear`: the paper's linear hybrid model in Hermite-cubic Euler-Bernoulli
//!   elements, [`Plant`]. Its public methods are the interface the steppers of
//!   [`crate::sim`] use: the matrices and the step matrix's blocks (`mass`, `stiffness`,
//!   `m_r`, `i_beam`), the beam forces and their fused passes, the energies and
//!   dissipations, and the root forces by consistent reaction recovery;
//! - `parts`: the beams of a plant that carries several ([`Part`], [`Beam`]): where their
//!   DOFs sit in the plant's vectors;
//! - `exact`: the geometrically exact hub-beam, [`ExactPlant`]: finite stretch and
//!   rotation, absolute velocities in hub components, four DOFs a node.

mod exact;
mod linear;
mod mechanics;
mod params;
mod parts;

pub use exact::{quarter_turn, turned_from, ExactPlant, TipBody, CLAMPED};
pub use linear::Plant;
pub use mechanics::Mechanics;
pub use params::{dot, EndOfStep, PlantParams, PointForce, FIRST_FREE};
pub use parts::{Beam, Part};
