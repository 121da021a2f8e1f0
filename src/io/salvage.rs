//! What a resume keeps of a run file that a crash left behind, and how it knows the rows are
//! the ones the run wrote.
//!
//! A process killed while HDF5 writes leaves the file's allocation records behind its
//! contents: it can open and read well and still fail its next write ("addr overflow"), or
//! worse, place new chunks over old ones. So a crashed file (`NAME.partial`) is never
//! continued in place: its objects are copied into a new file ([`salvage`]), the time series
//! cut to the checkpoint's rows, and the copy, once checked, replaces it. A copy that finds
//! no room (a full disk, a file-size limit) leaves both files as they were, to be resumed
//! once there is room: it says nothing of the rows.
//!
//! The rows are checked, not trusted: every run hashes each time series as it writes it,
//! and the crash-safe checkpoint records the hash of the rows it counts ([`rows_hash`]).
//! Rows that do not hash to it are not kept (the file is rebuilt from the checkpoint and
//! says what it lost). The hash is FNV-1a over the values' bit patterns, one word at a
//! time: each step is a bijection of the state, so any one changed value changes it.

use hdf5::types::{FloatSize, IntSize, TypeDescriptor, VarLenUnicode};
use std::path::Path;

const BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// The running hash of one time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RowHash(u64);

impl Default for RowHash {
    fn default() -> Self {
        Self(BASIS)
    }
}

impl RowHash {
    pub(crate) fn push(&mut self, values: &[f64]) {
        for v in values {
            self.0 = (self.0 ^ v.to_bits()).wrapping_mul(PRIME);
        }
    }

    fn push_bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(PRIME);
        }
    }
}

/// One hash of every series: each series' hash with its name, in the order of the names,
/// so that it does not depend on the order the writer keeps them in.
pub(crate) fn combine(mut series: Vec<(String, RowHash)>) -> u64 {
    series.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = RowHash::default();
    for (name, s) in &series {
        h.push_bytes(name.as_bytes());
        h.0 = (h.0 ^ s.0).wrapping_mul(PRIME);
    }
    h.0
}

// The time series of a run file: its extendable datasets, outside the checkpoint and the
// shapes (which are not resumed). They are the writer's `datasets`, `law_sets` and `states`,
// each extendable and each hashed as it is written; a dataset added to a run file beside
// them must be fixed-size or under `shapes/`, or be hashed too.
fn series(g: &hdf5::Group, out: &mut Vec<hdf5::Dataset>) -> hdf5::Result<()> {
    for ds in g.datasets()? {
        if ds.is_resizable() {
            out.push(ds);
        }
    }
    for sub in g.groups()? {
        let name = sub.name();
        if name != "/checkpoint" && name != "/shapes" {
            series(&sub, out)?;
        }
    }
    Ok(())
}

/// The hash of each time series' first `rows` rows (row-major for a table), by name, and
/// the combined hash a checkpoint records. A series shorter than `rows` is an error.
pub(crate) fn rows_hash(
    file: &hdf5::File,
    rows: u64,
) -> hdf5::Result<(u64, Vec<(String, RowHash)>)> {
    let mut sets = Vec::new();
    series(file, &mut sets)?;
    let n = rows as usize;
    let mut hashes = Vec::with_capacity(sets.len());
    for ds in &sets {
        let shape = ds.shape();
        if shape.first().copied().unwrap_or(0) < n {
            return Err(format!(
                "dataset {} holds {} rows, fewer than the checkpoint's {rows}",
                ds.name(),
                shape.first().copied().unwrap_or(0)
            )
            .into());
        }
        let values: Vec<f64> = match shape.len() {
            1 => ds.read_slice_1d::<f64, _>(..n)?.to_vec(),
            2 => ds
                .read_slice_2d::<f64, _>((..n, ..))?
                .iter()
                .copied()
                .collect(),
            d => return Err(format!("dataset {} has {d} dimensions", ds.name()).into()),
        };
        let mut h = RowHash::default();
        h.push(&values);
        hashes.push((ds.name(), h));
    }
    Ok((combine(hashes.clone()), hashes))
}

