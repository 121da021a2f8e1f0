//! What every model of the plant shares: the physical parameters, the root's clamped DOFs
//! and the energies a stepper's passes return.

/// A constant force perpendicular to the beam at `x = x_f` (N), positive towards increasing theta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForce {
    /// Force (N).
    pub f: f64,
    /// Point of application, measured from the hub centre (m); `l0 <= x_f <= l0 + l`.
    pub x_f: f64,
}

/// Physical parameters of the plant, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantParams {
    /// Hub moment of inertia about O (kg m^2).
    pub ir: f64,
    /// Hub radius: the beam root sits at x = l0 (m).
    pub l0: f64,
    /// Beam length (m).
    pub l: f64,
    /// Bending stiffness (N m^2).
    pub ei: f64,
    /// Mass per unit length (kg/m).
    pub rho_a: f64,
    /// Kelvin-Voigt damping time: moment = EI (w'' + eta dw''/dt) (s).
    pub eta: f64,
    /// Mass-proportional Rayleigh coefficient (1/s), acting on the absolute velocity.
    pub rayleigh_alpha: f64,
    /// Stiffness-proportional Rayleigh coefficient (s); adds to eta.
    pub rayleigh_beta: f64,
    /// Point mass at the tip (kg).
    pub tip_mass: f64,
    /// Rotary inertia of the tip body about its centre of mass (kg m^2).
    pub tip_inertia: f64,
    /// The tip body's centre of mass beyond the tip, along the beam's axis (m).
    pub tip_offset: f64,
    /// Optional constant point force.
    pub force: Option<PointForce>,
}

impl PlantParams {
    /// The benchmark plant of BENCHMARK.md, without a point force.
    pub fn benchmark() -> Self {
        Self {
            ir: 0.25,
            l0: 0.1,
            l: 1.0,
            ei: 0.045,
            rho_a: 0.2,
            eta: 0.005,
            rayleigh_alpha: 0.0,
            rayleigh_beta: 0.0,
            tip_mass: 0.0,
            tip_inertia: 0.0,
            tip_offset: 0.0,
            force: None,
        }
    }
}

/// The energies of a step's end state that [`crate::plant::Plant::end_pass`] and
/// [`crate::plant::Plant::newmark_end`] give with the step's own passes over the elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndOfStep {
    /// Strain energy `1/2 q^T K q`.
    pub strain: f64,
    /// Beam kinetic energy, as [`crate::plant::Plant::kinetic`].
    pub kinetic: f64,
    /// `(M r)^T qdot`, for the angular momentum; the beam's whole angular momentum
    /// `(J r)^T M V` in the geometrically exact model.
    pub mr_qd: f64,
}

/// Index of the first free (unclamped) DOF: the root's `w_0` and `w'_0` are held at zero.
pub const FIRST_FREE: usize = 2;

/// Dot product over the common length, with several accumulators
/// ([`slewlab_solvers::reduce`]).
pub use slewlab_solvers::reduce::dot;
