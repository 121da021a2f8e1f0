//! The geometrically exact hub-beam: a planar Euler-Bernoulli beam with finite stretch and
//! rotation, described in the hub frame ([`slewlab_solvers::planar`]).
//!
//! # Model
//! The centreline is `r(x, t) = (x + u, w)` in the hub frame, `l0 <= x <= l0 + l`, in
//! Hermite cubics with the nodal DOFs `(u, u', w, w')`. The clamp holds `u = w = w' = 0` at
//! `x = l0` and leaves `u'` free, so that the root can stretch: holding `u'` as well would
//! force zero root strain, and the centrifugal stretch would come out O(h) wrong.
//!
//! The velocity unknown is the beam's absolute velocity in hub components,
//! `V = r_t + thetadot J r` (`J` the quarter turn, nodewise `(u, u', w, w') -> (-w, -w', u,
//! u')` of `r = X + q`, `X = (x_i, 1, 0, 0)` the undeformed line). The kinetic energy is
//! then `1/2 V^T M V` with the constant consistent mass `M`; the centrifugal, Coriolis and
//! Euler forces all come out of it. At the root `V` is fixed by the hub: `V_u = 0`,
//! `V_w = l0 thetadot`, `V_w' = thetadot (1 + u'_0)`.
//!
//! ```text
//! H_hub  = 1/2 I_r thetadot^2
//! H_beam = 1/2 V^T M V + W(q) + U,   U = -f (w(x_f) + x_f theta)
//! W      = int EA eps^2 / 2 + EI kappa^2 / 2,  eps = |r'| - 1,  kappa = r' x r'' / |r'|^2
//! ```
//!
//! The point force keeps its direction in the hub frame, perpendicular to the undeformed
//! beam, so it is not conservative here: its power is `f (w_t + thetadot (x_f + u))`, and
//! `U` leaves out `f u(x_f) thetadot`, which the steps report as the force's extra power.
//! Kelvin-Voigt damping acts on the curvature rate with `eta` (plus `rayleigh_beta`) and
//! on the stretch rate with `eta_axial`; `rayleigh_alpha` is a drag on the absolute
//! velocity. A tip body with an offset or a rotary inertia rides on a director constrained
//! to the tip's tangent ([`TipBody`]).
//!
//! # Several beams (issue 28)
//! Beams 2, 3, ... follow beam 1 in every vector, each in its own frame (x from the hub
//! centre along the beam, w counterclockwise), as in the linear model. On a pinned hub a
//! beam's root angle enters no equation: each beam is the one-beam model in its own
//! rotating frame, and the beams meet only in the hub's `I_r thetadot' = tau - sum_i T_i`.
//! Each root's clamped rows give its `T_i = (J r_m)^T g` over them, so `T`, summed over
//! every constrained row, is the hub's load as for one beam. The passes go beam by beam
//! over one layout; the mass is block diagonal, so the Newton matrix keeps its band.

use super::mechanics::Mechanics;
use super::params::{dot, EndOfStep, PlantParams};
use slewlab_solvers::band::SymBand;
use slewlab_solvers::hermite::Mesh;
use slewlab_solvers::planar::{Invariants, PlanarBeam, NODE_DOFS};

mod free_hub;
mod tip;
pub use tip::TipBody;

/// The clamped DOFs of the root node: `u_0`, `w_0`, `w'_0` (`u'_0` is free).
pub const CLAMPED: [usize; 3] = [0, 2, 3];

