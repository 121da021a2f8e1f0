//! The polish of a decay-rate design: a local solve on the active set.
//!
//! The decay rate `alpha(p) = -max Re s` is not differentiable where the rightmost poles
//! share their real part, and that is where its maxima sit: `m` real poles coalesced at
//! `s0` plus `P` pairs at `s0 +- i w_k`, with `m + P = n + 1` for `n` free gains. There
//! `alpha` falls like `|gain error|^(1/m)` (a triple root: the cube root), so a direct
//! search stalls below the optimum. The polish solves the coalescence conditions for the
//! gains instead:
//!
//! ```text
//! Phi^(j)(s0) = 0   (j < m),       Phi(s0 + i w_k) = 0   (k <= P),
//! ```
//!
//! by Newton's method in `(s0, p, w)`, where `Phi` is the closed loop's characteristic
//! function with the plant entering only through `Z(s) = T / theta`, the root torque per unit
//! hub angle with the hub's angle prescribed (the FE model's consistent reaction, which no
//! law changes). With the law's transfers `K_x(s) = d_x + c^T (s - A)^-1 b_x` and the hub
//! equation `I_r s^2 theta = tau - T`:
//!
//! ```text
//! Phi(s) = I_r s^2 + Z(s) - K_theta(s) - s K_rate(s) - K_T(s) Z(s).
//! ```
//!
//! For Eq. 71 that is `(a I_r s^2 + c + k s + b Z(s)) / a`. `Z`'s Taylor coefficients come
//! exactly from one band LU of `s0^2 M + s0 C + K` (the beam block) and a recursion, so
//! `Phi^(j)` has no finite-difference error; only the gains' derivatives are differenced.
//! A solution counts only once the counting certificate ([`super::certify`]) finds no pole
//! right of it.

use crate::analysis::pencil::FeMatrices;
use crate::control::LinearLaw;
use crate::plant::Plant;
use nalgebra::{Complex, DMatrix, DVector};
use slewlab_solvers::gband::PivotedBordered;
use slewlab_solvers::SolverError;

type C64 = Complex<f64>;

/// `Z(s) = T / theta` of a plant (see the module docs), by Taylor series.
#[derive(Debug, Clone)]
pub struct RootTorque {
    fe: FeMatrices,
}

/// `y = A x` for sparse entries.
fn mul(t: &[(usize, usize, f64)], x: &[C64], y: &mut [C64]) {
    for &(i, j, v) in t {
        y[i] += x[j] * v;
    }
}

impl RootTorque {
    pub fn new(plant: &Plant) -> Self {
        Self {
            fe: FeMatrices::new(plant),
        }
    }

    /// The first `order + 1` Taylor coefficients of `Z` at `s0`.
    pub fn taylor(&self, s0: C64, order: usize) -> Result<Vec<C64>, SolverError> {
        let fe = &self.fe;
        let n = fe.n();
        let zero = C64::new(0.0, 0.0);
        // D(s0 + h) = D0 + h D1 + h^2 M, with D0 = s0^2 M + s0 C + K and D1 = 2 s0 M + C,
        // as entries over X = (theta, q).
        let combine = |fm: C64, fc: C64, fk: C64| -> Vec<(usize, usize, C64)> {
            let scaled = |t: &[(usize, usize, f64)], f: C64| {
                t.iter()
                    .map(move |&(i, j, v)| (i, j, f * v))
                    .collect::<Vec<_>>()
            };
            let mut e = scaled(&fe.m, fm);
            e.extend(scaled(&fe.c, fc));
            if fk != zero {
                e.extend(scaled(&fe.k, fk));
            }
            e
        };
        let one = C64::new(1.0, 0.0);
        let d0 = combine(s0 * s0, s0, one);
        let d1 = combine(s0 * 2.0, one, zero);
        let beam: Vec<(usize, usize, C64)> = d0
            .iter()
            .filter(|e| e.0 > 0 && e.1 > 0)
            .map(|&(i, j, v)| (i - 1, j - 1, v))
            .collect();
        let order_b: Vec<usize> = (0..n - 1).collect();
        let mut lu = PivotedBordered::from_triplets(n - 1, &beam, &order_b, &[])?;
        let cmul = |t: &[(usize, usize, C64)], x: &[C64], y: &mut [C64]| {
            for &(i, j, v) in t {
                y[i] += x[j] * v;
            }
        };
        // u_k = (theta_k, q_k) with theta = 1: theta_0 = 1, theta_k = 0 after. Row by row,
        // D0 u_k + D1 u_{k-1} + M u_{k-2} = 0 on the beam and Z_k + (I_r s^2)_k in the hub's.
        let mut u: Vec<Vec<C64>> = Vec::with_capacity(order + 1);
        let mut z = Vec::with_capacity(order + 1);
        for k in 0..=order {
            // r = D0 (theta_k e0) + D1 u_{k-1} + M u_{k-2}: every term but D0 q_k.
            let mut r = vec![zero; n];
            if k == 0 {
                for &(i, j, v) in &d0 {
                    if j == 0 {
                        r[i] += v;
                    }
                }
            }
            if k >= 1 {
                cmul(&d1, &u[k - 1], &mut r);
            }
            if k >= 2 {
                mul(&fe.m, &u[k - 2], &mut r);
            }
            let mut uk = vec![zero; n];
            uk[1..].iter_mut().zip(&r[1..]).for_each(|(q, x)| *q = -*x);
            lu.solve_in_place(&mut uk[1..]);
            let hub: C64 = d0
                .iter()
                .filter(|e| e.0 == 0 && e.1 > 0)
                .map(|&(_, j, v)| v * uk[j])
                .sum();
            let s2 = match k {
                0 => s0 * s0,
                1 => s0 * 2.0,
                2 => one,
                _ => zero,
            };
            z.push(r[0] + hub - s2 * fe.ir);
            uk[0] = if k == 0 { one } else { zero };
            u.push(uk);
        }
        Ok(z)
    }

