//! The paper's linear hybrid hub-beam model (Sec. IV, BENCHMARK.md), discretized with
//! Euler-Bernoulli Hermite-cubic elements.
//!
//! # Model
//! A rigid hub (inertia `I_r`, angle `theta`) carries a beam clamped at radius `l0`. The
//! deflection `w(x, t)` is measured in the hub frame, so the beam's absolute transverse
//! velocity is `x thetadot + dw/dt`. With the nodal vector `r = (x_i, 1)` of the rigid
//! rotation `w = x`, the beam velocity field is `N (r thetadot + qdot) = N V`:
//!
//! ```text
//! H_hub  = 1/2 I_r thetadot^2                                         (Eq. 64's Hamiltonian)
//! H_beam = 1/2 V^T M V + 1/2 q^T K q + U,   U = -f (w(x_f) + x_f theta)   (Eq. 81)
//! D_beam = V^T C V,   C = alpha_R M + (eta + beta_R) K                (dissipation >= 0)
//! ```
//!
//! `M` and `K` are the beam's full consistent matrices including the two root DOFs, which
//! the clamp holds at zero. Because `K r = 0`, stiffness-proportional (Kelvin-Voigt) damping
//! acts on the elastic rates only; mass-proportional damping acts on the absolute velocity
//! (an external viscous drag), so that it dissipates and the Lyapunov identity survives.
//!
//! # Root forces by consistent reaction recovery
//! The beam equations `g = M (r thetaddot + qddot) + C V + K q - F` vanish on the free DOFs
//! and equal, on the two root DOFs, the generalized forces that the hub exerts on the beam:
//! the root shear `S0 = g[0]` and minus the root moment, `M0 = -g[1]`. Then
//! `T = l0 S0 - M0 = r^T g`, which the hub equation `I_r thetaddot = tau - T` (Eq. 73)
//! balances to round-off. Differentiating shape functions would converge more slowly and

use super::mechanics::Mechanics;
use super::params::{dot, EndOfStep, PlantParams, FIRST_FREE};
use super::parts::{Beam, Part, Shares};
use slewlab_solvers::band::SymBand;
use slewlab_solvers::hermite::{self, Mesh};

/// The discretized plant: beam matrices, hub coupling and loads.
///
/// With several beams (issue 28) their DOFs follow one another in every vector: beam 1's
/// `[0, n_1)`, beam 2's `[n_1, n_1 + n_2)`, and so on, each in its own frame (x from the hub
/// centre along the beam, w counterclockwise). The matrices are block diagonal, so they keep
/// the band. The step's solve sees every DOF past beam 1's root (`FIRST_FREE..`): the other
/// roots' clamped DOFs are rows of the identity there, with zero right-hand sides, which
/// keeps the layout and the band of one beam. The hub couples the beams through
/// `I_r thetaddot = tau - sum_i T_i`, and `T = sum_i T_i = tau - I_r thetaddot` is what the
/// law's loop closes through, as for one beam.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The hub and beam 1.
    pub params: PlantParams,
    /// Beam 1's mesh.
    pub mesh: Mesh,
    /// Beams 2, 3, ... (none for the paper's plant).
    pub more: Vec<Beam>,
    /// Consistent mass of the beams (and tip masses), all DOFs including the roots.
    pub mass: SymBand,
    /// Bending stiffness, all DOFs.
    pub stiffness: SymBand,
    /// Nodal vector of the rigid rotation, `(x_i, 1)` on every beam.
    pub rigid: Vec<f64>,
    /// `M r`: the inertial coupling of hub rotation and beam DOFs.
    pub m_r: Vec<f64>,
    /// `r^T M r`: the beams' rotary inertia about O.
    pub i_beam: f64,
    /// Consistent load vector of the point force, by its nonzero entries `(DOF, value)`:
    /// at most the 4 DOFs of the element that holds the force (none without one), so the
    /// steps' load terms cost O(1), not a pass over the beam.
    pub load: Vec<(usize, f64)>,
    /// `r^T load = f x_f`: the moment of the point force about O.
    pub load_moment: f64,
    /// Every root's clamped DOFs.
    clamped: Vec<usize>,
    /// Beam 1's root angle in the hub frame (rad).
    pub root_angle: f64,
    /// Each beam's `r_k^T M_k r_k`.
    i_beams: Vec<f64>,
    /// Each beam's share of the last energy pass's sums (several beams only).
    shares: Shares,
}

