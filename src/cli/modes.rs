//! `slewlab modes`: the FE model's frequencies and poles, and with `--exact` the exact
//! roots of the continuum model next to them ([`crate::analysis::modes::spectrum`]), as a
//! table or JSON.

use super::args::ModesArgs;
use super::input::{linear_model_only, load, CliError};
use super::progress::Progress;
use crate::analysis::modes::{spectrum, Stage, BAND_ELEMENTS};
use crate::scenario::Overrides;
use crate::sim::AlgebraicLoop;
use nalgebra::Complex;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

pub fn run(args: &ModesArgs) -> Result<(), CliError> {
    let ov = Overrides {
        elements: args.elements,
        ..Default::default()
    };
    let sc = load(Some(&args.scenario), &ov)?;
    crate::cli::input::one_weight(&sc, "`modes`")?;
    if let Some(omega) = args.spin {
        return spinning(&sc, omega, args);
    }
    if let Some(ts) = args.sample_period {
        return sampled(&sc, ts, args);
    }
    linear_model_only(&sc, "`modes`")?;
    let plant = sc.plant();
    let count = args.count as usize;
    // Arnoldi steps on a terminal (band path, from BAND_ELEMENTS on), after a second.
    let bar = Progress::new(0, "", args.quiet);
    let mut stage = None;
    let mut on_step = |st: Stage, k: usize, budget: usize| {
        if stage != Some(st) {
            stage = Some(st);
            bar.restart(budget as u64, &format!("{} (Arnoldi steps)", st.label()));
        }
        bar.set_position(k as u64);
    };
    let sp = spectrum(&sc, count, args.exact, &mut on_step);
    bar.finish();
    let sp = sp.map_err(|e| CliError::Run(e.to_string()))?;
    let (modes, cant, poles) = (&sp.modes, &sp.cantilever_hz, &sp.poles);
    let (ex_open, ex_cant, ex_poles) =
        (&sp.exact_open_hz, &sp.exact_cantilever_hz, &sp.exact_poles);
    let ab = sc.config.ablation;
    let band = plant.elements() >= BAND_ELEMENTS;
    let method = if band { "band_arnoldi" } else { "dense" };

    if args.json {
        let pair = |s: &Complex<f64>| vec![s.re, s.im];
        let mut j = serde_json::json!({
            "scenario": sc.name,
            "elements": sc.elements,
            "method": method,
            "open_loop_hz": modes.iter().map(|m| m.hz).collect::<Vec<_>>(),
            "open_loop_shapes": modes.iter().take(count).map(|m| serde_json::json!({"theta": m.theta, "w": m.w})).collect::<Vec<_>>(),
            "node_x": crate::plant::Mechanics::node_positions(&plant),
            "cantilever_hz": cant,
            "closed_loop_poles": poles.iter().map(pair).collect::<Vec<_>>(),
        });
        if args.exact {
            j["exact_open_loop_hz"] = serde_json::json!(ex_open);
            j["exact_cantilever_hz"] = serde_json::json!(ex_cant);
            j["exact_closed_loop_poles"] = serde_json::json!(ex_poles
                .iter()
                .map(|p: &Option<Complex<f64>>| p.as_ref().map(pair))
                .collect::<Vec<_>>());
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&j).expect("JSON of numbers")
        );
        return Ok(());
    }

    println!(
        "slewlab modes: {}, {} elements{}, law {}",
        sc.name,
        sc.elements_label(),
        if sc.grading < 1.0 {
            format!(" graded ({})", sc.grading)
        } else {
            String::new()
        },
        sc.law.controller().describe()
    );
    if band {
        println!(
            "shift-invert Arnoldi on the pivoted band ({BAND_ELEMENTS} elements and more): the {count} lowest of each"
        );
    }
    let hz_table = |title: &str, fe: &[f64], ex: &[Option<f64>]| {
        println!("\n{title}");
        if args.exact {
            println!(
                "  {:>3}  {:>20}  {:>20}  {:>10}",
                "#", "FE (Hz)", "exact (Hz)", "rel. diff"
            );
        } else {
            println!("  {:>3}  {:>20}", "#", "FE (Hz)");
        }
        for (i, f) in fe.iter().take(count).enumerate() {
            match ex.get(i) {
                Some(Some(e)) => println!(
                    "  {:>3}  {f:>20.12e}  {e:>20.12e}  {:>10.2e}",
                    i + 1,
                    rel(*f, *e)
                ),
                Some(None) => println!("  {:>3}  {f:>20.12e}  {:>20}", i + 1, "(no convergence)"),
                None => println!("  {:>3}  {f:>20.12e}", i + 1),
            }
        }
    };
    let fe_open: Vec<f64> = modes.iter().map(|m| m.hz).collect();
    hz_table(
        "vehicle (free hub, undamped) frequencies, rigid rotation excluded",
        &fe_open,
        ex_open,
    );
    println!("  mode shapes (mass-normalized): hub rotation and tip deflection");
    // Each beam's tip node, in its own frame.
    let tips: Vec<usize> = plant.parts().map(|b| (b.offset + b.dofs) / 2 - 1).collect();
    for (i, m) in modes.iter().take(count).enumerate() {
        let w: Vec<String> = tips
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let name = if tips.len() == 1 {
                    "w(tip)".to_string()
                } else {
                    format!("w(tip {})", k + 1)
                };
                format!("{name} = {:+.6e} m", m.w[t])
            })
            .collect();
        println!(
            "  {:>3}  theta = {:+.6e} rad, {}",
            i + 1,
            m.theta,
            w.join(", ")
        );
    }
    hz_table(
        "cantilever (clamped hub, undamped) frequencies",
        cant,
        ex_cant,
    );
    if ab.any() {
        println!("\nABLATION: {}", ab.describe());
        if ab.algebraic_loop == AlgebraicLoop::Lagged {
            println!("  a lagged loop is a discrete delay with no continuous-time pencil; the poles below close the loop implicitly");
        }
    }
    println!("\nclosed-loop poles, sorted by |s| (1/s)");
    let blind = crate::analysis::modes::hub_blind(&plant, &poles[..poles.len().min(count)])
        .map_err(|e| CliError::Run(e.to_string()))?;
    for (i, s) in poles.iter().take(count).enumerate() {
        let tag = if blind[i] { "  hub-blind" } else { "" };
        let zeta = if s.norm() > 0.0 {
            -s.re / s.norm()
        } else {
            0.0
        };
        let fe = format!("{:+.12e} {:+.12e}i", s.re, s.im);
        match ex_poles.get(i) {
            Some(Some(e)) => println!(
                "  {:>3}  FE {fe}  exact {:+.12e} {:+.12e}i  rel. diff {:.2e}  zeta {zeta:.4}{tag}",
                i + 1,
                e.re,
                e.im,
                (s - e).norm() / e.norm()
            ),
            Some(None) => println!(
                "  {:>3}  FE {fe}  exact (no convergence)  zeta {zeta:.4}{tag}",
                i + 1
            ),
            None => println!(
                "  {:>3}  {fe}  |s| = {:.6e}  zeta {zeta:.4}{tag}",
                i + 1,
                s.norm()
            ),
        }
    }
    let n_blind = blind.iter().filter(|&&b| b).count();
    if n_blind > 0 {
        println!(
            "  {n_blind} of these (hub-blind) are a beam's own clamped modes: they move no hub angle and no torque on the hub\n  (equal beams in antisymmetry), so no law of theta, thetadot and T reaches them; they decay only by the beams'\n  own damping, and with eta = 0 not at all: the loop is then stable but not asymptotically stable"
        );
    }
    if poles.len() < count {
        let bk = plant.damp_stiff();
        let cluster = if bk > 0.0 {
            format!(
                ", such as the Kelvin-Voigt poles' accumulation at s = -1/bk = {} 1/s",
                crate::short(-1.0 / bk)
            )
        } else {
            String::new()
        };
        println!(
            "  ({} of the {count} asked: Arnoldi converged the slowest {} in a row and stopped at a cluster it does not separate{cluster})",
            poles.len(),
            poles.len()
        );
    }
    for (what, got) in [("vehicle", modes.len()), ("cantilever", cant.len())] {
        if got < count {
            println!("  ({got} of the {count} {what} frequencies asked converged)");
        }
    }
    Ok(())
}

