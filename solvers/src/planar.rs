//! Geometrically exact planar Euler-Bernoulli beams on Hermite cubics.
//!
//! The centreline is `r(x) = (x + u(x), w(x))`, both components Hermite cubic, so each node
//! carries four DOFs ordered `(u, u', w, w')` and a mesh of `n` elements has `4 (n + 1)`.
//! The strains are built from two quadratic, rotation-invariant functions of the nodal
//! vector, `a = |r'|^2` and `b = r' x r''`:
//!
//! ```text
//! eps   = |r'| - 1 = (a - 1) / (sqrt(a) + 1)       (stretch of the centreline)
//! kappa = (r' x r'') / |r'|^2 = b / a                (d phi / dx: rotation of the tangent
//!                                                      per unit undeformed length)
//! W     = sum_gauss w h [ EA eps^2 / 2 + EI kappa^2 / 2 ]
//! ```
//!
//! `kappa = b / a` is the bending strain of Reissner's beam under the Euler-Bernoulli
//! constraint: the work conjugate of the bending moment, with `M = EI kappa` exact for any
//! stretch. The geometric curvature `b / a^{3/2}` differs from it by the factor `1 + eps`,
//! which is 1e-5 to 1e-4 for the benchmark's beams. `a - 1 = 2 u' + u'^2 + w'^2` is formed
//! from the displacements, not from `|r'|^2 - 1`, so a small stretch keeps its digits.
//!
//! # Energy-consistent forces
//! Because `a` and `b` are quadratic, `a(q1) - a(q0) = grad a(q_mid) . (q1 - q0)` exactly.
//! The discrete gradients
//!
//! ```text
//! d eps   = grad a(q_mid) / (sqrt(a0) + sqrt(a1))                  (eps1 - eps0 exactly)
//! d kappa = (a_avg grad b(q_mid) - b_avg grad a(q_mid)) / (a0 a1)  (kappa1 - kappa0 exactly)
//! ```
//!
//! give the force `f = sum w h [EA (eps_avg + eta_a deps/dt) d eps + EI (kappa_avg +
//! eta dkappa/dt) d kappa]` with `f . (q1 - q0) = W(q1) - W(q0) + dt D`, `D >= 0` the
//! Kelvin-Voigt dissipation, to round-off ([`PlanarBeam::discrete_force`]). Both gradients
//! are combinations of `grad a` and `grad b` at `q_mid`, which are orthogonal to an
//! infinitesimal rotation of `r_mid`: the force does no work in a rigid rotation, which is
//! what keeps the identity exact in a rotating frame. Integration is by 3-point Gauss per
//! element, the same rule for the energy and the forces.

use crate::band::SymBand;
use crate::hermite::{self, Mesh};

/// DOFs per node: `(u, u', w, w')`.
pub const NODE_DOFS: usize = 4;

