//! Analytic results for the beam alone (hub held fixed): cantilever frequencies and the
//! static tip deflection.

use nalgebra::DMatrix;
use slewlab::plant::{Plant, PlantParams, FIRST_FREE};
use slewlab::reference::{cantilever_omega, cantilever_tip_deflection};
use slewlab::solvers::eigen::generalized_eigenvalues;

// With the hub held fixed the beam is a cantilever: its free-DOF block of K and M.
fn clamped_blocks(plant: &Plant) -> (DMatrix<f64>, DMatrix<f64>) {
    let nf = plant.free_dofs();
    let f = |i, j| (i + FIRST_FREE, j + FIRST_FREE);
    let k = DMatrix::from_fn(nf, nf, |i, j| {
        let (a, b) = f(i, j);
        plant.stiffness.get(a, b)
    });
    let m = DMatrix::from_fn(nf, nf, |i, j| {
        let (a, b) = f(i, j);
        plant.mass.get(a, b)
    });
    (k, m)
}

#[test]
fn cantilever_frequencies_converge_at_fourth_order() {
    let p = PlantParams::benchmark();
    let exact: Vec<f64> = (1..=3)
        .map(|n| cantilever_omega(n, p.ei, p.rho_a, p.l))
        .collect();
    let meshes = [4, 8, 16, 32];
    let mut errs = vec![[0.0; 3]; meshes.len()];
    for (m, &n) in meshes.iter().enumerate() {
        let plant = Plant::new(p.clone(), n);
        let (k, mm) = clamped_blocks(&plant);
        let ev = generalized_eigenvalues(&k, &mm).unwrap();
        for mode in 0..3 {
            let w = ev[mode].sqrt();
            // Consistent mass gives upper bounds (Rayleigh-Ritz).
            assert!(
                w >= exact[mode] * (1.0 - 1e-12),
                "N = {n}, mode {}: {w} below {}",
                mode + 1,
                exact[mode]
            );
            errs[m][mode] = (w - exact[mode]) / exact[mode];
        }
    }
    for mode in 0..3 {
        // Orders from the two finest pairs, where every mode is in the asymptotic range.
        for m in 1..meshes.len() - 1 {
            let order = (errs[m][mode] / errs[m + 1][mode]).log2();
            assert!(
                (3.8..=4.2).contains(&order),
                "mode {}: order {order:.3} between N = {} and {} (errors {:?})",
                mode + 1,
                meshes[m],
                meshes[m + 1],
                errs
            );
        }
    }
    // And the finest mesh is accurate in absolute terms.
    // From the N = 16 error and the fourth order: 4.0e-5 / 16 = 2.5e-6.
    assert!(errs[3][2] < 3e-6, "{:?}", errs);
}

#[test]
fn static_tip_deflection_is_nodally_exact() {
    let p = PlantParams::benchmark();
    let load = 0.37;
    for n in [1, 3, 10, 64] {
        let plant = Plant::new(p.clone(), n);
        let (k, _) = clamped_blocks(&plant);
        let nf = plant.free_dofs();
        let mut f = nalgebra::DVector::zeros(nf);
        f[nf - 2] = load;
        let u = k.lu().solve(&f).unwrap();
        let exact = cantilever_tip_deflection(load, p.l, p.ei);
        // Exact in exact arithmetic; the solve's round-off grows like cond(K) ~ N^4.
        let tol = 1e-14 * (n as f64).powi(4).max(1.0) * 10.0;
        assert!(
            ((u[nf - 2] - exact) / exact).abs() < tol,
            "N = {n}: {} vs {exact}",
            u[nf - 2]
        );
    }
}