    /// The beam block's dimension (the clamped beam's undamped modes).
    pub fn beam_dofs(&self) -> usize {
        self.fe.n() - 1
    }

    /// The clamped beam's undamped modes with `omega^2 < sigma`, by inertia.
    pub fn modes_below(&self, sigma: f64) -> Result<usize, SolverError> {
        let mut a = slewlab_solvers::band::SymBand::zeros(self.fe.n() - 1, 3);
        for (t, f) in [(&self.fe.k, 1.0), (&self.fe.m, -sigma)] {
            for &(i, j, v) in t.iter() {
                if i > 0 && j >= i {
                    a.add(i - 1, j - 1, f * v);
                }
            }
        }
        a.negative_count()
    }

    /// The hub's inertia `I_r`.
    pub fn ir(&self) -> f64 {
        self.fe.ir
    }
}

/// The Taylor coefficients of `d + c^T (s - A)^-1 b` at `s0`, up to `order`.
pub(crate) fn law_taylor(law: &LinearLaw, d: f64, b: &[f64], s0: C64, order: usize) -> Vec<C64> {
    let ns = law.n_states();
    let mut out = vec![C64::new(0.0, 0.0); order + 1];
    out[0] = C64::new(d, 0.0);
    if ns == 0 {
        return out;
    }
    let a = DMatrix::from_fn(ns, ns, |i, j| {
        let v = C64::new(-law.a[i * ns + j], 0.0);
        if i == j {
            v + s0
        } else {
            v
        }
    });
    let lu = a.lu();
    let c = DVector::from_fn(ns, |i, _| C64::new(law.c[i], 0.0));
    // (s0 + h - A)^-1 = sum_k (-h)^k R^(k+1), R = (s0 - A)^-1.
    let mut x = DVector::from_fn(ns, |i, _| C64::new(b[i], 0.0));
    for (k, o) in out.iter_mut().enumerate() {
        x = lu
            .solve(&x)
            .unwrap_or_else(|| DVector::from_element(ns, C64::new(f64::NAN, 0.0)));
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        *o += c.dot(&x) * sign;
    }
    out
}

/// Truncated product of two series.
fn series_mul(a: &[C64], b: &[C64]) -> Vec<C64> {
    (0..a.len())
        .map(|k| (0..=k).map(|j| a[j] * b[k - j]).sum())
        .collect()
}

/// The Taylor coefficients of `Phi` at `s0` up to `order` (see the module docs).
pub fn phi_taylor(law: &LinearLaw, z: &[C64], ir: f64, s0: C64) -> Vec<C64> {
    let order = z.len() - 1;
    let kt = law_taylor(law, law.d_theta, &law.b_theta, s0, order);
    let kr = law_taylor(law, law.d_rate, &law.b_rate, s0, order);
    let kz = law_taylor(law, law.d_t, &law.b_t, s0, order);
    let kzz = series_mul(&kz, z);
    (0..=order)
        .map(|k| {
            let s2 = match k {
                0 => s0 * s0,
                1 => s0 * 2.0,
                2 => C64::new(1.0, 0.0),
                _ => C64::new(0.0, 0.0),
            };
            // s K_rate(s) = (s0 + h) K_rate(h).
            let skr = kr[k] * s0 + if k > 0 { kr[k - 1] } else { C64::new(0.0, 0.0) };
            s2 * ir + z[k] - kt[k] - skr - kzz[k]
        })
        .collect()
}

