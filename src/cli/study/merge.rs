//! `slewlab merge OUT.h5 SHARD.h5...`: the study's file from its shard files, after checking
//! that they are one study's (the same study id: version, kind, options and scenario text),
//! that every shard is there once, and that each holds exactly its slice.

use super::plans::from_plan;
use crate::cli::args::MergeArgs;
use crate::cli::input::{png_beside, CliError};
use crate::io::shards::{read_shard, ShardFile};
use crate::io::OutputError;
use std::collections::BTreeMap;

pub fn merge(a: &MergeArgs) -> Result<(), CliError> {
    if a.out.exists() && !a.force {
        return Err(OutputError::Exists(a.out.clone()).into());
    }
    if let Some(s) = a.shards.iter().find(|s| **s == a.out) {
        return Err(CliError::Input(format!(
            "`OUT` = {}: it is also given as a shard; the merged file needs a name of its own",
            s.display()
        )));
    }
    let shards = a
        .shards
        .iter()
        .map(|p| read_shard(p))
        .collect::<Result<Vec<ShardFile>, _>>()?;
    let first = &shards[0];
    for s in &shards[1..] {
        if s.id != first.id {
            return Err(CliError::Input(format!(
                "{} is shard {} of {} study {} (slewlab {}), but {} is of {} study {} (slewlab {}){}: \
                 shards merge only with shards of the same study (the same scenario text, options and version)",
                s.path.display(),
                s.shard,
                s.meta.kind,
                s.id,
                s.version,
                first.path.display(),
                first.meta.kind,
                first.id,
                first.version,
                differences(&first.meta.plan, &s.meta.plan)
            )));
        }
        if s.shard.count != first.shard.count {
            return Err(CliError::Input(format!(
                "{} is shard {} but {} is shard {}: the shards of one merge share their N",
                s.path.display(),
                s.shard,
                first.path.display(),
                first.shard
            )));
        }
    }
    let n = first.shard.count;
    let mut by_index: BTreeMap<u64, &ShardFile> = BTreeMap::new();
    for s in &shards {
        if let Some(other) = by_index.insert(s.shard.index, s) {
            return Err(CliError::Input(format!(
                "shard {} is given twice: {} and {}",
                s.shard,
                other.path.display(),
                s.path.display()
            )));
        }
    }
    let missing: Vec<String> = (0..n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::Input(format!(
            "{} of the {n} shards missing: {} (given {})",
            missing.len(),
            missing.join(", "),
            by_index
                .keys()
                .map(|i| format!("{i}/{n}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let total = first.meta.variants;
    for s in &shards {
        let want = s.shard.variants(total);
        let have: Vec<u64> = s.records.iter().map(|r| r.index).collect();
        if have != want {
            return Err(CliError::Input(format!(
                "{} holds {} variants of shard {}, which has {}: the file is not a complete shard",
                s.path.display(),
                have.len(),
                s.shard,
                want.len()
            )));
        }
    }
    if first.version != env!("CARGO_PKG_VERSION") {
        return Err(CliError::Input(format!(
            "{} was written by slewlab {}, this is slewlab {}: merge with the slewlab that ran the shards",
            first.path.display(),
            first.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    let def = from_plan(&first.meta)?;
    if def.meta().plan != first.meta.plan || def.meta().id() != first.id {
        return Err(CliError::Run(format!(
            "the plan of {} does not read back to itself; this slewlab cannot rebuild its study",
            first.path.display()
        )));
    }
    let kind = first.meta.kind.clone();
    let png = if def.has_png() {
        Some(png_beside(&a.out, a.force)?)
    } else {
        None
    };
    let mut records: Vec<_> = shards.into_iter().flat_map(|s| s.records).collect();
    records.sort_by_key(|r| r.index);
    eprintln!(
        "merging {n} shards of {} study {} ({} variants)",
        kind,
        def.meta().id(),
        records.len()
    );
    def.assemble(&records, &a.out, png.as_deref())
}

/// Which of two plans' entries differ, as `; they differ in seed, samples`.
fn differences(a: &str, b: &str) -> String {
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::from_str(a), serde_json::from_str(b))
    else {
        return String::new();
    };
    let keys: Vec<&str> = a
        .keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| k.as_str())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if keys.is_empty() {
        String::new()
    } else {
        format!("; they differ in {}", keys.join(", "))
    }
}