/// The geometrically exact plant, discretized.
#[derive(Debug, Clone)]
pub struct ExactPlant {
    pub params: PlantParams,
    /// Axial stiffness (N).
    pub ea: f64,
    /// Kelvin-Voigt time of the stretch (s).
    pub eta_axial: f64,
    pub beam: PlanarBeam,
    /// Consistent mass, both components, with the tip mass on the tip's `u` and `w`.
    pub mass: SymBand,
    /// The elements' Hermite mass matrices, for the steps' products ([`Self::mass_mul_add`]).
    pub elem_mass: Vec<[[f64; 4]; 4]>,
    /// The undeformed line `X = (x_i, 1, 0, 0)`.
    pub rigid: Vec<f64>,
    /// `f N(x_f)` on the `w` DOFs, and `f N(x_f)` on the `u` DOFs (the extra power's).
    pub load: Vec<(usize, f64)>,
    pub load_u: Vec<(usize, f64)>,
    /// `f x_f`.
    pub load_moment: f64,
    /// The DOFs that move, and those the model holds: the clamp's (and, for the
    /// softening model, every `u` and `u'`).
    pub free: Vec<usize>,
    pub constrained: Vec<usize>,
    /// `"nonlinear"` or `"linear_softening"`.
    pub name: &'static str,
    /// Beams 2, 3, ... (none for the paper's plant).
    pub more: Vec<ExactBeam>,
    /// Every root's axial DOF `u_0`, whose absolute velocity the clamp holds at zero.
    clamped_rate: Vec<usize>,
    /// Each beam's share of the last strain pass (several beams only).
    shares: crate::plant::parts::Shares,
    /// The hub's translation, when it floats free ([`ExactPlant::set_free_hub`]).
    pub free_hub: Option<FreeHub>,
    /// Beam 1's root angle in the hub frame (rad).
    pub root_angle: f64,
    /// The tip bodies with an offset or a rotary inertia ([`TipBody`]), each with its
    /// pseudo-node after its beam's last node.
    pub tips: Vec<TipBody>,
}

/// A hub that floats free (issue 28), eliminated through the system's fixed centre of mass.
///
/// With no external force the centre of mass stays put, so the hub centre's velocity in hub
/// components is `-E^T M V / m`: `E`'s two columns are the nodal vectors of a rigid
/// translation along the hub's x and y (in each beam's own frame), `m` the whole system's
/// mass and `V` the beams' velocity relative to the hub centre (the pinned model's unknown).
/// The kinetic energy of hub, translation and beams is then
/// `1/2 I_r thetadot^2 + 1/2 V^T (M - B B^T / m) V`, `B = M E`: the pinned model's with a
/// constant, symmetric positive definite mass that commutes with the quarter turn `J` (a
/// rigid translation turns into another). So the energy-consistent step, its identity and its
/// angular momentum (now about the centre of mass) carry over as they are; the rank-2 term
/// enters the Newton matrix as two bordered unknowns. The hub centre follows from the
/// configuration, `X_h = X_cm - R(theta) B^T (X + q) / m`, and the centre of mass is where
/// the undeformed system at rest with its hub at the origin puts it.
#[derive(Debug, Clone)]
pub struct FreeHub {
    /// The hub's mass and the whole system's (kg).
    pub hub_mass: f64,
    pub total: f64,
    /// `B = M E`, its two columns.
    pub b: [Vec<f64>; 2],
    /// `J B`, the columns turned.
    pub jb: [Vec<f64>; 2],
    /// The centre of mass in the inertial frame (m).
    pub centre: [f64; 2],
    /// Each beam's mass, its tip mass included (kg).
    pub beam_mass: Vec<f64>,
}

/// A beam after the first, in its own frame, with where its DOFs and Gauss points start.
#[derive(Debug, Clone)]
pub struct ExactBeam {
    /// Its parameters (`ir` unused).
    pub params: PlantParams,
    pub eta_axial: f64,
    pub beam: PlanarBeam,
    pub elem_mass: Vec<[[f64; 4]; 4]>,
    pub root_angle: f64,
    pub offset: usize,
    pub points: usize,
}

/// One beam of the plant as the passes see it.
#[derive(Clone, Copy)]
pub struct ExactPart<'a> {
    pub params: &'a PlantParams,
    pub beam: &'a PlanarBeam,
    pub elem_mass: &'a [[[f64; 4]; 4]],
    /// The Kelvin-Voigt times `(eta_axial, eta + rayleigh_beta)`.
    pub kv: [f64; 2],
    /// Its first DOF and first Gauss point.
    pub offset: usize,
    pub points: usize,
}

impl ExactPart<'_> {
    /// Its DOFs' range in the plant's vectors.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.beam.dofs()
    }

    /// Its Gauss points' range in the plant's invariants.
    pub fn point_range(&self) -> std::ops::Range<usize> {
        self.points..self.points + self.beam.points()
    }
}

