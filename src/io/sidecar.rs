//! The crash-safe checkpoint beside a run's file: `OUT.h5.checkpoint`.
//!
//! HDF5 is not crash-safe: a process killed while it writes can leave the file unreadable.
//! So each checkpoint also goes to a file of its own. It is written as a temporary file,
//! fsynced, renamed over the old one, and the directory is fsynced, so that a crash at any
//! moment leaves either the old checkpoint or the new one, whole. The run's HDF5 file is
//! flushed before, so the rows the checkpoint counts are on disk when it is.
//!
//! Format (little-endian): the line `slewlab checkpoint 2\n`; `step`, `rows`, `save_every`,
//! `rows_hash` (u64; the hash of the rows the checkpoint counts, [`super::salvage`]; version
//! 1, read still, has none); the scenario text and the run options (JSON), each as a u64 length and UTF-8
//! bytes; the number of named vectors (u64), then for each its name (length and bytes), its
//! length (u64) and its values (f64); and last the FNV-1a 64-bit hash of everything before
//! it. A file whose hash does not match is refused: one flipped byte is caught.
//!
//! The guarantee has the limits of the storage under it: a disk or a virtual machine that
//! acknowledges fsync before the data is durable can still lose the newest checkpoint,
//! though not corrupt an older one unnoticed (the hash).

use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"slewlab checkpoint 2\n";
/// Written before the rows' hash: read, with no hash.
const MAGIC_1: &[u8] = b"slewlab checkpoint 1\n";

/// A checkpoint with what is needed to rebuild the run's file from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sidecar {
    pub step: u64,
    /// Rows of the time series saved up to the checkpoint.
    pub rows: u64,
    pub save_every: u64,
    /// The hash of the time series' first `rows` rows ([`super::salvage::rows_hash`]), by
    /// which a resume knows the rows a crashed file still holds are the run's.
    pub rows_hash: Option<u64>,
    pub scenario: String,
    pub run_options: String,
    pub values: Vec<(String, Vec<f64>)>,
}

// The directory that holds `path`.
fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Syncs the directory of `path`, so that a rename into it is durable (best effort).
pub(crate) fn sync_dir(path: &Path) {
    if let Ok(d) = std::fs::File::open(dir_of(path)) {
        let _ = d.sync_all();
    }
}

