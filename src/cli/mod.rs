//! The `slewlab` command line: the outermost layer, and the only one that knows clap,
//! prints tables or maps errors to exit codes. This file holds the clap types, the errors
//! and the dispatch; each subcommand has a file of its own:
//! - [`run`]: the default run, `run` and `resume`;
//! - [`modes`], [`compare`], [`study`] (`mesh`, `dt`, `decay`, `gains`), [`bench`]: the
//!   analyses of [`crate::analysis`], formatted;
//! - [`plot`]: `plot` and `figures`;
//! - [`progress`]: the progress bar, an observer of the loop.
//!
//! Exit status: 0 on success, 2 for bad input (scenario, flags, an output path that
//! cannot be written or exists without `--force`), 1 when a run diverges, breaks the
//! Lyapunov check under `--strict-lyapunov`, or its output fails mid-run, and 130 when
//! SIGINT or SIGTERM stopped it (its file then reads `interrupted` and keeps every saved step).

mod bench;
mod compare;
mod modes;
mod plot;
pub mod progress;
mod run;
mod study;

use crate::analysis::AnalysisError;
use crate::io::{OutputError, ReadError};
use crate::scenario::{Overrides, Scenario, ScenarioError};
use crate::sim::SimError;
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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

impl From<AnalysisError> for CliError {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::Input(m) => CliError::Input(m),
            AnalysisError::Scenario(e) => CliError::Scenario(e),
            AnalysisError::Sim(e) => CliError::Sim(e),
            AnalysisError::Solver(e) => CliError::Run(e.to_string()),
            AnalysisError::Failed(m) => CliError::Run(m),
        }
    }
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
        None => run::run_scenario(None, &cli.run),
        Some(Command::Run { scenario, opts }) => run::run_scenario(Some(&scenario), &opts),
        Some(Command::Modes(args)) => modes::run(&args),
        Some(Command::Study { kind }) => study::run(&kind),
        Some(Command::CompareModal(args)) => compare::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Plot(args)) => plot::run(&args),
        Some(Command::Figures(args)) => plot::figures(&args),
        Some(Command::Resume(args)) => run::resume(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slewlab: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// The scenario at `path` (the embedded fig4 without one), with the command line's
/// overrides.
fn load(path: Option<&Path>, ov: &Overrides) -> Result<Scenario, CliError> {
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

