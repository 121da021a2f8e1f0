//! `slewlab export-ss`: the FE model's state space and the law's blocks as an HDF5 file
//! ([`crate::analysis::export`]).

use super::args::ExportArgs;
use super::input::{linear_only, load, CliError};
use crate::analysis::export::{law_blocks, open_loop, OUTPUTS};
use crate::io::TableFile;
use crate::scenario::Overrides;
use nalgebra::DMatrix;

/// Row-major data of a matrix.
fn rows(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

pub fn run(a: &ExportArgs) -> Result<(), CliError> {
    let ov = Overrides {
        elements: a.elements,
        ..Default::default()
    };
    let sc = load(Some(&a.scenario), &ov)?;
    linear_only(&sc, "`export-ss`")?;
    let plant = sc.plant();
    let ss = open_loop(&plant)?;
    let ctrl = sc.law.controller();
    let law = law_blocks(ctrl.as_ref());
    let t = TableFile::create(&a.out, a.force)?;
    let nx = ss.a.nrows();
    let n = nx / 2;
    let names: Vec<String> = OUTPUTS
        .iter()
        .map(|o| format!("{} ({})", o.0, o.1))
        .collect();
    t.attr("/", "software", "slewlab")?;
    t.attr("/", "scenario", &sc.text)?;
    t.num("/", "l0", sc.plant.l0)?;
    t.num("/", "Ir", sc.plant.ir)?;
    t.attr(
        "/",
        "state",
        &format!(
            "x = (X, X'), X = (theta (rad), then the {} free beam DOFs: w (m) and w' (1) at nodes 1..N in the hub frame); {nx} states",
            n - 1
        ),
    )?;
    t.matrix(
        "ss/A",
        nx,
        nx,
        &rows(&ss.a),
        "1/s, 1/s^2",
        "x' = A x + B tau",
    )?;
    t.matrix(
        "ss/B",
        nx,
        1,
        ss.b.as_slice(),
        "per N m",
        "x' = A x + B tau",
    )?;
    t.matrix(
        "ss/C",
        5,
        nx,
        &rows(&ss.c),
        "rows: theta (rad), theta_dot (rad/s), S0 (N), M0 (N m), tip_deflection (m)",
        "y = C x + D tau",
    )?;
    t.matrix(
        "ss/D",
        5,
        1,
        ss.d.as_slice(),
        "rows as C's, per N m",
        "y = C x + D tau. S0 and M0 jump with tau through the root element's consistent mass: O(h), a discretization artifact (the continuum's D is 0); S0 and M0 are the root rows' reactions",
    )?;
    t.attr("ss", "outputs", &names.join(", "))?;
    t.attr("ss", "input", "tau (N m)")?;
    t.dataset(
        "ss/node_x",
        &plant.mesh.node_positions(),
        "m",
        "node positions from the hub centre; node 0, the clamped root, has no state",
    )?;
    let ns = law.a.nrows();
    let law_doc = "tau = D y + C xi, xi' = A xi + B y, y = (theta, thetadot, T), T = l0 S0 - M0";
    t.matrix("law/A", ns, ns, &rows(&law.a), "1/s", law_doc)?;
    t.matrix(
        "law/B",
        ns,
        3,
        &rows(&law.b),
        "columns theta, thetadot, T",
        law_doc,
    )?;
    t.matrix("law/C", 1, ns, &rows(&law.c), "N m per state", law_doc)?;
    t.matrix(
        "law/D",
        1,
        3,
        &rows(&law.d),
        "columns: N m/rad, N m s/rad, 1",
        law_doc,
    )?;
    t.matrix(
        "law/b_tau",
        ns,
        1,
        law.b_tau.as_slice(),
        "per N m",
        "the states' dependence on the torque before the law's output is substituted (an observer's hub model); already in A and B",
    )?;
    t.attr("law", "description", &ctrl.describe())?;
    let p = t.finish()?;
    println!(
        "wrote {}: the FE model ({} elements, {nx} states; D of S0, M0 = {:.3e}, {:.3e}) and the law ({ns} states)",
        p.display(),
        sc.elements,
        ss.d[2],
        ss.d[3]
    );
    Ok(())
}
