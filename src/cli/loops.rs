//! `slewlab loop`: the loop broken at the torque input on the FE model
//! ([`crate::analysis::margins`]): its margins, the passivity checks the theory needs, a
//! check that `1 + L` vanishes at the closed-loop poles, the HDF5 file of the response, and
//! Bode and Nyquist PNGs.

use super::args::LoopArgs;
use super::input::{beams_share_damping, linear_model_only, load, refuse_existing, CliError};
use crate::analysis::design::certify::decay_rate_found;
use crate::analysis::margins::{log_grid, margins_on, Loop, Margins};
use crate::io::TableFile;
use crate::plot::{lines, loglog, Series};
use crate::scenario::Overrides;
use nalgebra::Complex;
use std::path::PathBuf;

/// The least real part over the grid of a transfer that should be positive real, and where.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Passivity {
    min_re: f64,
    at_rad_s: f64,
}

fn passivity(omegas: &[f64], v: &[Complex<f64>]) -> Passivity {
    let (i, re) = v
        .iter()
        .map(|x| x.re)
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, f64::NAN));
    Passivity {
        min_re: re,
        at_rad_s: omegas[i],
    }
}

pub fn run(a: &LoopArgs) -> Result<(), CliError> {
    let (lo, hi) = match &a.omega {
        None => (1e-2, 1e3),
        Some(s) => {
            let bad = || {
                CliError::Input(format!(
                    "`--omega` = {s}: the form is LOW..HIGH in rad/s, 0 < LOW < HIGH, e.g. 0.01..1000"
                ))
            };
            let (l, h) = s.split_once("..").ok_or_else(bad)?;
            let (l, h): (f64, f64) = (
                l.trim().parse().map_err(|_| bad())?,
                h.trim().parse().map_err(|_| bad())?,
            );
            if !(l > 0.0 && h > l && h.is_finite()) {
                return Err(bad());
            }
            (l, h)
        }
    };
    if a.points < 10 {
        return Err(CliError::Input(format!(
            "`--points` = {}: at least 10 frequencies are needed to bracket the crossovers",
            a.points
        )));
    }
    let ov = Overrides {
        elements: a.elements,
        ..Default::default()
    };
    let sc = load(Some(&a.scenario), &ov)?;
    crate::cli::input::one_weight(&sc, "the loop's frequency response")?;
    linear_model_only(&sc, "the loop's frequency response")?;
    beams_share_damping(&sc, "the loop's frequency response")?;
    if sc.implementation.is_some() {
        return Err(CliError::Input(format!(
            "{}: the scenario has an [implementation] (a sampled law): `loop` is the continuous law's; see `modes --sample-period` for the sampled loop",
            sc.name
        )));
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-loop-{}.h5", sc.name)));
    let stem = out.with_extension("");
    let bode = PathBuf::from(format!("{}_bode.png", stem.display()));
    let nyquist = PathBuf::from(format!("{}_nyquist.png", stem.display()));
    let phase_png = PathBuf::from(format!("{}_phase.png", stem.display()));
    refuse_existing(&[&out, &bode, &phase_png, &nyquist], a.force)?;
    let ctrl = sc.law.controller();
    let plant = sc.plant();
    let lp = Loop::new(&plant, ctrl.law(), ctrl.weights())?;
    let omegas = log_grid(lo, hi, a.points);
    let resp = omegas
        .iter()
        .map(|&w| lp.at(Complex::new(0.0, w)))
        .collect::<Result<Vec<_>, _>>()?;
    // The grid's L brackets the crossovers too.
    let ls: Vec<Complex<f64>> = resp.iter().map(|r| r.l).collect();
    let m = margins_on(&|w| lp.l(w), &omegas, &ls)?;
    let (wa, wb) = lp.weights;
    let s_g: Vec<Complex<f64>> = resp.iter().map(|r| r.s * r.g_theta).collect();
    let z_s: Vec<Complex<f64>> = resp.iter().map(|r| r.g_t / (r.s * r.g_theta)).collect();
    let shaped: Vec<Complex<f64>> = resp
        .iter()
        .map(|r| r.s * r.g_theta / (Complex::new(wa, 0.0) + r.g_t * (wb - wa)))
        .collect();
    let pr = [
        ("s G_theta", passivity(&omegas, &s_g)),
        ("T / thetadot", passivity(&omegas, &z_s)),
        ("s G_theta / (a + (b - a) G_T)", passivity(&omegas, &shaped)),
    ];
    // 1 + L at the slowest closed-loop poles, which it must vanish at.
    let (_, poles) =
        decay_rate_found(&plant, &ctrl.law()).map_err(|e| CliError::Run(e.to_string()))?;
    let at_poles = poles
        .iter()
        .map(|&s| lp.at(s).map(|r| (Complex::new(1.0, 0.0) + r.l).norm()))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .fold(0.0, f64::max);
    let high: Vec<(f64, f64)> = [1e3, 1e4, 1e5]
        .iter()
        .map(|&w| lp.l(w).map(|l| (w, l.norm())))
        .collect::<Result<_, _>>()?;
    let t = TableFile::create(&out, a.force)?;
    t.attr("/", "software", "slewlab")?;
    t.attr("/", "kind", "loop")?;
    t.attr("/", "scenario", &sc.text)?;
    t.dataset("omega", &omegas, "rad/s", "frequencies")?;
    let parts =
        |v: &dyn Fn(&crate::analysis::margins::Response) -> Complex<f64>| -> (Vec<f64>, Vec<f64>) {
            (
                resp.iter().map(|r| v(r).re).collect(),
                resp.iter().map(|r| v(r).im).collect(),
            )
        };
    for (name, units, what, f) in [
        (
            "L",
            "1",
            "the loop broken at the torque input",
            &(|r: &crate::analysis::margins::Response| r.l) as &dyn Fn(&_) -> _,
        ),
        (
            "G_theta",
            "rad/(N m)",
            "theta / tau",
            &|r: &crate::analysis::margins::Response| r.g_theta,
        ),
        (
            "G_T",
            "1",
            "T / tau, T = l0 S0 - M0",
            &|r: &crate::analysis::margins::Response| r.g_t,
        ),
    ] {
        let (re, im) = parts(f);
        t.dataset(
            &format!("{name}/re"),
            &re,
            units,
            &format!("Re of {what} at i omega"),
        )?;
        t.dataset(
            &format!("{name}/im"),
            &im,
            units,
            &format!("Im of {what} at i omega"),
        )?;
    }
    t.dataset(
        "margins/gain_crossovers",
        &m.crossovers.iter().map(|c| c.omega).collect::<Vec<_>>(),
        "rad/s",
        "every |L| = 1, refined by root-finding",
    )?;
    t.dataset(
        "margins/phase_margins",
        &m.crossovers
            .iter()
            .map(|c| c.phase_margin_deg)
            .collect::<Vec<_>>(),
        "deg",
        "arg(-L) at each gain crossover",
    )?;
    t.num("margins", "modulus_margin", m.modulus_margin)?;
    t.num("margins", "modulus_margin_omega", m.modulus_omega)?;
    t.num("margins", "delay_margin_s", m.delay_margin)?;
    t.num("margins", "gain_margin_upper", m.gain_margin_upper)?;
    t.num(
        "margins",
        "gain_margin_lower",
        m.gain_margin_lower.unwrap_or(f64::NAN),
    )?;
    t.finish()?;
    let mag: Vec<(f64, f64)> = omegas
        .iter()
        .zip(&resp)
        .map(|(w, r)| (*w, r.l.norm()))
        .collect();
    let phase: Vec<(f64, f64)> = omegas
        .iter()
        .zip(&resp)
        .map(|(w, r)| (w.log10(), r.l.arg().to_degrees()))
        .collect();
    loglog(
        &bode,
        &format!("{}: |L(i omega)|", sc.name),
        "omega (rad/s)",
        "|L|",
        &[Series {
            name: "|L|".into(),
            points: mag,
        }],
    )
    .and_then(|_| {
        lines(
            &phase_png,
            &format!("{}: arg L(i omega)", sc.name),
            "log10 omega (rad/s)",
            "arg L (deg)",
            &[Series {
                name: "arg L".into(),
                points: phase,
            }],
            &[],
        )
    })
    .and_then(|_| {
        // Beyond |L| = 5 the curve is drawn on that circle, so that it stays continuous.
        let ny: Vec<(f64, f64)> = resp
            .iter()
            .map(|r| {
                let k = (5.0 / r.l.norm()).min(1.0);
                (k * r.l.re, k * r.l.im)
            })
            .collect();
        let circle: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let t = i as f64 / 200.0 * std::f64::consts::TAU;
                (
                    -1.0 + m.modulus_margin * t.cos(),
                    m.modulus_margin * t.sin(),
                )
            })
            .collect();
        lines(
            &nyquist,
            &format!(
                "{}: Nyquist of L (|L| > 5 drawn at 5), modulus-margin circle about -1",
                sc.name
            ),
            "Re L",
            "Im L",
            &[
                Series {
                    name: "L(i omega)".into(),
                    points: ny,
                },
                Series {
                    name: "modulus margin".into(),
                    points: circle,
                },
            ],
            &[Series {
                name: "-1".into(),
                points: vec![(-1.0, 0.0)],
            }],
        )
    })
    .map_err(|e| CliError::Run(e.to_string()))?;
    if a.json {
        let j = serde_json::json!({
            "scenario": sc.name,
            "elements": sc.elements,
            "omega_range_rad_s": [lo, hi],
            "phase_margins_deg": m.crossovers.iter().map(|c| c.phase_margin_deg).collect::<Vec<_>>(),
            "gain_crossovers_rad_s": m.crossovers.iter().map(|c| c.omega).collect::<Vec<_>>(),
            "modulus_margin": m.modulus_margin,
            "modulus_margin_omega_rad_s": m.modulus_omega,
            "delay_margin_s": finite(m.delay_margin),
            "gain_margins": {"upper": finite(m.gain_margin_upper), "lower": m.gain_margin_lower},
            "phase_crossovers_rad_s": m.phase_crossovers.iter().map(|p| p.0).collect::<Vec<_>>(),
            "positive_real_min_re": pr.iter().map(|(n, p)| (n.to_string(), serde_json::json!({"min_re": p.min_re, "at_rad_s": p.at_rad_s}))).collect::<serde_json::Map<_, _>>(),
            "max_abs_1_plus_L_at_slowest_poles": at_poles,
            "abs_L_high_frequency": high.iter().map(|(w, l)| (format!("{w}"), serde_json::json!(l))).collect::<serde_json::Map<_, _>>(),
        });
        println!("{}", serde_json::to_string_pretty(&j).expect("JSON"));
    } else {
        print_table(&sc.name, sc.elements, lo, hi, &m, &pr, at_poles, &high);
    }
    if !a.json {
        println!(
            "wrote {}, {}, {} and {}",
            out.display(),
            bode.display(),
            phase_png.display(),
            nyquist.display()
        );
    }
    Ok(())
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::json!("inf")
    }
}