/// The shape of an active set: `real` coalesced real poles and `pairs` pairs with one real
/// part, the gains `fixed` at their bounds (index, value) left out of the solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Structure {
    pub real: usize,
    pub pairs: usize,
    pub fixed: Vec<(usize, f64)>,
}

impl Structure {
    pub fn describe(&self, names: &[String]) -> String {
        let mut parts = Vec::new();
        match self.real {
            0 => {}
            1 => parts.push("a real pole".to_string()),
            2 => parts.push("a double real pole".to_string()),
            3 => parts.push("a triple real pole".to_string()),
            m => parts.push(format!("a real pole of multiplicity {m}")),
        }
        match self.pairs {
            0 => {}
            1 => parts.push("a pair".to_string()),
            p => parts.push(format!("{p} pairs")),
        }
        let mut s = format!("{} at one real part", parts.join(" and "));
        for (i, v) in &self.fixed {
            s.push_str(&format!(", {} at its bound {v}", names[*i]));
        }
        s
    }
}

/// A solution of the coalescence conditions.
#[derive(Debug, Clone)]
pub struct Coalescence {
    pub params: Vec<f64>,
    /// The common real part.
    pub s0: f64,
    /// The pairs' imaginary parts.
    pub omegas: Vec<f64>,
    pub structure: Structure,
    /// The largest residual of the conditions at the solution, relative to `Phi`'s scale.
    pub residual: f64,
    /// Newton's last relative step in the unknowns: the precision the polish reached.
    pub step: f64,
}

/// The conditions' residuals at unknowns `(s0, free gains, omegas)`.
fn residuals(
    rt: &RootTorque,
    law_of: &dyn Fn(&[f64]) -> Option<LinearLaw>,
    st: &Structure,
    free: &[usize],
    base: &[f64],
    u: &[f64],
) -> Option<(Vec<f64>, f64)> {
    let mut p = base.to_vec();
    for (k, &i) in free.iter().enumerate() {
        p[i] = u[1 + k];
    }
    for &(i, v) in &st.fixed {
        p[i] = v;
    }
    let law = law_of(&p)?;
    let s0 = u[0];
    let mut r = Vec::with_capacity(st.real + 2 * st.pairs);
    let mut scale: f64 = 1.0;
    if st.real > 0 {
        let z = rt.taylor(C64::new(s0, 0.0), st.real).ok()?;
        let phi = phi_taylor(&law, &z, rt.ir(), C64::new(s0, 0.0));
        scale = scale.max(phi.iter().map(|x| x.norm()).fold(0.0, f64::max));
        r.extend(phi[..st.real].iter().map(|x| x.re));
    }
    for k in 0..st.pairs {
        let s = C64::new(s0, u[1 + free.len() + k]);
        let z = rt.taylor(s, 1).ok()?;
        let phi = phi_taylor(&law, &z, rt.ir(), s);
        // Phi's scale near the pair: its slope times the distance to the origin.
        scale = scale.max(phi[1].norm() * s.norm());
        r.push(phi[0].re);
        r.push(phi[0].im);
    }
    Some((r, scale))
}