/// The sidecar of the run file `out` (its final name).
pub fn path_for(out: &Path) -> PathBuf {
    let mut p = out.as_os_str().to_owned();
    p.push(".checkpoint");
    PathBuf::from(p)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn put_str(buf: &mut Vec<u8>, s: &str) {
    buf.extend_from_slice(&(s.len() as u64).to_le_bytes());
    buf.extend_from_slice(s.as_bytes());
}

impl Sidecar {
    fn encode(&self) -> Vec<u8> {
        // Without a rows' hash (one read from version 1), version 1 again.
        let mut b = Vec::from(if self.rows_hash.is_some() {
            MAGIC
        } else {
            MAGIC_1
        });
        for x in [self.step, self.rows, self.save_every] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        if let Some(h) = self.rows_hash {
            b.extend_from_slice(&h.to_le_bytes());
        }
        put_str(&mut b, &self.scenario);
        put_str(&mut b, &self.run_options);
        b.extend_from_slice(&(self.values.len() as u64).to_le_bytes());
        for (name, v) in &self.values {
            put_str(&mut b, name);
            b.extend_from_slice(&(v.len() as u64).to_le_bytes());
            for x in v {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        let h = fnv1a(&b);
        b.extend_from_slice(&h.to_le_bytes());
        b
    }

    fn decode(b: &[u8]) -> Result<Self, String> {
        let version_1 = b.starts_with(MAGIC_1);
        if b.len() < MAGIC.len() + 8 || !(b.starts_with(MAGIC) || version_1) {
            return Err("not a slewlab checkpoint".into());
        }
        let (body, tail) = b.split_at(b.len() - 8);
        let want = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
        if fnv1a(body) != want {
            return Err("its checksum does not match: the file is corrupted".into());
        }
        let mut at = MAGIC.len();
        let short = || "it ends early".to_string();
        let u64_ = |at: &mut usize| -> Result<u64, String> {
            let s = body.get(*at..*at + 8).ok_or_else(short)?;
            *at += 8;
            Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
        };
        let (step, rows, save_every) = (u64_(&mut at)?, u64_(&mut at)?, u64_(&mut at)?);
        let rows_hash = if version_1 {
            None
        } else {
            Some(u64_(&mut at)?)
        };
        let string = |at: &mut usize| -> Result<String, String> {
            let n = u64_(at)? as usize;
            let s = body.get(*at..*at + n).ok_or_else(short)?;
            *at += n;
            String::from_utf8(s.to_vec()).map_err(|_| "a name is not UTF-8".to_string())
        };
        let scenario = string(&mut at)?;
        let run_options = string(&mut at)?;
        let count = u64_(&mut at)?;
        let mut values = Vec::new();
        for _ in 0..count {
            let name = string(&mut at)?;
            let n = u64_(&mut at)? as usize;
            let s = body.get(at..at + 8 * n).ok_or_else(short)?;
            at += 8 * n;
            let v = s
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect();
            values.push((name, v));
        }
        Ok(Self {
            step,
            rows,
            save_every,
            rows_hash,
            scenario,
            run_options,
            values,
        })
    }

    /// Writes the sidecar of `out` atomically and durably (see the module docs).
    pub fn write(&self, out: &Path) -> std::io::Result<()> {
        let path = path_for(out);
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&self.encode())?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, &path)?;
        std::fs::File::open(dir_of(&path))?.sync_all()
    }

    /// The sidecar of `out`: `Ok(None)` when there is none, an error naming the file when
    /// it cannot be read or is corrupted.
    pub fn read(out: &Path) -> Result<Option<Self>, String> {
        let path = path_for(out);
        match std::fs::read(&path) {
            Ok(b) => Self::decode(&b)
                .map(Some)
                .map_err(|e| format!("checkpoint {} is refused: {e}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("cannot read checkpoint {}: {e}", path.display())),
        }
    }

    /// Removes the sidecar of `out`, if any (a run that completed needs none).
    pub fn remove(out: &Path) {
        let _ = std::fs::remove_file(path_for(out));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Sidecar {
        Sidecar {
            step: 1234,
            rows: 124,
            save_every: 10,
            rows_hash: Some(0x0123_4567_89ab_cdef),
            scenario: "name = \"x\"\n".into(),
            run_options: "{}".into(),
            values: vec![
                ("q".into(), vec![1.5, -0.0, f64::MIN_POSITIVE, 1e300]),
                ("xi".into(), vec![]),
            ],
        }
    }

    #[test]
    fn round_trip_to_the_bit() {
        let s = sample();
        let d = Sidecar::decode(&s.encode()).unwrap();
        assert_eq!(d, s);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&d.values[0].1), bits(&s.values[0].1));
    }

    #[test]
    fn a_version_1_checkpoint_is_read_without_a_rows_hash() {
        let v2 = sample().encode();
        let head = MAGIC.len() + 24;
        let mut v1 = Vec::from(MAGIC_1);
        v1.extend_from_slice(&v2[MAGIC.len()..head]);
        v1.extend_from_slice(&v2[head + 8..v2.len() - 8]);
        let h = fnv1a(&v1);
        v1.extend_from_slice(&h.to_le_bytes());
        let d = Sidecar::decode(&v1).unwrap();
        assert_eq!(d.rows_hash, None);
        // And written back as it was read.
        assert_eq!(d.encode(), v1);
        assert_eq!(
            d,
            Sidecar {
                rows_hash: None,
                ..sample()
            }
        );
    }

    #[test]
    fn every_flipped_byte_is_caught() {
        let b = sample().encode();
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(Sidecar::decode(&c).is_err(), "byte {i}");
        }
        assert!(Sidecar::decode(&b[..b.len() - 1]).is_err());
    }

    #[test]
    fn written_atomically_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run.h5");
        assert_eq!(Sidecar::read(&out).unwrap(), None);
        sample().write(&out).unwrap();
        assert_eq!(Sidecar::read(&out).unwrap(), Some(sample()));
        assert!(!dir.path().join("run.h5.checkpoint.tmp").exists());
        Sidecar::remove(&out);
        assert_eq!(Sidecar::read(&out).unwrap(), None);
    }
}
