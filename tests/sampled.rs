//! The digital implementation (issue 18): sampled runs against the exact analysis of the
//! sampled loop, the continuous limit, noise, saturation and the input rules.

use slewlab::analysis::decay::log_slope;
use slewlab::analysis::sampled::{modal_plant, settings, spectral_radius, stability_limit};
use slewlab::scenario::{Overrides, Scenario};
use slewlab::sim::record::Recorder;
use slewlab::sim::RunSummary;

fn text(file: &str, edits: &[(&str, &str)]) -> String {
    let path = format!("{}/data/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{file} has no {a:?}");
        text = text.replacen(a, b, 1);
    }
    text
}

fn load(file: &str, edits: &[(&str, &str)], ov: &Overrides) -> Scenario {
    Scenario::parse(&text(file, edits), file, file, ov).unwrap()
}

fn run(sc: &Scenario, every: u64) -> (RunSummary, Recorder) {
    let mut sim = sc.simulation().unwrap();
    let mut rec = Recorder::every(every);
    let s = sim.run(&mut [&mut rec]).unwrap();
    (s, rec)
}

fn at(elements: i64, t_end: f64) -> Overrides {
    Overrides {
        elements: Some(elements),
        t_end: Some(t_end),
        ..Default::default()
    }
}

/// `-d ln M / dt` over `t >= from`.
fn late_rate(rec: &Recorder, from: f64) -> f64 {
    let (t, m) = (rec.signal("time"), rec.signal("lyapunov/M"));
    let i = t.partition_point(|&x| x < from);
    -log_slope(&t[i..], &m[i..])
}

fn period_line(ts: f64) -> String {
    format!("sample_period = {ts}")
}

/// With the period equal to the step, the continuous run comes back at first order in dt:
/// the held torque and the stale T cost O(Ts). Radau IIA, because the trapezoidal rule
/// leaves the stiff Kelvin-Voigt modes ringing at z = -1, and T sampled every step feeds
/// that ringing back with the gain (b - a)/a = 20 (measured: it grows).
#[test]
fn the_continuous_run_is_recovered_at_first_order() {
    let mut err = Vec::new();
    for dt in [0.002, 0.001] {
        let ov = Overrides {
            elements: Some(16),
            t_end: Some(10.0),
            dt: Some(dt),
            integrator: Some("radau".into()),
        };
        let sampled = load(
            "fig4_sampled.toml",
            &[("sample_period = 0.02", &period_line(dt))],
            &ov,
        );
        let cont = Scenario::parse(&text("fig4_pd.toml", &[]), "fig4_pd", "fig4_pd", &ov).unwrap();
        let (_, a) = run(&sampled, 1);
        let (_, b) = run(&cont, 1);
        let d = a
            .signal("hub/theta")
            .iter()
            .zip(b.signal("hub/theta"))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        err.push(d);
    }
    let order = (err[0] / err[1]).log2();
    assert!(err[1] < 3e-4, "{err:?}");
    assert!(
        (0.8..1.2).contains(&order),
        "observed order {order} ({err:?})"
    );
}

/// A sampled run's M decays at the analysis's rate, -2 ln(rho)/Ts, fitted over a late
/// window (100-200 s) where the slowest pair dominates; its oscillation (a period of 18 s)
/// over five periods keeps the fit within 5%.
#[test]
fn a_sampled_run_decays_at_the_analysis_rate() {
    let sc = load("fig4_sampled.toml", &[], &at(16, 200.0));
    let mp = modal_plant(&sc).unwrap();
    let (delay, how) = settings(&sc);
    let rho = spectral_radius(&mp, sc.law.controller().as_ref(), 0.02, delay, how);
    let predicted = -2.0 * rho.ln() / 0.02;
    let (s, rec) = run(&sc, 100);
    let fitted = late_rate(&rec, 100.0);
    assert!(
        (fitted / predicted - 1.0).abs() < 0.05,
        "fitted {fitted}, predicted {predicted}"
    );
    // Sampling is physics: M rises, and the run is not failed for it.
    assert!(s.first_rise_time.is_some() && s.sum_of_rises > 0.0);
}

