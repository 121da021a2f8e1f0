//! Observed convergence order of the time integration.

mod common;
use common::*;

#[test]
fn newmark_is_second_order_in_dt() {
    // fig4 on a coarse mesh over 2 s; errors against a run with dt / 32, at common times.
    let n = 8;
    let t_end = 2.0;
    let base = 4e-3;
    let (_, reference) = fig4(n, base / 32.0, t_end, 32);
    let th_ref = reference.signal("hub/theta");
    let mut errs = Vec::new();
    for k in 0..3 {
        let f = 1 << k;
        let (_, r) = fig4(n, base / f as f64, t_end, f);
        errs.push(max_diff(r.signal("hub/theta"), th_ref));
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.85..=2.15).contains(&order),
            "observed order {order:.3}, errors {errs:?}"
        );
    }
}