/// Newton's method on the conditions of `st` from `(s0, p0, omegas)`; `None` when it does
/// not converge.
pub fn solve(
    rt: &RootTorque,
    law_of: &dyn Fn(&[f64]) -> Option<LinearLaw>,
    st: &Structure,
    p0: &[f64],
    s0: f64,
    omegas: &[f64],
) -> Option<Coalescence> {
    let free: Vec<usize> = (0..p0.len())
        .filter(|i| !st.fixed.iter().any(|f| f.0 == *i))
        .collect();
    let nu = 1 + free.len() + st.pairs;
    if st.real + 2 * st.pairs != nu || omegas.len() != st.pairs {
        return None;
    }
    let mut u: Vec<f64> = std::iter::once(s0)
        .chain(free.iter().map(|&i| p0[i]))
        .chain(omegas.iter().copied())
        .collect();
    let (mut r, mut scale) = residuals(rt, law_of, st, &free, p0, &u)?;
    let norm = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut step = f64::INFINITY;
    for _ in 0..40 {
        // The Jacobian by central differences (the gains enter through the law only).
        let mut j = DMatrix::zeros(nu, nu);
        for c in 0..nu {
            let h = 1e-6 * u[c].abs().max(1e-3);
            let (mut up, mut dn) = (u.clone(), u.clone());
            up[c] += h;
            dn[c] -= h;
            let (rp, _) = residuals(rt, law_of, st, &free, p0, &up)?;
            let (rm, _) = residuals(rt, law_of, st, &free, p0, &dn)?;
            for i in 0..nu {
                j[(i, c)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let du = j.lu().solve(&DVector::from_column_slice(&r))?;
        // Backtracking on the residual's norm. When no step lowers it, the residual sits
        // at the round-off of Phi (about 1e-10 of its scale at N = 64), and the last step
        // taken is the precision reached.
        let n0 = norm(&r);
        let mut t = 1.0;
        let mut moved = false;
        while t >= 1e-3 {
            let trial: Vec<f64> = u.iter().zip(du.iter()).map(|(a, d)| a - t * d).collect();
            if let Some((rt_, sc)) = residuals(rt, law_of, st, &free, p0, &trial) {
                if norm(&rt_) < n0 {
                    step = du
                        .iter()
                        .zip(&trial)
                        .map(|(d, x)| (t * d).abs() / x.abs().max(1e-3))
                        .fold(0.0, f64::max);
                    (u, r, scale) = (trial, rt_, sc);
                    moved = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !moved {
            step = du
                .iter()
                .zip(&u)
                .map(|(d, x)| d.abs() / x.abs().max(1e-3))
                .fold(0.0, f64::max);
            break;
        }
        if step < 1e-14 {
            break;
        }
    }
    let residual = r.iter().map(|x| x.abs()).fold(0.0, f64::max) / scale;
    if !(step < 1e-7) || !(residual < 1e-8) {
        return None;
    }
    let mut params = p0.to_vec();
    for (k, &i) in free.iter().enumerate() {
        params[i] = u[1 + k];
    }
    for &(i, v) in &st.fixed {
        params[i] = v;
    }
    Some(Coalescence {
        params,
        s0: u[0],
        omegas: u[1 + free.len()..].to_vec(),
        structure: st.clone(),
        residual,
        step,
    })
}

/// The candidate active sets and starting points near a design `p` whose rightmost poles
/// are `poles` (by decreasing real part): every split of `n + 1` conditions into a real
/// multiplicity and pairs, the pairs taken from the four rightmost, with no gain or one
/// gain at a bound.
pub fn candidates(
    p: &[f64],
    bounds: &[(f64, f64)],
    poles: &[C64],
) -> Vec<(Structure, f64, Vec<f64>)> {
    let s0 = poles.first().map_or(f64::NAN, |z| z.re);
    let pairs: Vec<f64> = poles
        .iter()
        .filter(|z| z.im > 1e-9 * z.norm())
        .map(|z| z.im)
        .take(4)
        .collect();
    let mut fixes: Vec<Vec<(usize, f64)>> = vec![Vec::new()];
    for (i, &(lo, hi)) in bounds.iter().enumerate() {
        fixes.push(vec![(i, lo)]);
        fixes.push(vec![(i, hi)]);
    }
    let mut out = Vec::new();
    for fixed in fixes {
        let nf = p.len() - fixed.len();
        for np in 0..=nf + 1 {
            let real = nf + 1 - np;
            for combo in combinations(pairs.len(), np) {
                let w: Vec<f64> = combo.iter().map(|&i| pairs[i]).collect();
                out.push((
                    Structure {
                        real,
                        pairs: np,
                        fixed: fixed.clone(),
                    },
                    s0,
                    w,
                ));
            }
        }
    }
    out
}

/// The `k`-subsets of `0..n`, in order.
fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return vec![Vec::new()];
    }
    if k > n {
        return Vec::new();
    }
    let mut out = Vec::new();
    for first in 0..n {
        for rest in combinations(n - first - 1, k - 1) {
            let mut v = vec![first];
            v.extend(rest.iter().map(|r| r + first + 1));
            out.push(v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets() {
        assert_eq!(combinations(4, 2).len(), 6);
        assert_eq!(combinations(3, 0), vec![Vec::<usize>::new()]);
        assert_eq!(combinations(2, 3).len(), 0);
        assert_eq!(combinations(3, 2), vec![vec![0, 1], vec![0, 2], vec![1, 2]]);
    }
}
