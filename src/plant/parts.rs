//! The beams of a plant that carries several (issue 28) as its vectors hold them: each
//! beam's DOFs follow the one before's, beam 1's first.

use super::params::{PlantParams, FIRST_FREE};
use slewlab_solvers::hermite::Mesh;

/// A beam after the first: its parameters (`ir` unused), mesh, root angle and where its DOFs
/// start.
#[derive(Debug, Clone)]
pub struct Beam {
    pub params: PlantParams,
    pub mesh: Mesh,
    /// Its root's angle in the hub frame (rad).
    pub root_angle: f64,
    /// Its first DOF (its root's `w`) in the plant's vectors.
    pub offset: usize,
}

/// One beam's part of the plant's vectors, as the element passes see it.
#[derive(Clone, Copy)]
pub struct Part<'a> {
    pub params: &'a PlantParams,
    pub mesh: &'a Mesh,
    /// Its first DOF.
    pub offset: usize,
    /// Its DOFs, root included.
    pub dofs: usize,
}

impl Part<'_> {
    /// Its DOFs' range in the plant's vectors.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.dofs
    }

    /// Its free DOFs' range in the step's solve layout (`DOF - FIRST_FREE`).
    pub fn free_range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.dofs - FIRST_FREE
    }

    /// `eta + beta_R`, its stiffness-proportional damping.
    pub fn damp_stiff(&self) -> f64 {
        self.params.eta + self.params.rayleigh_beta
    }
}
