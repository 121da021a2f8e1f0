//! The root forces by consistent reaction recovery (see the docs of [`super`]): the FE
//! equations of each root's clamped DOFs give `S0` and `M0`, which then balance the hub's
//! equation to round-off; and the shape-derivative ablation of issue 4.

use super::{hermite, Plant};
use crate::plant::parts::Part;

impl Plant {
    /// Root rows of `C V + K q - F`: O(1), the root couples only to the first element.
    pub fn root_internal(&self, theta_dot: f64, q: &[f64], qd: &[f64]) -> [f64; 2] {
        self.root_internal_of(self.part(0), theta_dot, q, qd)
    }

    // [`Plant::root_internal`] of a beam's root.
    #[inline]
    pub(super) fn root_internal_of(
        &self,
        b: Part,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
    ) -> [f64; 2] {
        let am = self.damp_mass();
        let bk = b.damp_stiff();
        let o = b.offset;
        let d = |i: usize| q[o + i] + bk * qd[o + i];
        let f = hermite::element_bending_force(b.params.ei, b.mesh.h(0), [d(0), d(1), d(2), d(3)]);
        let row = |i: usize| {
            let j = o + i;
            am * (self.mass.row_dot(j, qd) + self.m_r[j] * theta_dot) + f[i] - self.load_at(j)
        };
        [row(0), row(1)]
    }

    /// Root rows of the inertial force `M (r thetaddot + qddot)`.
    pub fn root_inertial(&self, theta_ddot: f64, qdd: &[f64]) -> [f64; 2] {
        self.root_inertial_of(0, theta_ddot, qdd)
    }

    // [`Plant::root_inertial`] of the root whose first DOF is `o`.
    #[inline]
    pub(super) fn root_inertial_of(&self, o: usize, theta_ddot: f64, qdd: &[f64]) -> [f64; 2] {
        [
            self.m_r[o] * theta_ddot + self.mass.row_dot(o, qdd),
            self.m_r[o + 1] * theta_ddot + self.mass.row_dot(o + 1, qdd),
        ]
    }

    /// Consistent reaction recovery at a time level: `(S0, M0)` from the root rows
    /// `M (r thetaddot + qddot) + s g(n+1) - alpha g(n)` of the (HHT-weighted) beam
    /// equations, with `g = C V + K q - F`. Returns also `g(n+1)`, the next step's `g(n)`.
    #[allow(clippy::too_many_arguments)]
    pub fn root_reaction(
        &self,
        theta_ddot: f64,
        qdd: &[f64],
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        s: f64,
        alpha: f64,
        prev: [f64; 2],
    ) -> ((f64, f64), [f64; 2]) {
        let ri = self.root_internal(theta_dot, q, qd);
        let rm = self.root_inertial(theta_ddot, qdd);
        let g = [
            rm[0] + s * ri[0] - alpha * prev[0],
            rm[1] + s * ri[1] - alpha * prev[1],
        ];
        (self.root_forces(g), ri)
    }

    /// `(S0, M0)` from the root reactions `g_root`: `S0 = g[0]`, `M0 = -g[1]`.
    pub fn root_forces(&self, g_root: [f64; 2]) -> (f64, f64) {
        (g_root[0], -g_root[1])
    }

    /// The ablation of issue 4: `(S0, M0)` by differentiating the first element's shape
    /// functions at the root, `S0 = EI w'''`, `M0 = EI w''` of `q + (eta + beta_R) qd`.
    /// Converges slowly (the element's `w'''` is constant) and breaks the discrete
    /// work-energy balance; [`Plant::root_reaction`] is the method of record.
    pub fn root_forces_by_derivatives(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let bk = self.damp_stiff();
        let d = [q[2] + bk * qd[2], q[3] + bk * qd[3]];
        let h = self.mesh.h(0);
        let ei = self.params.ei;
        let m0 = ei * (6.0 * d[0] / (h * h) - 2.0 * d[1] / h);
        let s0 = ei * (-12.0 * d[0] / (h * h * h) + 6.0 * d[1] / (h * h));
        (s0, m0)
    }

    /// `T = l0 S0 - M0` of [`Plant::root_forces_by_derivatives`] as coefficients of
    /// `(q + bk qd)` at DOFs 2 and 3 (the first free node's `w` and `w'`).
    pub fn derivative_torque_coefficients(&self) -> [f64; 2] {
        let h = self.mesh.h(0);
        let (ei, l0) = (self.params.ei, self.params.l0);
        [
            ei * (-12.0 * l0 / (h * h * h) - 6.0 / (h * h)),
            ei * (6.0 * l0 / (h * h) + 2.0 / h),
        ]
    }

    /// Entry `i` of the load vector.
    pub fn load_at(&self, i: usize) -> f64 {
        self.load
            .iter()
            .filter(|(j, _)| *j == i)
            .map(|(_, f)| f)
            .sum()
    }

    /// `T = l0 S0 - M0`, the torque of the hub on the beam.
    pub fn hub_torque_on_beam(&self, s0: f64, m0: f64) -> f64 {
        self.params.l0 * s0 - m0
    }
}
