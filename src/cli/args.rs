//! The subcommands' options, as clap parses them.

use clap::{Args, Subcommand};
use std::path::PathBuf;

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
    /// The plant model: `nonlinear` without --scenario benches the embedded fig4_nonlinear;
    /// with one, the scenario's model must be this one.
    #[arg(long)]
    pub model: Option<String>,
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

/// Options of `slewlab compare-models`.
#[derive(Args, Debug)]
pub struct CompareModelsArgs {
    /// The geometrically exact scenario (plant.model = "nonlinear"); the linear and the
    /// softening models run from it.
    pub scenario: PathBuf,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Keep every N-th step of the traces.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    pub save_every: u64,
    /// Amplitudes of the free-hub scaling study: theta(0), theta(0)/2, ... (0 to skip).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(0..=8))]
    pub levels: u64,
    /// Output HDF5 file [default: slewlab-compare-models-NAME.h5]; the PNG goes next to it.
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
    /// The sampled loop: at each period the exact spectral radius and a simulation whose
    /// decay of M is compared with -2 ln(rho)/Ts, and the largest stable period
    /// (`max_stable_period`), found by a uniform scan and bisection to 1e-7 relative.
    Sampling(SamplingArgs),
    /// Monte Carlo robustness: samples of the scenario's `[uncertainty]` keys, each
    /// validated (a sample that breaks a rule is recorded as rejected) and run in parallel;
    /// per sample the certificate, the closed loop's spectral abscissa, final |theta|, peak
    /// |tau|, the settling time, M(end)/M(0) and the monitor's increases.
    Montecarlo(MonteCarloArgs),
}

/// Options of `study montecarlo`.
#[derive(Args, Debug, Clone)]
pub struct MonteCarloArgs {
    /// Scenario file (TOML) with an `[uncertainty]` table.
    pub scenario: PathBuf,
    /// Number of samples (indices 0 to N-1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub samples: u64,
    /// Seed of the samples' streams: sample i draws from stream i of this seed.
    #[arg(long)]
    pub seed: u64,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// Time step in seconds (overrides time.dt).
    #[arg(long)]
    pub dt: Option<f64>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Output HDF5 file [default: slewlab-study-montecarlo-NAME.h5]; the PNG goes next to it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also give each sample its error budget (as `run --error-budget`): the numerical,
    /// model and implementation estimates of the largest theta and tau errors, as
    /// `error_budget/<part>/<signal>` in the HDF5 file and their quantiles in the summary.
    /// About 13 runs a sample.
    #[arg(long = "error-budget")]
    pub error_budget: bool,
    #[command(flatten)]
    pub run: StudyRun,
}

/// Options of `study sampling`.
#[derive(Args, Debug, Clone)]
pub struct SamplingArgs {
    /// Scenario file (TOML); its `[implementation]` gives the delay and discretization (ZOH
    /// and no delay without one).
    pub scenario: PathBuf,
    /// Sample periods in seconds (comma-separated), each a multiple of time.dt for its run.
    #[arg(long)]
    pub periods: String,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// End time of the runs in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Output HDF5 file [default: slewlab-study-sampling-NAME.h5]; the PNG goes next to it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub run: StudyRun,
}

/// Options of `study gains`.
#[derive(Args, Debug, Clone)]
pub struct GainArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// The key to sweep: a `[law]` key, e.g. `k`, `c`, `filter.D` (a key of a law table), `b.2` (beam 2's entry of a weight per beam), or
    /// a plant's, `plant.EI`, `beam.2.EI` (a `[[beam]]` entry, 1-based) or `hub.mass`.
    #[arg(long)]
    pub key: String,
    /// Its values (comma-separated; negative values allowed). Variants whose stability
    /// condition fails still run: the sweep reports their certificates.
    #[arg(long, allow_hyphen_values = true)]
    pub values: String,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// Output HDF5 file [default: slewlab-study-gains-NAME.h5].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also give each variant its error budget (as `run --error-budget`): the numerical,
    /// model and implementation estimates of the largest theta and tau errors, as columns and
    /// as `error_budget/<part>/<signal>` in the HDF5 file. About 13 runs a variant.
    #[arg(long = "error-budget")]
    pub error_budget: bool,
    #[command(flatten)]
    pub run: StudyRun,
}