#[allow(clippy::too_many_arguments)]
fn print_table(
    name: &str,
    elements: usize,
    lo: f64,
    hi: f64,
    m: &Margins,
    pr: &[(&str, Passivity)],
    at_poles: f64,
    high: &[(f64, f64)],
) {
    println!("loop of {name} broken at the torque input, FE model with {elements} elements, omega in [{lo}, {hi}] rad/s");
    println!(
        "{:>24} {:>22}",
        "gain crossover (rad/s)", "phase margin (deg)"
    );
    for c in &m.crossovers {
        println!("{:>24.12} {:>22.10}", c.omega, c.phase_margin_deg);
    }
    println!(
        "modulus margin: min |1 + L| = {:.12} at {:.10} rad/s",
        m.modulus_margin, m.modulus_omega
    );
    println!("delay margin: {:.12} s", m.delay_margin);
    match (m.phase_crossovers.is_empty(), m.gain_margin_lower) {
        (true, _) => {
            println!("gain margins: no phase crossover in the range: upper inf, lower none")
        }
        (false, lower) => println!(
            "gain margins: upper {:.10}, lower {}",
            m.gain_margin_upper,
            lower.map_or("none".into(), |l| format!("{l:.10}"))
        ),
    }
    for (n, p) in pr {
        println!(
            "positive real on the grid: {n}: min Re = {:.3e} at {:.4} rad/s{}",
            p.min_re,
            p.at_rad_s,
            if p.min_re >= 0.0 {
                ""
            } else {
                "  (NOT positive real)"
            }
        );
    }
    println!(
        "|1 + L| at the slowest closed-loop poles: at most {at_poles:.1e} (it vanishes there)"
    );
    println!(
        "|L| at high frequency: {} (the continuum's tends to 0; the FE model's to its O(h) feedthrough)",
        high.iter().map(|(w, l)| format!("{l:.4e} at {w:e}")).collect::<Vec<_>>().join(", ")
    );
}
