//! The `slewlab` command line.
//!
//! Exit status: 0 on success, 2 for bad input (scenario, flags, an output path that
//! cannot be written or exists without `--force`), 1 when a run diverges, breaks the
//! Lyapunov check under `--strict-lyapunov`, or its output fails mid-run, and 130 when
//! SIGINT or SIGTERM stopped it (its file then reads `interrupted` and keeps every saved step).

use crate::control::Verdict;
use crate::io::{Hdf5Writer, OutputError, ReadError};
use crate::scenario::{Overrides, Scenario, ScenarioError};
use crate::sim::{SimError, Simulation, Status};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

#[derive(Parser, Debug)]
#[command(
    name = "slewlab",
    version,
    about = "Verify Lyapunov-based slew controllers against converged hub-beam FE simulations",
    long_about = "slewlab simulates the paper's slewing hub-beam benchmark with Hermite-cubic \
Euler-Bernoulli elements and implicit time stepping (Newmark, HHT, Gauss-Legendre or Radau IIA), monitors the control law's Lyapunov \
function at every step, and writes HDF5.\n\nWith no command it runs the embedded Fig. 4 \
scenario and writes slewlab-fig4_pd.h5 in the working directory.",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunOptions,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a scenario file and write its HDF5 results.
    Run {
        /// Scenario file (TOML); see the README's "Scenario format".
        scenario: PathBuf,
        #[command(flatten)]
        opts: RunOptions,
    },
    /// Natural frequencies and closed-loop poles of a scenario's FE model, optionally
    /// refined to the exact roots of the continuum model.
    Modes(ModesArgs),
    /// Convergence studies: `study mesh` (--elements 4,8,16,...) or `study dt`
    /// (--dt 0.004,0.002,...), run in parallel, with errors, observed orders, the floor,
    /// and costs, as a table, HDF5 and a log-log PNG.
    Study {
        #[command(subcommand)]
        kind: StudyCommand,
    },
    /// The paper's truncated exact-modes model against the converged FE model: maximum
    /// errors of theta, thetadot, M0, S0, tau and M for each number of modes.
    CompareModal(CompareArgs),
    /// Cost per mesh size: microseconds per step, factorization time, peak memory, and the
    /// fitted scaling exponent of the step time in N.
    Bench(BenchArgs),
    /// PNG figures from a slewlab HDF5 file: for a run, the paper's four panels (theta,
    /// thetadot, M0, tau) and the Lyapunov function with its parts; for a study, bench or
    /// modal comparison, its log-log chart.
    Plot(PlotArgs),
    /// Continue an interrupted run (status `interrupted`, or a crashed run's FILE.h5.partial
    /// with a checkpoint) to t_end, in the same file; the result equals that of an
    /// uninterrupted run.
    Resume(ResumeArgs),
    /// Regenerate the paper's Figs. 4-9: run the six embedded scenarios in parallel and
    /// write each one's HDF5 file and figures (figN_*.h5, figN_*.png, figN_*_lyapunov.png).
    Figures(FiguresArgs),
}

