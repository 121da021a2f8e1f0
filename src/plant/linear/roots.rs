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

/// How beam `k`'s torque `T_k = l0 S0_k - M0_k` depends on a step's unknowns, from its root
/// rows (consistent reaction recovery, `T_k = l0 g_0 + g_1` of the rows `g` at its clamped
/// DOFs): the combination `l0 row_0 + row_1` of the mass and stiffness entries on the first
/// element's free DOFs and of the rigid coupling `M r`. A step's matrix takes them with its
/// own coefficients, as it takes the beam's free rows.
#[derive(Debug, Clone, Copy)]
pub struct TorqueRow {
    /// The first element's free DOFs.
    pub dofs: [usize; 2],
    pub mass: [f64; 2],
    pub stiff: [f64; 2],
    /// The coefficient of `thetaddot` (mass-like).
    pub hub: f64,
    /// The beam's Kelvin-Voigt time `eta + beta_R`.
    pub bk: f64,
}

impl Plant {
    /// [`TorqueRow`] of beam `k` (0-based).
    pub fn torque_row(&self, k: usize) -> TorqueRow {
        let b = self.part(k);
        let (o, l0) = (b.offset, b.params.l0);
        let dofs = [o + 2, o + 3];
        let comb =
            |m: &slewlab_solvers::band::SymBand, c: usize| l0 * m.get(o, c) + m.get(o + 1, c);
        TorqueRow {
            dofs,
            mass: dofs.map(|c| comb(&self.mass, c)),
            stiff: dofs.map(|c| comb(&self.stiffness, c)),
            hub: l0 * self.m_r[o] + self.m_r[o + 1],
            bk: b.damp_stiff(),
        }
    }

    /// The part of beam `k`'s `T_k` that a step knows before its solve: `l0 f_0 + f_1` of
    /// its root rows of `C V + K q - F` at `(theta_dot, q + shift qd, qd)`, a collocation
    /// stage's predictor (`shift = 0`: the state itself).
    pub fn torque_known(&self, k: usize, theta_dot: f64, q: &[f64], qd: &[f64], shift: f64) -> f64 {
        let b = self.part(k);
        let (am, bk, o) = (self.damp_mass(), b.damp_stiff(), b.offset);
        let d = |i: usize| q[o + i] + shift * qd[o + i] + bk * qd[o + i];
        let f = hermite::element_bending_force(b.params.ei, b.mesh.h(0), [d(0), d(1), d(2), d(3)]);
        let row = |i: usize| {
            let j = o + i;
            am * (self.mass.row_dot(j, qd) + self.m_r[j] * theta_dot) + f[i] - self.load_at(j)
        };
        b.params.l0 * row(0) + row(1)
    }

    /// `sum_k w_k` [`Plant::torque_known`]`(k + 1)`: the law's weights `w` of beams 2, 3, ...
    /// ([`crate::control::LinearLaw::t_beams`]) on their known torques.
    pub fn torques_known(
        &self,
        w: &[f64],
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        shift: f64,
    ) -> f64 {
        w.iter()
            .enumerate()
            .map(|(k, &w)| w * self.torque_known(k + 1, theta_dot, q, qd, shift))
            .sum()
    }

    /// Beam `k`'s dissipation rate `2 (eta + beta_R) E(v)` at velocities `v` (no
    /// mass-proportional damping, which a weight per beam refuses).
    pub fn dissipation_of(&self, k: usize, v: &[f64]) -> f64 {
        let b = self.part(k);
        2.0 * b.damp_stiff() * hermite::bending_energy(b.mesh, b.params.ei, &v[b.range()])
    }

    /// What a weight per beam adds to `b D_beam`: `sum_(k>=1) (b_k - b_0) D_k(v)`, with the
    /// weights `bw` of every beam (beam 1's first).
    pub fn extra_dissipation(&self, bw: &[f64], v: &[f64]) -> f64 {
        (1..bw.len())
            .map(|k| (bw[k] - bw[0]) * self.dissipation_of(k, v))
            .sum()
    }

    /// [`Plant::extra_dissipation`] at two collocation stages, with stage velocities
    /// `qd + coef_i0 a_0 + coef_i1 a_1` from the free DOFs' interleaved accelerations.
    pub fn extra_dissipation_pair(
        &self,
        bw: &[f64],
        qd: &[f64],
        acc_free: &[f64],
        coef: [[f64; 2]; 2],
    ) -> [f64; 2] {
        let mut out = [0.0; 2];
        for k in 1..bw.len() {
            let b = self.part(k);
            let (r, f) = (b.range(), b.free_range());
            let e = hermite::bending_energy_pair_free(
                b.mesh,
                b.params.ei,
                &qd[r],
                &acc_free[2 * f.start..2 * f.end],
                coef,
            );
            for i in 0..2 {
                out[i] += (bw[k] - bw[0]) * 2.0 * b.damp_stiff() * e[i];
            }
        }
        out
    }
}
