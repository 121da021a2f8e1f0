use super::*;

// The paired passes are the single passes of the combined vectors, to round-off.
#[test]
fn paired_stage_passes_match_single_passes() {
    let mesh = Mesh::graded(0.1, 1.0, 7, 0.3);
    let n = mesh.dofs();
    let f = |k: f64| -> Vec<f64> { (0..n).map(|i| (k * i as f64 + 0.3).sin()).collect() };
    let (q, qd, a0, a1) = (f(0.7), f(1.3), f(0.4), f(2.1));
    let (ei, c, shift) = (0.045, 0.02, [0.001, 0.004]);
    let mut pair = vec![0.0; 2 * n];
    bending_force_pair_add(&mesh, ei, -1.0, &q, c, &qd, shift, &mut pair);
    let a2: Vec<f64> = (0..n).flat_map(|j| [a0[j], a1[j]]).collect();
    let coef = [[0.3, -0.1], [0.7, 0.25]];
    let energies = bending_energy_pair(&mesh, ei, &qd, &a2, coef);
    // The free DOFs' variants: the same numbers to the bit, the clamped first node's
    // rows dropped from the forces and its accelerations zero for the energies.
    let mut set = vec![f64::NAN; 2 * n - 4];
    bending_force_pair_set_free(&mesh, ei, -1.0, &q, c, &qd, shift, &mut set);
    assert_eq!(set, pair[4..]);
    let mut a2_root0 = a2.clone();
    a2_root0[..4].fill(0.0);
    assert_eq!(
        bending_energy_pair_free(&mesh, ei, &qd, &a2[4..], coef),
        bending_energy_pair(&mesh, ei, &qd, &a2_root0, coef)
    );
    for st in 0..2 {
        let qs: Vec<f64> = (0..n).map(|j| q[j] + shift[st] * qd[j]).collect();
        let mut single = vec![0.0; n];
        bending_force_add(&mesh, ei, -1.0, &qs, c, &qd, &mut single);
        for j in 0..n {
            let d = (pair[2 * j + st] - single[j]).abs();
            assert!(
                d < 1e-12 * single[j].abs().max(1.0),
                "stage {st}, dof {j}: {d:e}"
            );
        }
        let v: Vec<f64> = (0..n)
            .map(|j| qd[j] + coef[st][0] * a0[j] + coef[st][1] * a1[j])
            .collect();
        let e1 = bending_energy(&mesh, ei, &v);
        assert!(
            (energies[st] - e1).abs() < 1e-13 * e1,
            "{} vs {e1}",
            energies[st]
        );
    }
}

// The end-of-step pass is the passes it replaces, to round-off; its forces and strain
// energy to the bit.
#[test]
fn end_pass_matches_separate_passes() {
    let mesh = Mesh::graded(0.1, 1.0, 9, 0.4);
    let n = mesh.dofs();
    let f = |k: f64| -> Vec<f64> { (0..n).map(|i| (k * i as f64 + 0.3).sin()).collect() };
    let (mut q, mut v, mut a0, mut a1, w) = (f(0.7), f(1.3), f(0.4), f(2.1), f(0.9));
    // The clamped first node.
    for x in [&mut q, &mut v, &mut a0, &mut a1] {
        x[0] = 0.0;
        x[1] = 0.0;
    }
    let k = EndPass {
        ei: 0.045,
        rho_a: 0.2,
        scale: -1.0,
        c: 0.02,
        shift: [0.001, 0.004],
        coef: [0.3, -0.1],
    };
    let a2: Vec<f64> = (0..n).flat_map(|j| [a0[j], a1[j]]).collect();
    let mut out = vec![f64::NAN; 2 * n];
    let e = end_pass(&mesh, &k, &q, &v, &a2[4..], &w, &mut out);
    // To the bit, so that a run resumed from a checkpoint (whose first step forms the
    // forces afresh) repeats the uninterrupted one.
    let mut pair = vec![0.0; 2 * n];
    bending_force_pair_add(&mesh, k.ei, -1.0, &q, k.c, &v, k.shift, &mut pair);
    assert_eq!(out, pair);
    assert_eq!(e.bending[0], bending_energy(&mesh, k.ei, &q));
    // The same sums side by side, to the bit.
    let two = bending_energy_two(&mesh, k.ei, &q, &v);
    assert_eq!(two, [e.bending[0], e.bending[1]]);
    let stages = bending_energy_pair(&mesh, k.ei, &v, &a2, [k.coef, [0.0; 2]]);
    for (got, want) in [(e.bending[1], stages[1]), (e.bending[2], stages[0])] {
        assert!((got - want).abs() < 1e-13 * want, "{got} vs {want}");
    }
    let mut kin = 0.0;
    for el in 0..mesh.elements {
        let m = element_mass(k.rho_a, mesh.h(el));
        for r in 0..4 {
            for s in 0..4 {
                kin += 0.5 * v[2 * el + r] * m[r][s] * v[2 * el + s];
            }
        }
    }
    assert!(
        (e.kinetic - kin).abs() < 1e-13 * kin,
        "{} vs {kin}",
        e.kinetic
    );
    let dot: f64 = w.iter().zip(&v).map(|(a, b)| a * b).sum();
    assert!(
        (e.dot - dot).abs() < 1e-13 * dot.abs().max(1.0),
        "{} vs {dot}",
        e.dot
    );
}