/// Gauss-Legendre points on [0, 1] and their weights: exact for the quartic `u'^2` of a
/// small stretch and for the quadratic `w''^2`.
pub const GAUSS: [(f64, f64); 3] = [
    (0.112_701_665_379_258_31, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// The two invariants at a Gauss point, `a - 1` and `b`, with the strains they give (formed
/// once, when the invariants are).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Invariants {
    pub am1: f64,
    pub b: f64,
    /// `eps = |r'| - 1`, without cancellation, and `kappa = b / a`.
    pub eps: f64,
    pub kap: f64,
    /// `sqrt(a) = |r'|`.
    pub sa: f64,
    /// The displacement derivatives `(u', w', u'', w'')` they come from: linear in the DOFs,
    /// so a step's midpoint values are the mean of its ends'.
    pub g: [f64; 4],
}

impl Invariants {
    /// `a = |r'|^2`.
    pub fn a(&self) -> f64 {
        1.0 + self.am1
    }
}

/// The element's global DOFs, the `u` component's four and then the `w` component's.
#[inline]
pub fn element_dofs(e: usize) -> [usize; 8] {
    let d = NODE_DOFS * e;
    [d, d + 1, d + 4, d + 5, d + 2, d + 3, d + 6, d + 7]
}

/// `(N', N'')` in `x` of the element's four Hermite functions at local `xi`, length `h`.
#[inline]
pub fn shape_derivatives(xi: f64, h: f64) -> ([f64; 4], [f64; 4]) {
    shape_derivatives_inv(xi, 1.0 / h)
}

/// [`shape_derivatives`] from the inverse length `ih = 1/h`, which the mesh keeps: no
/// division in the element loops.
#[inline]
pub fn shape_derivatives_inv(xi: f64, ih: f64) -> ([f64; 4], [f64; 4]) {
    let ih2 = ih * ih;
    let x2 = xi * xi;
    (
        [
            (6.0 * x2 - 6.0 * xi) * ih,
            1.0 - 4.0 * xi + 3.0 * x2,
            (6.0 * xi - 6.0 * x2) * ih,
            3.0 * x2 - 2.0 * xi,
        ],
        [
            (12.0 * xi - 6.0) * ih2,
            (6.0 * xi - 4.0) * ih,
            (6.0 - 12.0 * xi) * ih2,
            (6.0 * xi - 2.0) * ih,
        ],
    )
}

/// The displacement derivatives `(u', w', u'', w'')` at a point from the element DOFs.
#[inline]
fn derivatives(d1: &[f64; 4], d2: &[f64; 4], ue: &[f64; 8]) -> [f64; 4] {
    let mut o = [0.0; 4];
    for k in 0..4 {
        o[0] += d1[k] * ue[k];
        o[1] += d1[k] * ue[4 + k];
        o[2] += d2[k] * ue[k];
        o[3] += d2[k] * ue[4 + k];
    }
    o
}

/// The element DOFs `ue` scaled for the unit element's shape functions: values times
/// `1/h`, slopes as they are.
#[inline]
fn unit_scaled(ue: &[f64; 8], ih: f64) -> [f64; 8] {
    let mut v = *ue;
    for k in [0, 2, 4, 6] {
        v[k] *= ih;
    }
    v
}

/// [`derivatives`] from the unit element's shape derivatives `(r1, r2)` and the scaled DOFs
/// of [`unit_scaled`]: `N' = r1 (scaled)`, `N'' = r2 (scaled) / h`.
#[inline]
fn unit_derivatives(r1: &[f64; 4], r2: &[f64; 4], v: &[f64; 8], ih: f64) -> [f64; 4] {
    let mut g = [0.0; 4];
    for k in 0..4 {
        g[0] += r1[k] * v[k];
        g[1] += r1[k] * v[4 + k];
        g[2] += r2[k] * v[k];
        g[3] += r2[k] * v[4 + k];
    }
    [g[0], g[1], g[2] * ih, g[3] * ih]
}

#[inline]
fn invariants_of(g: [f64; 4]) -> Invariants {
    let [p, s, pp, ss] = g;
    let am1 = 2.0 * p + p * p + s * s;
    let b = (1.0 + p) * ss - s * pp;
    let sa = (1.0 + am1).sqrt();
    Invariants {
        am1,
        b,
        eps: am1 / (sa + 1.0),
        kap: b / (1.0 + am1),
        sa,
        g,
    }
}

/// `grad a` and `grad b` over the element DOFs at a point with derivatives `g`.
#[inline]
fn gradients(d1: &[f64; 4], d2: &[f64; 4], g: [f64; 4]) -> ([f64; 8], [f64; 8]) {
    let [p, s, pp, ss] = g;
    let (mut ga, mut gb) = ([0.0; 8], [0.0; 8]);
    for k in 0..4 {
        ga[k] = 2.0 * (1.0 + p) * d1[k];
        ga[4 + k] = 2.0 * s * d1[k];
        gb[k] = ss * d1[k] - s * d2[k];
        gb[4 + k] = (1.0 + p) * d2[k] - pp * d1[k];
    }
    (ga, gb)
}

/// A planar geometrically exact beam: the mesh and the section's stiffnesses.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarBeam {
    pub mesh: Mesh,
    /// Axial stiffness (N).
    pub ea: f64,
    /// Bending stiffness (N m^2).
    pub ei: f64,
    /// Linear strains instead: `eps = u'`, `kappa = w''` (stored in [`Invariants`] as `am1`
    /// and `b`). Not rotation invariant: for models that hold `u` and keep small rotations,
    /// where the bending force still does no work in a rigid rotation (`(x, 1)'' = 0`).
    pub linear: bool,
}

