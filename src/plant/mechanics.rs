//! The plant as the simulation loop sees it, whatever the model.

use super::params::EndOfStep;

/// What the simulation loop and its observers read of a plant model, whatever its
/// discretization: the monitor's energies (Eq. 66's Hamiltonians), the recorded kinematics
/// and the mesh. Beam vectors are in the model's DOF layout, clamped DOFs included.
pub trait Mechanics {
    /// Beam elements.
    fn elements(&self) -> usize;
    /// Beam DOFs, clamped ones included.
    fn dofs(&self) -> usize;
    /// The DOFs the root's clamp holds at zero.
    fn clamped_dofs(&self) -> &[usize];
    /// The DOFs whose rates the clamp holds at zero (all of [`Mechanics::clamped_dofs`] when
    /// the rates are taken in the hub frame).
    fn clamped_rate_dofs(&self) -> &[usize] {
        self.clamped_dofs()
    }
    /// The mesh's node positions `x` (m).
    fn node_positions(&self) -> Vec<f64>;
    /// The DOF of each node's deflection `w`, in the order of
    /// [`Mechanics::node_positions`] (a tip body's DOFs in between are skipped).
    fn deflection_dofs(&self) -> Vec<usize>;
    /// `H_hub = 1/2 I_r thetadot^2`.
    fn h_hub(&self, theta_dot: f64) -> f64;
    /// The beam's kinetic and strain energies (and what the angular momentum needs), in one
    /// pass over the elements.
    fn state_energies(&self, theta_dot: f64, q: &[f64], qd: &[f64]) -> EndOfStep;
    /// The point force's potential `U`.
    fn load_potential(&self, theta: f64, q: &[f64]) -> f64;
    /// The tip's deflection in the hub frame (m).
    fn tip_deflection(&self, q: &[f64]) -> f64;
    /// How many beams the hub carries.
    fn beam_count(&self) -> usize;
    /// Beam `k`'s (0-based) tip deflection, in its own frame.
    fn tip_deflection_of(&self, k: usize, q: &[f64]) -> f64;
    /// Beam `k`'s `H_beam` (kinetic, strain and point-force energy). With several beams its
    /// strain energy is the share of the plant's last energy pass, which must be of this
    /// state.
    fn h_beam_of(&self, k: usize, theta: f64, theta_dot: f64, q: &[f64], qd: &[f64]) -> f64;
    /// The angular momentum about O; `end`, when given, holds the state's energies from
    /// [`Mechanics::state_energies`] or a stepper's own passes, which spares a pass.
    fn angular_momentum(
        &self,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        end: Option<&EndOfStep>,
    ) -> f64;
}
