//! `slewlab study mesh|dt|decay|gains|sampling|montecarlo` and `slewlab merge`: the tables,
//! HDF5 files and PNGs of the studies in [`crate::analysis`], run whole, in shards, or
//! resumed.
//!
//! Every study is a list of variants (`driver::Def`): a level, a gain value, a scenario, a
//! period or a sample. The driver (`driver::execute`) runs the variants of its slice in
//! parallel, appends each finished one to the journal beside the output
//! ([`crate::io::shards::Journal`]), and then either writes a shard file (`--shard I/N`) or
//! assembles the study's file from the records. `merge` assembles the same file from the shard files, with the same code, so a
//! merged study equals the study run whole, bit for bit, apart from its wall-clock times.

mod convergence;
mod driver;
mod merge;
mod montecarlo;
mod plans;
mod sampling;
mod sweeps;

pub use merge::merge;

use super::args::StudyCommand;
use super::input::CliError;

pub fn run(cmd: &StudyCommand) -> Result<(), CliError> {
    match cmd {
        StudyCommand::Mesh(a) => convergence::run(crate::analysis::study::StudyKind::Mesh, a),
        StudyCommand::Dt(a) => convergence::run(crate::analysis::study::StudyKind::Dt, a),
        StudyCommand::Decay(a) => sweeps::run_decay(a),
        StudyCommand::Gains(a) => sweeps::run_gains(a),
        StudyCommand::Sampling(a) => sampling::run(a),
        StudyCommand::Montecarlo(a) => montecarlo::run(a),
    }
}
