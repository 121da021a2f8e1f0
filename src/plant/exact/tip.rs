//! A rigid body at a geometrically exact beam's tip (issue 28): its mass `m` at the offset
//! `e` beyond the tip along the tip's tangent, and its rotary inertia `J` about its centre.
//!
//! The body's orientation is a unit *director* `d` along the tip's tangent, kept as a
//! pseudo-node of four DOFs after the beam's last node, `(held, d_x - 1, held, d_y)` with
//! the undeformed `X = (0, 1, 0, 0)`: a planar vector like a node's slope, so the quarter
//! turn, the rigid velocity `thetadot J X` and the absolute velocity `V = q_t + thetadot J r`
//! carry over node by node. The body's centre is `p = r_L + e d`, and since `|d| = 1` the
//! velocity `V_d` of `d` has `|V_d| = omega`, the body's absolute angular rate. Its kinetic
//! energy is then
//!
//! ```text
//! 1/2 m |V_L + e V_d|^2 + 1/2 J |V_d|^2
//!   = 1/2 [V_L; V_d]^T [[m, m e], [m e, m e^2 + J]] [V_L; V_d]
//! ```
//!
//! a *constant* mass, times the identity in (x, y), so it commutes with the quarter turn:
//! the energy-consistent step and its identity carry over unchanged, and the angular
//! momentum `(J r)^T M V` gains `m p x V_p + J omega`. Two constraints tie `d` to the tip:
//!
//! ```text
//! g_1 = |d|^2 - 1 = 0,     g_2 = d x r'_L = 0
//! ```
//!
//! both quadratic and invariant under rotation. So `g(q1) - g(q0) = G(q_m) (q1 - q0)`
//! exactly, and the constraint force `G(q_m)^T lambda` of the midpoint step does no work over
//! a step (`lambda . (g(q1) - g(q0)) = 0`) nor in the rigid rotation (`G(q) J r = 0`): the
//! discrete Lyapunov identity keeps holding to the Newton tolerance. The multipliers are
//! unknowns of the border; `g_2 = 0` with `d . r'_L > 0` (kept by continuity) makes `d` the
//! unit tangent, so the body turns with the tip's slope. The linear model's tip body
//! (`tip_inertia`, `tip_offset` there) is this one's linearization.

use crate::plant::params::PlantParams;

/// One beam's tip body: where its DOFs are and its mass's two further entries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipBody {
    /// Which beam (0-based).
    pub beam: usize,
    /// The beam's last node's first DOF (`u_L`; `u'_L`, `w_L`, `w'_L` follow).
    pub tip: usize,
    /// The pseudo-node's first DOF: `(held, d_x - 1, held, d_y)`.
    pub at: usize,
    /// `m e`, the coupling of the tip's velocity and the director's.
    pub me: f64,
    /// `m e^2 + J`, the director's own.
    pub jd: f64,
}

impl TipBody {
    /// The body of `p` (`tip_mass`, `tip_offset`, `tip_inertia`) at the tip node `tip`, its
    /// pseudo-node at `at`; `None` for a point mass (no rotary inertia, and no offset or no
    /// mass), which the beam's tip node carries alone.
    pub fn of(beam: usize, p: &PlantParams, tip: usize, at: usize) -> Option<Self> {
        // A massless offset carries nothing: the director would have no inertia.
        let body = p.tip_inertia != 0.0 || (p.tip_offset != 0.0 && p.tip_mass != 0.0);
        body.then_some(Self {
            beam,
            tip,
            at,
            me: p.tip_mass * p.tip_offset,
            jd: p.tip_mass * p.tip_offset * p.tip_offset + p.tip_inertia,
        })
    }

    /// The constraints' DOFs, in the order of [`TipBody::gradients`]: `u'_L`, `w'_L`, `d_x`,
    /// `d_y`.
    pub fn dofs(&self) -> [usize; 4] {
        [self.tip + 1, self.tip + 3, self.at + 1, self.at + 3]
    }

    /// `(r'_L, d)` of the displacements `q` (the undeformed ones are `(1, 0)` both).
    fn vectors(&self, q: &[f64]) -> ([f64; 2], [f64; 2]) {
        (
            [1.0 + q[self.tip + 1], q[self.tip + 3]],
            [1.0 + q[self.at + 1], q[self.at + 3]],
        )
    }

    /// `(g_1, g_2)` at `q`; `g_1` from the displacement, without the cancellation of
    /// `|d|^2 - 1`.
    pub fn constraints(&self, q: &[f64]) -> [f64; 2] {
        let (rp, d) = self.vectors(q);
        let (dx, dy) = (q[self.at + 1], q[self.at + 3]);
        [dx * (2.0 + dx) + dy * dy, d[0] * rp[1] - d[1] * rp[0]]
    }

    /// The gradients of `g_1` and `g_2` at `q` on [`TipBody::dofs`].
    pub fn gradients(&self, q: &[f64]) -> [[f64; 4]; 2] {
        let (rp, d) = self.vectors(q);
        [
            [0.0, 0.0, 2.0 * d[0], 2.0 * d[1]],
            [-d[1], d[0], rp[1], -rp[0]],
        ]
    }

    /// `sum_c lambda_c H_c` as entries `(dof, dof, value)`, both triangles: the constant
    /// Hessians of the quadratic constraints.
    pub fn hessian_entries(&self, lambda: [f64; 2], f: &mut dyn FnMut(usize, usize, f64)) {
        let [up, wp, dx, dy] = self.dofs();
        f(dx, dx, 2.0 * lambda[0]);
        f(dy, dy, 2.0 * lambda[0]);
        for (i, j, v) in [(wp, dx, lambda[1]), (up, dy, -lambda[1])] {
            f(i, j, v);
            f(j, i, v);
        }
    }

    /// `qt^T H_c qt` of constraint `c`: its second derivative along `qt` that its gradient
    /// leaves out (`g_c'' = G_c q_tt + qt^T H_c qt`).
    pub fn curvature(&self, c: usize, qt: &[f64]) -> f64 {
        let [up, wp, dx, dy] = self.dofs();
        match c {
            0 => 2.0 * (qt[dx] * qt[dx] + qt[dy] * qt[dy]),
            _ => 2.0 * (qt[wp] * qt[dx] - qt[up] * qt[dy]),
        }
    }

    /// The mass's entries beyond the point mass on the tip node, both triangles.
    pub fn mass_entries(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        let (u, w, dx, dy) = (self.tip, self.tip + 2, self.at + 1, self.at + 3);
        for (i, j) in [(u, dx), (w, dy)] {
            f(i, j, self.me);
            f(j, i, self.me);
        }
        f(dx, dx, self.jd);
        f(dy, dy, self.jd);
    }

    /// `y += M_body x` for those entries.
    #[inline]
    pub fn mass_mul_add(&self, x: &[f64], y: &mut [f64]) {
        let (u, w, dx, dy) = (self.tip, self.tip + 2, self.at + 1, self.at + 3);
        y[u] += self.me * x[dx];
        y[w] += self.me * x[dy];
        y[dx] += self.me * x[u] + self.jd * x[dx];
        y[dy] += self.me * x[w] + self.jd * x[dy];
    }

    /// `1/2 v^T M_body v` of those entries.
    pub fn kinetic(&self, v: &[f64]) -> f64 {
        let (u, w, dx, dy) = (self.tip, self.tip + 2, self.at + 1, self.at + 3);
        self.me * (v[u] * v[dx] + v[w] * v[dy]) + 0.5 * self.jd * (v[dx] * v[dx] + v[dy] * v[dy])
    }
}