/// `out = J x`, the quarter turn of every node's `(u, u', w, w')`.
#[inline]
pub fn quarter_turn(x: &[f64], out: &mut [f64]) {
    for (o, v) in out
        .chunks_exact_mut(NODE_DOFS)
        .zip(x.chunks_exact(NODE_DOFS))
    {
        o[0] = -v[2];
        o[1] = -v[3];
        o[2] = v[0];
        o[3] = v[1];
    }
}

/// The column `j` and sign with `J e_j = sign e_k`, for the `k` given: `(M J)_{ik} ...`
/// is `sign M_{i k}` at column `j`.
#[inline]
pub fn turned_from(k: usize) -> (usize, f64) {
    match k % NODE_DOFS {
        0 => (k + 2, -1.0),
        1 => (k + 2, -1.0),
        2 => (k - 2, 1.0),
        _ => (k - 2, 1.0),
    }
}

impl ExactPlant {
    /// Discretizes the plant on `mesh`, with a tip body when it has one ([`TipBody`]).
    pub fn new(params: PlantParams, ea: f64, eta_axial: f64, mesh: Mesh) -> Self {
        Self::with_beams(params, ea, eta_axial, mesh, Vec::new())
    }

    /// The plant with beams 2, 3, ... after beam 1, each `(params, EA, eta_axial, mesh,
    /// root_angle)`: see the module docs.
    pub fn with_beams(
        params: PlantParams,
        ea: f64,
        eta_axial: f64,
        mesh: Mesh,
        more: Vec<(PlantParams, f64, f64, Mesh, f64)>,
    ) -> Self {
        let beam = PlanarBeam::new(mesh, ea, params.ei);
        let more = more
            .into_iter()
            .map(|(p, ea, eta_a, m, angle)| {
                let b = PlanarBeam::new(m, ea, p.ei);
                (p, eta_a, b, angle)
            })
            .collect();
        // Every node's DOFs but the root's u, w, w'.
        let free = |n: usize| std::iter::once(1).chain(4..n).collect();
        Self::build(params, eta_axial, beam, more, free, "nonlinear")
    }

    /// The classic linearization that keeps the centrifugal softening but not the
    /// stiffening (Kane et al. 1987): this model with `u = u' = 0` held everywhere and the
    /// linear bending strain `w''`. Its kinetic energy is then
    /// `1/2 int rhoA [(w_t + x thetadot)^2 + thetadot^2 w^2]`, in the beam's and in the hub's
    /// equations (the `u` rows' reactions enter `T`).
    pub fn softening(params: PlantParams, mesh: Mesh) -> Self {
        Self::softening_beams(params, mesh, Vec::new())
    }

    /// [`ExactPlant::softening`] with beams 2, 3, ..., each `(params, mesh, root_angle)`.
    pub fn softening_beams(
        params: PlantParams,
        mesh: Mesh,
        more: Vec<(PlantParams, Mesh, f64)>,
    ) -> Self {
        let beam = PlanarBeam::linear(mesh, 0.0, params.ei);
        let more = more
            .into_iter()
            .map(|(p, m, angle)| {
                let b = PlanarBeam::linear(m, 0.0, p.ei);
                (p, 0.0, b, angle)
            })
            .collect();
        let free = |n: usize| (4..n).filter(|i| i % NODE_DOFS >= 2).collect();
        Self::build(params, 0.0, beam, more, free, "linear_softening")
    }

