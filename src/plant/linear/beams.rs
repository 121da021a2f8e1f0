//! The plant's several beams (issue 28): how their DOFs follow one another in the plant's
//! vectors ([`Part`]), the assembly of their block-diagonal matrices, and what is per beam
//! (energies, root forces, the torque on all of them).

use super::{hermite, Mesh, Plant, PlantParams, SymBand, FIRST_FREE};
use crate::plant::parts::{Beam, Part, Shares};

impl Plant {
    /// The hub with beam 1 (`params`, on `mesh`, at `root_angle`) and further beams
    /// `(params, mesh, root_angle)`, each mesh spanning its beam.
    pub fn with_beams(
        params: PlantParams,
        mesh: Mesh,
        root_angle: f64,
        more: Vec<(PlantParams, Mesh, f64)>,
    ) -> Self {
        let spans = |p: &PlantParams, m: &Mesh| {
            (m.x0 - p.l0).abs() <= 1e-12 * (1.0 + p.l0) && (m.length - p.l).abs() <= 1e-12 * p.l
        };
        assert!(
            spans(&params, &mesh) && more.iter().all(|(p, m, _)| spans(p, m)),
            "the mesh must span the beam"
        );
        let mut offset = mesh.dofs();
        let more: Vec<Beam> = more
            .into_iter()
            .map(|(params, mesh, root_angle)| {
                let b = Beam {
                    offset,
                    params,
                    mesh,
                    root_angle,
                };
                offset += b.mesh.dofs();
                b
            })
            .collect();
        let n = offset;
        let mut mass = SymBand::zeros(n, 3);
        let mut stiffness = SymBand::zeros(n, 3);
        let mut rigid = Vec::with_capacity(n);
        let mut load: Vec<(usize, f64)> = Vec::new();
        let mut clamped = Vec::new();
        let parts = std::iter::once((&params, &mesh, 0))
            .chain(more.iter().map(|b| (&b.params, &b.mesh, b.offset)));
        for (p, mesh, o) in parts {
            for e in 0..mesh.elements {
                let d = [o + 2 * e, o + 2 * e + 1, o + 2 * e + 2, o + 2 * e + 3];
                mass.add_element(d, &hermite::element_mass(p.rho_a, mesh.h(e)), 1.0);
                stiffness.add_element(d, &hermite::element_stiffness(p.ei, mesh.h(e)), 1.0);
            }
            // Tip mass: kinetic energy 1/2 m (x_L thetadot + wdot_L)^2 + 1/2 J (thetadot +
            // wdot'_L)^2, which is 1/2 V^T diag(m, J) V on the tip DOFs because r there is
            // (x_L, 1).
            let tip = o + mesh.dofs() - 2;
            mass.add(tip, tip, p.tip_mass);
            mass.add(tip + 1, tip + 1, p.tip_inertia);
            // A tip body whose centre of mass is e beyond the tip moves with V_w + e V_w'
            // (linearized): 1/2 m (V_w + e V_w')^2 adds m [[0, e], [e, e^2]].
            if p.tip_offset != 0.0 {
                let e = p.tip_offset;
                mass.add(tip, tip + 1, p.tip_mass * e);
                mass.add(tip + 1, tip + 1, p.tip_mass * e * e);
            }
            rigid.extend(mesh.rigid_rotation());
            clamped.extend((0..FIRST_FREE).map(|d| o + d));
            if let Some(pf) = p.force {
                let (idx, nv) = hermite::point_interpolation(mesh, pf.x_f);
                for (&i, v) in idx.iter().zip(nv) {
                    match load.iter_mut().find(|(j, _)| *j == o + i) {
                        Some((_, w)) => *w += pf.f * v,
                        None => load.push((o + i, pf.f * v)),
                    }
                }
            }
        }
        let mut m_r = vec![0.0; n];
        mass.mul_add(1.0, &rigid, &mut m_r);
        let i_beam = rigid.iter().zip(&m_r).map(|(a, b)| a * b).sum();
        let mut starts: Vec<usize> = std::iter::once(0)
            .chain(more.iter().map(|b| b.offset))
            .collect();
        starts.push(n);
        let i_beams = starts
            .windows(2)
            .map(|w| (w[0]..w[1]).map(|i| rigid[i] * m_r[i]).sum())
            .collect();
        let shares = Shares::new(1 + more.len());
        let load_moment = load.iter().map(|&(i, f)| rigid[i] * f).sum();
        Self {
            params,
            mesh,
            more,
            mass,
            stiffness,
            rigid,
            m_r,
            i_beam,
            load,
            load_moment,
            clamped,
            root_angle,
            i_beams,
            shares,
        }
    }

