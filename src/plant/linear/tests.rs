use super::*;
use crate::plant::params::PointForce;
use slewlab_solvers::newmark::NewmarkParams;

#[test]
fn rotary_inertia_is_exact() {
    // r^T M r = int rhoA x^2 dx, exactly, for any mesh.
    let p = PlantParams::benchmark();
    for n in [1, 3, 16] {
        let plant = Plant::new(p.clone(), n);
        let exact = p.rho_a * ((p.l0 + p.l).powi(3) - p.l0.powi(3)) / 3.0;
        assert!((plant.i_beam - exact).abs() < 1e-14 * exact, "n = {n}");
    }
}

#[test]
fn graded_mesh_keeps_exact_inertia() {
    let p = PlantParams::benchmark();
    let plant = Plant::with_mesh(p.clone(), Mesh::graded(p.l0, p.l, 9, 0.3));
    let exact = p.rho_a * ((p.l0 + p.l).powi(3) - p.l0.powi(3)) / 3.0;
    assert!((plant.i_beam - exact).abs() < 1e-14 * exact);
}

// The end pass's energies, product and dissipations are the plant's own, tip mass
// included, to round-off.
#[test]
fn end_pass_gives_the_plants_energies() {
    let mut p = PlantParams::benchmark();
    (p.tip_mass, p.tip_inertia) = (0.03, 2e-4);
    let plant = Plant::with_mesh(p.clone(), Mesh::graded(p.l0, p.l, 11, 0.4));
    let n = plant.dofs();
    let f = |k: f64| -> Vec<f64> {
        (0..n)
            .map(|i| {
                if i < FIRST_FREE {
                    0.0
                } else {
                    (k * i as f64).sin()
                }
            })
            .collect()
    };
    let (q, qd, a0, a1) = (f(0.7), f(1.3), f(0.4), f(2.1));
    let acc2: Vec<f64> = (FIRST_FREE..n).flat_map(|j| [a0[j], a1[j]]).collect();
    let (theta_dot, coef) = (0.37, [0.02, -0.01]);
    let mut out = vec![0.0; 2 * n];
    let (e, diss) = plant.end_pass(theta_dot, &q, &qd, [1e-3, 4e-3], &acc2, coef, &mut out);
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() < 1e-13 * want.abs().max(1e-3),
            "{what}: {got} vs {want}"
        );
    };
    close(e.strain, plant.strain(&q), "strain");
    close(e.kinetic, plant.kinetic(theta_dot, &qd), "kinetic");
    close(
        plant.angular_momentum_from(theta_dot, e.mr_qd),
        plant.angular_momentum(theta_dot, &qd),
        "angular momentum",
    );
    let v1: Vec<f64> = (0..n)
        .map(|j| qd[j] + coef[0] * a0[j] + coef[1] * a1[j])
        .collect();
    close(
        diss[0],
        plant.dissipation(theta_dot, &v1),
        "stage-1 dissipation",
    );
    close(
        diss[1],
        plant.dissipation(theta_dot, &qd),
        "stage-2 dissipation",
    );
    // A state's energies from one element pass: those of the band and the dots.
    let se = plant.state_energies(theta_dot, &q, &qd);
    close(se.kinetic, plant.kinetic(theta_dot, &qd), "state kinetic");
    assert_eq!(se.strain, plant.strain(&q));
    close(
        plant.angular_momentum_from(theta_dot, se.mr_qd),
        plant.angular_momentum(theta_dot, &qd),
        "state angular momentum",
    );
    // Newmark's end: the same energies, and the dissipation at the midpoint velocity.
    let (nm, d_mid) = plant.newmark_end(theta_dot, &q, &qd, &v1);
    close(nm.strain, e.strain, "Newmark strain");
    assert_eq!((nm.kinetic, nm.mr_qd), (e.kinetic, e.mr_qd));
    close(d_mid, diss[0], "Newmark dissipation");
    // The fused predictor, corrector and end: from the step's start `(q, qd, a1)` and
    // the accelerations `a0`, the end state and `newmark_end` of it, to the bit.
    let nm = NewmarkParams::average_acceleration();
    let dt = 1e-3;
    let (pred, (cv, cu)) = (nm.predictor_coefficients(dt), nm.corrector(dt));
    let (mut qdd1, mut q1, mut qd1) = (a1.clone(), q.clone(), qd.clone());
    // All DOFs' accelerations, the clamped ones zero.
    let mut acc = a0.clone();
    acc[..FIRST_FREE].fill(0.0);
    let (end1, d1) = plant.newmark_correct_and_end(
        pred,
        [cu, cv],
        &acc,
        theta_dot,
        &mut qdd1,
        &mut q1,
        &mut qd1,
    );
    let (mut q2, mut qd2) = (q.clone(), qd.clone());
    for j in FIRST_FREE..n {
        (q2[j], qd2[j]) = nm.predict(dt, q[j], qd[j], a1[j]);
        q2[j] += cu * a0[j];
        qd2[j] += cv * a0[j];
    }
    let mid2: Vec<f64> = qd.iter().zip(&qd2).map(|(a, b)| 0.5 * (a + b)).collect();
    let (end2, d2) = plant.newmark_end(theta_dot, &q2, &qd2, &mid2);
    assert_eq!((&q1, &qd1), (&q2, &qd2));
    assert_eq!(qdd1, acc);
    assert_eq!(
        (end1.strain, end1.kinetic, end1.mr_qd, d1),
        (end2.strain, end2.kinetic, end2.mr_qd, d2)
    );
}

#[test]
fn stiffness_annihilates_rigid_rotation() {
    let plant = Plant::new(PlantParams::benchmark(), 8);
    let mut out = vec![0.0; plant.dofs()];
    plant.stiffness.mul_add(1.0, &plant.rigid, &mut out);
    assert!(out.iter().all(|v| v.abs() < 1e-9), "{out:?}");
}

#[test]
fn load_moment_is_f_times_xf() {
    let mut p = PlantParams::benchmark();
    p.force = Some(PointForce {
        f: -0.01,
        x_f: 0.6123,
    });
    let plant = Plant::new(p, 7);
    assert!((plant.load_moment - (-0.01 * 0.6123)).abs() < 1e-16);
}