impl PlanarBeam {
    pub fn new(mesh: Mesh, ea: f64, ei: f64) -> Self {
        Self {
            mesh,
            ea,
            ei,
            linear: false,
        }
    }

    /// The beam with the linear strains `u'` and `w''`.
    pub fn linear(mesh: Mesh, ea: f64, ei: f64) -> Self {
        Self {
            linear: true,
            ..Self::new(mesh, ea, ei)
        }
    }

    // (eps, kappa) of the invariants.
    #[inline]
    fn strains(&self, i: Invariants) -> (f64, f64) {
        (i.eps, i.kap)
    }

    #[inline]
    fn invariants_at(&self, g: [f64; 4]) -> Invariants {
        if self.linear {
            Invariants {
                am1: g[0],
                b: g[3],
                eps: g[0],
                kap: g[3],
                sa: 1.0,
                g,
            }
        } else {
            invariants_of(g)
        }
    }

    /// `4 (n + 1)`.
    pub fn dofs(&self) -> usize {
        NODE_DOFS * self.mesh.nodes()
    }

    /// Gauss points in all, three an element.
    pub fn points(&self) -> usize {
        GAUSS.len() * self.mesh.elements
    }

    fn gather(q: &[f64], e: usize) -> [f64; 8] {
        let d = element_dofs(e);
        let mut ue = [0.0; 8];
        for k in 0..8 {
            ue[k] = q[d[k]];
        }
        ue
    }

    /// `y += M x` for the consistent mass of `rho_a` per element (`elem[e]`, the Hermite
    /// matrix of [`hermite::element_mass`]) on both components, element by element: half
    /// the multiplies of the band's, whose `u`-`w` entries are zeros.
    pub fn mass_mul_add(&self, elem: &[[[f64; 4]; 4]], x: &[f64], y: &mut [f64]) {
        crate::wide::wide(
            #[inline(always)]
            || {
                for (e, me) in elem.iter().enumerate() {
                    let d = element_dofs(e);
                    for c in [0, 4] {
                        let xe = [x[d[c]], x[d[c + 1]], x[d[c + 2]], x[d[c + 3]]];
                        for i in 0..4 {
                            y[d[c + i]] += me[i][0] * xe[0]
                                + me[i][1] * xe[1]
                                + me[i][2] * xe[2]
                                + me[i][3] * xe[3];
                        }
                    }
                }
            },
        );
    }

    /// `x^T M x` for the element masses `elem` of [`PlanarBeam::mass_mul_add`], element by
    /// element, without forming `M x`.
    pub fn mass_quad(&self, elem: &[[[f64; 4]; 4]], x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (e, me) in elem.iter().enumerate() {
            let d = element_dofs(e);
            for c in [0, 4] {
                let xe = [x[d[c]], x[d[c + 1]], x[d[c + 2]], x[d[c + 3]]];
                for i in 0..4 {
                    s += xe[i]
                        * (me[i][0] * xe[0]
                            + me[i][1] * xe[1]
                            + me[i][2] * xe[2]
                            + me[i][3] * xe[3]);
                }
            }
        }
        s
    }

    /// The consistent mass of `rho_a`, the same Hermite matrix on both components, with
    /// half-bandwidth 7.
    pub fn mass(&self, rho_a: f64) -> SymBand {
        let mut m = SymBand::zeros(self.dofs(), 7);
        for e in 0..self.mesh.elements {
            let me = hermite::element_mass(rho_a, self.mesh.h(e));
            let d = element_dofs(e);
            m.add_element([d[0], d[1], d[2], d[3]], &me, 1.0);
            m.add_element([d[4], d[5], d[6], d[7]], &me, 1.0);
        }
        m
    }