#[test]
fn bending_force_equals_stiffness_product() {
    let (ei, h) = (0.045, 0.13);
    let k = element_stiffness(ei, h);
    let d = [0.3, -1.2, 0.7, 2.1];
    let f = element_bending_force(ei, h, d);
    for a in 0..4 {
        let kd: f64 = (0..4).map(|b| k[a][b] * d[b]).sum();
        assert!(
            (f[a] - kd).abs() < 1e-12 * kd.abs().max(1.0),
            "{a}: {} vs {kd}",
            f[a]
        );
    }
}

// The mesh loops' forces, from each element's (m, u), are the assembled stiffness product.
#[test]
fn bending_force_loop_equals_assembled_product() {
    let mesh = Mesh::graded(0.1, 1.0, 5, 0.4);
    let n = mesh.dofs();
    let q: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin()).collect();
    let qd: Vec<f64> = (0..n).map(|i| (1.9 * i as f64).cos()).collect();
    let (ei, c, scale) = (0.045, 0.03, -2.0);
    let mut want = vec![0.0; n];
    for e in 0..mesh.elements {
        let k = element_stiffness(ei, mesh.h(e));
        for a in 0..4 {
            for b in 0..4 {
                let j = 2 * e + b;
                want[2 * e + a] += scale * k[a][b] * (q[j] + c * qd[j]);
            }
        }
    }
    let mut got = vec![0.0; n];
    bending_force_add(&mesh, ei, scale, &q, c, &qd, &mut got);
    for j in 0..n {
        assert!(
            (got[j] - want[j]).abs() < 1e-12 * want[j].abs().max(1.0),
            "dof {j}: {} vs {}",
            got[j],
            want[j]
        );
    } // The free-DOF writer is the adding pass over a zeroed buffer, to the bit.
    let mut free = vec![f64::NAN; n - 2];
    bending_force_set_free(&mesh, ei, scale, &q, c, &qd, &mut free);
    assert_eq!(free, got[2..]);
}

#[test]
fn bending_energy_equals_stiffness_quadratic_form() {
    let mesh = Mesh::uniform(0.1, 1.0, 3);
    let q: Vec<f64> = (0..mesh.dofs()).map(|i| (0.7 * i as f64).sin()).collect();
    let mesh = Mesh::graded(0.1, 1.0, 3, 0.4);
    let mut quad = 0.0;
    for e in 0..3 {
        let k = element_stiffness(0.045, mesh.h(e));
        let d = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        for a in 0..4 {
            for b in 0..4 {
                quad += q[d[a]] * k[a][b] * q[d[b]];
            }
        }
    }
    let be = bending_energy(&mesh, 0.045, &q);
    assert!(
        (be - 0.5 * quad).abs() < 1e-13 * quad.abs(),
        "{be} vs {}",
        0.5 * quad
    );
}

#[test]
fn shape_functions_reproduce_cubics() {
    // Hermite cubics interpolate any cubic exactly from its nodal values and slopes.
    let mesh = Mesh::graded(0.3, 1.7, 5, 0.5);
    let p = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x - 0.3 * x * x * x;
    let dp = |x: f64| -2.0 + x - 0.9 * x * x;
    let q: Vec<f64> = (0..mesh.nodes())
        .flat_map(|i| [p(mesh.node_x(i)), dp(mesh.node_x(i))])
        .collect();
    for k in 0..=40 {
        let x = 0.3 + 1.7 * k as f64 / 40.0;
        let (idx, n) = point_interpolation(&mesh, x);
        let w: f64 = idx.iter().zip(n).map(|(&i, ni)| q[i] * ni).sum();
        assert!((w - p(x)).abs() < 1e-13, "x = {x}: {w} vs {}", p(x));
    }
}

#[test]
fn element_mass_integrates_rigid_modes() {
    // Translation: total element mass; rotation about the left node: rho_a h^3 / 3.
    let (rho, h) = (0.7, 0.37);
    let m = element_mass(rho, h);
    let t = [1.0, 0.0, 1.0, 0.0];
    let r = [0.0, 1.0, h, 1.0];
    let quad = |v: &[f64; 4]| -> f64 {
        (0..4)
            .map(|i| (0..4).map(|j| v[i] * m[i][j] * v[j]).sum::<f64>())
            .sum()
    };
    assert!((quad(&t) - rho * h).abs() < 1e-15);
    assert!((quad(&r) - rho * h.powi(3) / 3.0).abs() < 1e-15);
}

#[test]
fn element_stiffness_has_rigid_null_space() {
    let k = element_stiffness(2.0, 0.4);
    for v in [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.4, 1.0]] {
        for row in &k {
            let s: f64 = row.iter().zip(v).map(|(a, b)| a * b).sum();
            assert!(s.abs() < 1e-12);
        }
    }
}

#[test]
fn graded_mesh_refines_the_root() {
    let m = Mesh::graded(0.1, 1.0, 8, 0.25);
    assert!((m.node_x(8) - 1.1).abs() < 1e-15);
    // Exactly g + (1 - g) / n of the uniform length.
    assert!(
        (m.h(0) * 8.0 - (0.25 + 0.75 / 8.0)).abs() < 1e-14,
        "{}",
        m.h(0)
    );
    assert!(m.h(0) < m.h(7));
    let (e, xi) = m.locate(m.node_x(3) + 0.5 * m.h(3));
    assert_eq!(e, 3);
    assert!((xi - 0.5).abs() < 1e-12);
}

#[test]
fn locate_handles_nodes_and_ends() {
    let mesh = Mesh::uniform(1.0, 2.0, 4);
    assert_eq!(mesh.locate(1.0), (0, 0.0));
    assert_eq!(mesh.locate(3.0), (3, 1.0));
    let (e, xi) = mesh.locate(2.0);
    assert_eq!(e, 1);
    assert!((xi - 1.0).abs() < 1e-15);
}