/// Options of `plot`.
#[derive(Args, Debug, Clone)]
pub struct PlotArgs {
    /// A file written by `run`, `study`, `bench --out` or `compare-modal`.
    pub file: PathBuf,
    /// Directory for the PNGs [default: the file's directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing PNGs.
    #[arg(long)]
    pub force: bool,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `resume`.
#[derive(Args, Debug, Clone)]
pub struct ResumeArgs {
    /// The run's output file.
    pub file: PathBuf,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `figures`.
#[derive(Args, Debug, Clone)]
pub struct FiguresArgs {
    /// Output directory (created if missing).
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    /// Overwrite existing files there.
    #[arg(long)]
    pub force: bool,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Element counts (comma-separated), run in ascending order.
    #[arg(long, default_value = "1024,4096,16384,65536")]
    pub elements: String,
    /// Time steps per level.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Blocks the steps are timed in; the time per step is the median over the blocks.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
    pub blocks: u64,
    /// Scenario file [default: the embedded fig4].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Time integrator (overrides the scenario's).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Print JSON: {"rows": [{"elements", "dofs", "us_per_step", "factor_ms", "peak_rss_mb"}], "scaling_exponent"}.
    #[arg(long)]
    pub json: bool,
    /// Also write the table to this HDF5 file (`slewlab plot` draws it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
}

/// Options of `compare-modal`.
#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Numbers of flexible modes to keep (comma-separated).
    #[arg(long, default_value = "1,2,4,8")]
    pub modes: String,
    /// Elements of the FE reference.
    #[arg(long, default_value_t = 256)]
    pub elements: i64,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Output HDF5 file [default: slewlab-compare-modal-NAME.h5]; the PNG goes next to it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

/// Which refinement.
#[derive(Subcommand, Debug)]
pub enum StudyCommand {
    /// Refine the mesh at the scenario's (or --dt's) time step.
    Mesh(StudyArgs),
    /// Refine the time step on the scenario's (or --elements') mesh.
    Dt(StudyArgs),
    /// Energy decay: the fitted exponential rate of the monitored function against
    /// 2 |Re| of the slowest closed-loop pole, and the first flexible mode's logarithmic
    /// decrement, for each scenario given.
    Decay(DecayArgs),
    /// A gain sweep: one law parameter over a list of values, run in parallel, with the
    /// certificate, final angle, peak torque and decay of each.
    Gains(GainArgs),
}

/// Options of `study gains`.
#[derive(Args, Debug, Clone)]
pub struct GainArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// The `[law]` key to sweep, e.g. `k`, `c`, `filter.D` (a key of a law table).
    #[arg(long)]
    pub key: String,
    /// Its values (comma-separated; negative values allowed). Variants whose stability
    /// condition fails still run: the sweep reports their certificates.
    #[arg(long, allow_hyphen_values = true)]
    pub values: String,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Number of beam elements (overrides mesh.elements).
    #[arg(long)]
    pub elements: Option<i64>,
    /// Output HDF5 file [default: slewlab-study-gains-NAME.h5].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// Options of `study decay`.
#[derive(Args, Debug, Clone)]
pub struct DecayArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Number of beam elements (overrides mesh.elements).
    #[arg(long)]
    pub elements: Option<i64>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Output HDF5 file [default: slewlab-study-decay.h5].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// Options of `study`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Element counts (mesh study: a comma-separated list, e.g. 4,8,16,32; dt study: one).
    #[arg(long)]
    pub elements: Option<String>,
    /// Time steps in seconds (dt study: a comma-separated list, e.g. 0.004,0.002,0.001;
    /// mesh study: one).
    #[arg(long)]
    pub dt: Option<String>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Time integrator (overrides time.integrator).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Output HDF5 file [default: slewlab-study-KIND-NAME.h5]; the PNG goes next to it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// No progress bar (it shows only on a terminal, after a second).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `modes`.
#[derive(Args, Debug, Clone)]
pub struct ModesArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Number of beam elements (overrides mesh.elements).
    #[arg(long)]
    pub elements: Option<i64>,
    /// How many frequencies and poles to print (and refine with --exact).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub count: u64,
    /// Print JSON: {"open_loop_hz": [...], "cantilever_hz": [...], "closed_loop_poles": [[re, im], ...]}.
    #[arg(long)]
    pub json: bool,
    /// Refine the FE values to the exact roots of the Laplace-domain boundary value problem
    /// and print both, with their differences.
    #[arg(long)]
    pub exact: bool,
}

/// Options shared by `run` and the default run.
#[derive(Args, Debug, Default, Clone)]
pub struct RunOptions {
    /// Number of beam elements (overrides mesh.elements).
    #[arg(long)]
    pub elements: Option<i64>,
    /// Time step in seconds (overrides time.dt).
    #[arg(long)]
    pub dt: Option<f64>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Time integrator (overrides time.integrator): newmark (average acceleration, exact
    /// Lyapunov identity), hht, gauss (2-stage Gauss-Legendre, order 4, exact identity) or
    /// radau (2-stage Radau IIA, order 3, L-stable; the scenarios' choice).
    #[arg(long)]
    pub integrator: Option<String>,
    /// Output file [default: slewlab-NAME.h5 in the working directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Save every K-th step (and t = 0).
    #[arg(long = "save-every", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub save_every: u64,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Fail on any step that increases the Lyapunov function by more than its round-off
    /// tolerance: 1e-12 times max(|M(0)|, the size M's rounding is proportional to)
    /// (reported, not enforced, under HHT, which does not keep the identity).
    #[arg(long = "strict-lyapunov")]
    pub strict_lyapunov: bool,
    /// Run a law whose stability condition fails (the HDF5 file records it).
    #[arg(long = "allow-uncertified")]
    pub allow_uncertified: bool,
    /// Store the full state in the output file every K steps (group `checkpoint`), so that
    /// `slewlab resume` can continue the run after a crash. A run stopped by SIGINT or
    /// SIGTERM always stores one. 0: only then.
    #[arg(long = "checkpoint-every", default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What can end a CLI call early.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}")]
    Run(String),
    /// Stopped by SIGINT or SIGTERM; exits 130, as shells expect of an interrupted job.
    #[error("{0}")]
    Interrupted(String),
}

impl CliError {
    /// The exit status: 2 for input errors, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_)
            | CliError::Scenario(_)
            | CliError::Output(_)
            | CliError::Read(_) => 2,
            CliError::Sim(_) | CliError::Run(_) => 1,
            CliError::Interrupted(_) => 130,
        }
    }
}