    /// The invariants at every Gauss point of the displacements `q`, to the bit as the
    /// step pass forms them.
    pub fn invariants(&self, q: &[f64], out: &mut [Invariants]) {
        for e in 0..self.mesh.elements {
            let (ih, ue) = (self.mesh.inv_h(e), Self::gather(q, e));
            if !self.linear {
                let v = unit_scaled(&ue, ih);
                for (gp, &(xi, _)) in GAUSS.iter().enumerate() {
                    let (r1, r2) = shape_derivatives_inv(xi, 1.0);
                    out[3 * e + gp] = invariants_of(unit_derivatives(&r1, &r2, &v, ih));
                }
                continue;
            }
            for (gp, &(xi, _)) in GAUSS.iter().enumerate() {
                let (d1, d2) = shape_derivatives_inv(xi, ih);
                out[3 * e + gp] = self.invariants_at(derivatives(&d1, &d2, &ue));
            }
        }
    }

    /// The strain energy `W` of the invariants `inv`.
    pub fn energy(&self, inv: &[Invariants]) -> f64 {
        let mut w = 0.0;
        for e in 0..self.mesh.elements {
            let h = self.mesh.h(e);
            for (gp, &(_, wt)) in GAUSS.iter().enumerate() {
                let (eps, kap) = self.strains(inv[3 * e + gp]);
                w += wt * h * 0.5 * (self.ea * eps * eps + self.ei * kap * kap);
            }
        }
        w
    }

    /// Adds the energy-consistent internal force of the step from `q0` (invariants `inv0`)
    /// to `q1` to `f` (see the module docs); `rates = (eta_a / dt, eta / dt)` are the
    /// Kelvin-Voigt times over the step. Returns the energy the damping takes over the step,
    /// `dt D >= 0`, so that `f . (q1 - q0) = W1 - W0 + dt D`. Allocates: the steps use
    /// [`PlanarBeam::step_force`].
    pub fn discrete_force(
        &self,
        q0: &[f64],
        q1: &[f64],
        inv0: &[Invariants],
        rates: [f64; 2],
        f: &mut [f64],
    ) -> f64 {
        let dq: Vec<f64> = q1.iter().zip(q0).map(|(a, b)| a - b).collect();
        let mut inv1 = vec![Invariants::default(); self.points()];
        self.step_force(q0, &dq, inv0, &mut inv1, rates, f)
    }

    /// One pass of a Newton iteration of the energy-consistent step: writes the invariants of
    /// `q1 = q0 + dq` into `inv1` and adds the discrete force of the step from `q0` (with
    /// invariants `inv0`) to `q1` to `f`, with the gradients at `q_m = q0 + dq/2`, in one
    /// pass over the elements. Returns `dt D` (see [`PlanarBeam::discrete_force`]).
    pub fn step_force(
        &self,
        q0: &[f64],
        dq: &[f64],
        inv0: &[Invariants],
        inv1: &mut [Invariants],
        rates: [f64; 2],
        f: &mut [f64],
    ) -> f64 {
        if !self.linear {
            return self.step_force_exact(q0, dq, inv0, inv1, rates, f);
        }
        let mut diss = 0.0;
        for e in 0..self.mesh.elements {
            let (h, ih) = (self.mesh.h(e), self.mesh.inv_h(e));
            let d = element_dofs(e);
            let mut u1 = [0.0; 8];
            for k in 0..8 {
                u1[k] = q0[d[k]] + dq[d[k]];
            }
            let mut fe = [0.0; 8];
            for (gp, &(xi, wt)) in GAUSS.iter().enumerate() {
                let (d1, d2) = shape_derivatives_inv(xi, ih);
                let i1 = self.invariants_at(derivatives(&d1, &d2, &u1));
                inv1[3 * e + gp] = i1;
                let i0 = inv0[3 * e + gp];
                let (de, dk) = (i1.eps - i0.eps, i1.kap - i0.kap);
                let n = self.ea * (0.5 * (i0.eps + i1.eps) + rates[0] * de);
                let m = self.ei * (0.5 * (i0.kap + i1.kap) + rates[1] * dk);
                let s = wt * h;
                for k in 0..4 {
                    fe[k] += s * n * d1[k];
                    fe[4 + k] += s * m * d2[k];
                }
                diss += s * (self.ea * rates[0] * de * de + self.ei * rates[1] * dk * dk);
            }
            for k in 0..8 {
                f[d[k]] += fe[k];
            }
        }
        diss
    }

