//! FE frequencies and closed-loop poles against the exact roots of the Laplace-domain
//! boundary value problem (`slewlab::exact`), which shares no code with the elements.

use nalgebra::Complex;
use slewlab::analysis::exact::{refine_hz, ExactModel, Problem};
use slewlab::analysis::modes::{cantilever_hz, closed_loop_poles, vehicle_modes};
use slewlab::control::{ConstantGain, Controller};
use slewlab::plant::{Plant, PlantParams};
use slewlab::reference::cantilever_omega;
use slewlab::scenario::{Overrides, Scenario};

fn scenario(file: &str) -> Scenario {
    let path = format!("{}/data/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    Scenario::parse(
        &std::fs::read_to_string(&path).unwrap(),
        &path,
        file,
        &Overrides::default(),
    )
    .unwrap()
}

#[test]
fn exact_cantilever_roots_match_the_closed_form() {
    // The Krylov-function determinant against the tabulated roots of cos(bl) cosh(bl) = -1.
    let p = PlantParams {
        eta: 0.0,
        ..PlantParams::benchmark()
    };
    let m = ExactModel::new(&p, Problem::Clamped);
    for n in 1..=5 {
        let f = cantilever_omega(n, p.ei, p.rho_a, p.l) / (2.0 * std::f64::consts::PI);
        let r = refine_hz(&m, f * 1.01).unwrap();
        assert!((r - f).abs() < 1e-10 * f, "mode {n}: {r} vs {f}");
    }
}

#[test]
fn six_lowest_closed_loop_poles_match_the_exact_roots() {
    // Issue 4: fig4, fig5, fig6 and fig9 at N = 64 to 1e-6 relative (measured: <= 8.7e-8).
    for file in [
        "fig4_pd.toml",
        "fig5_filter.toml",
        "fig6_observer.toml",
        "fig9_integral_force.toml",
        "combined_rof.toml",
    ] {
        let sc = scenario(file);
        let law = sc.law.controller().law();
        let fe = closed_loop_poles(&sc.plant(), &law).unwrap();
        let model = ExactModel::new(&sc.plant, Problem::ClosedLoop(law));
        for s in fe.iter().take(6) {
            let (e, _) = model
                .refine(*s)
                .unwrap_or_else(|| panic!("{file}: no root near {s}"));
            let d = (s - e).norm() / e.norm();
            assert!(d < 1e-6, "{file}: FE {s} vs exact {e}: {d:e}");
        }
    }
}

#[test]
fn vehicle_frequencies_match_and_straddle_0_318_hz() {
    let sc = scenario("fig4_pd.toml");
    let mut p = sc.plant.clone();
    p.eta = 0.0;
    let modes = vehicle_modes(&sc.plant()).unwrap();
    let model = ExactModel::new(&p, Problem::FreeHub);
    for m in modes.iter().take(3) {
        let e = refine_hz(&model, m.hz).unwrap();
        assert!((m.hz - e).abs() < 1e-6 * e, "{} vs {e}", m.hz);
    }
    // 0.318 Hz is 1/pi Hz, omega = 2 rad/s.
    let f = std::f64::consts::FRAC_1_PI;
    assert!(
        modes[0].hz < f && modes[1].hz > f,
        "{} {}",
        modes[0].hz,
        modes[1].hz
    );
    // The free hub turns against the beam: above the cantilever's first frequency.
    let cant = cantilever_hz(&sc.plant()).unwrap();
    assert!(modes[0].hz > cant[0]);
}