    fn build(
        params: PlantParams,
        eta_axial: f64,
        beam: PlanarBeam,
        more: Vec<(PlantParams, f64, PlanarBeam, f64)>,
        free_of: impl Fn(usize) -> Vec<usize>,
        name: &'static str,
    ) -> Self {
        let elem_mass_of = |p: &PlantParams, b: &PlanarBeam| -> Vec<[[f64; 4]; 4]> {
            (0..b.mesh.elements)
                .map(|e| slewlab_solvers::hermite::element_mass(p.rho_a, b.mesh.h(e)))
                .collect()
        };
        // A tip body's pseudo-node follows its beam's last node.
        let body = |p: &PlantParams| {
            if TipBody::of(0, p, 0, 0).is_some() {
                NODE_DOFS
            } else {
                0
            }
        };
        let (mut offset, mut points) = (beam.dofs() + body(&params), beam.points());
        let more: Vec<ExactBeam> = more
            .into_iter()
            .map(|(p, eta_axial, b, root_angle)| {
                let e = ExactBeam {
                    elem_mass: elem_mass_of(&p, &b),
                    params: p,
                    eta_axial,
                    root_angle,
                    offset,
                    points,
                    beam: b,
                };
                offset += e.beam.dofs() + body(&e.params);
                points += e.beam.points();
                e
            })
            .collect();
        let n = offset;
        let ea = beam.ea;
        let elem_mass = elem_mass_of(&params, &beam);
        // One beam keeps its band as it was built; several, or a tip body, fill one band,
        // block by block.
        let one = more.is_empty() && body(&params) == 0;
        let mut mass = if one {
            beam.mass(params.rho_a)
        } else {
            SymBand::zeros(n, 7)
        };
        let (mut rigid, mut free, mut clamped_rate) = (vec![0.0; n], Vec::new(), Vec::new());
        let (mut load, mut load_u, mut load_moment) = (Vec::new(), Vec::new(), 0.0);
        let mut tips = Vec::new();
        let parts = std::iter::once((&params, &beam, 0))
            .chain(more.iter().map(|b| (&b.params, &b.beam, b.offset)));
        for (k, (p, b, o)) in parts.enumerate() {
            let nb = b.dofs();
            if !one {
                for (i, k, v) in b.mass(p.rho_a).upper_entries() {
                    mass.add(o + i, o + k, v);
                }
            }
            mass.add(o + nb - 4, o + nb - 4, p.tip_mass);
            mass.add(o + nb - 2, o + nb - 2, p.tip_mass);
            for i in 0..b.mesh.nodes() {
                rigid[o + NODE_DOFS * i] = b.mesh.node_x(i);
                rigid[o + NODE_DOFS * i + 1] = 1.0;
            }
            free.extend(free_of(nb).into_iter().map(|i| o + i));
            if let Some(t) = TipBody::of(k, p, o + nb - 4, o + nb) {
                t.mass_entries(&mut |i, j, v| {
                    if i <= j {
                        mass.add(i, j, v);
                    }
                });
                // The director: d = (1, 0) undeformed, its x and y in the slope's slots, after
                // the beam's free DOFs (the band's order is the DOFs').
                rigid[t.at + 1] = 1.0;
                free.extend([t.at + 1, t.at + 3]);
                tips.push(t);
            }
            clamped_rate.push(o + CLAMPED[0]);
            if let Some(pf) = p.force {
                let (du, dw, nv) = b.point_interpolation(pf.x_f);
                for k in 0..4 {
                    load.push((o + dw[k], pf.f * nv[k]));
                    load_u.push((o + du[k], pf.f * nv[k]));
                }
                load_moment += pf.f * pf.x_f;
            }
        }
        let constrained = (0..n).filter(|i| !free.contains(i)).collect();
        let shares = crate::plant::parts::Shares::new(1 + more.len());
        Self {
            params,
            ea,
            eta_axial,
            beam,
            mass,
            elem_mass,
            rigid,
            load,
            load_u,
            load_moment,
            free,
            constrained,
            name,
            more,
            clamped_rate,
            shares,
            free_hub: None,
            root_angle: 0.0,
            tips,
        }
    }