    /// The beams' parts of the plant's vectors, beam 1 first.
    #[inline]
    pub fn parts(&self) -> impl Iterator<Item = Part<'_>> + '_ {
        let first = Part {
            params: &self.params,
            mesh: &self.mesh,
            offset: 0,
            dofs: self.mesh.dofs(),
            index: 0,
        };
        std::iter::once(first).chain(self.more.iter().enumerate().map(|(k, b)| Part {
            params: &b.params,
            mesh: &b.mesh,
            offset: b.offset,
            dofs: b.mesh.dofs(),
            index: k + 1,
        }))
    }

    /// Number of beams.
    pub fn beam_count(&self) -> usize {
        1 + self.more.len()
    }

    /// Beam `k`'s part (0-based).
    #[inline]
    pub fn part(&self, k: usize) -> Part<'_> {
        self.parts().nth(k).expect("a beam of the plant")
    }

    /// All beams' elements.
    pub fn elements(&self) -> usize {
        self.parts().map(|b| b.mesh.elements).sum()
    }

    /// The index of DOF `d` among the free DOFs of all beams, the roots left out (`None` for
    /// a root's): each element's outer node in turn, so beam k's free DOFs follow beam
    /// k - 1's. The modal analyses' coordinates; `d - FIRST_FREE` for one beam.
    pub fn compact(&self, d: usize) -> Option<usize> {
        if self.is_clamped(d) {
            return None;
        }
        let k = self.parts().take_while(|b| b.offset <= d).count();
        Some(d - FIRST_FREE * k)
    }

    /// Whether DOF `i` is a root's, held at zero by its clamp.
    #[inline]
    pub fn is_clamped(&self, i: usize) -> bool {
        i < FIRST_FREE || (!self.more.is_empty() && self.clamped.contains(&i))
    }

    /// The element counts as a setting names them: `` `mesh.elements` (or `--elements`) = N ``,
    /// or with several beams each `beam.K.elements` and their total.
    pub fn elements_setting(&self) -> String {
        if self.more.is_empty() {
            return format!("`mesh.elements` (or `--elements`) = {}", self.mesh.elements);
        }
        let each: Vec<String> = self
            .parts()
            .map(|b| format!("`beam.{}.elements` = {}", b.index + 1, b.mesh.elements))
            .collect();
        format!(
            "{} (or `--elements`): {} in all",
            each.join(", "),
            self.elements()
        )
    }

    /// The clamped DOFs of the roots after beam 1's.
    pub fn inner_roots(&self) -> impl Iterator<Item = usize> + '_ {
        self.clamped[FIRST_FREE..].iter().copied()
    }

    /// `eta + beta_R` of the beam that holds DOF `i`.
    pub fn damp_stiff_at(&self, i: usize) -> f64 {
        self.parts()
            .find(|b| b.range().contains(&i))
            .expect("a DOF of the plant")
            .damp_stiff()
    }

    /// Sets the rows of the roots after beam 1's to zero in a vector of the solve's layout
    /// (`v[i]` is DOF `FIRST_FREE + i`), `per` entries a DOF: they are rows of the identity.
    #[inline]
    pub fn clear_inner_roots(&self, v: &mut [f64], per: usize) {
        for b in &self.more {
            let at = per * (b.offset - FIRST_FREE);
            v[at..at + per * FIRST_FREE].fill(0.0);
        }
    }

    /// Beam `k`'s (0-based) share of [`Plant::h_beam`] at the state of the plant's last
    /// energy pass ([`Plant::state_energies`] or a step's own), which must be `(theta_dot,
    /// q, qd)`: its kinetic energy `1/2 V_k^T M_k V_k`, its strain energy and the potential
    /// of a force on it. With one beam, [`Plant::h_beam`].
    pub fn h_beam_of(&self, k: usize, theta: f64, theta_dot: f64, q: &[f64], qd: &[f64]) -> f64 {
        if self.more.is_empty() {
            return self.h_beam(theta, theta_dot, q, qd);
        }
        let b = self.part(k);
        let r = b.range();
        let [strain, t, dot] = self.shares.get(k);
        let n = b.offset + b.dofs;
        let tip = Self::tip_kinetic(b.params, qd[n - 2], qd[n - 1]);
        let kinetic =
            0.5 * (self.i_beams[k] * theta_dot * theta_dot + 2.0 * theta_dot * dot + 2.0 * t + tip);
        let load: f64 = self
            .load
            .iter()
            .filter(|(i, _)| r.contains(i))
            .map(|&(i, f)| -f * (q[i] + self.rigid[i] * theta))
            .sum();
        kinetic + strain + load
    }

    /// `(S0, M0)` of beams 2, 3, ... into `out`, by consistent reaction recovery from their
    /// unweighted root rows at a time level (HHT's: [`Plant::more_root_forces_hht`]).
    #[inline]
    pub fn more_root_forces(
        &self,
        theta_ddot: f64,
        qdd: &[f64],
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        out: &mut [(f64, f64)],
    ) {
        self.more_roots_weighted(theta_ddot, qdd, theta_dot, q, qd, None, out);
    }

    /// [`Plant::more_root_forces`] from HHT's weighted root rows, `M (r thetaddot + qddot) +
    /// s g(n+1) - alpha g(n)` with `g = C V + K q - F`, as beam 1's
    /// ([`Plant::root_reaction`]): `prev` holds `g(n)` over all DOFs, HHT's history.
    #[allow(clippy::too_many_arguments)]
    pub fn more_root_forces_hht(
        &self,
        theta_ddot: f64,
        qdd: &[f64],
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        (s, alpha): (f64, f64),
        prev: &[f64],
        out: &mut [(f64, f64)],
    ) {
        let hht = Some((s, alpha, prev));
        self.more_roots_weighted(theta_ddot, qdd, theta_dot, q, qd, hht, out);
    }

    // The two above: the root rows unweighted, or with HHT's weights and history.
    #[allow(clippy::too_many_arguments)]
    fn more_roots_weighted(
        &self,
        theta_ddot: f64,
        qdd: &[f64],
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        hht: Option<(f64, f64, &[f64])>,
        out: &mut [(f64, f64)],
    ) {
        for (b, o) in self.parts().skip(1).zip(out) {
            let ri = self.root_internal_of(b, theta_dot, q, qd);
            let rm = self.root_inertial_of(b.offset, theta_ddot, qdd);
            let g = |i: usize| match hht {
                None => rm[i] + ri[i],
                Some((s, alpha, prev)) => rm[i] + s * ri[i] - alpha * prev[b.offset + i],
            };
            *o = self.root_forces([g(0), g(1)]);
        }
    }

    /// `T = sum_i (l0_i S0_i - M0_i)`, the torque of the hub on all beams: beam 1's
    /// `(s0, m0)` and the others' `more`.
    #[inline]
    pub fn hub_torque(&self, s0: f64, m0: f64, more: &[(f64, f64)]) -> f64 {
        let first = self.hub_torque_on_beam(s0, m0);
        if self.more.is_empty() {
            return first;
        }
        self.more
            .iter()
            .zip(more)
            .fold(first, |t, (b, &(s, m))| t + (b.params.l0 * s - m))
    }
}
