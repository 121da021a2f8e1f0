//! Full-length accuracy of scenario files as written (N and dt from the file) against a
//! converged reference of the same scenario: N = 256 on the file's grading, dt / 8, same
//! integrator. Prints the max errors over the whole run, relative to each signal's peak.
//!
//! ```sh
//! cargo run --release --example scenario_accuracy -- data/scenarios/fig5_filter.toml ...
//! ```

use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;

fn run(path: &str, ov: &Overrides) -> (Scenario, Recorder) {
    let text = std::fs::read_to_string(path).expect("scenario file");
    let sc = Scenario::parse(&text, path, "scenario", ov).expect("valid scenario");
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(1);
    sim.run(&mut [&mut rec]).unwrap();
    (sc, rec)
}

fn main() {
    for path in std::env::args().skip(1) {
        let (sc, coarse) = run(&path, &Overrides::default());
        let fine_dt = sc.config.dt / 8.0;
        let ov = Overrides {
            elements: Some(256),
            dt: Some(fine_dt),
            ..Default::default()
        };
        let mut fine = run(&path, &ov).1;
        // Keep the reference's samples at the coarse times.
        for col in fine.columns.iter_mut() {
            *col = col.iter().step_by(8).copied().collect();
        }
        let mut line = format!("{}: N = {}, dt = {}:", sc.name, sc.elements, sc.config.dt);
        for sig in [
            "hub/theta",
            "beam/root_moment",
            "hub/torque",
            "beam/root_shear",
        ] {
            let (a, b) = (fine.signal(sig), coarse.signal(sig));
            let e = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = if sig == "hub/theta" { 1.0 } else { peak };
            line += &format!(" {}={:.2e}", sig.split('/').nth(1).unwrap(), e / scale);
        }
        println!("{line}");
    }
}
