//! The default run, `slewlab run` and `slewlab resume`: a scenario's simulation with the
//! HDF5 writer and the progress bar as observers, SIGINT/SIGTERM handling and the summary.

use super::args::{ResumeArgs, RunOptions};
use super::input::{load, CliError};
use super::progress::Progress;
use crate::control::Verdict;
use crate::io::sidecar::Sidecar;
use crate::io::{H5File, Hdf5Writer};
use crate::scenario::{Overrides, Scenario};
use crate::sim::{Checkpoint, SimError, Simulation, Status};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The options a run was started with, kept in its file (`run_options`) so that `resume`
/// rebuilds the same model and run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct RunRecord {
    elements: Option<i64>,
    dt: Option<f64>,
    t_end: Option<f64>,
    integrator: Option<String>,
    save_every: u64,
    strict_lyapunov: bool,
    checkpoint_every: u64,
}

impl RunRecord {
    fn overrides(&self) -> Overrides {
        Overrides {
            elements: self.elements,
            dt: self.dt,
            t_end: self.t_end,
            integrator: self.integrator.clone(),
        }
    }
}

pub(super) fn run_scenario(path: Option<&Path>, o: &RunOptions) -> Result<(), CliError> {
    let record = RunRecord {
        elements: o.elements,
        dt: o.dt,
        t_end: o.t_end,
        integrator: o.integrator.clone(),
        save_every: o.save_every,
        strict_lyapunov: o.strict_lyapunov,
        checkpoint_every: o.checkpoint_every,
    };
    let mut sc = load(path, &record.overrides())?;
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-{}.h5", sc.name)));
    // Refuse a clobber or an unwritable path before any work is done.
    let cert = sc.law.controller().certificate();
    if cert.verdict == Verdict::Fails && !o.allow_uncertified {
        return Err(CliError::Input(format!(
            "the law fails its stability condition: {cert}; pass --allow-uncertified to run it anyway"
        )));
    }
    let shapes_every = match o.save_shapes {
        None => None,
        Some(d) if d.is_finite() && d >= sc.config.dt => Some((d / sc.config.dt).round() as u64),
        Some(d) => {
            return Err(CliError::Input(format!(
                "`--save-shapes` = {d}: must be a finite time step, dt = {} s or longer",
                crate::short(sc.config.dt)
            )))
        }
    };
    if o.error_budget && o.checkpoint_every > 0 {
        return Err(CliError::Input(
            "`--error-budget` with `--checkpoint-every`: the budget is made for a run that completes in one go (a resumed run has no companions); store checkpoints in a run of its own".into(),
        ));
    }
    if shapes_every.is_some() && o.checkpoint_every > 0 {
        return Err(CliError::Input(
            "`--save-shapes` with `--checkpoint-every`: a resumed run does not continue the shapes yet; store them in a run of its own".into(),
        ));
    }
    let mut writer = Hdf5Writer::create(&out, &sc.text, o.save_every, o.force)?;
    writer.set_run_options(serde_json::to_string(&record).expect("JSON of plain fields"));
    if let Some(every) = shapes_every {
        writer.set_shapes(every);
    }
    let sim = simulation(&mut sc, &record)?;
    if !o.error_budget {
        return execute(&sc, sim, writer, None, o.quiet, None);
    }
    // The companions run on rayon's pool beside the main run; the budget is written into
    // the file before it takes its final name.
    let source = path.map_or("the default scenario".into(), |p| p.display().to_string());
    let mut budget = super::budget::BudgetObserver::start(&sc, &record.overrides(), &source)?;
    writer.set_finisher(crate::io::budget_finisher(budget.slot()));
    execute(&sc, sim, writer, None, o.quiet, Some(&mut budget)).map_err(|e| match e {
        CliError::Interrupted(m) => CliError::Interrupted(format!(
            "{m} (without the error budget, which is made for a run that completes in one go: run it again with --error-budget)"
        )),
        e => e,
    })?;
    budget.report(o.quiet)
}

