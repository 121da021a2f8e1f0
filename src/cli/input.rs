//! What a command reads (the scenario it names) and how a command fails: [`CliError`] and
//! its exit status.

use crate::analysis::AnalysisError;
use crate::io::{OutputError, ReadError};
use crate::scenario::{Overrides, Scenario, ScenarioError};
use crate::sim::SimError;
use std::path::{Path, PathBuf};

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

/// The scenario at `path` (the embedded fig4 without one), with the command line's
/// overrides.
pub(super) fn load(path: Option<&Path>, ov: &Overrides) -> Result<Scenario, CliError> {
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

/// Refuses a geometrically exact scenario for an analysis of the linear model (its modes,
/// its modal solution, its predicted decay), which would otherwise answer for the model the
/// scenario did not ask for.
pub(crate) fn linear_model_only(sc: &Scenario, what: &str) -> Result<(), CliError> {
    match sc.model {
        crate::scenario::PlantModel::Linear => Ok(()),
        m => Err(CliError::Input(format!(
            "{}: `plant.model` = \"{}\": {what} is an analysis of the linear model; \
             run it on the scenario with model = \"linear\"",
            sc.name,
            m.name()
        ))),
    }
}

/// Refuses a weight per beam (`law.b` a list) for an analysis of the closed loop's linear
/// algebra, which feeds back the total `T` alone: the runs and the studies made of runs take
/// it (their steps give each beam's `T_i` from its root rows); the analyses do not yet.
pub(crate) fn one_weight(sc: &Scenario, what: &str) -> Result<(), CliError> {
    let crate::scenario::LawChoice::Weighted(w) = &sc.law else {
        return Ok(());
    };
    let shown: Vec<String> = w.b.iter().map(|x| crate::short(*x)).collect();
    Err(CliError::Input(format!(
        "{}: `law.b` = [{}]: {what} takes one weight b for every beam; a weight per beam runs with `run`, `resume` and the studies of runs (mesh, dt, gains, montecarlo)",
        sc.name,
        shown.join(", ")
    )))
}

/// Refuses several beams with different damping for an analysis built on the beams'
/// return function `Z(s) = T / theta` (`loop`, `design`): their clamped poles are counted
/// with one Kelvin-Voigt time and one mass-proportional damping. Every beam has the same
/// `rayleigh_alpha` (the scenario requires it); the Kelvin-Voigt times are checked here.
pub(crate) fn beams_share_damping(sc: &Scenario, what: &str) -> Result<(), CliError> {
    let c1 = sc.plant.eta + sc.plant.rayleigh_beta;
    for (k, b) in sc.more.iter().enumerate() {
        let c = b.params.eta + b.params.rayleigh_beta;
        if c != c1 {
            return Err(CliError::Input(format!(
                "{}: `beam.{k}.eta` + `beam.{k}.rayleigh_beta` = {}: {what} with several beams needs every beam's eta + rayleigh_beta equal to beam 1's ({})",
                sc.name,
                crate::short(c),
                crate::short(c1),
                k = k + 2,
            )));
        }
    }
    Ok(())
}

/// The PNG that goes beside the HDF5 output `out`, refused before any work if it exists and
/// `force` is not set.
pub(super) fn png_beside(out: &Path, force: bool) -> Result<PathBuf, CliError> {
    let png = out.with_extension("png");
    if png.exists() && !force {
        return Err(CliError::Input(format!(
            "output file {} exists; pass --force to overwrite it",
            png.display()
        )));
    }
    Ok(png)
}

/// Refuses, before any work, output files that exist when `force` is not set.
pub(super) fn refuse_existing(paths: &[&Path], force: bool) -> Result<(), CliError> {
    match paths.iter().find(|p| p.exists()) {
        Some(p) if !force => Err(OutputError::Exists(p.to_path_buf()).into()),
        _ => Ok(()),
    }
}

/// A flag that SIGINT and SIGTERM (Slurm's time limit) set: a study starts no new variants, a
/// design no new evaluations, and what runs finishes. A second signal ends the process at
/// once (exit 130).
pub(crate) fn stop_on_signals() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>, CliError> {
    use std::sync::{atomic::AtomicBool, Arc};
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&stop))
            .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&stop)))
            .map_err(|e| CliError::Run(format!("cannot install the signal handler: {e}")))?;
    }
    Ok(stop)
}