/// Options of `loop`.
#[derive(Args, Debug, Clone)]
pub struct LoopArgs {
    /// Scenario file (TOML) with a linear, continuous law.
    pub scenario: PathBuf,
    /// The frequency range, LOW..HIGH in rad/s.
    #[arg(long, default_value = None)]
    pub omega: Option<String>,
    /// Frequencies on the grid (log-spaced) that bracket the crossovers.
    #[arg(long, default_value_t = 2000)]
    pub points: usize,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// Print the margins as JSON.
    #[arg(long)]
    pub json: bool,
    /// Output HDF5 file [default: slewlab-loop-NAME.h5]; the PNGs go beside it
    /// (STEM_bode.png, STEM_phase.png, STEM_nyquist.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

/// Options of `design`.
#[derive(Args, Debug, Clone)]
pub struct DesignArgs {
    /// Scenario file (TOML) whose law is designed.
    pub scenario: PathBuf,
    /// A `[law]` key and its box, KEY=LOW..HIGH (dotted for a law table, e.g.
    /// `filter.D=0.1..2`), a plant's key (`plant.EI`, `beam.2.EI` for a `[[beam]]` entry,
    /// `hub.mass`: the structure designed with its law), or a whole positive-real filter on
    /// the rate, filter:ORDER=SCALE (order 1-4, port-Hamiltonian, SCALE sets its box); repeat
    /// for each.
    #[arg(long, required = true, allow_hyphen_values = true)]
    pub vary: Vec<String>,
    /// What to minimize: a sum of [WEIGHT*]METRIC terms, METRIC one of decay_rate,
    /// settling_time, peak_torque, ise, tip_ise, phase_margin, modulus_margin, delay_margin
    /// (the rate and the margins are maximized: they enter with a minus sign); e.g.
    /// 'settling_time + 2*peak_torque'.
    #[arg(long, allow_hyphen_values = true)]
    pub objective: String,
    /// A bound, 'METRIC <= VALUE' or 'METRIC >= VALUE', METRIC as for --objective or
    /// spectral_radius(TS) (the sampled loop at period TS); repeat for several. A point that
    /// breaks one is infeasible.
    #[arg(long, allow_hyphen_values = true)]
    pub constraint: Vec<String>,
    /// nelder-mead (in coordinates mapped onto the box) or swarm (argmin's particle swarm).
    #[arg(long, default_value = "nelder-mead")]
    pub optimizer: String,
    /// Evaluations for the search, shared among the starts (the polish adds a few); 0
    /// evaluates the scenario's own gains alone (e.g. a design on fresh robust samples).
    #[arg(long, default_value_t = 200)]
    pub budget: usize,
    /// Independent starts, run in parallel: the scenario's own gains, then uniform draws.
    #[arg(long, default_value_t = 2)]
    pub multistart: usize,
    /// Seed of the starts' draws and of the swarm: the same seed gives the same design.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Nelder-Mead stops once its simplex's values spread less than this, relative to the
    /// initial point's objective (or when its share of the budget is spent).
    #[arg(long, default_value_t = 1e-10)]
    pub sd_tolerance: f64,
    /// Skip the active-set polish of a decay-rate design.
    #[arg(long)]
    pub no_polish: bool,
    /// Evaluate each point over the scenario's `[uncertainty]` samples, the same draws at
    /// every point: `worst` (the least decay rate, the largest of the other metrics) or
    /// `q95` (the 95% quantile in the bad direction).
    #[arg(long)]
    pub robust: Option<String>,
    /// Samples of a robust design.
    #[arg(long, default_value_t = 16)]
    pub samples: usize,
    /// Seed of the robust samples' draws [default: --seed]; sample i comes from ChaCha20
    /// stream i, as in `study montecarlo`.
    #[arg(long)]
    pub sample_seed: Option<u64>,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// The designed scenario [default: NAME.designed.toml]; its HDF5 history and PNG go
    /// beside it (same stem).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `study decay`.
#[derive(Args, Debug, Clone)]
pub struct DecayArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// End time in seconds (overrides time.t_end).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Output HDF5 file [default: slewlab-study-decay.h5].
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub run: StudyRun,
}

/// Options of `study`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Element counts (mesh study: a comma-separated list, e.g. 4,8,16,32; dt study: one); with
    /// several beams beam 1's, the others scaled in proportion, so that all refine together.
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
    #[command(flatten)]
    pub run: StudyRun,
}