    /// [`PlanarBeam::step_force`] for the exact strains, arranged for speed: it is most of a
    /// nonlinear step's cost.
    /// - Four elements at a time share the lanes of a vector, compiled for AVX2 where the
    ///   CPU has it ([`crate::wide`]); the rest go one at a time through the same code, so
    ///   the arithmetic, and the result, does not depend on the CPU.
    /// - The shape derivatives are the unit element's, constants at the Gauss points: the
    ///   element's values (not its slopes) are scaled by `1/h` on the way in, and the
    ///   force's on the way out.
    /// - The midpoint derivatives are the mean of the ends' (they are linear in the DOFs),
    ///   and `grad a`, `grad b` enter through four scalars a point.
    fn step_force_exact(
        &self,
        q0: &[f64],
        dq: &[f64],
        inv0: &[Invariants],
        inv1: &mut [Invariants],
        rates: [f64; 2],
        f: &mut [f64],
    ) -> f64 {
        let ne = self.mesh.elements;
        let mut diss = 0.0;
        crate::wide::wide(
            #[inline(always)]
            || {
                let mut e = 0;
                while e + 4 <= ne {
                    self.exact_block::<4>(e, q0, dq, inv0, inv1, rates, f, &mut diss);
                    e += 4;
                }
                while e < ne {
                    self.exact_block::<1>(e, q0, dq, inv0, inv1, rates, f, &mut diss);
                    e += 1;
                }
            },
        );
        diss
    }