impl Plant {
    /// Discretizes the plant with `elements` uniform Hermite elements.
    pub fn new(params: PlantParams, elements: usize) -> Self {
        let mesh = Mesh::uniform(params.l0, params.l, elements);
        Self::with_mesh(params, mesh)
    }

    /// Discretizes the plant on a given mesh of the span `l0 <= x <= l0 + l`.
    pub fn with_mesh(params: PlantParams, mesh: Mesh) -> Self {
        Self::with_beams(params, mesh, 0.0, Vec::new())
    }

    /// Total number of beam DOFs, including the roots' clamped DOFs.
    pub fn dofs(&self) -> usize {
        self.rigid.len()
    }

    /// The beam unknowns of the step's solve: every DOF past beam 1's root (the other
    /// roots' as rows of the identity).
    pub fn free_dofs(&self) -> usize {
        self.dofs() - FIRST_FREE
    }

    /// Mass-proportional damping coefficient.
    pub fn damp_mass(&self) -> f64 {
        self.params.rayleigh_alpha
    }

    /// Stiffness-proportional damping coefficient, `eta + beta_R`.
    pub fn damp_stiff(&self) -> f64 {
        self.params.eta + self.params.rayleigh_beta
    }

    /// Total inertia about O of hub and undeformed beam.
    pub fn total_inertia(&self) -> f64 {
        self.params.ir + self.i_beam
    }

    /// `1/2 I_r thetadot^2`.
    pub fn h_hub(&self, theta_dot: f64) -> f64 {
        0.5 * self.params.ir * theta_dot * theta_dot
    }

    /// Beam kinetic energy `1/2 V^T M V` with `V = r thetadot + qdot`.
    pub fn kinetic(&self, theta_dot: f64, qd: &[f64]) -> f64 {
        0.5 * (self.i_beam * theta_dot * theta_dot
            + 2.0 * theta_dot * dot(&self.m_r, qd)
            + self.mass.quad(qd))
    }

    /// Strain energy `1/2 q^T K q`, from element curvatures: the product with `K` would
    /// lose a relative `N^4 eps` to cancellation and swamp the Lyapunov check at large N.
    pub fn strain(&self, q: &[f64]) -> f64 {
        self.sum_parts(|b| {
            let e = hermite::bending_energy(b.mesh, b.params.ei, &q[b.range()]);
            self.shares.set_strain(b.index, e);
            e
        })
    }

    /// `f` summed over the beams: beam 1's value as it is, so that one beam's sums are the
    /// paper plant's to the bit.
    #[inline]
    fn sum_parts(&self, mut f: impl FnMut(Part) -> f64) -> f64 {
        let mut parts = self.parts();
        let first = f(parts.next().expect("beam 1"));
        parts.fold(first, |acc, b| acc + f(b))
    }

    /// The stiffness-proportional dissipation `2 (eta + beta_R) E(v)` summed over the beams.
    fn stiff_dissipation(&self, v: &[f64]) -> f64 {
        self.sum_parts(|b| {
            2.0 * b.damp_stiff() * hermite::bending_energy(b.mesh, b.params.ei, &v[b.range()])
        })
    }

    /// Potential of the point force, `U = -f (w(x_f) + x_f theta)` (Eq. 81).
    pub fn load_potential(&self, theta: f64, q: &[f64]) -> f64 {
        -(self.load.iter().map(|&(i, f)| f * q[i]).sum::<f64>() + self.load_moment * theta)
    }

