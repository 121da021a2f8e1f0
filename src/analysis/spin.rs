//! The beam's vibrations about its steady spin (`slewlab modes --spin OMEGA`), for the
//! models with centrifugal effects ([`crate::plant::ExactPlant`]); with several beams, every
//! beam's about its own steady spin (on a pinned hub they do not interact at a fixed rate).
//!
//! With the hub rate held at `Omega`, the steady state is the relative equilibrium
//! `V = Omega J r`, where the beam equations reduce to the static
//!
//! ```text
//! f(q) - Omega^2 M (X + q) - F = 0        (on the free DOFs)
//! ```
//!
//! solved by Newton's method from the undeformed beam. About it, with `dq` the perturbation
//! in the hub frame, the linearized equations are gyroscopic:
//!
//! ```text
//! M dq'' + 2 Omega (M J) dq' + (K_T(q) - Omega^2 M) dq = 0
//! ```
//!
//! `K_T` is the exact tangent (with the prestress of the centrifugal tension) and `2 Omega
//! M J` is the Coriolis coupling of bending and stretch. The frequencies are the
//! `|Im lambda| / 2 pi` of the first-order form's eigenvalues; the Kelvin-Voigt damping is
//! left out. Dense: up to [`MAX_FREE`] free DOFs.

use super::AnalysisError;
use crate::plant::{turned_from, ExactPlant};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Largest number of free DOFs the dense eigenvalue solve takes (about 200 elements).
pub const MAX_FREE: usize = 800;

/// The steady spin and the vibrations about it.
#[derive(Debug, Clone, PartialEq)]
pub struct SpinModes {
    /// Hub rate (rad/s).
    pub omega: f64,
    /// Natural frequencies (Hz), ascending: in-plane bending and axial together.
    pub hz: Vec<f64>,
    /// Growth rates (1/s) of the modes the spin has made unstable, largest first.
    pub unstable: Vec<f64>,
    /// The steady state's tip stretch `u(L)` (m) and root tension (N).
    pub tip_axial: f64,
    pub root_tension: f64,
    /// Newton iterations of the static solve.
    pub iterations: usize,
}

// Full n x n dense matrices of the mass and of M J.
fn dense_mass(p: &ExactPlant) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = p.dofs();
    let (mut m, mut mj) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    p.mass_entries(&mut |r, c, v| {
        m[(r, c)] += v;
        let (j, s) = turned_from(c);
        mj[(r, j)] += s * v;
    });
    (m, mj)
}

// The full dense tangent of the strain energy at q.
fn dense_tangent(p: &ExactPlant, q: &[f64]) -> DMatrix<f64> {
    let n = p.dofs();
    let mut k = DMatrix::zeros(n, n);
    p.static_tangent(q, &mut |i, j, v| k[(i, j)] += v);
    k
}

fn restrict(a: &DMatrix<f64>, free: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(free.len(), free.len(), |i, j| a[(free[i], free[j])])
}