/// Runs the CLI with parsed arguments.
pub fn main_with(cli: Cli) -> ExitCode {
    let result = match cli.command {
        None => run_scenario(None, &cli.run),
        Some(Command::Run { scenario, opts }) => run_scenario(Some(&scenario), &opts),
        Some(Command::Modes(args)) => crate::modes_cli::run(&args),
        Some(Command::Study { kind }) => crate::study_cli::run(&kind),
        Some(Command::CompareModal(args)) => crate::compare_cli::run(&args),
        Some(Command::Bench(args)) => crate::bench_cli::run(&args),
        Some(Command::Plot(args)) => crate::plot_cli::run(&args),
        Some(Command::Figures(args)) => crate::plot_cli::figures(&args),
        Some(Command::Resume(args)) => resume(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slewlab: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

pub(crate) fn load(path: Option<&Path>, ov: &Overrides) -> Result<Scenario, CliError> {
    let Some(path) = path else {
        return Ok(Scenario::default_fig4(ov)?);
    };
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::Input(format!("cannot read scenario {}: {e}", path.display())))?;
    let text = String::from_utf8(bytes).map_err(|_| {
        CliError::Input(format!(
            "scenario {} is not UTF-8 text (a TOML file is expected)",
            path.display()
        ))
    })?;
    if text.trim().is_empty() {
        return Err(CliError::Input(format!(
            "scenario {} is empty",
            path.display()
        )));
    }
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    Ok(Scenario::parse(
        &text,
        &path.display().to_string(),
        stem,
        ov,
    )?)
}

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

fn run_scenario(path: Option<&Path>, o: &RunOptions) -> Result<(), CliError> {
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
    let mut writer = Hdf5Writer::create(&out, &sc.text, o.save_every, o.force)?;
    writer.set_run_options(serde_json::to_string(&record).expect("JSON of plain fields"));
    let sim = simulation(&mut sc, &record)?;
    execute(&sc, sim, writer, None, o.quiet)
}

/// `slewlab resume FILE.h5`: continues an interrupted (or crashed, `FILE.h5.partial`) run
/// from its checkpoint to t_end, in the same file.
fn resume(a: &ResumeArgs) -> Result<(), CliError> {
    let mut partial = a.file.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let source = if a.file.exists() {
        a.file.clone()
    } else if partial.exists() {
        partial.clone()
    } else {
        return Err(CliError::Input(format!(
            "cannot resume {}: no such file (nor {})",
            a.file.display(),
            partial.display()
        )));
    };
    let (text, record) = {
        let f = crate::io::H5File::open(&source)?;
        let status = f.str_attr("", "status").unwrap_or_default();
        if status == "complete" {
            return Err(CliError::Input(format!(
                "{} is complete (status complete): nothing to resume",
                source.display()
            )));
        }
        if !f.has("checkpoint") {
            return Err(CliError::Input(format!(
                "{} (status {status}) has no checkpoint: only runs stopped by a signal, or run with --checkpoint-every K, can be resumed",
                source.display()
            )));
        }
        let json = f.str_attr("", "run_options").unwrap_or_default();
        let record: RunRecord = serde_json::from_str(&json).map_err(|e| {
            CliError::Input(format!(
                "{}: attribute run_options = {json:?} cannot be read: {e}",
                source.display()
            ))
        })?;
        (f.str_attr("", "scenario").unwrap_or_default(), record)
    };
    let stem = a.file.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    let mut sc = Scenario::parse(
        &text,
        &source.display().to_string(),
        stem,
        &record.overrides(),
    )?;
    // The checkpoint is checked against the model before the file is moved or changed.
    let sim = simulation(&mut sc, &record)?;
    let cp = Hdf5Writer::read_checkpoint(&source)?;
    sim.check_checkpoint(&cp).map_err(|e| match e {
        SimError::Resume(m) => CliError::Input(format!(
            "cannot resume {}: {m}; the file is left as it was",
            source.display()
        )),
        e => CliError::Sim(e),
    })?;
    let (mut writer, cp) = Hdf5Writer::reopen(&a.file, &source)?;
    writer.set_run_options(serde_json::to_string(&record).expect("JSON of plain fields"));
    execute(&sc, sim, writer, Some(&cp), a.quiet)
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
    checkpoint: Option<&crate::sim::Checkpoint>,
    quiet: bool,
) -> Result<(), CliError> {
    // SIGINT and SIGTERM set a flag; the loop finishes its step, and the writer closes the
    // file with every saved step, a checkpoint and status `interrupted`.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .map_err(|e| CliError::Run(format!("cannot install the signal handler: {e}")))?;
    }
    sim.stop_when(stop);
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
            info.integrator.describe()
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
    let progress = crate::progress::Progress::new(info.steps.saturating_sub(done), &sc.name, quiet);
    let mut ticker = progress.ticker();
    let s = match checkpoint {
        Some(c) => sim.resume(&mut [&mut writer, &mut ticker], c),
        None => sim.run(&mut [&mut writer, &mut ticker]),
    };
    progress.finish();
    let s = s?;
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
        Status::Interrupted { step, time } => Err(CliError::Interrupted(format!(
            "interrupted after step {step}, t = {time:.6} s; {} keeps every saved step, with status interrupted; continue it with `slewlab resume {}`",
            writer.path().display(),
            writer.path().display()
        ))),
    }
}