    /// `H_beam`: kinetic plus strain energy plus the point-force potential.
    pub fn h_beam(&self, theta: f64, theta_dot: f64, q: &[f64], qd: &[f64]) -> f64 {
        self.kinetic(theta_dot, qd) + self.strain(q) + self.load_potential(theta, q)
    }

    /// Dissipation rate `V^T C V` (W), non-negative.
    pub fn dissipation(&self, theta_dot: f64, qd: &[f64]) -> f64 {
        let drag = if self.damp_mass() != 0.0 {
            2.0 * self.damp_mass() * self.kinetic(theta_dot, qd)
        } else {
            0.0
        };
        drag + self.stiff_dissipation(qd)
    }

    /// The dissipation rates at two collocation stages, whose beam velocities
    /// `qd + coef_i0 a_0 + coef_i1 a_1` are formed on the fly from the interleaved stage
    /// accelerations `acc2` (`acc2[2 j + k]`: DOF j at stage k). `buf` is scratch for the
    /// mass-proportional part, used only when that damping is on.
    pub fn dissipation_pair(
        &self,
        rate: [f64; 2],
        qd: &[f64],
        acc2: &[f64],
        coef: [[f64; 2]; 2],
        buf: &mut [f64],
    ) -> [f64; 2] {
        let mut out = self.pair_parts(|b| {
            let (r, c) = (b.range(), b.damp_stiff());
            let a = &acc2[2 * r.start..2 * r.end];
            hermite::bending_energy_pair(b.mesh, b.params.ei, &qd[r], a, coef).map(|e| 2.0 * c * e)
        });
        for i in 0..2 {
            if self.damp_mass() != 0.0 {
                for (j, b) in buf.iter_mut().enumerate() {
                    *b = qd[j] + coef[i][0] * acc2[2 * j] + coef[i][1] * acc2[2 * j + 1];
                }
                out[i] += 2.0 * self.damp_mass() * self.kinetic(rate[i], buf);
            }
        }
        out
    }

    /// [`Plant::dissipation_pair`] without mass-proportional damping, from the free DOFs'
    /// interleaved stage accelerations `acc_free` (the clamped ones zero), the same numbers
    /// without the copy into the DOFs' layout.
    pub fn dissipation_pair_free(
        &self,
        qd: &[f64],
        acc_free: &[f64],
        coef: [[f64; 2]; 2],
    ) -> [f64; 2] {
        debug_assert_eq!(self.damp_mass(), 0.0);
        self.pair_parts(|b| {
            let (r, f, c) = (b.range(), b.free_range(), b.damp_stiff());
            let a = &acc_free[2 * f.start..2 * f.end];
            hermite::bending_energy_pair_free(b.mesh, b.params.ei, &qd[r], a, coef)
                .map(|e| 2.0 * c * e)
        })
    }

    // [`Plant::sum_parts`] of pairs.
    #[inline]
    fn pair_parts(&self, mut f: impl FnMut(Part) -> [f64; 2]) -> [f64; 2] {
        let mut parts = self.parts();
        let first = f(parts.next().expect("beam 1"));
        parts.fold(first, |acc, b| {
            let x = f(b);
            [acc[0] + x[0], acc[1] + x[1]]
        })
    }

