//! The largest mesh a scenario may ask for (`scenario::MAX_ELEMENTS`, 4,194,304 elements)
//! runs. About 25 s and 3 GB, so it is ignored in the default suite; run it with
//!
//! ```sh
//! cargo test --release --test largest_mesh -- --ignored
//! ```

mod common;
use common::{scenario, slewlab, succeeded};

#[test]
#[ignore = "25 s and 3 GB: cargo test --release --test largest_mesh -- --ignored"]
fn the_largest_allowed_mesh_takes_a_few_steps() {
    let dir = tempfile::tempdir().unwrap();
    let n = slewlab::scenario::MAX_ELEMENTS.to_string();
    for integrator in ["newmark", "radau"] {
        let out = slewlab(
            dir.path(),
            &[
                "run",
                &scenario("fig4_pd.toml"),
                "--elements",
                &n,
                "--t-end",
                "0.002",
                "--integrator",
                integrator,
                "--out",
                &format!("{integrator}.h5"),
                "-q",
            ],
        );
        succeeded(&out);
        let f = hdf5::File::open(dir.path().join(format!("{integrator}.h5"))).unwrap();
        let theta: Vec<f64> = f.dataset("hub/theta").unwrap().read_raw().unwrap();
        assert_eq!(theta.len(), 3, "{integrator}");
        assert!(
            theta.iter().all(|t| t.is_finite()),
            "{integrator}: {theta:?}"
        );
    }
}
