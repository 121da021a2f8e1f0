//! HDF5 files of tables (studies, comparisons, exports): whole 1-D and 2-D datasets with units, written to
//! `NAME.partial` and renamed when complete, like a run's file.

use super::attrs::{num_attr, str_attr};
use super::hdf5_writer::OutputError;
use super::hdf5_writer::{create_partial, hdf5_reason};
use std::path::{Path, PathBuf};

/// An HDF5 file of named 1-D datasets and string attributes.
pub struct TableFile {
    path: PathBuf,
    partial: PathBuf,
    file: Option<hdf5::File>,
}

impl TableFile {
    /// Creates `path.partial`; refuses an existing `path` unless `force`.
    pub fn create(path: &Path, force: bool) -> Result<Self, OutputError> {
        let (partial, file) = create_partial(path, force)?;
        Ok(Self {
            path: path.to_path_buf(),
            partial,
            file: Some(file),
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn w(&self, e: hdf5::Error) -> OutputError {
        OutputError::Write {
            path: self.path.clone(),
            reason: hdf5_reason(&e),
        }
    }

    fn group(&self, path: &str) -> hdf5::Result<hdf5::Group> {
        let f = self.file.as_ref().expect("open until finish");
        let mut g = f.group("/")?;
        for part in path.split('/').filter(|p| !p.is_empty()) {
            g = match g.group(part) {
                Ok(x) => x,
                Err(_) => g.create_group(part)?,
            };
        }
        Ok(g)
    }

    /// Writes the dataset `path` (`group/name`) with its units and description.
    pub fn dataset(
        &self,
        path: &str,
        data: &[f64],
        units: &str,
        description: &str,
    ) -> Result<(), OutputError> {
        let (dir, name) = path.rsplit_once('/').unwrap_or(("", path));
        let r = (|| {
            let g = self.group(dir)?;
            let ds = g.new_dataset::<f64>().shape(data.len()).create(name)?;
            ds.write_raw(data)?;
            str_attr(&ds, "units", units)?;
            str_attr(&ds, "description", description)
        })();
        r.map_err(|e| self.w(e))
    }

    /// Writes the 2-D dataset `path` of `rows x cols`, `data` row by row (h5py reads it as
    /// `(rows, cols)`; MATLAB's `h5read`, being column-major, as its transpose).
    pub fn matrix(
        &self,
        path: &str,
        rows: usize,
        cols: usize,
        data: &[f64],
        units: &str,
        description: &str,
    ) -> Result<(), OutputError> {
        assert_eq!(data.len(), rows * cols, "a matrix's data fills it");
        let (dir, name) = path.rsplit_once('/').unwrap_or(("", path));
        let r = (|| {
            let g = self.group(dir)?;
            let ds = g.new_dataset::<f64>().shape((rows, cols)).create(name)?;
            ds.write_raw(data)?;
            str_attr(&ds, "units", units)?;
            str_attr(&ds, "description", description)
        })();
        r.map_err(|e| self.w(e))
    }

    // A dataset if there is one at `path`, else a group (created on demand).
    fn location(&self, path: &str) -> hdf5::Result<hdf5::Location> {
        let f = self.file.as_ref().expect("open until finish");
        let p = path.trim_matches('/');
        if !p.is_empty() {
            if let Ok(ds) = f.dataset(p) {
                return Ok((**ds).clone());
            }
        }
        Ok((*self.group(p)?).clone())
    }

    /// A string attribute on the dataset or group at `path` ("" or "/" for the root).
    pub fn attr(&self, path: &str, name: &str, value: &str) -> Result<(), OutputError> {
        let r = self.location(path).and_then(|l| str_attr(&l, name, value));
        r.map_err(|e| self.w(e))
    }

    /// A numeric attribute on the dataset or group at `path`.
    pub fn num(&self, path: &str, name: &str, value: f64) -> Result<(), OutputError> {
        let r = self.location(path).and_then(|l| num_attr(&l, name, value));
        r.map_err(|e| self.w(e))
    }

    /// Closes the file and gives it its final name.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        drop(self.file.take());
        std::fs::rename(&self.partial, &self.path).map_err(|e| OutputError::Write {
            path: self.path.clone(),
            reason: format!("renaming {}: {e}", self.partial.display()),
        })?;
        Ok(self.path.clone())
    }
}

impl Drop for TableFile {
    fn drop(&mut self) {
        // An unfinished table leaves no file that could pass for complete.
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// One part of a run's error budget as `/error_budget/<part>` stores it: its companion in
/// words, that companion's wall time, and its `(signal, value, units)` scalars.
#[derive(Debug, Clone)]
pub struct BudgetGroup {
    pub part: &'static str,
    pub companion: String,
    pub seconds: f64,
    pub values: Vec<(&'static str, f64, &'static str)>,
    /// The order its third level observed, and a warning when far from nominal.
    pub observed_order: Option<f64>,
    pub warning: Option<String>,
}

/// A run's error budget as its file stores it: the parts, and those without a companion
/// with why.
#[derive(Debug, Clone, Default)]
pub struct BudgetTable {
    pub groups: Vec<BudgetGroup>,
    pub skipped: Vec<(&'static str, String)>,
}

/// The run's end that writes the budget `slot` then holds into the file
/// ([`super::Hdf5Writer::set_finisher`]).
pub fn budget_finisher(
    slot: std::sync::Arc<std::sync::Mutex<Option<BudgetTable>>>,
) -> super::hdf5_writer::Finisher {
    Box::new(move |f| {
        let table = slot.lock().map(|mut t| t.take()).unwrap_or(None);
        match table {
            Some(t) => write_budget(f, &t),
            None => Ok(()),
        }
    })
}

/// Writes `/error_budget/<part>/<signal>` (scalar datasets with `units` and `description`)
/// into the open run file `f`, and the parts without a companion as attributes of
/// `/error_budget` naming why.
fn write_budget(f: &hdf5::File, b: &BudgetTable) -> hdf5::Result<()> {
    let g = f.create_group("error_budget")?;
    str_attr(
        &g,
        "description",
        "the run's estimated errors: each part's largest difference over the run, compared at every step",
    )?;
    for p in &b.groups {
        let pg = g.create_group(p.part)?;
        str_attr(&pg, "companion", &p.companion)?;
        num_attr(&pg, "wall_seconds", p.seconds)?;
        if let Some(o) = p.observed_order {
            num_attr(&pg, "observed_order", o)?;
        }
        if let Some(w) = &p.warning {
            str_attr(&pg, "warning", w)?;
        }
        for &(name, v, units) in &p.values {
            let ds = pg.new_dataset::<f64>().shape(()).create(name)?;
            ds.write_scalar(&v)?;
            str_attr(&ds, "units", units)?;
            str_attr(
                &ds,
                "description",
                &format!(
                    "the largest estimated error of {name} over the run ({})",
                    p.part
                ),
            )?;
        }
    }
    for (part, why) in &b.skipped {
        str_attr(&g, &format!("{part}_none"), why)?;
    }
    Ok(())
}