    /// The end of a stiffly accurate two-stage step, in a pass over the elements and a short
    /// one for the kinetic energy (see [`hermite::end_pass`]), for the end state
    /// `(theta_dot, q, qd)`: its energies and the dissipation rates at both stages, `[D(qd + d), D(qd)]` with the stage-1 offset `d = coef_0 a_0 + coef_1 a_1` of
    /// the free DOFs' interleaved accelerations `acc2`. It also writes `out2`, the next
    /// step's stage forces, as [`Plant::stiffness_force_pair_add`] with `scale = -1` adds
    /// them. Only without mass-proportional damping, whose dissipation needs the mass matrix.
    #[allow(clippy::too_many_arguments)]
    pub fn end_pass(
        &self,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        shift: [f64; 2],
        acc2: &[f64],
        coef: [f64; 2],
        out2: &mut [f64],
    ) -> (EndOfStep, [f64; 2]) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        let mut sums: Option<(f64, f64, f64, [f64; 2])> = None;
        for b in self.parts() {
            let k = hermite::EndPass {
                ei: b.params.ei,
                rho_a: b.params.rho_a,
                scale: -1.0,
                c: b.damp_stiff(),
                shift,
                coef,
            };
            let (r, f) = (b.range(), b.free_range());
            let (a, o) = (
                &acc2[2 * f.start..2 * f.end],
                &mut out2[2 * r.start..2 * r.end],
            );
            let e = hermite::end_pass(
                b.mesh,
                &k,
                &q[r.clone()],
                &qd[r.clone()],
                a,
                &self.m_r[r],
                o,
            );
            if b.offset > 0 {
                // Another root's rows: the identity's, with nothing on the right.
                o[..2 * FIRST_FREE].fill(0.0);
            }
            let d = [2.0 * k.c * e.bending[2], 2.0 * k.c * e.bending[1]];
            self.shares.set(b.index, [e.bending[0], e.kinetic, e.dot]);
            let x = (e.bending[0], e.kinetic, e.dot, d);
            sums = Some(match sums {
                None => x,
                Some((s, t, w, dd)) => (s + x.0, t + x.1, w + x.2, [dd[0] + d[0], dd[1] + d[1]]),
            });
        }
        let (strain, kinetic, dot, diss) = sums.expect("beam 1");
        let end = EndOfStep {
            strain,
            kinetic: self.kinetic_from(theta_dot, qd, kinetic, dot),
            mr_qd: dot,
        };
        (end, diss)
    }

    /// The end of a Newmark step: the energies of the end state `(theta_dot, q, qd)` and the
    /// dissipation rate at the midpoint velocity `qd_mid`, from one pass over the elements
    /// for both bending energies and one for the kinetic energy ([`hermite::kinetic_and_dot`]),
    /// instead of separate passes and a product with the mass band. Only without
    /// mass-proportional damping.
    pub fn newmark_end(
        &self,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        qd_mid: &[f64],
    ) -> (EndOfStep, f64) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        let [strain, diss] = self.pair_parts(|b| {
            let r = b.range();
            let [e, e_mid] =
                hermite::bending_energy_two(b.mesh, b.params.ei, &q[r.clone()], &qd_mid[r]);
            self.shares.set_strain(b.index, e);
            [e, 2.0 * b.damp_stiff() * e_mid]
        });
        let [t, mr_qd] = self.kinetic_and_dot(qd);
        let end = EndOfStep {
            strain,
            kinetic: self.kinetic_from(theta_dot, qd, t, mr_qd),
            mr_qd,
        };
        (end, diss)
    }

    // The element masses' `1/2 qd^T M_e qd` and `(M r)^T qd`, over the beams.
    fn kinetic_and_dot(&self, qd: &[f64]) -> [f64; 2] {
        self.pair_parts(|b| {
            let r = b.range();
            let (t, w) =
                hermite::kinetic_and_dot(b.mesh, b.params.rho_a, &qd[r.clone()], &self.m_r[r]);
            self.shares.set_kinetic(b.index, t, w);
            [t, w]
        })
    }

    /// The Newmark predictor and corrector of the beam DOFs and [`Plant::newmark_end`] in one
    /// pass where the CPU allows ([`hermite::correct_and_energies`]), the same states as the
    /// separate passes: `qdd`, `q`, `qd` hold the step's start, and become its end, predicted
    /// with `pred` (see [`Plant::predict_and_internal_force_set_free`]) and corrected by the
    /// accelerations `acc` (all DOFs, the clamped ones zero) with `corr = [beta dt^2, gamma
    /// dt]`; the dissipation is at the midpoint velocity. `theta_dot` is the end state's.
    #[allow(clippy::too_many_arguments)]
    pub fn newmark_correct_and_end(
        &self,
        pred: [f64; 3],
        corr: [f64; 2],
        acc: &[f64],
        theta_dot: f64,
        qdd: &mut [f64],
        q: &mut [f64],
        qd: &mut [f64],
    ) -> (EndOfStep, f64) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        let mut sums = None;
        for b in self.parts() {
            let r = b.range();
            let (ei, rho_a) = (b.params.ei, b.params.rho_a);
            let x = hermite::correct_and_energies(
                b.mesh,
                ei,
                rho_a,
                pred,
                corr,
                &acc[r.clone()],
                &mut qdd[r.clone()],
                &mut q[r.clone()],
                &mut qd[r.clone()],
                &self.m_r[r],
            );
            self.shares.set(b.index, [x.0[0], x.1, x.2]);
            sums = Some(accumulate(sums, x, b.damp_stiff()));
        }
        self.end_from(theta_dot, qd, sums.expect("beam 1"))
    }

    /// [`Plant::newmark_correct_and_end`], and in the same pass the next step's
    /// [`Plant::predict_and_internal_force_set_free`] with `scale` at the end state
    /// ([`hermite::correct_energies_and_forces`]): `acc` is the end state's `qdd` already,
    /// and `qdd_forces` holds the step's start `qdd` on entry and those forces in its free
    /// DOFs (`FIRST_FREE..`) on return, the numbers the next step would form itself.
    #[allow(clippy::too_many_arguments)]
    pub fn newmark_correct_end_and_forces(
        &self,
        scale: f64,
        pred: [f64; 3],
        corr: [f64; 2],
        acc: &[f64],
        theta_dot: f64,
        qdd_forces: &mut [f64],
        q: &mut [f64],
        qd: &mut [f64],
    ) -> (EndOfStep, f64) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        if self.more.is_empty() {
            // Newmark's every step: one beam without the loop's slicing (1% of a step at
            // N = 64).
            let (ei, rho_a, c) = (self.params.ei, self.params.rho_a, self.damp_stiff());
            let x = hermite::correct_energies_and_forces(
                &self.mesh,
                ei,
                rho_a,
                pred,
                corr,
                [ei, scale, c],
                acc,
                qdd_forces,
                q,
                qd,
                &self.m_r,
            );
            self.load_sub_free(scale, &mut qdd_forces[FIRST_FREE..]);
            return self.end_from(theta_dot, qd, accumulate(None, x, c));
        }
        let mut sums = None;
        for b in self.parts() {
            let r = b.range();
            let (ei, rho_a) = (b.params.ei, b.params.rho_a);
            let force = [ei, scale, b.damp_stiff()];
            let x = hermite::correct_energies_and_forces(
                b.mesh,
                ei,
                rho_a,
                pred,
                corr,
                force,
                &acc[r.clone()],
                &mut qdd_forces[r.clone()],
                &mut q[r.clone()],
                &mut qd[r.clone()],
                &self.m_r[r],
            );
            self.shares.set(b.index, [x.0[0], x.1, x.2]);
            sums = Some(accumulate(sums, x, b.damp_stiff()));
        }
        self.clear_inner_roots(&mut qdd_forces[FIRST_FREE..], 1);
        self.load_sub_free(scale, &mut qdd_forces[FIRST_FREE..]);
        self.end_from(theta_dot, qd, sums.expect("beam 1"))
    }

    // The end state's energies from the beams' accumulated sums (see [`accumulate`]): the
    // strain energy, the Kelvin-Voigt dissipation at the midpoint velocity, the element
    // masses' kinetic energy and `(M r)^T qd`.
    #[inline]
    fn end_from(&self, theta_dot: f64, qd: &[f64], sums: [f64; 4]) -> (EndOfStep, f64) {
        let [strain, diss, t, mr_qd] = sums;
        let end = EndOfStep {
            strain,
            kinetic: self.kinetic_from(theta_dot, qd, t, mr_qd),
            mr_qd,
        };
        (end, diss)
    }

    // The point loads' part of the free DOFs' forces, `- scale F`.
    #[inline]
    fn load_sub_free(&self, scale: f64, out_free: &mut [f64]) {
        for &(i, f) in &self.load {
            if !self.is_clamped(i) {
                out_free[i - FIRST_FREE] -= scale * f;
            }
        }
    }

    /// The energies of a state `(theta_dot, q, qd)`, as the corrector's pass forms them: the
    /// strain energy from curvatures, the kinetic energy and `(M r)^T qd` from the element
    /// masses in one pass ([`hermite::kinetic_and_dot`]), not from the assembled band.
    pub fn state_energies(&self, theta_dot: f64, q: &[f64], qd: &[f64]) -> EndOfStep {
        let [t, mr_qd] = self.kinetic_and_dot(qd);
        EndOfStep {
            strain: self.strain(q),
            kinetic: self.kinetic_from(theta_dot, qd, t, mr_qd),
            mr_qd,
        }
    }

    // `Plant::kinetic` from the element masses' `1/2 qd^T M_e qd` and `(M r)^T qd`: the
    // lumped tip mass and inertia, which the element masses leave out, are added here.
    #[inline]
    fn kinetic_from(&self, theta_dot: f64, qd: &[f64], elements: f64, mr_qd: f64) -> f64 {
        let tip_of = |p: &PlantParams, n: usize| Self::tip_kinetic(p, qd[n - 2], qd[n - 1]);
        let tip = if self.more.is_empty() {
            tip_of(&self.params, self.dofs())
        } else {
            self.sum_parts(|b| tip_of(b.params, b.offset + b.dofs))
        };
        let vmv = 2.0 * elements + tip;
        0.5 * (self.i_beam * theta_dot * theta_dot + 2.0 * theta_dot * mr_qd + vmv)
    }

    /// Twice the tip body's kinetic energy that the element masses leave out, from the tip's
    /// rates `(wdot, wdot')`: `m (wdot + e wdot')^2 + J wdot'^2` (the hub's part is in
    /// `r^T M r` and `M r`).
    #[inline]
    pub(crate) fn tip_kinetic(p: &PlantParams, w: f64, slope: f64) -> f64 {
        // e = 0 keeps the paper plant's sum to the bit.
        let v = if p.tip_offset == 0.0 {
            w
        } else {
            w + p.tip_offset * slope
        };
        p.tip_mass * v * v + p.tip_inertia * slope * slope
    }

    /// [`Plant::angular_momentum`] from `(M r)^T qdot`.
    pub fn angular_momentum_from(&self, theta_dot: f64, mr_qd: f64) -> f64 {
        self.total_inertia() * theta_dot + mr_qd
    }

    /// Angular momentum about O, `(I_r + r^T M r) thetadot + (M r)^T qdot`.
    pub fn angular_momentum(&self, theta_dot: f64, qd: &[f64]) -> f64 {
        self.angular_momentum_from(theta_dot, dot(&self.m_r, qd))
    }

    /// Beam 1's tip deflection `w(l0 + l)`.
    pub fn tip_deflection(&self, q: &[f64]) -> f64 {
        self.tip_deflection_of(0, q)
    }

    /// Beam `k`'s (0-based) tip deflection, in its own frame.
    pub fn tip_deflection_of(&self, k: usize, q: &[f64]) -> f64 {
        let b = self.part(k);
        q[b.offset + b.dofs - 2]
    }

    /// Adds `scale * (C V + K q - F)` to `out` over all DOFs: the beam's internal and
    /// external forces, without inertia. Its free rows enter the step's right-hand side.
    pub fn internal_force_add(
        &self,
        scale: f64,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        self.drag_and_load_add(scale, theta_dot, qd, out);
        // K (q + (eta + beta_R) qd) from curvatures: N^2 less round-off than a band product.
        for b in self.parts() {
            let r = b.range();
            let (q, qd) = (&q[r.clone()], &qd[r.clone()]);
            hermite::bending_force_add(
                b.mesh,
                b.params.ei,
                scale,
                q,
                b.damp_stiff(),
                qd,
                &mut out[r],
            );
        }
    }

    /// [`Plant::internal_force_add`] for the free DOFs alone, written into `out_free`
    /// (`out_free[i]` is DOF `FIRST_FREE + i`), to the bit the same. Only without
    /// mass-proportional damping: the step's right-hand side then needs no zeroed buffer and
    /// no copy.
    pub fn internal_force_set_free(&self, scale: f64, q: &[f64], qd: &[f64], out_free: &mut [f64]) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        for b in self.parts() {
            let (r, f) = (b.range(), b.free_range());
            let (q, qd) = (&q[r.clone()], &qd[r]);
            let c = b.damp_stiff();
            hermite::bending_force_set_free(b.mesh, b.params.ei, scale, q, c, qd, &mut out_free[f]);
        }
        self.clear_inner_roots(out_free, 1);
        self.load_sub_free(scale, out_free);
    }

    /// [`Plant::internal_force_set_free`] at the Newmark predictions of the beam DOFs, from
    /// the step's start `(q, qd, qdd)` with `pred = [dt, k2, k3]`
    /// ([`NewmarkParams::predictor_coefficients`](slewlab_solvers::newmark::NewmarkParams::predictor_coefficients)),
    /// in one pass where the CPU allows ([`hermite::predict_and_force_set_free`]); the same
    /// numbers as the two passes. The predictions are not stored:
    /// [`Plant::newmark_correct_and_end`] forms them again.
    pub fn predict_and_internal_force_set_free(
        &self,
        scale: f64,
        pred: [f64; 3],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out_free: &mut [f64],
    ) {
        debug_assert_eq!(self.damp_mass(), 0.0);
        for b in self.parts() {
            let (r, f) = (b.range(), b.free_range());
            let force = [b.params.ei, scale, b.damp_stiff()];
            let (q, qd, qdd) = (&q[r.clone()], &qd[r.clone()], &qdd[r]);
            hermite::predict_and_force_set_free(b.mesh, force, pred, q, qd, qdd, &mut out_free[f]);
        }
        self.clear_inner_roots(out_free, 1);
        self.load_sub_free(scale, out_free);
    }

    /// Adds `scale * (C_mass V - F)`: the part of [`Plant::internal_force_add`] that does not
    /// depend on the positions, shared by both collocation stages.
    pub fn drag_and_load_add(&self, scale: f64, theta_dot: f64, qd: &[f64], out: &mut [f64]) {
        let am = self.damp_mass();
        if am != 0.0 {
            self.mass.mul_add(scale * am, qd, out);
            for (o, m) in out.iter_mut().zip(&self.m_r) {
                *o += scale * am * theta_dot * m;
            }
        }
        for &(i, f) in &self.load {
            out[i] -= scale * f;
        }
    }

    /// The stiffness forces of two collocation stages at positions `q + shift_i qd`, in one
    /// pass: `out2[2 j + i] += scale K (q + shift_i qd + (eta + beta_R) qd)` at DOF j.
    pub fn stiffness_force_pair_add(
        &self,
        scale: f64,
        q: &[f64],
        qd: &[f64],
        shift: [f64; 2],
        out2: &mut [f64],
    ) {
        for b in self.parts() {
            let r = b.range();
            let (q, qd) = (&q[r.clone()], &qd[r.clone()]);
            let (ei, c, o) = (
                b.params.ei,
                b.damp_stiff(),
                &mut out2[2 * r.start..2 * r.end],
            );
            hermite::bending_force_pair_add(b.mesh, ei, scale, q, c, qd, shift, o);
        }
    }

    /// [`Plant::stiffness_force_pair_add`] written into the free DOFs' rows (`out_free[2 (j -
    /// FIRST_FREE) + i]`), the same numbers, with no zeroed buffer and no copy.
    pub fn stiffness_force_pair_set_free(
        &self,
        scale: f64,
        q: &[f64],
        qd: &[f64],
        shift: [f64; 2],
        out_free: &mut [f64],
    ) {
        for b in self.parts() {
            let (r, f) = (b.range(), b.free_range());
            let (q, qd) = (&q[r.clone()], &qd[r]);
            let (ei, c, o) = (
                b.params.ei,
                b.damp_stiff(),
                &mut out_free[2 * f.start..2 * f.end],
            );
            hermite::bending_force_pair_set_free(b.mesh, ei, scale, q, c, qd, shift, o);
        }
        self.clear_inner_roots(out_free, 2);
    }

    /// The rotational component `r^T (C V + K q - F)`; `r^T K = 0`.
    pub fn internal_moment(&self, theta_dot: f64, qd: &[f64]) -> f64 {
        let am = self.damp_mass();
        if am == 0.0 {
            // Without mass-proportional damping, skip an O(N) product that would be zeroed.
            return -self.load_moment;
        }
        am * (self.i_beam * theta_dot + dot(&self.m_r, qd)) - self.load_moment
    }
}

