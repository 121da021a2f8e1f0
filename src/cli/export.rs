//! `slewlab export-ss`: the FE model's state space and the law's blocks as an HDF5 file
//! ([`crate::analysis::export`]).

use super::args::ExportArgs;
use super::input::{linear_model_only, load, CliError};
use crate::analysis::export::{law_blocks, open_loop, output_names};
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
    crate::cli::input::one_weight(&sc, "`export-ss`")?;
    linear_model_only(&sc, "`export-ss`")?;
    let plant = sc.plant();
    let ss = open_loop(&plant)?;
    let ctrl = sc.law.controller();
    let law = law_blocks(ctrl.as_ref());
    let t = TableFile::create(&a.out, a.force)?;
    let nx = ss.a.nrows();
    let n = nx / 2;
    let nb = 1 + sc.more.len();
    let outputs = output_names(nb);
    let ny = outputs.len();
    let names: Vec<String> = outputs
        .iter()
        .map(|o| format!("{} ({})", o.0, o.1))
        .collect();
    // With several beams, X holds each beam's free DOFs in turn, in its own frame.
    let dofs_of = if nb == 1 {
        "w (m) and w' (1) at nodes 1..N in the hub frame".to_string()
    } else {
        let each: Vec<String> = plant
            .parts()
            .map(|b| format!("beam {}'s {}", b.index + 1, b.dofs - 2))
            .collect();
        format!(
            "{}: w (m) and w' (1) at nodes 1..N of each beam in turn, in its own frame (x along the beam from its root, w counterclockwise)",
            each.join(", ")
        )
    };
    t.attr("/", "software", "slewlab")?;
    t.attr("/", "scenario", &sc.text)?;
    t.num("/", "l0", sc.plant.l0)?;
    t.num("/", "Ir", sc.plant.ir)?;
    t.attr(
        "/",
        "state",
        &format!(
            "x = (X, X'), X = (theta (rad), then the {} free beam DOFs: {dofs_of}); {nx} states",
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
    let c_rows = format!("rows: {}", names.join(", "));
    t.matrix("ss/C", ny, nx, &rows(&ss.c), &c_rows, "y = C x + D tau")?;
    t.matrix(
        "ss/D",
        ny,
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
    for b in plant.parts().skip(1) {
        t.dataset(
            &format!("ss/beam/{}/node_x", b.index + 1),
            &b.mesh.node_positions(),
            "m",
            "beam's node positions from the hub centre along its axis; node 0, the clamped root, has no state",
        )?;
        // Its S0 weighs in T with its own l0.
        t.num(&format!("ss/beam/{}", b.index + 1), "l0", b.params.l0)?;
    }
    let ns = law.a.nrows();
    let law_doc = if nb == 1 {
        "tau = D y + C xi, xi' = A xi + B y, y = (theta, thetadot, T), T = l0 S0 - M0"
    } else {
        "tau = D y + C xi, xi' = A xi + B y, y = (theta, thetadot, T), T = sum_k (l0_k S0_k - M0_k) over the beams"
    };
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
        "wrote {}: the FE model ({} elements, {nx} states{}; D of S0, M0 = {:.3e}, {:.3e}) and the law ({ns} states)",
        p.display(),
        sc.elements_label(),
        if nb > 1 {
            format!(", {ny} outputs")
        } else {
            String::new()
        },
        ss.d[2],
        ss.d[3]
    );
    Ok(())
}
