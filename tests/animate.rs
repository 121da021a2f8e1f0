//! `slewlab animate` (issue 28): the GIF of spacecraft_two_arrays decoded, its frame count
//! and size checked, and the drawn tips followed against the stored tip deflections.

mod common;
use common::*;
use slewlab::io::shapes::Shapes;

// The centroid (x, y) in pixels of a frame's pixels near `rgb`, and how many there are.
fn centroid(buf: &[u8], width: usize, near: impl Fn(u8, u8, u8) -> bool) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0);
    for (i, p) in buf.chunks_exact(4).enumerate() {
        if near(p[0], p[1], p[2]) {
            sx += (i % width) as f64;
            sy += (i / width) as f64;
            n += 1;
        }
    }
    (sx / n.max(1) as f64, sy / n.max(1) as f64, n)
}

// The least-squares line y = a + b x, and the largest residual.
fn fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let worst = x
        .iter()
        .zip(y)
        .map(|(u, v)| (v - a - b * u).abs())
        .fold(0.0, f64::max);
    (a, b, worst)
}

#[test]
fn the_gif_shows_the_stored_motion() {
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("two.h5");
    let gif = dir.path().join("two.gif");
    let sc = scenario("spacecraft_two_arrays.toml");
    let args = [
        "run",
        &sc,
        "--elements",
        "8",
        "--t-end",
        "3",
        "--save-shapes",
        "0.02",
        "--out",
        h5.to_str().unwrap(),
        "-q",
    ];
    succeeded(&slewlab(dir.path(), &args));
    let (fps, scale, size) = (10u32, 5.0, (320usize, 200usize));
    let args = [
        "animate",
        h5.to_str().unwrap(),
        "--frame",
        "hub",
        "--fps",
        "10",
        "--scale",
        "5",
        "--size",
        "320x200",
        "--out",
        gif.to_str().unwrap(),
    ];
    succeeded(&slewlab(dir.path(), &args));
    // An existing GIF is not clobbered without --force.
    let again = slewlab(dir.path(), &args);
    assert_eq!(
        again.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );

    // The layout guide names what --save-shapes writes.
    let guide =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/hdf5-layout.md"))
            .unwrap();
    let file = hdf5::File::open(&h5).unwrap();
    let mut written: Vec<String> = file
        .group("shapes")
        .unwrap()
        .member_names()
        .unwrap()
        .iter()
        .map(|m| format!("shapes/{m}"))
        .collect();
    written.extend(["mesh/beam_nodes".to_string(), "mesh/root_angle".to_string()]);
    for path in written {
        assert!(file.dataset(&path).is_ok(), "{path} written");
        assert!(
            guide.contains(&format!("`{path}`")),
            "docs/hdf5-layout.md lacks {path}"
        );
    }
    let shapes = Shapes::read(&h5).unwrap();
    assert_eq!(shapes.time.len(), 151, "a shape every 0.02 s over 3 s");
    let frames = slewlab::animate::frame_indices(&shapes.time, fps, 1.0);
    assert_eq!(frames.len(), 31, "3 s at 10 fps and real time");

    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(&gif).unwrap()).unwrap();
    assert_eq!((dec.width() as usize, dec.height() as usize), size);
    let (mut red_y, mut blue_y) = (Vec::new(), Vec::new());
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width as usize, f.height as usize), size, "full frames");
        let (_, ry, rn) = centroid(&f.buffer, size.0, |r, g, b| r > 120 && g < 90 && b < 90);
        let (_, by, bn) = centroid(&f.buffer, size.0, |r, g, b| b > 120 && r < 90 && g < 90);
        assert!(rn > 20 && bn > 20, "both tips drawn ({rn}, {bn} pixels)");
        red_y.push(ry);
        blue_y.push(by);
    }
    assert_eq!(red_y.len(), frames.len());
    // In the hub frame beam 1 (root angle 0) has its tip at (x_L, K w_1): up the picture as
    // w_1 grows; beam 2 (root angle pi) at (-x_L, -K w_2): down as w_2 grows. The tips'
    // heights in pixels follow the stored deflections along a line, whose slope is the
    // scale over the view's metres a pixel.
    let n1 = shapes.beam_nodes[0];
    let w1: Vec<f64> = frames.iter().map(|&s| shapes.w[s][n1 - 1]).collect();
    let w2: Vec<f64> = frames
        .iter()
        .map(|&s| *shapes.w[s].last().unwrap())
        .collect();
    assert!(max_abs(&w1) * scale > 0.2, "the tips move visibly");
    let per_metre = (size.1 as f64 - 20.0) / (2.0 * slewlab::animate::view_radius(&shapes, scale));
    for (name, w, y, sign) in [("beam 1", &w1, &red_y, -1.0), ("beam 2", &w2, &blue_y, 1.0)] {
        let (_, slope, worst) = fit(w, y);
        let want = sign * scale * per_metre;
        assert!(
            (slope / want - 1.0).abs() < 0.05,
            "{name}: {slope} px/m against {want}"
        );
        assert!(worst < 1.5, "{name}: a tip {worst} px off the line");
    }
}

