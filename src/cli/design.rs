//! `slewlab design`: the certified search of [`crate::analysis::design`], its designed
//! scenario (the input with the law's keys replaced at full precision, and a comment block
//! saying how it was found), the HDF5 history of every evaluation, the PNGs, and the table
//! comparing the initial and the designed law.

use super::args::DesignArgs;
use super::input::{load, png_beside, refuse_existing, stop_on_signals, CliError};
use super::progress::Progress;
use crate::analysis::design::{
    fragility, search, Aggregate, Constraint, Evaluation, Metric, Objective, Optimizer, Options,
    Outcome, Problem, Status, Var, FILTER, METRICS,
};
use crate::io::{OutputError, TableFile};
use crate::plot::{lines, Series};
use crate::scenario::Overrides;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn run(a: &DesignArgs) -> Result<(), CliError> {
    let vars: Vec<Var> = a
        .vary
        .iter()
        .map(|s| Var::parse_all(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::Input)?
        .into_iter()
        .flatten()
        .collect();
    let objective = Objective::parse(&a.objective).map_err(CliError::Input)?;
    let constraints = a
        .constraint
        .iter()
        .map(|s| Constraint::parse(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::Input)?;
    let optimizer = Optimizer::parse(&a.optimizer).map_err(CliError::Input)?;
    if !(a.sd_tolerance >= 0.0 && a.sd_tolerance.is_finite()) {
        return Err(CliError::Input(format!(
            "`--sd-tolerance` = {}: must be a finite number >= 0",
            a.sd_tolerance
        )));
    }
    if let Some(o) = &a.out {
        if matches!(o.extension().and_then(|e| e.to_str()), Some("h5" | "png")) {
            return Err(CliError::Input(format!(
                "`--out` = {}: it names the designed scenario (a .toml); its .h5 and .png go beside it",
                o.display()
            )));
        }
    }
    if a.multistart < 1 {
        return Err(CliError::Input(format!(
            "`--multistart` = {}: at least 1 start",
            a.multistart
        )));
    }
    let ov = Overrides {
        elements: a.elements,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    crate::cli::input::one_weight(&base, "`design`")?;
    crate::cli::input::beams_share_damping(&base, "`design`")?;
    let source = a.scenario.display().to_string();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.designed.toml", base.name)));
    let h5 = out.with_extension("h5");
    refuse_existing(&[&out, &h5], a.force)?;
    let png = png_beside(&out, a.force)?;
    // Two gains: the evaluated points and the path of the best, beside it.
    let path_png = (vars.len() == 2).then(|| {
        png.with_file_name(format!(
            "{}_path.png",
            png.file_stem().and_then(|s| s.to_str()).unwrap_or("design")
        ))
    });
    if let Some(p) = &path_png {
        refuse_existing(&[p], a.force)?;
    }
    let mut problem = Problem::new(base, &source, vars, objective, constraints, ov)?;
    if let Some(r) = &a.robust {
        let agg = Aggregate::parse(r).map_err(CliError::Input)?;
        problem = problem.robust(agg, a.samples, a.sample_seed.unwrap_or(a.seed))?;
    }
    let opts = Options {
        optimizer,
        budget: a.budget,
        multistart: a.multistart,
        seed: a.seed,
        polish: !a.no_polish,
        sd_tolerance: a.sd_tolerance,
    };
    let progress = Progress::counting(a.budget as u64, "design", "evaluations", a.quiet);
    let stop = stop_on_signals()?;
    let t0 = Instant::now();
    let outcome = search(&problem, &opts, &stop, &|n| progress.set_position(n as u64));
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    let Some(best) = outcome.best.clone() else {
        if outcome.interrupted {
            return Err(CliError::Interrupted(format!(
                "interrupted after {} evaluations, before any point was feasible; nothing written",
                outcome.history.len()
            )));
        }
        let why: Vec<String> = std::iter::once(&outcome.initial)
            .chain(outcome.history.iter())
            .take(3)
            .map(|e| e.why.clone())
            .collect();
        return Err(CliError::Run(format!(
            "no feasible point in {} evaluations and the initial one; the first were infeasible because: {}",
            outcome.history.len(),
            why.join("; ")
        )));
    };
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let report = Report::new(&problem, &outcome, &best);
    // The files first: a closed stdout loses no design.
    let text = designed_text(&problem, &best, &report, &command)?;
    write_new(&out, &text, a.force)?;
    write_history(&h5, a.force, &problem, &outcome, &text)?;
    draw(&png, path_png.as_deref(), &problem, &outcome)
        .map_err(|e| CliError::Run(e.to_string()))?;
    print_table(&problem, &outcome, &best, &report, wall);
    println!(
        "wrote {}, {} and {}{}",
        out.display(),
        h5.display(),
        png.display(),
        path_png
            .as_ref()
            .map_or(String::new(), |p| format!(" ({})", p.display()))
    );
    if outcome.interrupted {
        return Err(CliError::Interrupted(format!(
            "interrupted after {} evaluations: {} holds the best point so far",
            outcome.history.len(),
            out.display()
        )));
    }
    Ok(())
}

/// What the comment block and the table say of the best point.
struct Report {
    active_bounds: Vec<String>,
    active_constraints: Vec<String>,
    certificate: String,
    decay: String,
    polish: String,
    fragility: Vec<(f64, f64)>,
}

impl Report {
    fn new(problem: &Problem, outcome: &Outcome, best: &Evaluation) -> Self {
        let active_bounds = problem
            .vars
            .iter()
            .zip(&best.params)
            .filter_map(|(v, &x)| {
                let tol = 1e-9 * (v.hi - v.lo);
                if (x - v.lo).abs() <= tol {
                    Some(format!("{} at its lower bound {}", v.key, v.lo))
                } else if (x - v.hi).abs() <= tol {
                    Some(format!("{} at its upper bound {}", v.key, v.hi))
                } else {
                    None
                }
            })
            .collect();
        let active_constraints = problem
            .constraints
            .iter()
            .filter(|c| {
                let v = best.metrics.get(c.metric);
                (v - c.bound).abs() <= 1e-3 * c.bound.abs().max(1e-9)
            })
            .map(|c| c.text.clone())
            .collect();
        let certificate = problem
            .scenario_at(&best.params)
            .map(|s| {
                let c = s.law.controller().certificate();
                format!("{} holds: {}", c.condition, c.detail)
            })
            .unwrap_or_default();
        let decay = match &best.decay {
            Some(d) => match d.margin {
                Some(m) => format!(
                    "no closed-loop pole right of Re s = {:.12} (-decay rate + {m:e} |decay rate|), counted by the argument principle in {} determinants",
                    -d.alpha + m * d.alpha.abs().max(1e-12),
                    d.points
                ),
                None => "not certified by counting".into(),
            },
            None => "not evaluated (the objective does not use it)".into(),
        };
        let names: Vec<String> = problem.vars.iter().map(|v| v.key.clone()).collect();
        let polish = match &outcome.polish {
            Some(p) => match &p.adopted {
                Some(c) => format!(
                    "{}: s0 = {:.15}{}; the conditions hold to {:.1e} of Phi's scale, Newton's last relative step {:.1e}",
                    c.structure.describe(&names),
                    c.s0,
                    if c.omegas.is_empty() {
                        String::new()
                    } else {
                        format!(
                            ", pairs at +-{}",
                            c.omegas.iter().map(|w| format!("{w:.9}i")).collect::<Vec<_>>().join(", +-")
                        )
                    },
                    c.residual,
                    c.step
                ),
                None => format!("not adopted: {}", p.note),
            },
            None => "not run (it runs for a decay_rate objective alone, not robust, with a budget, uninterrupted and without --no-polish)".into(),
        };
        let fragility = if problem
            .objective
            .terms
            .iter()
            .any(|t| t.1 == Metric::DecayRate)
        {
            let alpha = best.metrics.get(Metric::DecayRate);
            [1e-6, 1e-3]
                .iter()
                .map(|&r| (r, fragility(problem, &best.params, alpha, r)))
                .collect()
        } else {
            Vec::new()
        };
        Self {
            active_bounds,
            active_constraints,
            certificate,
            decay,
            polish,
            fragility,
        }
    }
}

fn print_table(problem: &Problem, outcome: &Outcome, best: &Evaluation, r: &Report, wall: f64) {
    let init = &outcome.initial;
    let polished = outcome
        .history
        .iter()
        .filter(|e| e.phase == "polish")
        .count();
    println!(
        "design of {} ({}): objective {} over {} (box), {} evaluations{} in {:.2} s",
        problem.base.name,
        problem.base.law.controller().equation(),
        problem.objective.text,
        problem
            .vars
            .iter()
            .map(|v| format!("{} in [{}, {}]", v.key, v.lo, v.hi))
            .collect::<Vec<_>>()
            .join(", "),
        outcome.history.len() - polished,
        if polished > 0 {
            format!(" + {polished} for the polish")
        } else {
            String::new()
        },
        wall
    );
    if let Some(r) = &problem.robust {
        println!(
            "robust: every metric the {} over {} samples of [uncertainty] (seed {})",
            r.aggregate.name(),
            r.samples.len(),
            r.seed
        );
    }
    println!("{:>16} {:>24} {:>24}", "", "initial", "designed");
    for (v, (a, b)) in problem
        .vars
        .iter()
        .zip(init.params.iter().zip(&best.params))
    {
        println!(
            "{:>16} {:>24} {:>24}",
            v.key,
            format!("{a}"),
            format!("{b}")
        );
    }
    let show = |e: &Evaluation, m: Metric| {
        let v = e.metrics.get(m);
        if v.is_nan() {
            "-".to_string()
        } else {
            format!("{v:.10}")
        }
    };
    for m in METRICS {
        if problem.objective.terms.iter().any(|t| t.1 == m)
            || problem.constraints.iter().any(|c| c.metric == m)
        {
            println!(
                "{:>16} {:>24} {:>24}",
                m.name(),
                show(init, m),
                show(best, m)
            );
        }
    }
    let obj = |e: &Evaluation| {
        if e.feasible() {
            format!("{:.10}", e.objective)
        } else {
            "infeasible".into()
        }
    };
    println!("{:>16} {:>24} {:>24}", "minimized", obj(init), obj(best));
    if !init.feasible() {
        println!("initial point infeasible: {}", init.why);
    }
    println!("certificate: {}", r.certificate);
    println!("decay rate: {}", r.decay);
    println!("polish: {}", r.polish);
    for (rel, lost) in &r.fragility {
        println!("fragility: gains x (1 + {rel:e}) lose {lost:.3e} 1/s of decay rate");
    }
    if !r.active_bounds.is_empty() {
        println!("active bounds: {}", r.active_bounds.join("; "));
    }
    if !r.active_constraints.is_empty() {
        println!("active constraints: {}", r.active_constraints.join("; "));
    }
    let infeasible = outcome.history.iter().filter(|e| !e.feasible()).count();
    println!(
        "{infeasible} of the {} evaluations infeasible (their reasons are in the HDF5 history; a decay rate is counted where it improved on the best so far)",
        outcome.history.len()
    );
}

/// The designed scenario: the comment block, then the input with the varied keys' values
/// replaced in place (comments kept), written with Rust's shortest round-trip formatting so
/// that the file gives back the very same binary64 gains.
fn designed_text(
    problem: &Problem,
    best: &Evaluation,
    r: &Report,
    command: &str,
) -> Result<String, CliError> {
    // A general filter rewrites the law's table (comments are lost there); plain keys are
    // replaced in place.
    let mut body = if problem.filter().is_some() {
        problem.text_at(&best.params).map_err(CliError::Run)?
    } else {
        problem.base.text.clone()
    };
    for (v, &x) in problem
        .vars
        .iter()
        .zip(&best.params)
        .filter(|(v, _)| !v.key.starts_with(FILTER))
    {
        let (table, key) = crate::analysis::gains::split_key(&v.key);
        body = replace_key(&body, table, key, x).map_or_else(
            || crate::analysis::gains::with_value(&body, table, key, x).map_err(CliError::Run),
            Ok,
        )?;
    }
    // The values must come back to the bit.
    let doc: toml::Value =
        toml::from_str(&body).map_err(|e| CliError::Run(format!("designed scenario: {e}")))?;
    for (v, &x) in problem
        .vars
        .iter()
        .zip(&best.params)
        .filter(|(v, _)| !v.key.starts_with(FILTER))
    {
        let back = crate::analysis::gains::value_in(&doc, &v.key);
        if back.map(f64::to_bits) != Some(x.to_bits()) {
            return Err(CliError::Run(format!(
                "designed scenario: {} does not read back as {x:?}",
                crate::analysis::gains::qualified(&v.key)
            )));
        }
    }
    let mut head = String::new();
    let mut line = |s: String| {
        head.push_str("# ");
        head.push_str(&s);
        head.push('\n');
    };
    line(format!(
        "Designed by slewlab {} `design`.",
        env!("CARGO_PKG_VERSION")
    ));
    line(format!("command: {command}"));
    line(format!(
        "objective: {} = {:.15} (minimized; decay_rate enters with a minus sign)",
        problem.objective.text, best.objective
    ));
    for m in METRICS {
        let v = best.metrics.get(m);
        if !v.is_nan() {
            line(format!("  {} = {v:.15} {}", m.name(), m.units()));
        }
    }
    if let Some(rb) = &problem.robust {
        line(format!(
            "robust: each metric the {} over {} samples of [uncertainty], seed {}",
            rb.aggregate.name(),
            rb.samples.len(),
            rb.seed
        ));
    }
    line(format!(
        "varied: {}",
        problem
            .vars
            .iter()
            .zip(&best.params)
            .map(|(v, x)| {
                let key = crate::analysis::gains::qualified(&v.key);
                format!("{key} = {x:?} in [{}, {}]", v.lo, v.hi)
            })
            .collect::<Vec<_>>()
            .join(", ")
    ));
    line(format!(
        "active bounds: {}",
        if r.active_bounds.is_empty() {
            "none".into()
        } else {
            r.active_bounds.join("; ")
        }
    ));
    line(format!(
        "constraints: {}; active: {}",
        if problem.constraints.is_empty() {
            "none".to_string()
        } else {
            problem
                .constraints
                .iter()
                .map(|c| c.text.clone())
                .collect::<Vec<_>>()
                .join(", ")
        },
        if r.active_constraints.is_empty() {
            "none".into()
        } else {
            r.active_constraints.join(", ")
        }
    ));
    line(format!("certificate: {}", r.certificate));
    line(format!("decay rate: {}", r.decay));
    line(format!("polish: {}", r.polish));
    for (rel, lost) in &r.fragility {
        line(format!(
            "fragility: gains x (1 + {rel:e}) lose {lost:.3e} 1/s of decay rate"
        ));
    }
    line(
        "The gains are written in full (shortest round-trip) precision: at coalescing poles".into(),
    );
    line("the decay rate falls like |gain error|^(1/multiplicity), so do not round them.".into());
    head.push('\n');
    Ok(head + &body)
}

/// `text` with `[TABLE]`'s `key` (dotted: `[TABLE.SUB]`'s, or `K.KEY` for the K-th
/// `[[TABLE]]` entry) set to `x` in place, keeping the line's comment; `None` where the key is
/// not written as a plain `key = value` line (a list's entry, `law.b.2`), which the caller
/// sets by re-writing the file.
fn replace_key(text: &str, table: &str, key: &str, x: f64) -> Option<String> {
    let (table, name) = match key.rsplit_once('.') {
        Some((t, n)) => (format!("{table}.{t}"), n),
        None => (table.to_string(), key),
    };
    let mut current = String::new();
    let mut entries = std::collections::HashMap::<String, usize>::new();
    let mut done = false;
    let mut out = String::with_capacity(text.len() + 32);
    for l in text.split_inclusive('\n') {
        let t = l.trim();
        if t.starts_with('[') {
            let array = t.starts_with("[[");
            current = t
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .replace(' ', "");
            // `[[beam]]`: its entries are `beam.1`, `beam.2`, ... in file order.
            if array {
                let k = entries.entry(current.clone()).or_insert(0);
                *k += 1;
                current = format!("{current}.{k}");
            }
        }
        if !done && current == table {
            if let Some((lhs, rhs)) = l.split_once('=') {
                if lhs.trim() == name && !t.starts_with('#') {
                    let comment = rhs.find('#').map(|i| &rhs[i..]).unwrap_or("");
                    let comment = comment.trim_end_matches(['\n', '\r']);
                    let newline = if l.ends_with('\n') { "\n" } else { "" };
                    let sep = if comment.is_empty() { "" } else { "   " };
                    out.push_str(&format!("{lhs}= {x:?}{sep}{comment}{newline}"));
                    done = true;
                    continue;
                }
            }
        }
        out.push_str(l);
    }
    done.then_some(out)
}

fn write_new(path: &Path, text: &str, force: bool) -> Result<(), CliError> {
    if path.exists() && !force {
        return Err(OutputError::Exists(path.to_path_buf()).into());
    }
    let tmp = path.with_extension("toml.partial");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            CliError::Output(OutputError::Write {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })
        })
}

fn write_history(
    path: &Path,
    force: bool,
    problem: &Problem,
    outcome: &Outcome,
    designed: &str,
) -> Result<(), CliError> {
    let h = &outcome.history;
    let t = TableFile::create(path, force)?;
    t.attr("/", "software", "slewlab")?;
    t.attr("/", "kind", "design")?;
    t.attr("/", "scenario", &problem.base.text)?;
    t.attr("/", "designed", designed)?;
    t.attr("/", "objective", &problem.objective.text)?;
    t.attr(
        "/",
        "constraints",
        &problem
            .constraints
            .iter()
            .map(|c| c.text.clone())
            .collect::<Vec<_>>()
            .join("\n"),
    )?;
    for v in &problem.vars {
        let col: Vec<f64> = h
            .iter()
            .map(|e| e.params[problem.vars.iter().position(|w| w.key == v.key).unwrap()])
            .collect();
        let path = format!("evaluations/params/{}", v.key);
        t.dataset(
            &path,
            &col,
            "law units",
            &format!(
                "{} at each evaluation",
                crate::analysis::gains::qualified(&v.key)
            ),
        )?;
        t.num(&path, "low", v.lo)?;
        t.num(&path, "high", v.hi)?;
    }
    let col = |f: &dyn Fn(&Evaluation) -> f64| h.iter().map(f).collect::<Vec<f64>>();
    t.dataset(
        "evaluations/objective",
        &col(&|e| e.objective),
        "1",
        "the value minimized (NaN where infeasible)",
    )?;
    t.dataset(
        "evaluations/feasible",
        &col(&|e| f64::from(u8::from(e.feasible()))),
        "1",
        "1 where every certificate and constraint holds",
    )?;
    t.dataset(
        "evaluations/status",
        &col(&|e| e.status.code()),
        "1",
        "0 feasible, 1 invalid scenario or failed run, 2 law certificate fails, 3 decay rate not certified by counting, 4 a constraint violated",
    )?;
    t.dataset(
        "evaluations/start",
        &col(&|e| {
            if e.start == usize::MAX {
                -1.0
            } else {
                e.start as f64
            }
        }),
        "1",
        "the multistart index (-1: the polish)",
    )?;
    t.dataset(
        "evaluations/certified_margin",
        &col(&|e| e.decay.as_ref().and_then(|d| d.margin).unwrap_or(f64::NAN)),
        "1",
        "delta of the counting certificate, no pole right of -decay_rate (1 - delta); NaN where not counted",
    )?;
    for m in METRICS {
        t.dataset(
            &format!("evaluations/{}", m.name()),
            &col(&|e| e.metrics.get(m)),
            m.units(),
            &format!("{} at each evaluation (NaN where not computed)", m.name()),
        )?;
    }
    let why: Vec<String> = h
        .iter()
        .enumerate()
        .filter(|(_, e)| e.status != Status::Feasible)
        .map(|(i, e)| format!("{i}: {}", e.why))
        .collect();
    t.attr("evaluations", "why", &why.join("\n"))?;
    t.finish()?;
    Ok(())
}

/// The best value so far against the evaluation count; for two gains, a second PNG of the
/// points evaluated and the path of the best.
fn draw(
    png: &Path,
    path_png: Option<&Path>,
    problem: &Problem,
    outcome: &Outcome,
) -> Result<(), crate::plot::PlotError> {
    // The initial point first (evaluation 0), then the search's, as made.
    let evals: Vec<&Evaluation> = std::iter::once(&outcome.initial)
        .chain(outcome.history.iter())
        .collect();
    let mut best = f64::INFINITY;
    let mut path = Vec::new();
    let mut conv = Vec::new();
    for (i, e) in evals.iter().enumerate() {
        if e.feasible() && e.objective < best {
            best = e.objective;
            path.push((e.params.clone(), i));
        }
        if best.is_finite() {
            conv.push((i as f64, best));
        }
    }
    let all: Vec<(f64, f64)> = evals
        .iter()
        .enumerate()
        .filter(|(_, e)| e.feasible())
        .map(|(i, e)| (i as f64, e.objective))
        .collect();
    lines(
        png,
        &format!(
            "design of {}: {}",
            problem.base.name, problem.objective.text
        ),
        "evaluation",
        "minimized objective",
        &[Series {
            name: "best so far".into(),
            points: conv,
        }],
        &[Series {
            name: "feasible evaluations".into(),
            points: all,
        }],
    )?;
    if let Some(land) = path_png {
        let pts = |ok: bool| -> Vec<(f64, f64)> {
            evals
                .iter()
                .filter(|e| e.feasible() == ok)
                .map(|e| (e.params[0], e.params[1]))
                .collect()
        };
        lines(
            land,
            &format!(
                "design of {}: evaluated points and the path of the best",
                problem.base.name
            ),
            &problem.vars[0].key,
            &problem.vars[1].key,
            &[Series {
                name: "path of the best".into(),
                points: path.iter().map(|(p, _)| (p[0], p[1])).collect(),
            }],
            &[
                Series {
                    name: "feasible".into(),
                    points: pts(true),
                },
                Series {
                    name: "infeasible".into(),
                    points: pts(false),
                },
            ],
        )?;
    }
    Ok(())
}