#[test]
fn fe_poles_converge_to_the_exact_roots_at_order_four() {
    let p = PlantParams::benchmark();
    let law = ConstantGain::paper().law();
    let exact = ExactModel::new(&p, Problem::ClosedLoop(law.clone()));
    let err = |n: usize, k: usize| {
        let s = closed_loop_poles(&Plant::new(p.clone(), n), &law).unwrap()[k];
        let (e, _) = exact.refine(s).unwrap();
        (s - e).norm() / e.norm()
    };
    // The first flexible pair (index 2) and the second (index 4).
    for k in [2, 4] {
        let e: Vec<f64> = [4, 8, 16].iter().map(|&n| err(n, k)).collect();
        eprintln!("pole {k}: relative errors at N = 4, 8, 16: {e:?}");
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order > 3.5, "pole {k}: errors {e:?}, order {order}");
        }
    }
}

#[test]
fn tip_mass_and_inertia_enter_both_models_alike() {
    // The tip conditions mu Y''' = m s^2 Y and mu Y'' = -J s^2 Y' against the FE tip DOFs.
    let p = PlantParams {
        tip_mass: 0.05,
        tip_inertia: 2e-3,
        tip_offset: 0.0,
        eta: 0.0,
        ..PlantParams::benchmark()
    };
    let fe = vehicle_modes(&Plant::new(p.clone(), 32)).unwrap();
    let model = ExactModel::new(&p, Problem::FreeHub);
    for m in fe.iter().take(3) {
        let e = refine_hz(&model, m.hz).unwrap();
        assert!((m.hz - e).abs() < 1e-6 * e, "{} vs {e}", m.hz);
    }
    let fe_c = cantilever_hz(&Plant::new(p.clone(), 32)).unwrap();
    let e = refine_hz(&ExactModel::new(&p, Problem::Clamped), fe_c[0]).unwrap();
    assert!((fe_c[0] - e).abs() < 1e-6 * e);
}

#[test]
fn exact_refinement_is_independent_of_the_start() {
    // Newton from 1% away lands on the same root as from the FE pole.
    let p = PlantParams::benchmark();
    let law = ConstantGain::paper().law();
    let exact = ExactModel::new(&p, Problem::ClosedLoop(law.clone()));
    let s = closed_loop_poles(&Plant::new(p, 16), &law).unwrap()[2];
    let (a, _) = exact.refine(s).unwrap();
    let (b, _) = exact.refine(s * Complex::new(1.01, 0.005)).unwrap();
    assert!((a - b).norm() < 1e-12 * a.norm(), "{a} vs {b}");
}

#[test]
fn fe_frequencies_are_upper_bounds_converging_at_order_four() {
    // Rayleigh-Ritz with consistent mass: FE >= exact, and the factored (curvature) solve
    // keeps the order until N = 256, where the plain reduction had lost it to round-off.
    let p = PlantParams {
        eta: 0.0,
        ..PlantParams::benchmark()
    };
    let model = ExactModel::new(&p, Problem::FreeHub);
    let exact: Vec<f64> = vehicle_modes(&Plant::new(p.clone(), 64)).unwrap()[..2]
        .iter()
        .map(|m| refine_hz(&model, m.hz).unwrap())
        .collect();
    let err = |n: usize| -> Vec<f64> {
        let fe = vehicle_modes(&Plant::new(p.clone(), n)).unwrap();
        (0..2).map(|k| (fe[k].hz - exact[k]) / exact[k]).collect()
    };
    let e: Vec<Vec<f64>> = [16, 32, 64, 128].iter().map(|&n| err(n)).collect();
    eprintln!("relative errors of modes 1, 2 at N = 16, 32, 64, 128: {e:?}");
    for k in 0..2 {
        for w in e.windows(2) {
            assert!(w[0][k] > 0.0 && w[1][k] > 0.0, "upper bound: {e:?}");
            let order = (w[0][k] / w[1][k]).log2();
            assert!(order > 3.5, "mode {}: {e:?}", k + 1);
        }
    }
}

