//! The study driver: a study as a list of variants ([`Def`]), run by [`execute`] in
//! parallel, its slice only with `--shard`, each finished variant appended to the journal.

use crate::cli::args::StudyRun;
use crate::cli::input::{png_beside, stop_on_signals, CliError};
use crate::cli::progress::Progress;
use crate::io::shards::{write_shard, Journal, JournalError, Record, Shard, StudyMeta};
use crate::io::OutputError;
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

impl From<JournalError> for CliError {
    fn from(e: JournalError) -> Self {
        match e {
            JournalError::Other { .. } | JournalError::Create { .. } => {
                CliError::Input(e.to_string())
            }
            JournalError::Io { .. } => CliError::Run(e.to_string()),
        }
    }
}

/// A scenario as a study plan holds it: its name and its whole text, so `merge` can
/// rebuild the study from a shard file alone.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Named {
    pub name: String,
    pub text: String,
}

impl Named {
    pub fn of(sc: &crate::scenario::Scenario) -> Self {
        Self {
            name: sc.name.clone(),
            text: sc.text.clone(),
        }
    }
}

/// A study as a list of variants.
pub(super) trait Def: Sync {
    /// What identifies it; `plan` is the JSON its `from_plan` reads back.
    fn meta(&self) -> &StudyMeta;
    /// The output's default name.
    fn default_out(&self) -> PathBuf;
    /// Whether its output has a PNG beside it.
    fn has_png(&self) -> bool {
        true
    }
    /// Whether the progress bar counts time steps, which a variant's run ticks itself
    /// (through `Progress::ticker`), rather than finished variants.
    fn counts_steps(&self) -> bool {
        false
    }
    /// Variant `v`'s share of the bar: its steps, or 1.
    fn weight(&self, _v: u64) -> u64 {
        1
    }
    /// Runs variant `v`.
    fn run(&self, v: u64, progress: &Progress) -> Result<Record, CliError>;
    /// Prints the study's table and writes its file (and PNG) from all its records, in
    /// variant order.
    fn assemble(&self, records: &[Record], out: &Path, png: Option<&Path>) -> Result<(), CliError>;
}

/// The options every study shares.
pub(super) struct Common {
    pub out: Option<PathBuf>,
    pub force: bool,
    pub quiet: bool,
    /// `--shard`, checked; `None` runs the whole study.
    pub shard: Option<Shard>,
}

impl Common {
    /// The options, with `--shard` checked before any work.
    pub fn new(out: &Option<PathBuf>, run: &StudyRun) -> Result<Self, CliError> {
        Ok(Self {
            out: out.clone(),
            force: run.force,
            quiet: run.quiet,
            shard: run
                .shard
                .as_deref()
                .map(Shard::parse)
                .transpose()
                .map_err(CliError::Input)?,
        })
    }
}

/// A study's identity: its kind, its plan as JSON (field order is the struct's, so it is
/// canonical), the sources, a line each, and the number of variants.
pub(super) fn meta<T: serde::Serialize>(
    kind: &str,
    plan: &T,
    sources: &[String],
    variants: u64,
) -> StudyMeta {
    StudyMeta {
        kind: kind.into(),
        plan: serde_json::to_string(plan).expect("a plan serializes"),
        sources: sources.join("\n"),
        variants,
    }
}

/// `NAME.h5` as the shard file `NAME.shard-I-of-N.h5`.
fn shard_name(out: &Path, shard: Shard) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("study");
    out.with_file_name(format!(
        "{stem}.shard-{}-of-{}.h5",
        shard.index, shard.count
    ))
}

/// Runs a study's slice (the whole study without `--shard`): the variants its journal does
/// not hold, in parallel, each appended to the journal as it finishes; then the shard file,
/// or the study's file.
pub(super) fn execute(def: &dyn Def, c: Common) -> Result<(), CliError> {
    let meta = def.meta();
    let shard = c.shard.unwrap_or(Shard::WHOLE);
    let sharded = c.shard.is_some();
    let out = match c.out {
        Some(o) => o,
        None if sharded => shard_name(&def.default_out(), shard),
        None => def.default_out(),
    };
    if out.exists() && !c.force {
        return Err(OutputError::Exists(out).into());
    }
    let png = if !sharded && def.has_png() {
        Some(png_beside(&out, c.force)?)
    } else {
        None
    };
    let (journal, mut records) = Journal::open(&out, meta, shard, c.force)?;
    let mine = shard.variants(meta.variants);
    if !records.is_empty() {
        eprintln!(
            "resuming: {} of the {} variants{} already finished in {}",
            records.len(),
            mine.len(),
            if sharded {
                format!(" of shard {shard}")
            } else {
                String::new()
            },
            journal.path().display()
        );
    }
    let done: BTreeSet<u64> = records.iter().map(|r| r.index).collect();
    let todo: Vec<u64> = mine.into_iter().filter(|v| !done.contains(v)).collect();
    let total = todo.iter().map(|&v| def.weight(v)).sum();
    let label = format!(
        "study {}{}",
        meta.kind,
        if sharded {
            format!(" shard {shard}")
        } else {
            String::new()
        }
    );
    let units = if def.counts_steps() {
        "steps"
    } else {
        "variants"
    };
    let progress = Progress::counting(total, &label, units, c.quiet);
    let stop = stop_on_signals()?;
    let fresh = todo
        .par_iter()
        .map(|&v| {
            if stop.load(Ordering::Relaxed) {
                return Err(CliError::Interrupted(format!(
                    "interrupted: the finished variants are in {}; run the same command again to go on from there",
                    journal.path().display()
                )));
            }
            let r = def.run(v, &progress)?;
            if !def.counts_steps() {
                progress.inc(1);
            }
            journal.append(&r)?;
            Ok(r)
        })
        .collect::<Result<Vec<Record>, CliError>>();
    progress.finish();
    records.extend(fresh?);
    records.sort_by_key(|r| r.index);
    if sharded {
        let p = write_shard(&out, c.force, meta, shard, &records)?;
        println!(
            "wrote shard {shard} of {} study {} ({} of its {} variants) to {}; merge all {} with `slewlab merge OUT.h5 SHARD.h5...`",
            meta.kind,
            meta.id(),
            records.len(),
            meta.variants,
            p.display(),
            shard.count
        );
    } else {
        def.assemble(&records, &out, png.as_deref())?;
    }
    journal.remove();
    Ok(())
}

pub(super) fn list(key: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                CliError::Input(format!(
                    "`{key}` = {text}: `{}` is not a number (give a comma-separated list)",
                    v.trim()
                ))
            })
        })
        .collect()
}
