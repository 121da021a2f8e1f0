//! The `slewlab` command line: the outermost layer, and the only one that knows clap,
//! prints tables or maps errors to exit codes. This file holds the top-level clap types
//! and the dispatch (`args`: the subcommands' options; `input`: the errors and the
//! scenario a command reads); each subcommand has a file of its own:
//! - `run`: the default run, `run` and `resume`;
//! - `modes`, `compare`, `models`, `study` (`mesh`, `dt`, `decay`, `gains`), `bench`: the
//!   analyses of [`crate::analysis`], formatted;
//! - `plot`: `plot` and `figures`;
//! - `design`: the certified law design of [`crate::analysis::design`]; `loops`: `loop`,
//!   the frequency response and margins of [`crate::analysis::margins`];
//! - [`progress`]: the progress bar, an observer of the loop.
//!
//! Exit status: 0 on success, 2 for bad input (scenario, flags, an output path that
//! cannot be written or exists without `--force`), 1 when a run diverges, breaks the
//! Lyapunov check under `--strict-lyapunov`, or its output fails mid-run, and 130 when
//! SIGINT or SIGTERM stopped it (its file then reads `interrupted` and keeps every saved step).

mod animate;
mod args;
mod bench;
mod budget;
mod compare;
mod design;
mod export;
mod input;
mod loops;
mod models;
mod modes;
mod plot;
pub mod progress;
mod run;
mod study;

pub use args::*;
pub use input::CliError;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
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
    /// Join the shard files of a study run with `--shard I/N` into the study's file, equal
    /// to the study run whole apart from wall-clock times; refuses shards of different
    /// studies, a shard given twice and a missing one.
    Merge(MergeArgs),
    /// The paper's truncated exact-modes model against the converged FE model: maximum
    /// errors of theta, thetadot, M0, S0, tau and M for each number of modes.
    CompareModal(CompareArgs),
    /// The three plant models (linear, geometrically exact, softening) on one geometrically
    /// exact scenario: their differences in theta, tau, M0 and the tip deflection, and for a
    /// free hub how the difference scales with the amplitude; table, HDF5 and PNG.
    CompareModels(CompareModelsArgs),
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
    /// The FE model's open-loop state space (A, B, C, D: input tau; outputs theta,
    /// thetadot, S0, M0, tip deflection) and the law's blocks, as 2-D HDF5 datasets that
    /// h5py, MATLAB (v7.3 files are HDF5) and python-control read.
    ExportSs(ExportArgs),
    /// Regenerate the paper's Figs. 4-9: run the six embedded scenarios in parallel and
    /// write each one's HDF5 file and figures (figN_*.h5, figN_*.png, figN_*_lyapunov.png).
    Figures(FiguresArgs),
    /// Design a law: search the `--vary` keys' box for the best `--objective` among the
    /// points whose certificate holds (Theorem 1 and the law's conditions, and for
    /// decay_rate a count of the poles), with an active-set polish at coalescing poles;
    /// writes the designed scenario, the HDF5 history of every evaluation and PNGs.
    Design(DesignArgs),
    /// The loop broken at the torque input on the FE model: the transfers theta/tau and
    /// T/tau, L(s), every gain crossover with its phase margin, the modulus, delay and gain
    /// margins refined by root-finding, and the positive-realness checks; table or JSON,
    /// HDF5, and Bode and Nyquist PNGs.
    Loop(LoopArgs),
    /// An animated GIF of the hub and every beam's deflected shape from a run's stored
    /// shapes (`run --save-shapes DT`), with a deflection scale and the time on each frame.
    Animate(animate::AnimateArgs),
}

/// Runs the CLI with parsed arguments.
pub fn main_with(cli: Cli) -> ExitCode {
    let result = match cli.command {
        None => run::run_scenario(None, &cli.run),
        Some(Command::Run { scenario, opts }) => run::run_scenario(Some(&scenario), &opts),
        Some(Command::Modes(args)) => modes::run(&args),
        Some(Command::Study { kind }) => study::run(&kind),
        Some(Command::Merge(args)) => study::merge(&args),
        Some(Command::CompareModal(args)) => compare::run(&args),
        Some(Command::CompareModels(args)) => models::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Plot(args)) => plot::run(&args),
        Some(Command::Figures(args)) => plot::figures(&args),
        Some(Command::Resume(args)) => run::resume(&args),
        Some(Command::ExportSs(args)) => export::run(&args),
        Some(Command::Design(args)) => design::run(&args),
        Some(Command::Loop(args)) => loops::run(&args),
        Some(Command::Animate(args)) => animate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slewlab: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