/// Adds a beam's corrector sums `([strain, e_mid], t, (M r)^T qd)` with its `eta + beta_R`
/// to `acc`, as `[strain, 2 c e_mid, t, (M r)^T qd]`; beam 1's as they are.
#[inline]
fn accumulate(acc: Option<[f64; 4]>, x: ([f64; 2], f64, f64), c: f64) -> [f64; 4] {
    let ([e, e_mid], t, w) = x;
    let x = [e, 2.0 * c * e_mid, t, w];
    match acc {
        None => x,
        Some(a) => [a[0] + x[0], a[1] + x[1], a[2] + x[2], a[3] + x[3]],
    }
}

impl Mechanics for Plant {
    fn elements(&self) -> usize {
        self.parts().map(|b| b.mesh.elements).sum()
    }

    fn dofs(&self) -> usize {
        Plant::dofs(self)
    }

    fn clamped_dofs(&self) -> &[usize] {
        &self.clamped
    }

    fn node_positions(&self) -> Vec<f64> {
        self.parts().flat_map(|b| b.mesh.node_positions()).collect()
    }

    fn deflection_dofs(&self) -> Vec<usize> {
        // (w, w') a node, the beams one after another.
        self.parts()
            .flat_map(|b| (0..b.mesh.nodes()).map(move |i| b.offset + 2 * i))
            .collect()
    }