    /// Every beam, beam 1 first.
    pub fn parts(&self) -> impl Iterator<Item = ExactPart<'_>> {
        let first = ExactPart {
            params: &self.params,
            beam: &self.beam,
            elem_mass: &self.elem_mass,
            kv: self.kelvin_voigt(),
            offset: 0,
            points: 0,
        };
        std::iter::once(first).chain(self.more.iter().map(|b| ExactPart {
            params: &b.params,
            beam: &b.beam,
            elem_mass: &b.elem_mass,
            kv: [b.eta_axial, b.params.eta + b.params.rayleigh_beta],
            offset: b.offset,
            points: b.points,
        }))
    }

    /// The longest beam's length (m).
    pub fn longest(&self) -> f64 {
        self.parts().fold(0.0, |a, b| a.max(b.params.l))
    }

    /// How many beams the hub carries.
    pub fn beam_count(&self) -> usize {
        1 + self.more.len()
    }

    /// Beam DOFs, four a node, over every beam.
    pub fn dofs(&self) -> usize {
        self.rigid.len()
    }

    /// Gauss points, over every beam.
    pub fn points(&self) -> usize {
        self.parts().map(|b| b.beam.points()).sum()
    }

    /// The invariants at every Gauss point of `q`, beam by beam.
    pub fn invariants(&self, q: &[f64], out: &mut [Invariants]) {
        for b in self.parts() {
            b.beam.invariants(&q[b.range()], &mut out[b.point_range()]);
        }
    }

    /// [`PlanarBeam::step_force`] over every beam, each with its Kelvin-Voigt times over
    /// `dt`: returns `dt D`.
    pub fn step_force(
        &self,
        q0: &[f64],
        dq: &[f64],
        inv0: &[Invariants],
        inv1: &mut [Invariants],
        dt: f64,
        f: &mut [f64],
    ) -> f64 {
        let mut d = 0.0;
        for b in self.parts() {
            let (r, pr) = (b.range(), b.point_range());
            d += b.beam.step_force(
                &q0[r.clone()],
                &dq[r.clone()],
                &inv0[pr.clone()],
                &mut inv1[pr],
                [b.kv[0] / dt, b.kv[1] / dt],
                &mut f[r],
            );
        }
        d
    }

    /// [`PlanarBeam::tangent`] over every beam at `q`, each with the coefficients
    /// `(1/2 + eta_axial/dt, 1/2 + eta_bending/dt, 1/2)` of its own Kelvin-Voigt times.
    pub fn tangent(&self, q: &[f64], dt: f64, add: &mut dyn FnMut(usize, usize, f64)) {
        for b in self.parts() {
            let o = b.offset;
            let c = [0.5 + b.kv[0] / dt, 0.5 + b.kv[1] / dt, 0.5];
            b.beam
                .tangent(&q[b.range()], c, &mut |i, j, v| add(o + i, o + j, v));
        }
    }

    /// The tangent of the strain energy alone at `q` (no Kelvin-Voigt part), every beam's.
    pub fn static_tangent(&self, q: &[f64], add: &mut dyn FnMut(usize, usize, f64)) {
        for b in self.parts() {
            let o = b.offset;
            b.beam
                .tangent(&q[b.range()], [1.0, 1.0, 1.0], &mut |i, j, v| {
                    add(o + i, o + j, v)
                });
        }
    }

    /// [`PlanarBeam::force`] over every beam, each with its Kelvin-Voigt times, at the
    /// displacements `q` and their hub-frame rates `qt`: the internal force into `f`.
    pub fn force(&self, q: &[f64], qt: &[f64], f: &mut [f64]) {
        for b in self.parts() {
            let r = b.range();
            b.beam.force(&q[r.clone()], &qt[r.clone()], b.kv, &mut f[r]);
        }
    }

    /// The Kelvin-Voigt times `(eta_axial, eta + rayleigh_beta)`.
    pub fn kelvin_voigt(&self) -> [f64; 2] {
        [self.eta_axial, self.params.eta + self.params.rayleigh_beta]
    }

    /// Every nonzero entry `(row, column, value)` of the mass matrix, both triangles: the
    /// band's stored zeros would place the entries of `M J` outside the band.
    pub fn mass_entries(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        for (i, k, v) in self.mass.upper_entries().filter(|e| e.2 != 0.0) {
            f(i, k, v);
            if i != k {
                f(k, i, v);
            }
        }
    }

    /// `y += M x`, element by element (the tip masses included).
    pub fn mass_mul_add(&self, x: &[f64], y: &mut [f64]) {
        for b in self.parts() {
            let r = b.range();
            b.beam
                .mass_mul_add(b.elem_mass, &x[r.clone()], &mut y[r.clone()]);
            let m = b.params.tip_mass;
            y[r.end - 4] += m * x[r.end - 4];
            y[r.end - 2] += m * x[r.end - 2];
        }
        for t in &self.tips {
            t.mass_mul_add(x, y);
        }
        self.free_term(x, y);
    }

    /// Beam `k`'s (0-based) `1/2 V^T M V`, its tip mass included.
    pub fn kinetic_of(&self, k: usize, v: &[f64]) -> f64 {
        let b = self.parts().nth(k).expect("a beam of the plant");
        let r = b.range();
        let m = b.params.tip_mass;
        let body: f64 = self
            .tips
            .iter()
            .filter(|t| t.beam == k)
            .map(|t| t.kinetic(v))
            .sum();
        0.5 * (b.beam.mass_quad(b.elem_mass, &v[r.clone()])
            + m * (v[r.end - 4] * v[r.end - 4] + v[r.end - 2] * v[r.end - 2]))
            + body
    }

    /// `J (X + q)`.
    pub fn turned_line(&self, q: &[f64], out: &mut [f64]) {
        for ((o, x), v) in out
            .chunks_exact_mut(NODE_DOFS)
            .zip(self.rigid.chunks_exact(NODE_DOFS))
            .zip(q.chunks_exact(NODE_DOFS))
        {
            o[0] = -v[2];
            o[1] = -v[3];
            o[2] = x[0] + v[0];
            o[3] = x[1] + v[1];
        }
    }

    /// `sum f_k q_k` over the load's DOFs: `f w(x_f)` (or `f u(x_f)` with `load_u`).
    pub fn load_dot(load: &[(usize, f64)], q: &[f64]) -> f64 {
        load.iter().map(|&(i, f)| f * q[i]).sum()
    }

    /// Strain energy of the invariants, over every beam (each one's kept as its share).
    pub fn strain(&self, inv: &[Invariants]) -> f64 {
        let mut w = 0.0;
        for (k, b) in self.parts().enumerate() {
            let e = b.beam.energy(&inv[b.point_range()]);
            self.shares.set_strain(k, e);
            w += e;
        }
        w
    }

    /// Beam `k`'s strain energy from the last [`ExactPlant::strain`] pass (several beams).
    pub fn strain_of(&self, k: usize) -> f64 {
        self.shares.get(k)[0]
    }

    /// Beam `k`'s (0-based) tip deflection `w(l0 + l)` and axial displacement `u(l0 + l)`,
    /// in its own frame.
    pub fn tip_of(&self, k: usize, q: &[f64]) -> (f64, f64) {
        let end = self
            .parts()
            .nth(k)
            .expect("a beam of the plant")
            .range()
            .end;
        (q[end - 2], q[end - 4])
    }

    /// Beam `k`'s first DOF.
    pub fn offset_of(&self, k: usize) -> usize {
        self.parts().nth(k).expect("a beam of the plant").offset
    }

    /// `1/2 V^T M V` (with a free hub, the translation's energy included).
    pub fn kinetic(&self, v: &[f64]) -> f64 {
        let t = 0.5 * self.mass.quad(v);
        match &self.free_hub {
            Some(f) => t - f.b.iter().map(|c| dot(c, v).powi(2)).sum::<f64>() / (2.0 * f.total),
            None => t,
        }
    }

    /// The beams' angular momentum about O, `int rhoA r x v = (J r)^T M V` (with a free hub,
    /// about the centre of mass, the translation's included).
    pub fn beam_angular_momentum(&self, q: &[f64], v: &[f64]) -> f64 {
        let mut jr = vec![0.0; q.len()];
        self.turned_line(q, &mut jr);
        let l = self.mass.bilinear(&jr, v);
        match &self.free_hub {
            Some(f) => l - f.b.iter().map(|c| dot(c, &jr) * dot(c, v)).sum::<f64>() / f.total,
            None => l,
        }
    }

    /// The energies of a state from scratch (allocates: not for the step loop).
    pub fn energies(&self, q: &[f64], v: &[f64]) -> EndOfStep {
        let mut inv = vec![Invariants::default(); self.points()];
        self.invariants(q, &mut inv);
        EndOfStep {
            strain: self.strain(&inv),
            kinetic: self.kinetic(v),
            mr_qd: self.beam_angular_momentum(q, v),
        }
    }

    /// The absolute velocity of the plant at rest in the hub frame, spinning at `rate`:
    /// `V = rate J X`.
    pub fn rigid_velocity(&self, rate: f64) -> Vec<f64> {
        let mut v = vec![0.0; self.dofs()];
        self.turned_line(&vec![0.0; self.dofs()], &mut v);
        v.iter_mut().for_each(|x| *x *= rate);
        v
    }

    /// The axial displacement of beam 1's tip, `u(l0 + l)` (m).
    pub fn tip_axial(&self, q: &[f64]) -> f64 {
        q[self.beam.dofs() - 4]
    }
}