#[test]
fn the_energy_coordinate_pencil_keeps_order_four_past_the_assembled_floor() {
    // fig4's slowest pair at N = 64 (dense) and N = 256 (sparse Arnoldi, above the dense
    // limit): the error falls by about 4^4, where the assembled-stiffness pencil's rose.
    let sc = scenario("fig4_pd.toml");
    let law = sc.law.controller().law();
    let model = ExactModel::new(&sc.plant, Problem::ClosedLoop(law.clone()));
    let err = |n: i64| {
        let ov = Overrides {
            elements: Some(n),
            ..Default::default()
        };
        let path = format!("{}/data/scenarios/fig4_pd.toml", env!("CARGO_MANIFEST_DIR"));
        let s =
            Scenario::parse(&std::fs::read_to_string(&path).unwrap(), &path, "fig4", &ov).unwrap();
        let fe = closed_loop_poles(&s.plant(), &law).unwrap()[0];
        let (e, _) = model.refine(fe).unwrap();
        (fe - e).norm() / e.norm()
    };
    let (e64, e256) = (err(64), err(256));
    assert!(
        e256 < 2e-12 && e64 / e256 > 100.0,
        "N = 64: {e64:e}, N = 256: {e256:e}"
    );
}

/// `scenario(file)` at `n` elements.
fn at(file: &str, n: i64) -> Scenario {
    let path = format!("{}/data/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let ov = Overrides {
        elements: Some(n),
        ..Default::default()
    };
    Scenario::parse(&std::fs::read_to_string(&path).unwrap(), &path, file, &ov).unwrap()
}

/// The largest relative difference between the first `got.len()` poles of two lists sorted
/// by `|s|`, and that `got` holds at least `min`.
fn pole_difference(got: &[Complex<f64>], want: &[Complex<f64>], min: usize) -> f64 {
    assert!(
        got.len() >= min && want.len() >= got.len(),
        "{} poles",
        got.len()
    );
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).norm() / b.norm())
        .fold(0.0, f64::max)
}

/// Issue 19: the band Arnoldi path, which `modes` uses from `BAND_ELEMENTS` on, against the
/// dense path at 64 and 128 elements, for every law scenario with a linear loop and for
/// the shape-derivative ablation: the leading run of poles (at least 10), the 8 lowest
/// vehicle and cantilever frequencies, and the vehicle shapes (tip deflection positive in
/// both). Bound 1e-10 relative (the ablation: eps N^4); measured at most 4e-12 (poles),
/// 4e-12 (frequencies) and 7e-10 (the ablation's poles at 128 elements, bound 6e-8);
/// shapes within 1e-8 of their largest entry.
#[test]
fn band_arnoldi_matches_the_dense_spectrum() {
    use slewlab::analysis::modes::{
        cantilever_hz_by, closed_loop_poles_by, vehicle_modes_by, LoopT, Method,
    };
    let none = &mut |_: usize| {};
    for n in [64, 128] {
        for file in [
            "fig4_pd.toml",
            "fig5_filter.toml",
            "fig6_observer.toml",
            "fig9_integral_force.toml",
        ] {
            let sc = at(file, n);
            let plant = sc.plant();
            let law = sc.law.controller().law();
            let mut loops = vec![LoopT::Reaction];
            if file == "fig4_pd.toml" {
                loops.push(LoopT::ShapeDerivatives(
                    plant.derivative_torque_coefficients(),
                    plant.damp_stiff(),
                ));
            }
            for lt in loops {
                let by = |m| closed_loop_poles_by(&plant, &law, lt, m, 20, &mut |_| {}).unwrap();
                let d = pole_difference(&by(Method::Band), &by(Method::Dense), 10);
                // The ablation's pencil holds the assembled stiffness: its round-off is
                // eps N^4 (3.7e-9 at 64 elements), not the energy pencil's eps N^2.
                let bound = match lt {
                    LoopT::Reaction => 1e-10,
                    LoopT::ShapeDerivatives(..) => f64::EPSILON * (n as f64).powi(4),
                };
                eprintln!("{file}, N = {n}, {lt:?}: poles differ by {d:.1e}");
                assert!(d < bound, "{file}, N = {n}, {lt:?}: poles differ by {d:e}");
            }
            if file != "fig4_pd.toml" {
                continue;
            }
            let band = vehicle_modes_by(&plant, Method::Band, 8, none).unwrap();
            let dense = vehicle_modes_by(&plant, Method::Dense, 8, none).unwrap();
            assert!(band.len() >= 8);
            for (k, (b, d)) in band.iter().zip(&dense).take(8).enumerate() {
                assert!((b.hz - d.hz).abs() < 1e-10 * d.hz, "N = {n}, mode {k}");
                let big = d.w.iter().fold(d.theta.abs(), |m, v| m.max(v.abs()));
                let diff =
                    b.w.iter()
                        .zip(&d.w)
                        .fold((b.theta - d.theta).abs(), |m, (x, y)| m.max((x - y).abs()));
                assert!(diff < 1e-8 * big, "N = {n}, shape {k}: {diff:e} of {big:e}");
            }
            let band = cantilever_hz_by(&plant, Method::Band, 8, none).unwrap();
            let dense = cantilever_hz_by(&plant, Method::Dense, 8, none).unwrap();
            for (k, (b, d)) in band.iter().zip(&dense).take(8).enumerate() {
                assert!(
                    (b - d).abs() < 1e-10 * d,
                    "N = {n}, cantilever {k}: {b} vs {d}"
                );
            }
        }
    }
}

