//! What lets a study run in pieces (issue 20): a [`Record`] per finished variant, the
//! shard file that holds one slice of a study's records, and the journal beside a study's
//! output, which makes an interrupted study resumable.
//!
//! A study is a list of variants (levels, gain values, samples, ...). Each variant's result
//! is a [`Record`]; the study's file is made from the records alone, so a file assembled from
//! shards, from a journal or from memory is the same file. Every number is kept to the bit:
//! HDF5 stores f64 as it is, and the journal writes each as the hex of its bits.

use super::attrs::{num_attr, str_attr};
use super::hdf5_writer::{create_partial, hdf5_reason, OutputError};
use super::reader::{open_read, ReadError};
use hdf5::types::VarLenUnicode;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// One variant's result: named series and texts. A name may hold `/` (a shard file stores
/// it as `:`), not `:`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Record {
    /// The variant's index in its study.
    pub index: u64,
    pub nums: BTreeMap<String, Vec<f64>>,
    pub texts: BTreeMap<String, String>,
}

impl Record {
    pub fn new(index: u64) -> Self {
        Self {
            index,
            ..Default::default()
        }
    }

    /// Adds a series.
    pub fn put(&mut self, name: &str, v: Vec<f64>) -> &mut Self {
        self.nums.insert(name.to_string(), v);
        self
    }

    /// Adds a scalar.
    pub fn put1(&mut self, name: &str, v: f64) -> &mut Self {
        self.put(name, vec![v])
    }

    /// Adds a text.
    pub fn text(&mut self, name: &str, v: &str) -> &mut Self {
        self.texts.insert(name.to_string(), v.to_string());
        self
    }

    /// The series `name`; a record without it was not written by this study.
    pub fn get(&self, name: &str) -> &[f64] {
        self.nums.get(name).map_or(&[], |v| v.as_slice())
    }

    /// The scalar `name` (NaN without it).
    pub fn get1(&self, name: &str) -> f64 {
        self.get(name).first().copied().unwrap_or(f64::NAN)
    }

    /// The text `name`, if present.
    pub fn get_text(&self, name: &str) -> Option<&str> {
        self.texts.get(name).map(|s| s.as_str())
    }

    /// One journal line (no newline): numbers as the hex of their bits.
    fn to_line(&self) -> String {
        let nums: serde_json::Map<String, serde_json::Value> = self
            .nums
            .iter()
            .map(|(k, v)| {
                let hex: Vec<serde_json::Value> = v
                    .iter()
                    .map(|x| format!("{:016x}", x.to_bits()).into())
                    .collect();
                (k.clone(), hex.into())
            })
            .collect();
        serde_json::json!({"v": self.index, "n": nums, "t": self.texts}).to_string()
    }

    fn from_line(line: &str) -> Option<Self> {
        let j: serde_json::Value = serde_json::from_str(line).ok()?;
        let mut r = Record::new(j.get("v")?.as_u64()?);
        for (k, v) in j.get("n")?.as_object()? {
            let v = v
                .as_array()?
                .iter()
                .map(|h| Some(f64::from_bits(u64::from_str_radix(h.as_str()?, 16).ok()?)))
                .collect::<Option<Vec<f64>>>()?;
            r.nums.insert(k.clone(), v);
        }
        for (k, v) in j.get("t")?.as_object()? {
            r.texts.insert(k.clone(), v.as_str()?.to_string());
        }
        Some(r)
    }
}