impl Mechanics for ExactPlant {
    fn elements(&self) -> usize {
        self.parts().map(|b| b.beam.mesh.elements).sum()
    }

    fn dofs(&self) -> usize {
        ExactPlant::dofs(self)
    }

    fn clamped_dofs(&self) -> &[usize] {
        &self.constrained
    }

    fn clamped_rate_dofs(&self) -> &[usize] {
        // The root moves with the hub: only its axial velocity is zero (and under the
        // softening model, V_u = -thetadot w is not zero either).
        if self.name == "nonlinear" {
            &self.clamped_rate
        } else {
            &[]
        }
    }

    fn node_positions(&self) -> Vec<f64> {
        self.parts()
            .flat_map(|b| b.beam.mesh.node_positions())
            .collect()
    }

    fn deflection_dofs(&self) -> Vec<usize> {
        // (u, u', w, w') a node; a tip body's director follows its beam's last node.
        self.parts()
            .flat_map(|b| (0..b.beam.mesh.nodes()).map(move |i| b.offset + NODE_DOFS * i + 2))
            .collect()
    }

    fn h_hub(&self, theta_dot: f64) -> f64 {
        0.5 * self.params.ir * theta_dot * theta_dot
    }

    fn state_energies(&self, _theta_dot: f64, q: &[f64], qd: &[f64]) -> EndOfStep {
        self.energies(q, qd)
    }