// `modes --spin`: the frequencies about the steady spin.
fn spinning(sc: &crate::scenario::Scenario, omega: f64, args: &ModesArgs) -> Result<(), CliError> {
    if args.exact {
        return Err(CliError::Input(
            "`--exact` refines the linear model's values; it does not combine with `--spin`".into(),
        ));
    }
    let Some(p) = sc.exact_plant() else {
        return Err(CliError::Input(format!(
            "{}: `--spin` = {}: needs plant.model = \"nonlinear\" or \"linear_softening\" \
             (the linear model has no centrifugal effects), not \"{}\"",
            sc.name,
            crate::short(omega),
            sc.model.name()
        )));
    };
    let s = crate::analysis::spin::spinning_modes(&p, omega, args.count as usize)?;
    if args.json {
        let j = serde_json::json!({
            "scenario": sc.name,
            "model": sc.model.name(),
            "elements": sc.elements,
            "spin": omega,
            "spinning_hz": s.hz,
            "unstable_growth_rates": s.unstable,
            "tip_axial": s.tip_axial,
            "root_axial_force": s.root_tension,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&j).expect("JSON of numbers")
        );
        return Ok(());
    }
    println!(
        "slewlab modes --spin: {}, {} elements, model {}, hub held at {omega} rad/s",
        sc.name,
        sc.elements,
        sc.model.name()
    );
    println!(
        "  steady state     tip stretch {:.6e} m, root tension {:.6e} N ({} Newton iterations)",
        s.tip_axial, s.root_tension, s.iterations
    );
    for (i, f) in s.hz.iter().enumerate() {
        println!(
            "  mode {:>3}  {:>16.9e} Hz  {:>16.9e} rad/s",
            i + 1,
            f,
            2.0 * std::f64::consts::PI * f
        );
    }
    for r in &s.unstable {
        println!(
            "  UNSTABLE  growth rate {r:.6e} 1/s: the spin has overcome the bending stiffness"
        );
    }
    Ok(())
}