    fn h_hub(&self, theta_dot: f64) -> f64 {
        Plant::h_hub(self, theta_dot)
    }

    fn state_energies(&self, theta_dot: f64, q: &[f64], qd: &[f64]) -> EndOfStep {
        Plant::state_energies(self, theta_dot, q, qd)
    }

    fn load_potential(&self, theta: f64, q: &[f64]) -> f64 {
        Plant::load_potential(self, theta, q)
    }

    fn tip_deflection(&self, q: &[f64]) -> f64 {
        Plant::tip_deflection(self, q)
    }

    fn beam_count(&self) -> usize {
        Plant::beam_count(self)
    }

    fn tip_deflection_of(&self, k: usize, q: &[f64]) -> f64 {
        Plant::tip_deflection_of(self, k, q)
    }

    fn h_beam_of(&self, k: usize, theta: f64, theta_dot: f64, q: &[f64], qd: &[f64]) -> f64 {
        Plant::h_beam_of(self, k, theta, theta_dot, q, qd)
    }

    fn angular_momentum(
        &self,
        theta_dot: f64,
        _q: &[f64],
        qd: &[f64],
        end: Option<&EndOfStep>,
    ) -> f64 {
        match end {
            Some(e) => self.angular_momentum_from(theta_dot, e.mr_qd),
            None => Plant::angular_momentum(self, theta_dot, qd),
        }
    }
}

mod beams;
mod roots;
#[cfg(test)]
mod tests;