/// Options of `modes`.
#[derive(Args, Debug, Clone)]
pub struct ModesArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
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
    /// The beam's undamped frequencies about its steady spin at this hub rate (rad/s),
    /// held fixed (`plant.model = "nonlinear"` or `"linear_softening"`). JSON key
    /// `spinning_hz`.
    #[arg(long, allow_negative_numbers = true)]
    pub spin: Option<f64>,
    /// The sampled closed loop at this period (s): the z-plane eigenvalues from the exact
    /// zero-order hold of the FE model, closed with the law's discretization and the delay
    /// of the scenario's `[implementation]` (ZOH and no delay without one), T sampled at t_k-.
    /// JSON keys `sampled_poles` ([[re, im], ...], largest modulus first) and
    /// `sampled_spectral_radius`.
    #[arg(long = "sample-period")]
    pub sample_period: Option<f64>,
    /// No progress bar (it shows only on a terminal, after a second).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options shared by `run` and the default run.
#[derive(Args, Debug, Default, Clone)]
pub struct RunOptions {
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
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
    /// (reported, not enforced, under HHT, which does not keep the identity). A sampled run
    /// (`[implementation]`) is reported and never failed: there a rise of M is physics.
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
    /// Also store every beam's deflected shape every DT seconds (`shapes/`), for
    /// `slewlab animate`; DT is rounded to whole steps.
    #[arg(long = "save-shapes", value_name = "DT")]
    pub save_shapes: Option<f64>,
    /// Also state the run's own error: companions with dt/2 (Richardson at the scheme's
    /// order) and with twice the elements on every beam (at order 4), the other model of the
    /// beam (linear against geometrically exact; a linear scenario's EA defaults to
    /// EI x 2.22e5 m^-2, fig4_nonlinear's 1e4 N for the benchmark beam) and, for a sampled
    /// law, the continuous one. Each part is the largest difference in theta, tau, S0 and
    /// M0 over the run, at every step; a third level (dt/4, 4N) checks the observed order
    /// and warns when it is far from nominal. The companions run in parallel, and the table
    /// and `/error_budget/` in the HDF5 file give them with their cost.
    #[arg(long = "error-budget")]
    pub error_budget: bool,
    /// Print only errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `export-ss`.
#[derive(Args, Debug, Clone)]
pub struct ExportArgs {
    /// Scenario file (TOML), linear model.
    pub scenario: PathBuf,
    /// Number of beam elements (overrides mesh.elements); with several beams beam 1's, the
    /// others scaled in proportion.
    #[arg(long)]
    pub elements: Option<i64>,
    /// Output HDF5 file.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// Options of `merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The study's file to write (its PNG goes next to it, as for the study run whole).
    pub out: PathBuf,
    /// The shard files (`study ... --shard I/N`), all N of them, in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

/// What every study takes besides its own options: no clobbering, the progress bar, the
/// shard.
#[derive(Args, Debug, Clone)]
pub struct StudyRun {
    /// Overwrite existing output files (and start over from a journal of another study
    /// beside them).
    #[arg(long)]
    pub force: bool,
    /// No progress bar (it shows only on a terminal, after a second).
    #[arg(long, short)]
    pub quiet: bool,
    /// Run only slice I of N of the study's variants (0 <= I < N, e.g. a Slurm array
    /// index) and write a shard file [default: NAME.shard-I-of-N.h5]; `slewlab merge`
    /// joins the N shard files into the study's file.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}