/// `slewlab resume FILE.h5`: continues an interrupted (or crashed, `FILE.h5.partial`) run
/// from its checkpoint to t_end, in the same file. The crash-safe checkpoint
/// (`FILE.h5.checkpoint`, [`crate::io::sidecar`]) is preferred to the file's own; a file that
/// a crash left unreadable is rebuilt from it, and the rows before it are reported lost.
pub(super) fn resume(a: &ResumeArgs) -> Result<(), CliError> {
    let mut partial = a.file.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let side = Sidecar::read(&a.file)
        .map_err(|e| CliError::Input(format!("{e}; the files are left as they were")))?;
    let source = if a.file.exists() {
        Some(a.file.clone())
    } else if partial.exists() {
        Some(partial.clone())
    } else {
        None
    };
    let Some(source) = source.or_else(|| side.as_ref().map(|_| partial.clone())) else {
        return Err(CliError::Input(format!(
            "cannot resume {}: no such file (nor {})",
            a.file.display(),
            partial.display()
        )));
    };
    let opened = if source.exists() {
        open_or_extend(&source)
    } else {
        Err("it is missing".to_string())
    };
    let (text, record) = match (&opened, &side) {
        (Ok(f), _) => {
            let status = f.str_attr("", "status").unwrap_or_default();
            if status == "complete" || status == "rebuilt" {
                return Err(CliError::Input(format!(
                    "{} is complete (status {status}): nothing to resume",
                    source.display()
                )));
            }
            if f.has("shapes") {
                return Err(CliError::Input(format!(
                    "{} stores shapes (`--save-shapes`), which a resumed run does not continue yet: run it again with --save-shapes; the file is left as it was",
                    source.display()
                )));
            }
            if !f.has("checkpoint") && side.is_none() {
                return Err(CliError::Input(format!(
                    "{} (status {status}) has no checkpoint: only runs stopped by a signal, or run with --checkpoint-every K, can be resumed",
                    source.display()
                )));
            }
            match &side {
                Some(sc) => (sc.scenario.clone(), record_of(&sc.run_options, &source)?),
                None => (
                    f.str_attr("", "scenario").unwrap_or_default(),
                    record_of(&f.str_attr("", "run_options").unwrap_or_default(), &source)?,
                ),
            }
        }
        (Err(_), Some(sc)) => (sc.scenario.clone(), record_of(&sc.run_options, &source)?),
        (Err(e), None) => {
            return Err(CliError::Input(format!(
                "cannot resume {}: the file cannot be opened ({e}) and there is no checkpoint beside it",
                source.display()
            )))
        }
    };
    drop(opened);
    let stem = a.file.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    let mut sc = Scenario::parse(
        &text,
        &source.display().to_string(),
        stem,
        &record.overrides(),
    )?;
    // The checkpoint is checked against the model before the file is moved or changed.
    let sim = simulation(&mut sc, &record)?;
    let cp = match &side {
        Some(s) => Checkpoint {
            step: s.step,
            values: s.values.clone(),
        },
        None => Hdf5Writer::read_checkpoint(&source)?,
    };
    sim.check_checkpoint(&cp).map_err(|e| match e {
        SimError::Resume(m) => CliError::Input(format!(
            "cannot resume {}: {m}; the file is left as it was",
            source.display()
        )),
        e => CliError::Sim(e),
    })?;
    let json = serde_json::to_string(&record).expect("JSON of plain fields");
    let reopened = if source.exists() {
        Hdf5Writer::reopen_at(&a.file, &source, side.as_ref())
    } else {
        Err(crate::io::OutputError::Lost {
            path: source.clone(),
            reason: "it is missing".into(),
        })
    };
    let (mut writer, cp) = match (reopened, &side) {
        (Ok(w), _) => w,
        (Err(e @ crate::io::OutputError::Lost { .. }), Some(s)) => {
            // The file is lost; its checkpoint is not. A new file from the checkpoint on.
            let before = s.rows - u64::from(s.step.is_multiple_of(s.save_every.max(1))).min(s.rows);
            eprintln!(
                "slewlab: {} cannot be continued ({e}); rebuilding it from {} at step {}: the {before} rows saved before the checkpoint are lost, and the file will say so (status rebuilt, rows_lost)",
                source.display(),
                crate::io::sidecar::path_for(&a.file).display(),
                s.step,
            );
            let _ = std::fs::remove_file(&partial);
            let mut w = Hdf5Writer::create(&a.file, &s.scenario, s.save_every, true)?;
            // `create` clears a stale checkpoint; this one is the run's, and stays until the
            // next replaces it.
            s.write(&a.file).map_err(|e| {
                CliError::Run(format!(
                    "rewriting {}: {e}",
                    crate::io::sidecar::path_for(&a.file).display()
                ))
            })?;
            // The checkpoint's own row, when it was a saved one, starts the new file.
            w.set_rows_lost(before);
            (w, cp)
        }
        (Err(e), _) => return Err(e.into()),
    };
    writer.set_run_options(json);
    execute(&sc, sim, writer, Some(&cp), a.quiet, None)
}

