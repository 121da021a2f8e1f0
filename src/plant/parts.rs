//! The beams of a plant that carries several (issue 28) as its vectors hold them: each
//! beam's DOFs follow the one before's, beam 1's first.

use super::params::{PlantParams, FIRST_FREE};
use slewlab_solvers::hermite::Mesh;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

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
    /// Which beam (0-based).
    pub index: usize,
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

/// Each beam's share of the energies the plant's last pass formed: `[strain, 1/2 qd^T M_e
/// qd of the elements, (M r)^T qd]`, so that a run records every beam's `H_beam` without a
/// pass of its own. Empty, and never written, with one beam. Atomic only to keep the plant
/// `Sync`: one run's passes and its signals are one thread's.
#[derive(Debug, Default)]
pub struct Shares(Vec<[AtomicU64; 3]>);

impl Shares {
    /// Room for `beams` beams, or none for one.
    pub fn new(beams: usize) -> Self {
        let n = if beams > 1 { beams } else { 0 };
        Self((0..n).map(|_| Default::default()).collect())
    }

    /// Beam `k`'s sums, from the pass that is running.
    #[inline]
    pub fn set(&self, k: usize, sums: [f64; 3]) {
        if let Some(s) = self.0.get(k) {
            for (a, x) in s.iter().zip(sums) {
                a.store(x.to_bits(), Relaxed);
            }
        }
    }

    /// Beam `k`'s strain energy alone.
    #[inline]
    pub fn set_strain(&self, k: usize, e: f64) {
        if let Some(s) = self.0.get(k) {
            s[0].store(e.to_bits(), Relaxed);
        }
    }

    /// Beam `k`'s kinetic sum and product alone.
    #[inline]
    pub fn set_kinetic(&self, k: usize, t: f64, dot: f64) {
        if let Some(s) = self.0.get(k) {
            s[1].store(t.to_bits(), Relaxed);
            s[2].store(dot.to_bits(), Relaxed);
        }
    }

    /// Beam `k`'s sums from the last pass.
    pub fn get(&self, k: usize) -> [f64; 3] {
        self.0[k]
            .each_ref()
            .map(|a| f64::from_bits(a.load(Relaxed)))
    }
}

impl Clone for Shares {
    fn clone(&self) -> Self {
        Self(
            self.0
                .iter()
                .map(|s| s.each_ref().map(|a| AtomicU64::new(a.load(Relaxed))))
                .collect(),
        )
    }
}