/// Around the largest stable period: at 0.95 of it M decays, at 1.05 it grows, each at the
/// analysis's rate within 10% over 100-200 s. The growing mode is the 12 rad/s pair; M
/// falls for the first tens of seconds before it shows.
#[test]
fn runs_at_0_95_and_1_05_of_the_limit_decay_and_grow() {
    let sc = load("fig4_sampled.toml", &[], &at(16, 200.0));
    let mp = modal_plant(&sc).unwrap();
    let (delay, how) = settings(&sc);
    let ctrl = sc.law.controller();
    let limit = stability_limit(&mp, ctrl.as_ref(), delay, how, delay, 0.05)
        .period
        .expect("a limit below 0.4 s");
    assert!((0.07..0.09).contains(&limit), "{limit}");
    for (f, grows) in [(0.95, false), (1.05, true)] {
        // Rounded to the step, as a run needs.
        let ts = (f * limit / 1e-3).round() * 1e-3;
        let v = load(
            "fig4_sampled.toml",
            &[("sample_period = 0.02", &period_line(ts))],
            &at(16, 200.0),
        );
        let rho = spectral_radius(&mp, ctrl.as_ref(), ts, delay, how);
        assert_eq!(rho > 1.0, grows, "rho({ts}) = {rho}");
        let predicted = -2.0 * rho.ln() / ts;
        let (s, rec) = run(&v, 100);
        let fitted = late_rate(&rec, 100.0);
        assert!(
            (fitted / predicted - 1.0).abs() < 0.10,
            "Ts = {ts}: fitted {fitted}, predicted {predicted}"
        );
        let m = rec.signal("lyapunov/M");
        let half = m[m.len() / 2];
        assert_eq!(
            s.m_end > half,
            grows,
            "Ts = {ts}: M(100 s) {half}, M(end) {}",
            s.m_end
        );
    }
}

/// Both ways of stepping a held torque converge to the same sampled run: Newmark with its
/// acceleration restarted at every torque change, and Radau IIA. Radau converges at its
/// third order. Newmark converges more slowly (measured 2.2e-5, 8.9e-6 and 2.3e-6 rad at
/// dt = 1, 0.5 and 0.25 ms): each torque change excites the stiff Kelvin-Voigt modes, which
/// the trapezoidal rule leaves ringing instead of damping, and the sampled T picks the
/// ringing up. Both stay far below the sampling's own effect.
#[test]
fn newmark_with_restarts_and_radau_converge_to_one_run() {
    let sc = |i: &str, dt: f64| {
        let ov = Overrides {
            elements: Some(16),
            t_end: Some(30.0),
            integrator: Some(i.into()),
            dt: Some(dt),
        };
        load("fig4_sampled.toml", &[], &ov)
    };
    let every = |dt: f64| (1e-3 / dt).round() as u64;
    let theta = |i: &str, dt: f64| run(&sc(i, dt), every(dt)).1.signal("hub/theta").to_vec();
    let reference = theta("radau", 2.5e-4);
    let diff = |x: &[f64]| {
        x.iter()
            .zip(&reference)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    let (r1, r2) = (diff(&theta("radau", 1e-3)), diff(&theta("radau", 5e-4)));
    let (n1, n2) = (diff(&theta("newmark", 1e-3)), diff(&theta("newmark", 5e-4)));
    assert!(r1 < 1e-9 && r1 / r2 > 6.0, "Radau {r1} {r2}");
    assert!(n1 < 5e-5 && n1 / n2 > 1.8, "Newmark {n1} {n2}");
    let ov = Overrides {
        elements: Some(16),
        t_end: Some(30.0),
        integrator: Some("radau".into()),
        ..Default::default()
    };
    let cont = Scenario::parse(&text("fig4_pd.toml", &[]), "fig4_pd", "fig4_pd", &ov).unwrap();
    let sampling = diff(run(&cont, 1).1.signal("hub/theta"));
    assert!(
        n1 < 0.01 * sampling,
        "{n1} against the sampling's {sampling}"
    );
}

/// A seed reproduces its run to the bit; another seed gives another run.
#[test]
fn a_seed_reproduces_its_run() {
    let ov = at(8, 2.0);
    let thetas = |seed: &str| {
        let sc = load("fig6_digital.toml", &[("seed = 20261217", seed)], &ov);
        run(&sc, 1).1.signal("hub/torque").to_vec()
    };
    let (a, b, c) = (
        thetas("seed = 20261217"),
        thetas("seed = 20261217"),
        thetas("seed = 7"),
    );
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.iter().zip(&c).any(|(x, y)| x != y));
}