/// Which slice of a study: variants `v` with `v % count == index`. Round-robin, so a
/// study whose variants grow in cost (refinement levels) spreads them over its shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole study as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` (`--shard`), 0 <= I < N.
    pub fn parse(text: &str) -> Result<Self, String> {
        let rule = "give I/N with 0 <= I < N, e.g. --shard $SLURM_ARRAY_TASK_ID/4";
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`--shard` = {text}: {rule}"))?;
        let (Ok(index), Ok(count)) = (i.trim().parse::<u64>(), n.trim().parse::<u64>()) else {
            return Err(format!("`--shard` = {text}: {rule}"));
        };
        if count == 0 || index >= count {
            return Err(format!("`--shard` = {text}: {rule}"));
        }
        Ok(Self { index, count })
    }

    /// Whether variant `v` is in this slice.
    pub fn owns(&self, v: u64) -> bool {
        v % self.count == self.index
    }

    /// This slice's variants of a study of `total`.
    pub fn variants(&self, total: u64) -> Vec<u64> {
        (self.index..total).step_by(self.count as usize).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What identifies a study, written in its shard files and journal.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyMeta {
    /// `mesh`, `dt`, `gains`, `decay`, `sampling` or `montecarlo`.
    pub kind: String,
    /// The study's options and scenarios (JSON), from which `merge` rebuilds it.
    pub plan: String,
    /// Where the scenarios were read from (for messages; not part of the id).
    pub sources: String,
    /// Number of variants of the whole study.
    pub variants: u64,
}

impl StudyMeta {
    /// The study id: FNV-1a (64 bits) of the version, the kind and the plan, so shards of
    /// other options, other scenario text or another slewlab do not merge.
    pub fn id(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for part in [env!("CARGO_PKG_VERSION"), &self.kind, &self.plan] {
            for b in part.bytes().chain([0u8]) {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        format!("{h:016x}")
    }
}

/// A shard file as read back: its study, its slice and its records.
#[derive(Debug)]
pub struct ShardFile {
    pub path: PathBuf,
    pub meta: StudyMeta,
    pub id: String,
    pub version: String,
    pub shard: Shard,
    pub records: Vec<Record>,
}

/// Writes one shard's records to `path` (via `path.partial`, renamed when complete).
pub fn write_shard(
    path: &Path,
    force: bool,
    meta: &StudyMeta,
    shard: Shard,
    records: &[Record],
) -> Result<PathBuf, OutputError> {
    let (partial, file) = create_partial(path, force)?;
    let w = |e: hdf5::Error| OutputError::Write {
        path: path.to_path_buf(),
        reason: hdf5_reason(&e),
    };
    (|| -> hdf5::Result<()> {
        let root = file.group("/")?;
        str_attr(&root, "software", "slewlab")?;
        str_attr(&root, "version", env!("CARGO_PKG_VERSION"))?;
        str_attr(&root, "shard_of", &meta.kind)?;
        str_attr(&root, "study_id", &meta.id())?;
        str_attr(&root, "plan", &meta.plan)?;
        str_attr(&root, "sources", &meta.sources)?;
        str_attr(&root, "shard", &shard.to_string())?;
        num_attr(&root, "variants", meta.variants as f64)?;
        let g = root.create_group("variants")?;
        for r in records {
            let v = g.create_group(&format!("{:09}", r.index))?;
            for (k, x) in &r.nums {
                let ds = v
                    .new_dataset::<f64>()
                    .shape(x.len())
                    .create(k.replace('/', ":").as_str())?;
                ds.write_raw(x)?;
            }
            for (k, t) in &r.texts {
                str_attr(&v, k, t)?;
            }
        }
        Ok(())
    })()
    .map_err(|e| {
        // A shard that could not be written whole leaves nothing that could pass for one.
        let _ = std::fs::remove_file(&partial);
        w(e)
    })?;
    drop(file);
    std::fs::rename(&partial, path).map_err(|e| OutputError::Write {
        path: path.to_path_buf(),
        reason: format!("renaming {}: {e}", partial.display()),
    })?;
    Ok(path.to_path_buf())
}

/// Reads a shard file; one that is not HDF5, or not a slewlab shard, is named as such.
pub fn read_shard(path: &Path) -> Result<ShardFile, ReadError> {
    let file = open_read(path)?;
    let kind = |reason: String| ReadError::Kind {
        path: path.to_path_buf(),
        what: "shard file",
        reason,
    };
    let root = file.group("/").map_err(|e| kind(hdf5_reason(&e)))?;
    let text = |name: &str| -> Result<String, ReadError> {
        root.attr(name)
            .and_then(|a| a.read_scalar::<VarLenUnicode>())
            .map(|s| s.as_str().to_string())
            .map_err(|_| {
                kind(format!(
                    "it has no root attribute `{name}` (a shard file is written by `slewlab study ... --shard I/N`)"
                ))
            })
    };
    let shard_text = text("shard")?;
    let shard = Shard::parse(&shard_text).map_err(kind)?;
    let meta = StudyMeta {
        kind: text("shard_of")?,
        plan: text("plan")?,
        sources: text("sources")?,
        variants: root
            .attr("variants")
            .and_then(|a| a.read_scalar::<f64>())
            .map_err(|_| kind("it has no root attribute `variants`".into()))?
            as u64,
    };
    let mut records = Vec::new();
    let bad = |e: hdf5::Error| kind(format!("its variants cannot be read: {}", hdf5_reason(&e)));
    let g = root.group("variants").map_err(bad)?;
    for name in g.member_names().map_err(bad)? {
        let index = name
            .parse::<u64>()
            .map_err(|_| kind(format!("`variants/{name}` is not a variant's index")))?;
        let v = g.group(&name).map_err(bad)?;
        let mut r = Record::new(index);
        for ds in v.member_names().map_err(bad)? {
            let x = v
                .dataset(&ds)
                .and_then(|d| d.read_raw::<f64>())
                .map_err(bad)?;
            r.nums.insert(ds.replace(':', "/"), x);
        }
        for a in v.attr_names().map_err(bad)? {
            let t = v
                .attr(&a)
                .and_then(|x| x.read_scalar::<VarLenUnicode>())
                .map_err(bad)?;
            r.texts.insert(a, t.as_str().to_string());
        }
        records.push(r);
    }
    records.sort_by_key(|r| r.index);
    Ok(ShardFile {
        path: path.to_path_buf(),
        id: text("study_id")?,
        version: text("version")?,
        meta,
        shard,
        records,
    })
}

/// The journal beside a study's output (`OUT.journal`): a header line naming the study and
/// its slice, then one line per finished variant, appended and flushed as each finishes. A
/// killed study leaves at most its last line torn, which reading drops; re-running the same
/// study skips what the journal holds. It is removed once the output is complete.
pub struct Journal {
    path: PathBuf,
    file: std::sync::Mutex<std::fs::File>,
}

/// Why a journal cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    #[error("{path} belongs to another study ({why}); delete it, or pass --force to start over")]
    Other { path: PathBuf, why: String },
    /// It cannot be made or read where the output goes (no such folder, no permission).
    #[error("cannot create the journal {path}: {reason}")]
    Create { path: PathBuf, reason: String },
    /// Appending failed (a full disk); what it holds so far is intact.
    #[error("writing the journal {path}: {reason}")]
    Io { path: PathBuf, reason: String },
}

impl Journal {
    /// The journal of the output `out`.
    pub fn path_for(out: &Path) -> PathBuf {
        let mut p = out.as_os_str().to_owned();
        p.push(".journal");
        PathBuf::from(p)
    }

    fn header(meta: &StudyMeta, shard: Shard) -> String {
        serde_json::json!({
            "slewlab_journal": 1,
            "study_id": meta.id(),
            "kind": meta.kind,
            "shard": shard.to_string(),
        })
        .to_string()
    }

    /// Opens the journal of `out` for this study and slice, with the records it already
    /// holds. One of another study is refused, unless `force`, which starts it over.
    pub fn open(
        out: &Path,
        meta: &StudyMeta,
        shard: Shard,
        force: bool,
    ) -> Result<(Self, Vec<Record>), JournalError> {
        let path = Self::path_for(out);
        let io = |e: std::io::Error| JournalError::Create {
            path: path.clone(),
            reason: e.to_string(),
        };
        let header = Self::header(meta, shard);
        let mut done = Vec::new();
        if path.exists() {
            let f = std::fs::File::open(&path).map_err(io)?;
            let mut lines = std::io::BufReader::new(f).lines();
            let first = lines.next().transpose().map_err(io)?.unwrap_or_default();
            if first == header {
                for line in lines {
                    // A torn last line (a kill mid-write) is dropped.
                    match line.ok().as_deref().and_then(Record::from_line) {
                        Some(r) if shard.owns(r.index) && r.index < meta.variants => done.push(r),
                        _ => break,
                    }
                }
            } else if !force {
                let j: serde_json::Value = serde_json::from_str(&first).unwrap_or_default();
                return Err(JournalError::Other {
                    path: path.clone(),
                    why: format!(
                        "its header is {} {} shard {}, this is {} {} shard {shard}",
                        j["kind"].as_str().unwrap_or("?"),
                        j["study_id"].as_str().unwrap_or("?"),
                        j["shard"].as_str().unwrap_or("?"),
                        meta.kind,
                        meta.id()
                    ),
                });
            }
        }
        done.sort_by_key(|r| r.index);
        done.dedup_by_key(|r| r.index);
        // Rewritten whole: drops a torn tail, so appends start on a fresh line.
        let tmp = path.with_extension("journal.tmp");
        {
            let mut f = std::fs::File::create(&tmp).map_err(io)?;
            writeln!(f, "{header}").map_err(io)?;
            for r in &done {
                writeln!(f, "{}", r.to_line()).map_err(io)?;
            }
            f.sync_all().map_err(io)?;
        }
        std::fs::rename(&tmp, &path).map_err(io)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io)?;
        Ok((
            Self {
                path,
                file: std::sync::Mutex::new(file),
            },
            done,
        ))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends a finished variant (callable from any thread). Flushed to the OS, so a
    /// killed process loses nothing it appended.
    pub fn append(&self, r: &Record) -> Result<(), JournalError> {
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        let line = format!("{}\n", r.to_line());
        f.write_all(line.as_bytes())
            .and_then(|_| f.flush())
            .map_err(|e| JournalError::Io {
                path: self.path.clone(),
                reason: e.to_string(),
            })
    }

    /// Removes the journal once the output it fed is complete.
    pub fn remove(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: u64) -> Record {
        let mut r = Record::new(i);
        r.put(
            "x",
            vec![0.1 * i as f64, f64::NAN, -0.0, f64::INFINITY, 1e-310],
        )
        .put1("cost/y", std::f64::consts::PI)
        .text("why", "a \"quoted\"\nline");
        r
    }

    fn same(a: &Record, b: &Record) -> bool {
        a.index == b.index
            && a.texts == b.texts
            && a.nums.len() == b.nums.len()
            && a.nums.iter().all(|(k, v)| {
                let w = &b.nums[k];
                v.len() == w.len() && v.iter().zip(w).all(|(x, y)| x.to_bits() == y.to_bits())
            })
    }

    #[test]
    fn journal_lines_keep_every_bit_and_a_torn_line_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("s.h5");
        let meta = StudyMeta {
            kind: "test".into(),
            plan: "{}".into(),
            sources: String::new(),
            variants: 10,
        };
        let shard = Shard { index: 1, count: 3 };
        let (j, done) = Journal::open(&out, &meta, shard, false).unwrap();
        assert!(done.is_empty());
        j.append(&record(1)).unwrap();
        j.append(&record(4)).unwrap();
        drop(j);
        // A kill in the middle of the third line.
        let p = Journal::path_for(&out);
        let mut text = std::fs::read_to_string(&p).unwrap();
        let torn = record(7).to_line();
        text.push_str(&torn[..torn.len() / 2]);
        std::fs::write(&p, text).unwrap();
        let (j, done) = Journal::open(&out, &meta, shard, false).unwrap();
        assert_eq!(done.len(), 2);
        assert!(same(&done[0], &record(1)) && same(&done[1], &record(4)));
        j.append(&record(7)).unwrap();
        drop(j);
        let (_, done) = Journal::open(&out, &meta, shard, false).unwrap();
        assert_eq!(done.iter().map(|r| r.index).collect::<Vec<_>>(), [1, 4, 7]);
        // Another study's journal is refused, and named.
        let other = StudyMeta {
            plan: "{\"seed\":2}".into(),
            ..meta.clone()
        };
        let e = Journal::open(&out, &other, shard, false).err().unwrap();
        assert!(e.to_string().contains("belongs to another study"), "{e}");
        let (_, done) = Journal::open(&out, &other, shard, true).unwrap();
        assert!(done.is_empty());
    }

    #[test]
    fn a_shard_file_reads_back_to_the_bit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.h5");
        let meta = StudyMeta {
            kind: "test".into(),
            plan: "{\"a\":1}".into(),
            sources: "x.toml".into(),
            variants: 9,
        };
        let shard = Shard { index: 2, count: 4 };
        let recs = vec![record(2), record(6)];
        write_shard(&p, false, &meta, shard, &recs).unwrap();
        let s = read_shard(&p).unwrap();
        assert_eq!(
            (s.meta.clone(), s.shard, s.id.clone()),
            (meta.clone(), shard, meta.id())
        );
        assert!(s.records.iter().zip(&recs).all(|(a, b)| same(a, b)));
        assert!(matches!(
            write_shard(&p, false, &meta, shard, &recs),
            Err(OutputError::Exists(_))
        ));
    }

    proptest::proptest! {
        /// The N slices of any study hold each variant exactly once, and `owns` agrees.
        #[test]
        fn the_slices_partition_the_variants(total in 0u64..300, count in 1u64..40) {
            let mut seen = vec![0u32; total as usize];
            for index in 0..count {
                let s = Shard { index, count };
                for v in s.variants(total) {
                    proptest::prop_assert!(s.owns(v));
                    seen[v as usize] += 1;
                }
                let parsed = Shard::parse(&s.to_string());
                proptest::prop_assert_eq!(parsed, Ok(s));
            }
            proptest::prop_assert!(seen.iter().all(|&k| k == 1));
        }
    }

    #[test]
    fn shards_are_round_robin_slices_and_bad_specs_are_named() {
        let s = Shard::parse("1/4").unwrap();
        assert_eq!(s.variants(10), [1, 5, 9]);
        let all: Vec<u64> = (0..4)
            .flat_map(|i| Shard { index: i, count: 4 }.variants(10))
            .collect();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(sorted, (0..10).collect::<Vec<_>>());
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains("`--shard`") && e.contains(bad), "{e}");
        }
    }
}