    fn load_potential(&self, theta: f64, q: &[f64]) -> f64 {
        -(Self::load_dot(&self.load, q) + self.load_moment * theta)
    }

    fn tip_deflection(&self, q: &[f64]) -> f64 {
        q[self.beam.dofs() - 2]
    }

    fn beam_count(&self) -> usize {
        ExactPlant::beam_count(self)
    }

    fn tip_deflection_of(&self, k: usize, q: &[f64]) -> f64 {
        self.tip_of(k, q).0
    }

    fn h_beam_of(&self, k: usize, theta: f64, _theta_dot: f64, q: &[f64], qd: &[f64]) -> f64 {
        let b = self.parts().nth(k).expect("a beam of the plant");
        let r = b.range();
        let u = b.params.force.map_or(0.0, |pf| {
            let on: f64 = self
                .load
                .iter()
                .filter(|(i, _)| r.contains(i))
                .map(|&(i, f)| f * q[i])
                .sum();
            -(on + pf.f * pf.x_f * theta)
        });
        let strain = if self.more.is_empty() {
            self.energies(q, qd).strain
        } else {
            self.strain_of(k)
        };
        let kinetic = match &self.free_hub {
            // Its absolute velocity is V + E v_h: 1/2 V^T M_k V + v_h . B_k^T V + 1/2 m_k |v_h|^2.
            Some(f) => {
                let vh = self.hub_velocity(qd);
                // A tip body's director carries B too (its coupling m e to the tip).
                let body = |i: usize| -> f64 {
                    let (b, tips) = (&f.b[i], self.tips.iter().filter(|t| t.beam == k));
                    tips.map(|t| b[t.at + 1] * qd[t.at + 1] + b[t.at + 3] * qd[t.at + 3])
                        .sum()
                };
                let cross: f64 = (0..2)
                    .map(|i| vh[i] * (dot(&f.b[i][r.clone()], &qd[r.clone()]) + body(i)))
                    .sum();
                self.kinetic_of(k, qd)
                    + cross
                    + 0.5 * f.beam_mass[k] * (vh[0] * vh[0] + vh[1] * vh[1])
            }
            None => self.kinetic_of(k, qd),
        };
        kinetic + strain + u
    }

    fn angular_momentum(
        &self,
        theta_dot: f64,
        q: &[f64],
        qd: &[f64],
        end: Option<&EndOfStep>,
    ) -> f64 {
        let beam = match end {
            Some(e) => e.mr_qd,
            None => self.beam_angular_momentum(q, qd),
        };
        self.params.ir * theta_dot + beam
    }
}