/// The applied torque never exceeds the limit, and reaches it.
#[test]
fn the_applied_torque_never_exceeds_the_limit() {
    let sc = load("fig4_saturated.toml", &[], &at(16, 10.0));
    let (s, rec) = run(&sc, 1);
    let peak = rec
        .signal("hub/torque")
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(peak <= 0.1, "{peak}");
    assert_eq!(s.peak_tau, 0.1, "the command saturates");
}

/// The delay and the hold, as the README states them.
#[test]
fn the_delay_holds_the_torque_for_one_sample() {
    // fig6_digital: delay = Ts, so the torque of the first sample acts from t = Ts; on
    // [0, Ts) the torque is 0.
    let sc = load("fig6_digital.toml", &[], &at(8, 0.05));
    let (_, rec) = run(&sc, 1);
    let (t, tau) = (rec.signal("time"), rec.signal("hub/torque"));
    for (x, v) in t.iter().zip(tau) {
        if *x < 0.0105 {
            assert_eq!(*v, 0.0, "t = {x}");
        }
    }
    assert!(tau.iter().any(|v| *v != 0.0));
    // Within a period the recorded torque is constant (held), changing only at
    // t_k + delay.
    for w in 1..t.len() {
        let k = (t[w - 1] / 0.01).round();
        if (t[w - 1] - k * 0.01).abs() > 1e-9 {
            assert_eq!(tau[w], tau[w - 1], "t = {}", t[w]);
        }
    }
}