/// Issue 19: at 512 and 1024 elements, fig4's band Arnoldi poles against the earlier
/// faer-sparse-LU Arnoldi (`data/reference/poles_fig4_sparse_lu.toml`, commit 289bc41),
/// and the frequencies against faer's sparse LU in the same Arnoldi, to 1e-10 relative.
/// The round-off floor there is about eps N^2 (2.3e-10 at 1024 elements); measured 3.7e-11
/// (poles) and 1.1e-12 (frequencies).
#[test]
fn band_arnoldi_matches_the_sparse_lu_arnoldi_at_512_and_1024() {
    use slewlab::analysis::modes::{
        cantilever_hz_by, closed_loop_poles_by, vehicle_modes_by, LoopT, Method,
    };
    let none = &mut |_: usize| {};
    let path = format!(
        "{}/data/reference/poles_fig4_sparse_lu.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let table: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for mesh in table["mesh"].as_array().unwrap() {
        let n = mesh["elements"].as_integer().unwrap();
        let want: Vec<Complex<f64>> = mesh["poles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let p = p.as_array().unwrap();
                Complex::new(p[0].as_float().unwrap(), p[1].as_float().unwrap())
            })
            .collect();
        let sc = at("fig4_pd.toml", n);
        let plant = sc.plant();
        let law = sc.law.controller().law();
        let got =
            closed_loop_poles_by(&plant, &law, LoopT::Reaction, Method::Band, 16, none).unwrap();
        let d = pole_difference(&got[..16.min(got.len())], &want, 16);
        eprintln!("N = {n}: poles differ from the faer-LU Arnoldi by {d:.1e}");
        assert!(d < 1e-10, "N = {n}: poles differ by {d:e}");
        for (b, s) in [
            (
                cantilever_hz_by(&plant, Method::Band, 8, none).unwrap(),
                cantilever_hz_by(&plant, Method::SparseLu, 8, none).unwrap(),
            ),
            (
                vehicle_modes_by(&plant, Method::Band, 8, none)
                    .unwrap()
                    .iter()
                    .map(|m| m.hz)
                    .collect(),
                vehicle_modes_by(&plant, Method::SparseLu, 8, none)
                    .unwrap()
                    .iter()
                    .map(|m| m.hz)
                    .collect(),
            ),
        ] {
            assert!(b.len() >= 8 && s.len() >= 8);
            let d = b
                .iter()
                .zip(&s)
                .take(8)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs() / y));
            eprintln!("N = {n}: frequencies differ by {d:.1e}");
            assert!(d < 1e-10, "N = {n}: frequencies differ by {d:e}");
        }
    }
}