// Bad options are refused with their flag, and a run without stored shapes says how to
// store them.
#[test]
fn animate_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("plain.h5");
    let sc = scenario("spacecraft_two_arrays.toml");
    succeeded(&slewlab(
        dir.path(),
        &[
            "run",
            &sc,
            "--elements",
            "4",
            "--t-end",
            "0.1",
            "--out",
            h5.to_str().unwrap(),
            "-q",
        ],
    ));
    let f = h5.to_str().unwrap();
    let shaped_h5 = dir.path().join("shaped.h5");
    let shaped = shaped_h5.to_str().unwrap().to_string();
    succeeded(&slewlab(
        dir.path(),
        &[
            "run",
            &sc,
            "--elements",
            "4",
            "--t-end",
            "0.1",
            "--save-shapes",
            "0.01",
            "--out",
            &shaped,
            "-q",
        ],
    ));
    for (args, says) in [
        (vec!["animate", f], "run the scenario with --save-shapes DT"),
        (
            vec!["animate", f, "--frame", "rotating"],
            "`--frame` = rotating",
        ),
        (vec!["animate", f, "--size", "10x10"], "`--size` = 10x10"),
        (vec!["animate", f, "--scale=-1"], "`--scale` = -1"),
        (vec!["animate", f, "--fps", "0"], "`--fps` = 0"),
        (vec!["animate", &shaped, "--speed", "1e-9"], "at most 20000"),
    ] {
        let out = slewlab(dir.path(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(!dir.path().join("plain.gif").exists());
    let out = slewlab(
        dir.path(),
        &["run", &sc, "--save-shapes", "0.0001", "--out", "x.h5"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`--save-shapes` = 0.0001"));
}

// The stored shapes follow each beam's own DOFs: with a dish on beam 1 of the geometrically
// exact two-array hub (its director's DOFs after beam 1's last node), each beam's last node
// in shapes/w is the tip deflection the run records for it.
#[test]
fn shapes_skip_a_tip_bodys_director() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("spacecraft_two_arrays_nonlinear.toml")).unwrap();
    let text = text.replacen(
        "grading = 0.25",
        "grading = 0.25\ntip_mass = 0.1\ntip_inertia = 2e-3\ntip_offset = 0.1",
        1,
    );
    let toml = dir.path().join("dish.toml");
    std::fs::write(&toml, text).unwrap();
    let h5 = dir.path().join("dish.h5");
    let args = [
        "run",
        toml.to_str().unwrap(),
        "--elements",
        "8",
        "--t-end",
        "1",
        "--save-shapes",
        "0.1",
        "--out",
        h5.to_str().unwrap(),
        "-q",
    ];
    succeeded(&slewlab(dir.path(), &args));
    let s = Shapes::read(&h5).unwrap();
    let f = slewlab::io::H5File::open(&h5).unwrap();
    let t = f.series("time").unwrap();
    let last = s.w.last().unwrap();
    let row = t
        .iter()
        .position(|&x| x == *s.time.last().unwrap())
        .unwrap();
    let mut end = 0;
    for (k, &n) in s.beam_nodes.iter().enumerate() {
        end += n;
        let tip = f.series(&format!("beam/{}/tip_deflection", k + 1)).unwrap()[row];
        assert!(tip.abs() > 1e-4, "beam {} did not move", k + 1);
        assert_eq!(last[end - 1], tip, "beam {}'s tip in shapes/w", k + 1);
    }
}