// `modes --sample-period`: the sampled closed loop's eigenvalues.
fn sampled(sc: &crate::scenario::Scenario, ts: f64, args: &ModesArgs) -> Result<(), CliError> {
    if args.exact {
        return Err(CliError::Input(
            "`--exact` refines continuous-time values; it does not combine with `--sample-period`"
                .into(),
        ));
    }
    let l = crate::analysis::sampled::sampled_loop(sc, ts)?;
    if args.json {
        let j = serde_json::json!({
            "scenario": sc.name,
            "elements": sc.elements,
            "sample_period": l.period,
            "delay": l.delay,
            "discretization": l.discretization.name(),
            "sampled_poles": l.poles.iter().map(|z| vec![z.re, z.im]).collect::<Vec<_>>(),
            "sampled_spectral_radius": l.spectral_radius,
            "torque_feedthrough": l.feedthrough,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&j).expect("JSON of numbers")
        );
        return Ok(());
    }
    println!(
        "slewlab modes --sample-period: {}, {} elements, law {}",
        sc.name,
        sc.elements_label(),
        sc.law.controller().describe()
    );
    println!(
        "  Ts = {} s, delay {} s, {} on the law's states; T sampled at t_k- (torque feedthrough to T {:.6e})",
        crate::short(l.period),
        crate::short(l.delay),
        l.discretization.name(),
        l.feedthrough
    );
    println!(
        "  spectral radius {:.12} ({})",
        l.spectral_radius,
        if (l.spectral_radius - 1.0).abs() < 1e-12 {
            "1 to round-off: the period is too short for the decay over it to show".to_string()
        } else if l.spectral_radius < 1.0 {
            format!(
                "stable; decay rate ln(rho)/Ts = {:.6e} 1/s",
                l.spectral_radius.ln() / l.period
            )
        } else {
            "UNSTABLE".to_string()
        }
    );
    println!("\nsampled poles, largest |z| first");
    for (i, z) in l.poles.iter().take(args.count as usize).enumerate() {
        println!(
            "  {:>3}  {:+.12e} {:+.12e}i  |z| = {:.12e}",
            i + 1,
            z.re,
            z.im,
            z.norm()
        );
    }
    Ok(())
}