/// Opens a run file; one that a full disk or a file-size limit cut short of its recorded
/// end (HDF5's "truncated file: eof = A, ..., stored_eof = B") is first extended with zeros
/// to B, which makes it readable again: its rows up to the last checkpoint were flushed
/// before that checkpoint was written, and what lies beyond is dropped on resume.
fn open_or_extend(source: &Path) -> Result<H5File, String> {
    let first = match H5File::open(source) {
        Ok(f) => return Ok(f),
        Err(e) => e.to_string(),
    };
    let stored = first
        .split("stored_eof = ")
        .nth(1)
        .and_then(|t| t.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|d| d.parse::<u64>().ok());
    let len = std::fs::metadata(source).map(|m| m.len()).unwrap_or(0);
    match stored {
        Some(eof) if eof > len && eof - len < (1 << 32) => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(source)
                .map_err(|e| format!("{first}; extending it: {e}"))?;
            f.set_len(eof)
                .map_err(|e| format!("{first}; extending it: {e}"))?;
            f.sync_all()
                .map_err(|e| format!("{first}; extending it: {e}"))?;
            eprintln!(
                "slewlab: {} was cut short at {len} of its {eof} bytes (a full disk or a file-size limit); extended with zeros to open it",
                source.display()
            );
            H5File::open(source).map_err(|e| e.to_string())
        }
        _ => Err(first),
    }
}

/// The run's options, from the JSON it recorded.
fn record_of(json: &str, source: &Path) -> Result<RunRecord, CliError> {
    serde_json::from_str(json).map_err(|e| {
        CliError::Input(format!(
            "{}: attribute run_options = {json:?} cannot be read: {e}",
            source.display()
        ))
    })
}

/// The scenario's simulation with the run's own settings.
fn simulation(sc: &mut Scenario, record: &RunRecord) -> Result<Simulation, CliError> {
    sc.config.strict_lyapunov = record.strict_lyapunov;
    sc.config.checkpoint_every = record.checkpoint_every;
    Ok(sc.simulation()?)
}

