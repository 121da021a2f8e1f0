//! A study rebuilt from a shard file's `shard_of` and `plan`, for `merge`.

use super::convergence::Convergence;
use super::driver::Def;
use super::montecarlo::MonteCarlo;
use super::sampling::Sampling;
use super::sweeps::{Decays, Gains};
use crate::analysis::study::StudyKind;
use crate::cli::input::CliError;
use crate::io::shards::StudyMeta;

/// The study of a shard file's `kind` and `plan`.
pub(super) fn from_plan(meta: &StudyMeta) -> Result<Box<dyn Def>, CliError> {
    let plan = &meta.plan;
    let sources: Vec<String> = meta.sources.lines().map(str::to_string).collect();
    Ok(match meta.kind.as_str() {
        "mesh" => Box::new(Convergence::from_plan(
            StudyKind::Mesh,
            json(plan)?,
            &sources,
        )?),
        "dt" => Box::new(Convergence::from_plan(
            StudyKind::Dt,
            json(plan)?,
            &sources,
        )?),
        "gains" => Box::new(Gains::from_plan(json(plan)?, &sources)?),
        "decay" => Box::new(Decays::from_plan(json(plan)?, &sources)?),
        "sampling" => Box::new(Sampling::from_plan(json(plan)?, &sources)?),
        "montecarlo" => Box::new(MonteCarlo::from_plan(json(plan)?, &sources)?),
        k => {
            return Err(CliError::Input(format!(
                "`shard_of` = {k}: not a study this slewlab knows"
            )))
        }
    })
}

fn json<T: serde::de::DeserializeOwned>(plan: &str) -> Result<T, CliError> {
    serde_json::from_str(plan)
        .map_err(|e| CliError::Input(format!("a shard file's `plan` cannot be read: {e}")))
}
