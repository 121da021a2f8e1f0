//! The element-level kernels that the portable passes of [`super`] and their four-lane
//! copies in [`super::x4`] share, so that both round alike.

/// An element's curvature by its mean and half-difference, `m = (k_a + k_b)/2` and
/// `u = (k_b - k_a)/2`, from the reciprocal length: `m = (w'_b - w'_a)/h` and
/// `u = 3 (w'_a + w'_b - 2 chord)/h`. The same cancellation as [`super::element_curvatures`]
/// (for a smooth field, `u` is a difference of slopes), in 8 operations instead of 14;
/// the energy and the force below also cost fewer from `(m, u)` than from the end values.
#[inline(always)]
pub(super) fn curvature_mu(ih: f64, d: &[f64; 4]) -> (f64, f64) {
    let chord = (d[2] - d[0]) * ih;
    ((d[3] - d[1]) * ih, (d[1] + d[3] - 2.0 * chord) * (3.0 * ih))
}

// w'' is linear in the element, `k_a = m - u`, `k_b = m + u`, so
// `int_0^h w''^2 = h (k_a^2 + k_a k_b + k_b^2) / 3 = h m^2 + h u^2 / 3`: the two sums
// accumulate apart, and `energy_of` combines them.
#[inline(always)]
pub(super) fn add_energy(s: &mut [f64; 2], h: f64, m: f64, u: f64) {
    s[0] += h * m * m;
    s[1] += h * u * u;
}

#[inline(always)]
pub(super) fn energy_of(ei: f64, s: [f64; 2]) -> f64 {
    0.5 * ei * (s[0] + s[1] / 3.0)
}

// `840 / (rho_a h) d^T M_e d` for the element DOFs `d`. The consistent mass is symmetric
// under the element's reflection, so in the symmetric and antisymmetric parts
// `S = (w_a + w_b, h (w'_a - w'_b))` and `A = (w_a - w_b, h (w'_a + w'_b))` its form splits
// into two 2 x 2 ones: `7 (30 S0^2 + 10 S0 S1 + S1^2) + (102 A0^2 + 18 A0 A1 + A1^2)`.
#[inline(always)]
pub(super) fn mass_form(h: f64, d: &[f64; 4]) -> f64 {
    let (s0, s1) = (d[0] + d[2], h * (d[1] - d[3]));
    let (a0, a1) = (d[0] - d[2], h * (d[1] + d[3]));
    7.0 * (s0 * (30.0 * s0 + 10.0 * s1) + s1 * s1) + (a0 * (102.0 * a0 + 18.0 * a1) + a1 * a1)
}

// The Newmark predictions `[u~, v~]` of one node's 2 DOFs, rounded as
// `NewmarkParams::predict` rounds them (see `predict_and_force_set_free`).
#[inline(always)]
pub(super) fn predict_node(pred: [f64; 3], u: &[f64], v: &[f64], a: &[f64]) -> [[f64; 2]; 2] {
    let p = |k: usize| {
        (
            u[k] + pred[0] * v[k] + pred[1] * a[k],
            v[k] + pred[2] * a[k],
        )
    };
    let (p0, p1) = (p(0), p(1));
    [[p0.0, p1.0], [p0.1, p1.1]]
}

// `q + c qd` at one node's 2 DOFs: the Kelvin-Voigt (and Rayleigh) damped displacement.
#[inline(always)]
pub(super) fn damped_node(q: &[f64], v: &[f64], c: f64) -> [f64; 2] {
    let (q, v): (&[f64; 2], &[f64; 2]) = (
        q.try_into().expect("2 node DOFs"),
        v.try_into().expect("2 node DOFs"),
    );
    [q[0] + c * v[0], q[1] + c * v[1]]
}

// The element bending force of `element_bending_force`, times `scale`, from the curvature's
// `(m, u)` (see `curvature_mu`), with `se = scale EI` and `s2 = 2 se / h`:
// `se [(k_b - k_a)/h, -k_a, -(k_b - k_a)/h, k_b] = [s2 u, se (u - m), -s2 u, se (m + u)]`.
#[inline(always)]
pub(super) fn element_force_mu(se: f64, s2: f64, m: f64, u: f64) -> [f64; 4] {
    let shear = s2 * u;
    [shear, se * (u - m), -shear, se * (m + u)]
}