/// A period or delay that is not a multiple of dt is refused, naming both.
#[test]
fn non_multiples_of_dt_are_refused() {
    for (old, edit, key) in [
        (
            "sample_period = 0.02",
            "sample_period = 0.0105",
            "implementation.sample_period",
        ),
        ("delay = 0.0 ", "delay = 0.0015 ", "implementation.delay"),
        ("delay = 0.0 ", "delay = 0.03 ", "implementation.delay"),
    ] {
        let t = text("fig4_sampled.toml", &[(old, edit)]);
        let e = Scenario::parse(&t, "f", "f", &Overrides::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{e}");
        assert!(e.contains("dt") || e.contains("sample_period"), "{e}");
    }
    // 0.3 / 0.1 is a multiple, to a relative 1e-9.
    let t = text(
        "fig4_sampled.toml",
        &[
            ("sample_period = 0.02", "sample_period = 0.3"),
            ("dt = 0.001", "dt = 0.1"),
        ],
    );
    Scenario::parse(&t, "f", "f", &Overrides::default()).unwrap();
}

/// The reference table of `scripts/sampled_reference.py`.
fn reference() -> toml::Value {
    let path = format!(
        "{}/data/reference/sampled_fig4.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The largest stable period of fig4's sampled loop (Eq. 71, b = 21, ZOH, T at t_k-),
/// without and with a 10 ms delay, within 1e-4 relative of the independent Ritz reference
/// (its own error 1e-9), at 16 and 64 elements. Measured: 3.3e-7 at 64 elements without the
/// delay.
#[test]
fn the_stability_limit_matches_the_independent_reference() {
    let r = reference();
    for lim in r["limit"].as_array().unwrap() {
        let delay = lim["delay"].as_float().unwrap();
        let want = lim["max_stable_period"].as_float().unwrap();
        for n in [16, 64] {
            let sc = load(
                "fig4_sampled.toml",
                &[("delay = 0.0 ", &format!("delay = {delay} "))],
                &at(n, 1.0),
            );
            let mp = modal_plant(&sc).unwrap();
            let (d, how) = settings(&sc);
            assert_eq!(d, delay);
            let got = stability_limit(&mp, sc.law.controller().as_ref(), d, how, d, 0.05)
                .period
                .unwrap();
            let rel = (got / want - 1.0).abs();
            assert!(
                rel < 1e-4,
                "N = {n}, delay {delay}: {got} against {want} ({rel:.2e})"
            );
        }
    }
}

/// The three sampled poles of largest modulus at Ts = 0.02 s and 64 elements, one per
/// conjugate pair, within 1e-6 of the reference (measured: 1.7e-11).
#[test]
fn the_sampled_poles_match_the_independent_reference() {
    let r = reference();
    let p = &r["poles"];
    let ts = p["sample_period"].as_float().unwrap();
    let sc = load("fig4_sampled.toml", &[], &at(64, 1.0));
    let mp = modal_plant(&sc).unwrap();
    let (d, how) = settings(&sc);
    let z =
        slewlab::analysis::sampled::sampled_poles(&mp, sc.law.controller().as_ref(), ts, d, how);
    let upper: Vec<_> = z.iter().filter(|z| z.im >= 0.0).take(3).collect();
    for (got, want) in upper.iter().zip(p["z"].as_array().unwrap()) {
        let w = want.as_array().unwrap();
        let (re, im) = (w[0].as_float().unwrap(), w[1].as_float().unwrap());
        let dist = ((got.re - re).powi(2) + (got.im - im).powi(2)).sqrt();
        assert!(dist < 1e-6, "{got} against {re} {im}i: {dist:.2e}");
    }
}

/// export-ss's (A, B, C, D), closed with Eq. 71 here (T = l0 S0 - M0 from the exported
/// outputs, the algebraic loop through D solved), give `modes`' closed-loop poles: to 1e-9
/// relative at 8 elements (measured 2.8e-11). The assembled A spans N^4 in scale, so a dense
/// eigensolver loses accuracy as the mesh is refined, even balanced (9e-9 at 16 elements,
/// LAPACK 1.7e-9; 1.5e-6 at 32), which `modes` avoids by its energy coordinates.
#[test]
fn the_exported_state_space_closed_with_eq71_gives_the_modes_poles() {
    use slewlab::analysis::export::{close, law_blocks, open_loop};
    use slewlab::analysis::modes::closed_loop_poles;
    let sc = load("fig4_pd.toml", &[], &at(8, 1.0));
    let plant = sc.plant();
    let ss = open_loop(&plant).unwrap();
    // The root element's consistent mass makes S0 jump with tau: D is O(h), not 0.
    assert!(ss.d[2].abs() > 1e-6, "{}", ss.d[2]);
    let ctrl = sc.law.controller();
    let f = close(&ss, &law_blocks(ctrl.as_ref()));
    let dense = slewlab::solvers::eigen::eigenvalues(&f).unwrap();
    let mut poles = closed_loop_poles(&plant, &ctrl.law()).unwrap();
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    for s in poles.iter().take(8) {
        let near = dense
            .iter()
            .map(|p| (p - s).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(near / s.norm() < 1e-9, "{s}: {:.2e}", near / s.norm());
    }
}

/// A law with a state: fig6_digital's observer, with a one-sample delay (delay = Ts, so T
/// at t_k- sees the torque of two samples before) and neither noise nor quantization, decays
/// at the analysis's rate under both discretizations of its state. The analysis and the run
/// share only the law's discretization; the plant, the loop and the delay's bookkeeping are
/// each their own.
#[test]
fn a_sampled_observer_decays_at_the_analysis_rate_under_zoh_and_tustin() {
    for how in ["zoh", "tustin"] {
        let sc = load(
            "fig6_digital.toml",
            &[
                ("angle_resolution = ", "# angle_resolution = "),
                ("force_noise = 0.001 ", "force_noise = 0.0 "),
                (
                    "discretization = \"zoh\"",
                    &format!("discretization = \"{how}\""),
                ),
            ],
            &at(16, 200.0),
        );
        let imp = sc.implementation.unwrap();
        assert_eq!(imp.delay, imp.sample_period);
        let mp = modal_plant(&sc).unwrap();
        let (delay, d) = settings(&sc);
        let rho = spectral_radius(
            &mp,
            sc.law.controller().as_ref(),
            imp.sample_period,
            delay,
            d,
        );
        let predicted = -2.0 * rho.ln() / imp.sample_period;
        let (_, rec) = run(&sc, 100);
        let fitted = late_rate(&rec, 100.0);
        assert!(
            (fitted / predicted - 1.0).abs() < 0.05,
            "{how}: fitted {fitted}, predicted {predicted}"
        );
    }
}