/// The number of rows the file's own checkpoint counts.
pub(crate) fn checkpoint_rows(file: &hdf5::File) -> hdf5::Result<u64> {
    file.group("checkpoint")?.attr("rows")?.read_scalar()
}

/// Copies the crashed run file `source` into a new file `dest`: the root's attributes and
/// every object under it, with the time series cut to `rows` (or to the file's own
/// checkpoint's when `None`), flushed and synced. `source` is only read.
pub(crate) fn salvage(source: &Path, dest: &Path, rows: Option<u64>) -> hdf5::Result<()> {
    let src = hdf5::File::open(source)?;
    let rows = match rows {
        Some(r) => r,
        None => checkpoint_rows(&src)?,
    };
    {
        let dst = hdf5::File::create(dest)?;
        for name in src.attr_names()? {
            copy_attr(&src, &dst, &name)?;
        }
        for name in src.member_names()? {
            match src.loc_type_by_name(&name)? {
                hdf5::LocationType::Group => src.group(&name)?.copy_to(&dst, &name)?,
                hdf5::LocationType::Dataset => src.dataset(&name)?.copy_to(&dst, &name)?,
                t => return Err(format!("/{name} is a {t:?}, not a group or dataset").into()),
            }
        }
        let mut sets = Vec::new();
        series(&dst, &mut sets)?;
        for ds in &sets {
            let mut shape = ds.shape();
            if shape[0] < rows as usize {
                return Err(format!(
                    "dataset {} holds {} rows, fewer than the checkpoint's {rows}",
                    ds.name(),
                    shape[0]
                )
                .into());
            }
            shape[0] = rows as usize;
            ds.resize(shape)?;
        }
        dst.flush()?;
    }
    std::fs::File::open(dest)
        .and_then(|f| f.sync_all())
        .map_err(|e| hdf5::Error::from(format!("syncing {}: {e}", dest.display())))
}

// A root attribute of the types a run file has (text, u64, f64), copied.
fn copy_attr(src: &hdf5::File, dst: &hdf5::File, name: &str) -> hdf5::Result<()> {
    let a = src.attr(name)?;
    match a.dtype()?.to_descriptor()? {
        TypeDescriptor::VarLenUnicode => dst
            .new_attr::<VarLenUnicode>()
            .shape(())
            .create(name)?
            .write_scalar(&a.read_scalar::<VarLenUnicode>()?),
        TypeDescriptor::Unsigned(IntSize::U8) => dst
            .new_attr::<u64>()
            .shape(())
            .create(name)?
            .write_scalar(&a.read_scalar::<u64>()?),
        TypeDescriptor::Float(FloatSize::U8) => dst
            .new_attr::<f64>()
            .shape(())
            .create(name)?
            .write_scalar(&a.read_scalar::<f64>()?),
        t => Err(
            format!("root attribute {name} is of type {t:?}, which a run file does not hold")
                .into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_changed_value_changes_the_hash_and_the_names_order_does_not() {
        let v: Vec<f64> = (0..1000).map(|i| (i as f64).sin()).collect();
        let mut a = RowHash::default();
        a.push(&v);
        for i in [0, 1, 499, 999] {
            let mut w = v.clone();
            w[i] = f64::from_bits(w[i].to_bits() ^ 1);
            let mut b = RowHash::default();
            b.push(&w);
            assert_ne!(a, b, "a flipped bit of value {i}");
        }
        // Chunked pushes hash as one.
        let mut c = RowHash::default();
        c.push(&v[..300]);
        c.push(&v[300..]);
        assert_eq!(a, c);
        let x = vec![
            ("/a".to_string(), a),
            ("/b".to_string(), RowHash::default()),
        ];
        let y = vec![x[1].clone(), x[0].clone()];
        assert_eq!(combine(x.clone()), combine(y));
        let swapped = vec![("/a".to_string(), x[1].1), ("/b".to_string(), x[0].1)];
        assert_ne!(combine(x), combine(swapped));
    }
}
