//! Observed convergence orders of the time integrators.

mod common;
use common::*;
use slewlab::control::ConstantGain;
use slewlab::plant::PlantParams;
use slewlab::sim::{InitialState, Integrator, SimConfig};

// fig4 on a coarse mesh over 2 s: the max error in theta at common times against a run with
// dt / 32 of the same scheme, for dt, dt/2, dt/4.
fn observed_orders(integrator: Integrator, base: f64) -> (Vec<f64>, Vec<f64>) {
    let run_at = |dt: f64, every: u64| {
        let mut cfg = SimConfig::new(dt, 2.0);
        cfg.integrator = integrator;
        let init = InitialState {
            theta: THETA0,
            theta_dot: 0.0,
        };
        run(
            PlantParams::benchmark(),
            8,
            Box::new(ConstantGain::paper()),
            init,
            cfg,
            every,
        )
        .1
    };
    let reference = run_at(base / 32.0, 32);
    let errs: Vec<f64> = (0..3)
        .map(|k| {
            let f = 1u64 << k;
            max_diff(
                run_at(base / f as f64, f).signal("hub/theta"),
                reference.signal("hub/theta"),
            )
        })
        .collect();
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("{integrator:?}: errors {errs:?}, observed orders {orders:.3?}");
    (orders, errs)
}

#[test]
fn newmark_is_second_order_in_dt() {
    let (orders, errs) = observed_orders(Integrator::average_acceleration(), 4e-3);
    for o in orders {
        assert!(
            (1.85..=2.15).contains(&o),
            "observed order {o:.3}, errors {errs:?}"
        );
    }
}

#[test]
fn gauss_legendre_is_fourth_order_in_dt() {
    let (orders, errs) = observed_orders(Integrator::GaussLegendre2, 1.6e-2);
    for o in orders {
        assert!(
            (3.7..=4.3).contains(&o),
            "observed order {o:.3}, errors {errs:?}"
        );
    }
}

#[test]
fn radau_iia_is_third_order_in_dt() {
    let (orders, errs) = observed_orders(Integrator::RadauIIA2, 1.6e-2);
    for o in orders {
        assert!(
            (2.7..=3.4).contains(&o),
            "observed order {o:.3}, errors {errs:?}"
        );
    }
}