    /// Elements `e0..e0 + L` of [`PlanarBeam::step_force_exact`], lane by lane. The end
    /// invariants are those of [`unit_derivatives`] and [`invariants_of`], to the bit.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn exact_block<const L: usize>(
        &self,
        e0: usize,
        q0: &[f64],
        dq: &[f64],
        inv0: &[Invariants],
        inv1: &mut [Invariants],
        rates: [f64; 2],
        f: &mut [f64],
        diss: &mut f64,
    ) {
        let (mut h, mut ih) = ([0.0; L], [0.0; L]);
        let mut v = [[0.0; L]; 8];
        for l in 0..L {
            (h[l], ih[l]) = (self.mesh.h(e0 + l), self.mesh.inv_h(e0 + l));
            let d = element_dofs(e0 + l);
            let mut u = [0.0; 8];
            for k in 0..8 {
                u[k] = q0[d[k]] + dq[d[k]];
            }
            let u = unit_scaled(&u, ih[l]);
            for k in 0..8 {
                v[k][l] = u[k];
            }
        }
        let mut fe = [[0.0; L]; 8];
        let mut dterm = [[0.0; L]; 3];
        for (gp, &(xi, wt)) in GAUSS.iter().enumerate() {
            let (r1, r2) = shape_derivatives_inv(xi, 1.0);
            let mut g = [[0.0; L]; 4];
            for k in 0..4 {
                for l in 0..L {
                    g[0][l] += r1[k] * v[k][l];
                    g[1][l] += r1[k] * v[4 + k][l];
                    g[2][l] += r2[k] * v[k][l];
                    g[3][l] += r2[k] * v[4 + k][l];
                }
            }
            let (mut am1, mut b, mut sa, mut eps, mut kap) =
                ([0.0; L], [0.0; L], [0.0; L], [0.0; L], [0.0; L]);
            for l in 0..L {
                g[2][l] *= ih[l];
                g[3][l] *= ih[l];
                let (p, s, pp, ss) = (g[0][l], g[1][l], g[2][l], g[3][l]);
                // As `invariants_of`.
                am1[l] = 2.0 * p + p * p + s * s;
                b[l] = (1.0 + p) * ss - s * pp;
                sa[l] = (1.0 + am1[l]).sqrt();
                eps[l] = am1[l] / (sa[l] + 1.0);
                kap[l] = b[l] / (1.0 + am1[l]);
            }
            let mut i0 = [Invariants::default(); L];
            for l in 0..L {
                let at = 3 * (e0 + l) + gp;
                i0[l] = inv0[at];
                inv1[at] = Invariants {
                    am1: am1[l],
                    b: b[l],
                    eps: eps[l],
                    kap: kap[l],
                    sa: sa[l],
                    g: [g[0][l], g[1][l], g[2][l], g[3][l]],
                };
            }
            let (mut au, mut bu, mut aw, mut bw) = ([0.0; L], [0.0; L], [0.0; L], [0.0; L]);
            for l in 0..L {
                let o = &i0[l];
                let (de, dk) = (eps[l] - o.eps, kap[l] - o.kap);
                let n = self.ea * (0.5 * (o.eps + eps[l]) + rates[0] * de);
                let m = self.ei * (0.5 * (o.kap + kap[l]) + rates[1] * dk);
                let (a0, a1) = (1.0 + o.am1, 1.0 + am1[l]);
                let ce = n / (o.sa + sa[l]);
                let inv = 1.0 / (a0 * a1);
                let cb = m * 0.5 * (a0 + a1) * inv;
                let ca = ce - m * 0.5 * (o.b + b[l]) * inv;
                let s = wt * h[l];
                // ca grad a + cb grad b at the midpoint (see `gradients`), as A d1 + B d2 on
                // each component.
                let p = 0.5 * (o.g[0] + g[0][l]);
                let sw = 0.5 * (o.g[1] + g[1][l]);
                let pp = 0.5 * (o.g[2] + g[2][l]);
                let ss = 0.5 * (o.g[3] + g[3][l]);
                au[l] = s * (2.0 * ca * (1.0 + p) + cb * ss);
                bu[l] = -s * cb * sw * ih[l];
                aw[l] = s * (2.0 * ca * sw - cb * pp);
                bw[l] = s * cb * (1.0 + p) * ih[l];
                dterm[gp][l] = s * (self.ea * rates[0] * de * de + self.ei * rates[1] * dk * dk);
            }
            for k in 0..4 {
                for l in 0..L {
                    fe[k][l] += au[l] * r1[k] + bu[l] * r2[k];
                    fe[4 + k][l] += aw[l] * r1[k] + bw[l] * r2[k];
                }
            }
        }
        for l in 0..L {
            let d = element_dofs(e0 + l);
            for k in 0..8 {
                f[d[k]] += if k % 2 == 0 {
                    fe[k][l] * ih[l]
                } else {
                    fe[k][l]
                };
            }
            for t in &dterm {
                *diss += t[l];
            }
        }
    }

    /// Adds, through `add(i, j, v)` (both triangles), the tangent
    /// `sum w h [ce EA deps deps^T + ck EI dkappa dkappa^T + cg (N d2eps + M d2kappa)]` at
    /// `q`, with `N = EA eps`, `M = EI kappa`: `ce = ck = cg = 1` is the exact stiffness of
    /// `W`; Newton's method on the discrete force uses `(1/2 + eta_a/dt, 1/2 + eta/dt, 1/2)`.
    pub fn tangent(&self, q: &[f64], c: [f64; 3], add: &mut dyn FnMut(usize, usize, f64)) {
        let [ce, ck, cg] = c;
        for e in 0..self.mesh.elements {
            let (h, ue) = (self.mesh.h(e), Self::gather(q, e));
            let d = element_dofs(e);
            let mut ke = [[0.0; 8]; 8];
            for &(xi, wt) in GAUSS.iter() {
                let (d1, d2) = shape_derivatives(xi, h);
                if self.linear {
                    let s = wt * h;
                    for i in 0..4 {
                        for j in 0..4 {
                            ke[i][j] += s * ce * self.ea * d1[i] * d1[j];
                            ke[4 + i][4 + j] += s * ck * self.ei * d2[i] * d2[j];
                        }
                    }
                    continue;
                }
                let g = derivatives(&d1, &d2, &ue);
                let inv = invariants_of(g);
                let (ga, gb) = gradients(&d1, &d2, g);
                let (a, b) = (inv.a(), inv.b);
                let sa = a.sqrt();
                let (n, m) = (self.ea * inv.eps, self.ei * inv.kap);
                let s = wt * h;
                let mut geps = [0.0; 8];
                let mut gkap = [0.0; 8];
                for k in 0..8 {
                    geps[k] = ga[k] / (2.0 * sa);
                    gkap[k] = gb[k] / a - b * ga[k] / (a * a);
                }
                for i in 0..8 {
                    for j in 0..8 {
                        // The constant Hessians of a and b: 2 N'N'^T on each component, and
                        // N'_k N''_l - N''_k N'_l between u_k and w_l.
                        let (ci, cj) = (i / 4, j / 4);
                        let (ki, kj) = (i % 4, j % 4);
                        let haa = if ci == cj { 2.0 * d1[ki] * d1[kj] } else { 0.0 };
                        let hbb = match (ci, cj) {
                            (0, 1) => d1[ki] * d2[kj] - d2[ki] * d1[kj],
                            (1, 0) => d2[ki] * d1[kj] - d1[ki] * d2[kj],
                            _ => 0.0,
                        };
                        let d2eps = haa / (2.0 * sa) - ga[i] * ga[j] / (4.0 * a * sa);
                        let d2kap =
                            hbb / a - (gb[i] * ga[j] + ga[i] * gb[j]) / (a * a) - b * haa / (a * a)
                                + 2.0 * b * ga[i] * ga[j] / (a * a * a);
                        ke[i][j] += s
                            * (ce * self.ea * geps[i] * geps[j]
                                + ck * self.ei * gkap[i] * gkap[j]
                                + cg * (n * d2eps + m * d2kap));
                    }
                }
            }
            for i in 0..8 {
                for j in 0..8 {
                    add(d[i], d[j], ke[i][j]);
                }
            }
        }
    }

    /// Adds the continuous internal force at `q` with the displacement rates `qd` to `f`
    /// (the gradient of `W` plus the Kelvin-Voigt force with times `eta = (eta_a, eta)`).
    /// Returns the dissipation rate.
    pub fn force(&self, q: &[f64], qd: &[f64], eta: [f64; 2], f: &mut [f64]) -> f64 {
        let mut diss = 0.0;
        for e in 0..self.mesh.elements {
            let (h, ue, ve) = (self.mesh.h(e), Self::gather(q, e), Self::gather(qd, e));
            let d = element_dofs(e);
            let mut fe = [0.0; 8];
            for &(xi, wt) in GAUSS.iter() {
                let (d1, d2) = shape_derivatives(xi, h);
                let g = derivatives(&d1, &d2, &ue);
                let inv = self.invariants_at(g);
                let mut geps = [0.0; 8];
                let mut gkap = [0.0; 8];
                if self.linear {
                    geps[..4].copy_from_slice(&d1);
                    gkap[4..].copy_from_slice(&d2);
                } else {
                    let (ga, gb) = gradients(&d1, &d2, g);
                    let (a, b) = (inv.a(), inv.b);
                    let sa = a.sqrt();
                    for k in 0..8 {
                        geps[k] = ga[k] / (2.0 * sa);
                        gkap[k] = gb[k] / a - b * ga[k] / (a * a);
                    }
                }
                let (mut edot, mut kdot) = (0.0, 0.0);
                for k in 0..8 {
                    edot += geps[k] * ve[k];
                    kdot += gkap[k] * ve[k];
                }
                let (eps, kap) = self.strains(inv);
                let n = self.ea * (eps + eta[0] * edot);
                let m = self.ei * (kap + eta[1] * kdot);
                let s = wt * h;
                for k in 0..8 {
                    fe[k] += s * (n * geps[k] + m * gkap[k]);
                }
                diss += s * (self.ea * eta[0] * edot * edot + self.ei * eta[1] * kdot * kdot);
            }
            for k in 0..8 {
                f[d[k]] += fe[k];
            }
        }
        diss
    }

    /// The global DOFs and Hermite values that evaluate `u(x)` (the first four) and `w(x)`.
    pub fn point_interpolation(&self, x: f64) -> ([usize; 4], [usize; 4], [f64; 4]) {
        let (e, xi) = self.mesh.locate(x);
        let d = element_dofs(e);
        (
            [d[0], d[1], d[2], d[3]],
            [d[4], d[5], d[6], d[7]],
            hermite::shape(xi, self.mesh.h(e)),
        )
    }
}

#[cfg(test)]
mod tests;