/// Runs (or continues from `checkpoint`) with SIGINT/SIGTERM handling, a progress bar and the
/// summary on stdout.
fn execute(
    sc: &Scenario,
    mut sim: Simulation,
    mut writer: Hdf5Writer,
    checkpoint: Option<&Checkpoint>,
    quiet: bool,
    extra: Option<&mut dyn crate::sim::Observer>,
) -> Result<(), CliError> {
    // SIGINT and SIGTERM set a flag; the loop finishes its step, and the writer closes the
    // file with every saved step, a checkpoint and status `interrupted`.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .map_err(|e| CliError::Run(format!("cannot install the signal handler: {e}")))?;
    }
    sim.stop_when(stop);
    // A file-size limit (ulimit -f) would kill the process with SIGXFSZ mid-write. Caught,
    // the write fails with EFBIG instead, and the run stops with a message naming the file,
    // its last checkpoint intact.
    signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        Arc::new(AtomicBool::new(false)),
    )
    .map_err(|e| CliError::Run(format!("cannot install the signal handler: {e}")))?;
    let info = sim.info();
    if !quiet {
        println!(
            "slewlab {}: {}, {}",
            env!("CARGO_PKG_VERSION"),
            sc.name,
            info.law
        );
        println!(
            "  mesh {} elements{} ({} DOFs), dt = {} s, {} steps, {}",
            info.elements,
            if sc.grading < 1.0 {
                format!(" graded to the root (grading {})", sc.grading)
            } else {
                String::new()
            },
            info.dofs,
            info.dt,
            info.steps,
            info.scheme
        );
        if let Some(c) = checkpoint {
            println!(
                "  resumed            from step {} (t = {:.6} s)",
                c.step,
                c.step as f64 * info.dt
            );
        }
        println!("  certificate        {}", info.certificate);
        if info.ablation.any() {
            println!(
                "  ABLATION           {}: the monitor's identity no longer holds by design",
                info.ablation.describe()
            );
        }
    }
    let done = checkpoint.map_or(0, |c| c.step);
    let progress = Progress::new(info.steps.saturating_sub(done), &sc.name, quiet);
    let mut ticker = progress.ticker();
    // An extra observer goes first: the budget's fills what the writer writes at the end.
    let s = match (checkpoint, extra) {
        (Some(c), _) => sim.resume(&mut [&mut writer, &mut ticker], c),
        (None, Some(r)) => sim.run(&mut [r, &mut writer, &mut ticker]),
        (None, None) => sim.run(&mut [&mut writer, &mut ticker]),
    };
    progress.finish();
    let s = s.map_err(|e| {
        // A write that failed mid-run (a full disk, a file-size limit): the sidecar holds
        // the last checkpoint, which resume continues from.
        let write = matches!(e, crate::sim::SimError::Observer(_));
        match crate::io::sidecar::Sidecar::read(writer.path()) {
            Ok(Some(c)) if write => CliError::Run(format!(
                "{e}; the last checkpoint (step {}) is intact in {}: once there is room, continue with `slewlab resume {}`",
                c.step,
                crate::io::sidecar::path_for(writer.path()).display(),
                writer.path().display()
            )),
            _ => CliError::from(e),
        }
    })?;
    if !quiet {
        println!(
            "  final theta        {:+.9e} rad at t = {} s",
            s.final_theta, s.final_time
        );
        println!("  peak |tau|         {:.6e} N m", s.peak_tau);
        println!(
            "  {}(0), {}(end)     {:.9e} J, {:.9e} J",
            s.lyapunov_kind, s.lyapunov_kind, s.m0, s.m_end
        );
        println!(
            "  Lyapunov increases max {:.3e} J; {} step(s) above {:.3e} J (round-off tolerance)",
            s.max_increase, s.violations, s.tolerance
        );
        if info.integrator.keeps_identity() {
            println!(
                "  identity residual  {:.2e} |M(0)| (largest |dM - dt rate|)",
                s.max_identity_residual
            );
        } else {
            println!(
                "  numerical damping  {:.2e} |M(0)| (largest |dM - dt rate|; this scheme does not keep the identity)",
                s.max_identity_residual
            );
        }
        if s.sampled {
            println!(
                "  sampled loop       {}; sum of the rises {:.3e} J; {k}(end)/{k}(0) = {:.6e} (sampling is physics: the monitor reports rises and, even with --strict-lyapunov, does not fail the run)",
                match s.first_rise_time {
                    Some(t) => format!("{} first rose at t = {t} s", s.lyapunov_kind),
                    None => format!("{} never rose", s.lyapunov_kind),
                },
                s.sum_of_rises,
                s.m_end / s.m0,
                k = s.lyapunov_kind,
            );
        }
        if s.law_updates > 0 {
            println!(
                "  law updates        {} (the monitor rebased after each)",
                s.law_updates
            );
        }
        let taken = s.steps - done;
        println!(
            "  steps              {}{} in {:.3} s wall ({:.0} steps/s), {} factorizations",
            s.steps,
            if done > 0 {
                format!(" ({taken} after the resume)")
            } else {
                String::new()
            },
            s.wall_seconds,
            taken as f64 / s.wall_seconds.max(1e-9),
            s.factorizations
        );
        println!(
            "  wrote {} (status {})",
            writer.path().display(),
            s.status.word()
        );
    }
    match s.status {
        Status::Complete => Ok(()),
        Status::Diverged { step, time, reason } => Err(CliError::Run(format!(
            "run diverged at step {step}, t = {time:.6} s: {reason}; {} keeps the steps saved so far",
            writer.path().display()
        ))),
        Status::LyapunovViolation(v) => Err(CliError::Run(format!("--strict-lyapunov: {v}"))),
        Status::Interrupted { step, time } if writer.stores_shapes() => {
            Err(CliError::Interrupted(format!(
                "interrupted after step {step}, t = {time:.6} s; {} keeps every saved step and shape, with status interrupted; a run that stores shapes is not resumed yet: run it again with --save-shapes",
                writer.path().display()
            )))
        }
        Status::Interrupted { step, time } => Err(CliError::Interrupted(format!(
            "interrupted after step {step}, t = {time:.6} s; {} keeps every saved step, with status interrupted; continue it with `slewlab resume {}`",
            writer.path().display(),
            writer.path().display()
        ))),
    }
}
