use super::*;

fn spec() -> StateSpaceSpec {
    StateSpaceSpec {
        a: 1.0,
        b: 21.0,
        c: 0.3,
        k: 0.55,
        filter: None,
        observer: None,
        prefilter: None,
        ir: 0.25,
        theta0: -1.0,
    }
}

#[test]
fn presets_reproduce_the_closed_forms() {
    // Eq. 72: P_f = T/k1. Eqs. 77-78: S = k/(2 L_o). Eqs. 79-80: R_r = c^2/k.
    let f = StateSpaceLaw::new(StateSpaceSpec {
        filter: Some(PositiveRealFilter::low_pass(0.55, 0.5)),
        ..spec()
    });
    assert!(f.certifies_decrease(), "{}", f.certificate());
    assert!((f.p_f()[(0, 0)] - 0.5 / 0.55).abs() < 1e-14);
    let o = StateSpaceLaw::new(StateSpaceSpec {
        observer: Some(LuenbergerObserver::minimal(1.3, 0.0)),
        ..spec()
    });
    assert!(o.certifies_decrease(), "{}", o.certificate());
    assert!((o.s()[(0, 0)] - 0.55 / 2.6).abs() < 1e-14, "{}", o.s());
    assert!((o.weights_r().0 - 0.55).abs() < 1e-14);
    let p = StateSpaceLaw::new(StateSpaceSpec {
        prefilter: Some(CommandPrefilter::second_order(0.7, 1.3, 1.0, -1.0)),
        ..spec()
    });
    assert!(p.certifies_decrease(), "{}", p.certificate());
    assert!((p.weights_r().1 - 0.09 / 0.55).abs() < 1e-14);
}

#[test]
fn strictly_proper_filter_with_prefilter_fails_condition_54() {
    let l = StateSpaceLaw::new(StateSpaceSpec {
        filter: Some(PositiveRealFilter::low_pass(0.55, 0.5)),
        prefilter: Some(CommandPrefilter::second_order(0.7, 1.0, 1.0, -1.0)),
        ..spec()
    });
    assert!(!l.certifies_decrease());
    let c = l.certificate();
    assert_eq!(c.condition, "Eq. 54/55");
    assert!(c.detail.contains("condition 54 fails"), "{c}");
}

#[test]
fn non_pr_filter_is_refused_as_such() {
    let mut f = PositiveRealFilter::low_pass(0.55, 0.5);
    f.c[(0, 0)] = -1.0;
    let l = StateSpaceLaw::new(StateSpaceSpec {
        filter: Some(f),
        ..spec()
    });
    assert!(
        l.certificate().detail.contains("not positive real"),
        "{}",
        l.certificate()
    );
}

#[test]
fn observer_that_breaks_eq_24_is_refused() {
    let mut o = LuenbergerObserver::minimal(1.0, 0.0);
    o.l2[(0, 0)] = 0.9;
    let l = StateSpaceLaw::new(StateSpaceSpec {
        observer: Some(o),
        ..spec()
    });
    assert!(
        l.failures().iter().any(|f| f.contains("Eq. 24")),
        "{:?}",
        l.failures()
    );
}
