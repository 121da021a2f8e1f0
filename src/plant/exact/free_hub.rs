//! A hub that floats free (issue 28): the translation eliminated through the system's fixed
//! centre of mass ([`crate::plant::exact::FreeHub`]): its set-up and the hub's motion.

use crate::plant::exact::FreeHub;
use crate::plant::params::dot;
use crate::plant::{quarter_turn, ExactPlant};
use slewlab_solvers::planar::NODE_DOFS;

impl ExactPlant {
    /// Lets the hub of mass `hub_mass` float free, starting at the origin with the hub angle
    /// `theta0` and the beams undeformed (see [`FreeHub`]).
    pub fn set_free_hub(&mut self, hub_mass: f64, theta0: f64) {
        self.free_hub = None;
        let n = self.dofs();
        let mut e = [vec![0.0; n], vec![0.0; n]];
        for b in self.parts() {
            let phi = self.root_angle_of(b.offset);
            // A hub-frame translation (1, 0) is (cos phi, -sin phi) in the beam's frame.
            let dirs = [[phi.cos(), -phi.sin()], [phi.sin(), phi.cos()]];
            for (col, d) in e.iter_mut().zip(dirs) {
                for node in b.range().step_by(NODE_DOFS) {
                    col[node] = d[0];
                    col[node + 2] = d[1];
                }
            }
        }
        let mut b = [vec![0.0; n], vec![0.0; n]];
        for (bi, ei) in b.iter_mut().zip(&e) {
            self.mass_mul_add(ei, bi);
        }
        let total = hub_mass + dot(&e[0], &b[0]);
        let beam_mass = self
            .parts()
            .map(|p| dot(&e[0][p.range()], &b[0][p.range()]))
            .collect();
        let mut jb = [vec![0.0; n], vec![0.0; n]];
        for (j, bi) in jb.iter_mut().zip(&b) {
            quarter_turn(bi, j);
        }
        let c = [
            dot(&b[0], &self.rigid) / total,
            dot(&b[1], &self.rigid) / total,
        ];
        let (s, co) = theta0.sin_cos();
        self.free_hub = Some(FreeHub {
            hub_mass,
            total,
            b,
            jb,
            centre: [co * c[0] - s * c[1], s * c[0] + co * c[1]],
            beam_mass,
        });
    }

    /// The root angle of the beam whose DOFs start at `offset`.
    pub(super) fn root_angle_of(&self, offset: usize) -> f64 {
        if offset == 0 {
            self.root_angle
        } else {
            self.more
                .iter()
                .find(|b| b.offset == offset)
                .map_or(0.0, |b| b.root_angle)
        }
    }

    /// `y += M x` with the band (the free hub's rank-2 term included): for the set-up
    /// passes, not the step's residual ([`ExactPlant::mass_mul_add`]).
    pub fn mass_band_mul_add(&self, x: &[f64], y: &mut [f64]) {
        self.mass.mul_add(1.0, x, y);
        self.free_term(x, y);
    }

    // The free hub's `- B (B^T x) / m` added to `y`.
    #[inline]
    pub(super) fn free_term(&self, x: &[f64], y: &mut [f64]) {
        if let Some(f) = &self.free_hub {
            for col in &f.b {
                let s = dot(col, x) / f.total;
                for (yi, bi) in y.iter_mut().zip(col) {
                    *yi -= s * bi;
                }
            }
        }
    }

    /// The hub centre's inertial position at `theta`, `q` (free hub), from the fixed centre
    /// of mass.
    pub fn hub_position(&self, theta: f64, q: &[f64]) -> [f64; 2] {
        let Some(f) = &self.free_hub else {
            return [0.0, 0.0];
        };
        let mut c = [0.0; 2];
        for (ci, col) in c.iter_mut().zip(&f.b) {
            *ci = (dot(col, &self.rigid) + dot(col, q)) / f.total;
        }
        let (s, co) = theta.sin_cos();
        [
            f.centre[0] - (co * c[0] - s * c[1]),
            f.centre[1] - (s * c[0] + co * c[1]),
        ]
    }

    /// The hub centre's velocity in hub components, `-B^T V / m` (free hub).
    pub fn hub_velocity(&self, v: &[f64]) -> [f64; 2] {
        match &self.free_hub {
            Some(f) => [-dot(&f.b[0], v) / f.total, -dot(&f.b[1], v) / f.total],
            None => [0.0, 0.0],
        }
    }
}
