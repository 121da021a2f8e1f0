//! Reading slewlab's own HDF5 files back, for `slewlab plot`: what kind of file it is, its
//! attributes and its 1-D series. A file that is not HDF5, or not one of slewlab's, is an
//! input error that says which.

use super::hdf5_writer::hdf5_reason;
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// No such file, or not HDF5.
    #[error("cannot open {path} as HDF5: {reason}")]
    Open { path: PathBuf, reason: String },
    /// HDF5, but not written by slewlab, or not the kind asked for.
    #[error("{path} is not a slewlab {what}: {reason}")]
    Kind {
        path: PathBuf,
        what: &'static str,
        reason: String,
    },
}

/// The kinds of files slewlab writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// `run` (and the default run): time series.
    Run,
    /// `study mesh` / `study dt`: errors per refinement level.
    Study,
    /// `bench --out`: cost per mesh size.
    Bench,
    /// `compare-modal`: errors per number of modes.
    CompareModal,
}

/// An open slewlab HDF5 file.
pub struct H5File {
    path: PathBuf,
    file: hdf5::File,
}

/// Opens an HDF5 file read-only; a missing file or one that is not HDF5 is named.
pub(crate) fn open_read(path: &Path) -> Result<hdf5::File, ReadError> {
    hdf5::File::open(path).map_err(|e| ReadError::Open {
        path: path.to_path_buf(),
        reason: if path.exists() {
            hdf5_reason(&e)
        } else {
            "no such file".into()
        },
    })
}

impl H5File {
    /// Opens `path` read-only and checks that slewlab wrote it.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let file = open_read(path)?;
        let f = Self {
            path: path.to_path_buf(),
            file,
        };
        match f.str_attr("", "software").as_deref() {
            Some("slewlab") => Ok(f),
            other => Err(f.kind_error(
                "file",
                format!(
                    "its root attribute `software` is {}, not \"slewlab\"",
                    other.map_or("missing".to_string(), |s| format!("{s:?}"))
                ),
            )),
        }
    }

    /// The path it was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What wrote it.
    pub fn kind(&self) -> Result<FileKind, ReadError> {
        if self.str_attr("", "study").is_some() {
            Ok(FileKind::Study)
        } else if self.str_attr("", "bench").is_some() {
            Ok(FileKind::Bench)
        } else if self.has("modes") && self.has("errors") {
            Ok(FileKind::CompareModal)
        } else if self.has("time") && self.has("hub/theta") {
            Ok(FileKind::Run)
        } else {
            Err(self.kind_error(
                "file that `plot` can draw",
                "it is neither a run (time, hub/theta), a study (attribute study), a bench \
                 (attribute bench) nor a modal comparison (modes, errors)"
                    .into(),
            ))
        }
    }

    pub(crate) fn kind_error(&self, what: &'static str, reason: String) -> ReadError {
        ReadError::Kind {
            path: self.path.clone(),
            what,
            reason,
        }
    }

    /// Whether a dataset or group exists at `path`.
    pub fn has(&self, path: &str) -> bool {
        self.file.link_exists(path)
    }

    fn location(&self, at: &str) -> Option<hdf5::Location> {
        let at = at.trim_matches('/');
        if at.is_empty() {
            return Some((**self.file).clone());
        }
        if let Ok(ds) = self.file.dataset(at) {
            return Some((**ds).clone());
        }
        self.file.group(at).ok().map(|g| (*g).clone())
    }

    /// A string attribute of the object at `at` ("" for the root), if present.
    pub fn str_attr(&self, at: &str, name: &str) -> Option<String> {
        let a = self.location(at)?.attr(name).ok()?;
        a.read_scalar::<VarLenUnicode>()
            .ok()
            .map(|s| s.as_str().to_string())
    }

    /// A 1-D numeric attribute (`lyapunov/b_beams`).
    pub fn vec_attr(&self, at: &str, name: &str) -> Option<Vec<f64>> {
        self.location(at)?.attr(name).ok()?.read_raw::<f64>().ok()
    }

    /// A numeric attribute (stored as f64 or u64) of the object at `at`, if present.
    pub fn num_attr(&self, at: &str, name: &str) -> Option<f64> {
        let a = self.location(at)?.attr(name).ok()?;
        a.read_scalar::<f64>()
            .ok()
            .or_else(|| a.read_scalar::<u64>().ok().map(|v| v as f64))
    }

    /// The 1-D dataset at `path`.
    pub fn series(&self, path: &str) -> Result<Vec<f64>, ReadError> {
        let ds = self.file.dataset(path).map_err(|_| {
            self.kind_error("file of this kind", format!("it has no dataset `{path}`"))
        })?;
        ds.read_raw::<f64>().map_err(|e| {
            self.kind_error(
                "file of this kind",
                format!(
                    "dataset `{path}` cannot be read as numbers: {}",
                    hdf5_reason(&e)
                ),
            )
        })
    }

    /// The 1-D dataset at `path` if it exists.
    pub fn optional(&self, path: &str) -> Option<Vec<f64>> {
        self.has(path).then(|| self.series(path).ok()).flatten()
    }

    /// The names of the members of group `group`, sorted.
    pub fn members(&self, group: &str) -> Vec<String> {
        let mut v = self
            .file
            .group(group)
            .and_then(|g| g.member_names())
            .unwrap_or_default();
        v.sort();
        v
    }
}