/// The steady spin at `omega` and the `count` lowest frequencies about it.
pub fn spinning_modes(
    p: &ExactPlant,
    omega: f64,
    count: usize,
) -> Result<SpinModes, AnalysisError> {
    if p.free_hub.is_some() {
        return Err(AnalysisError::Input(
            "`--spin` holds the hub's rate on a pinned hub: a free hub's steady spin is not \
             analysed yet (remove [hub] free)"
                .into(),
        ));
    }
    if let Some(t) = p.tips.first() {
        return Err(AnalysisError::Input(format!(
            "`--spin`: beam {}'s tip body (tip_inertia or tip_offset) rides on constrained DOFs \
             that the spinning analysis does not eliminate yet; run it with a point tip mass",
            t.beam + 1
        )));
    }
    let free = &p.free;
    let nf = free.len();
    if nf > MAX_FREE {
        return Err(AnalysisError::Input(format!(
            "`--spin` solves densely: the model has {nf} free DOFs, at most {MAX_FREE} \
             (reduce --elements)"
        )));
    }
    if !omega.is_finite() {
        return Err(AnalysisError::Input(format!(
            "`--spin` = {omega}: must be a finite rate (rad/s)"
        )));
    }
    let n = p.dofs();
    let w2 = omega * omega;
    // The static relative equilibrium, by Newton with the exact tangent.
    let mut q = vec![0.0; n];
    let mut iterations = 0;
    let residual = |q: &[f64]| {
        let mut g = vec![0.0; n];
        p.force(q, &vec![0.0; n], &mut g);
        let r: Vec<f64> = p.rigid.iter().zip(q).map(|(x, u)| x + u).collect();
        let mut mr = vec![0.0; n];
        p.mass.mul_add(1.0, &r, &mut mr);
        for i in 0..n {
            g[i] -= w2 * mr[i];
        }
        for &(i, f) in &p.load {
            g[i] -= f;
        }
        g
    };
    let (m, mj) = dense_mass(p);
    loop {
        let g = residual(&q);
        let jac = restrict(&(dense_tangent(p, &q) - &m * w2), free);
        let rhs = DVector::from_iterator(nf, free.iter().map(|&i| -g[i]));
        let dx = jac.lu().solve(&rhs).ok_or_else(|| {
            AnalysisError::Failed(format!(
                "the steady spin at {omega} rad/s has a singular tangent: the spin buckles \
                 the beam (a mode at zero frequency)"
            ))
        })?;
        for (k, &i) in free.iter().enumerate() {
            q[i] += dx[k];
        }
        iterations += 1;
        let size = dx.amax();
        let scale = p.params.l + q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if size <= 1e-14 * scale {
            break;
        }
        if iterations == 50 {
            return Err(AnalysisError::Failed(format!(
                "the steady spin at {omega} rad/s: Newton's method did not converge in 50 \
                 iterations (last correction {size:.3e} m)"
            )));
        }
    }
    let g = residual(&q);
    let k = dense_tangent(p, &q);
    let (mf, gf, kf) = (
        restrict(&m, free),
        restrict(&mj, free) * (2.0 * omega),
        restrict(&(k - &m * w2), free),
    );
    // Shift-invert about zero: the eigenvalues of A^{-1} = [[-K^{-1} G, -K^{-1} M], [I, 0]].
    // The lowest modes are then the largest, accurate relative to themselves; in A itself
    // the stiff axial modes (1e12 times larger in omega^2) would swamp them.
    let lu = kf.lu();
    let solve = |a: &DMatrix<f64>| {
        lu.solve(a).ok_or_else(|| {
            AnalysisError::Failed(format!(
                "the steady spin at {omega} rad/s has a singular stiffness K_T - Omega^2 M: \
                 a mode at zero frequency"
            ))
        })
    };
    let (kg, km) = (solve(&gf)?, solve(&mf)?);
    let mut a = DMatrix::zeros(2 * nf, 2 * nf);
    for i in 0..nf {
        a[(nf + i, i)] = 1.0;
        for j in 0..nf {
            a[(i, j)] = -kg[(i, j)];
            a[(i, nf + j)] = -km[(i, j)];
        }
    }
    let ev: Vec<nalgebra::Complex<f64>> = a
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.norm() > 0.0)
        .map(|z| z.inv())
        .collect();
    let mut hz: Vec<f64> = ev
        .iter()
        .filter(|z| z.im > 1e-9 * z.norm())
        .map(|z| z.im / (2.0 * PI))
        .collect();
    hz.sort_by(f64::total_cmp);
    hz.truncate(count);
    let mut unstable: Vec<f64> = ev
        .iter()
        .filter(|z| z.re > 1e-9 * z.norm() && z.im.abs() <= 1e-9 * z.norm())
        .map(|z| z.re)
        .collect();
    unstable.sort_by(|a, b| b.total_cmp(a));
    Ok(SpinModes {
        omega,
        hz,
        unstable,
        tip_axial: p.tip_axial(&q),
        root_tension: -g[0],
        iterations,
    })
}
