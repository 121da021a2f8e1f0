//! HDF5 output, streamed.
//!
//! Layout (every dataset carries `units` and `description` attributes):
//!
//! ```text
//! /                      attrs: software, version, scenario (TOML text), status,
//!                               law, equation, certificate, certified, elements, dofs,
//!                               dt, integrator, ...
//! /time                  (n,)  s
//! /hub/{theta, theta_dot, theta_ddot, torque}
//! /beam/{root_shear, root_moment, tip_deflection}
//! /lyapunov/{M, H_hub, H_beam, potential, state_terms, dM, dV_dt, dM_predicted}
//!                        attrs: kind, a, b, max_increase, violations, tolerance,
//!                               max_identity_residual, M0
//! /diagnostics/angular_momentum
//! /mesh/x                (nodes,) m
//! /controller/states     (n, n_states), only for laws with states
//! /controller/<signal>   (n,) the law's named signals, e.g. theta_dot_estimate, theta_ref
//! ```
//!
//! The geometrically exact model (`model = "nonlinear"`) adds, one value a step:
//!
//! ```text
//! /beam/tip_axial          m   u at the tip, in the hub frame
//! /beam/root_axial_force   N   axial root force, tension positive (mid-step)
//! /lyapunov/force_power    W   the point force's power that U leaves out (mid-step)
//! /newton/iterations       1   Newton iterations of the step
//! ```
//!
//! Under that model `hub/torque`, `beam/root_shear` and `beam/root_moment` are a step's
//! mid-step values (row n: the step that ends at t_n), and the row at t = 0 holds the
//! instantaneous ones.
//!
//! Records are buffered and appended in chunks to extendable datasets, so memory does not
//! grow with the run. The file is written as `NAME.partial` and renamed to `NAME` when the
//! run ends, so a reader never sees a half-written file under the final name, and `status`
//! reads `running` until the end.

use super::attrs::{fresh, int_attr, num_attr, set_str_attr, str_attr};
use super::salvage::RowHash;
use crate::sim::{Checkpoint, Observer, ObserverError, RunInfo, RunSummary, Snapshot, SIGNALS};
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

const CHUNK: usize = 4096;

/// Why the output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output exists and `--force` was not given.
    #[error("output file {0} exists; pass --force to overwrite it")]
    Exists(PathBuf),
    /// The file could not be created where asked.
    #[error("cannot create output file {path}: {reason}")]
    Create { path: PathBuf, reason: String },
    /// An HDF5 call failed while writing.
    #[error("writing {path}: {reason}")]
    Write { path: PathBuf, reason: String },
    /// A crashed run file whose rows cannot be kept: unreadable, or not the rows its
    /// checkpoint counts. A resume rebuilds it from the checkpoint.
    #[error("{path}: {reason}")]
    Lost { path: PathBuf, reason: String },
}

/// What a complete run's end adds to its open file ([`Hdf5Writer::set_finisher`]).
pub type Finisher = Box<dyn FnOnce(&hdf5::File) -> hdf5::Result<()> + Send>;

/// Streams a run into an HDF5 file.
pub struct Hdf5Writer {
    path: PathBuf,
    partial: PathBuf,
    file: Option<hdf5::File>,
    scenario_text: String,
    every: u64,
    datasets: Vec<hdf5::Dataset>,
    buffers: Vec<Vec<f64>>,
    states: Option<hdf5::Dataset>,
    state_buf: Vec<f64>,
    law_sets: Vec<hdf5::Dataset>,
    law_bufs: Vec<Vec<f64>>,
    n_states: usize,
    written: usize,
    /// The options the run was started with (JSON), for `resume`.
    run_options: String,
    /// Continuing a file from its checkpoint: keep its header and its first `written` rows.
    resumed: bool,
    /// Rows lost with a file that a crash left unreadable (rebuilt from its checkpoint): such
    /// a file never claims `complete`.
    rows_lost: u64,
    /// `--save-shapes`: a shape every this many steps, and its datasets once created.
    shapes_every: Option<u64>,
    shapes: Option<super::shapes::ShapeSets>,
    /// What the run's end adds to the file before it takes its final name
    /// ([`Hdf5Writer::set_finisher`]).
    finisher: Option<Finisher>,
    /// The hash of each time series' rows so far (`datasets`, then `law_sets`, then
    /// `states`), which each checkpoint records; a resumed file's start from `resumed_hashes`.
    hashes: Vec<RowHash>,
    resumed_hashes: Vec<(String, RowHash)>,
}

impl std::fmt::Debug for Hdf5Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Hdf5Writer")
            .field("path", &self.path)
            .finish()
    }
}

impl Hdf5Writer {
    /// Creates the (partial) output file now, so that a path that cannot be written is
    /// reported before the run. Refuses an existing `path` unless `force`.
    pub fn create(
        path: &Path,
        scenario_text: &str,
        every: u64,
        force: bool,
    ) -> Result<Self, OutputError> {
        let (partial, file) = create_partial(path, force)?;
        // A new run replaces the partial file, so an old run's checkpoint must go with it:
        // a crash before this run's first checkpoint would otherwise resume the old run.
        super::sidecar::Sidecar::remove(path);
        Ok(Self::from_file(path, partial, file, scenario_text, every))
    }

    /// Stores the beams' shapes every `every` steps (`shapes/`, for `slewlab animate`).
    pub fn set_shapes(&mut self, every: u64) {
        self.shapes_every = Some(every.max(1));
    }

    /// Calls `f` at a complete run's end, before the file is closed and renamed (the error
    /// budget's `/error_budget/`): a complete file has what it writes, and a crash meanwhile
    /// leaves the partial file, as any crash does.
    pub fn set_finisher(&mut self, f: Finisher) {
        self.finisher = Some(f);
    }

    /// Whether it stores shapes ([`Hdf5Writer::set_shapes`]), which a resume does not
    /// continue.
    pub fn stores_shapes(&self) -> bool {
        self.shapes_every.is_some()
    }

    /// Records the run's command-line options (JSON) as the root attribute `run_options`.
    pub fn set_run_options(&mut self, json: String) {
        self.run_options = json;
    }

    /// Marks a file rebuilt from its checkpoint after a crash, without its first `rows`
    /// rows: its status ends `rebuilt`, never `complete`, and `rows_lost` says how many.
    pub fn set_rows_lost(&mut self, rows: u64) {
        self.rows_lost = rows;
    }

    /// Reopens a file with a checkpoint to continue it: `source` is the file under its final
    /// name `path` (an interrupted run) or `path.partial` (a crashed one). The file goes back
    /// to `path.partial` with status `running` until the run ends; rows after the checkpoint
    /// are dropped. Returns the writer and the checkpoint.
    pub fn reopen(path: &Path, source: &Path) -> Result<(Self, Checkpoint), OutputError> {
        Self::reopen_at(path, source, None)
    }

    /// [`Hdf5Writer::reopen`] at the crash-safe checkpoint `side` when there is one: its step
    /// and rows, not those of the file's own `checkpoint` group, which a crash can leave
    /// newer, older or damaged. The file must hold the rows the checkpoint counts.
    pub fn reopen_at(
        path: &Path,
        source: &Path,
        side: Option<&super::sidecar::Sidecar>,
    ) -> Result<(Self, Checkpoint), OutputError> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let write = |reason: String| OutputError::Write {
            path: path.to_path_buf(),
            reason: format!("{reason}; the files are left as they were"),
        };
        let lost = |reason: String| OutputError::Lost {
            path: path.to_path_buf(),
            reason,
        };
        // A crashed file is continued from a copy of what it holds (see `salvage`'s docs), a
        // closed one (interrupted) in place; either is checked before it takes the partial name.
        let crashed = source == partial;
        let work = if crashed {
            let mut tmp = partial.as_os_str().to_owned();
            tmp.push(".salvage");
            let tmp = PathBuf::from(tmp);
            if let Err(e) = super::salvage::salvage(&partial, &tmp, side.map(|s| s.rows)) {
                let _ = std::fs::remove_file(&tmp);
                let reason = format!("copying what it holds: {}", hdf5_reason(&e));
                // No room for the copy says nothing of the rows: try again once there is.
                return Err(if out_of_room(&reason) {
                    write(reason)
                } else {
                    lost(reason)
                });
            }
            tmp
        } else {
            source.to_path_buf()
        };
        let drop_copy = || {
            if crashed {
                let _ = std::fs::remove_file(&work);
            }
        };
        let file = hdf5::File::open_rw(&work).map_err(|e| {
            drop_copy();
            lost(hdf5_reason(&e))
        })?;
        // The checkpoint, its rows, save_every, the scenario and the rows' hashes.
        type Held = (Checkpoint, u64, u64, String, Vec<(String, RowHash)>);
        let check = || -> hdf5::Result<Held> {
            let (cp, rows) = match side {
                Some(sc) => (
                    Checkpoint {
                        step: sc.step,
                        values: sc.values.clone(),
                    },
                    sc.rows,
                ),
                None => (
                    checkpoint_of(&file)?,
                    super::salvage::checkpoint_rows(&file)?,
                ),
            };
            let (combined, hashes) = super::salvage::rows_hash(&file, rows)?;
            if let Some(want) = side.and_then(|s| s.rows_hash) {
                if combined != want {
                    return Err(hdf5::Error::from(format!(
                        "its first {rows} rows are not the run's (their hash is {combined:016x}, the checkpoint's {want:016x})"
                    )));
                }
            }
            let every: u64 = file.attr("save_every")?.read_scalar()?;
            let text = file.attr("scenario")?.read_scalar::<VarLenUnicode>()?;
            Ok((cp, rows, every, text.to_string(), hashes))
        };
        let (cp, rows, every, text, hashes) = match check() {
            Ok(h) => h,
            Err(e) => {
                drop(file);
                drop_copy();
                return Err(lost(hdf5_reason(&e)));
            }
        };
        if work != partial {
            if let Err(e) = std::fs::rename(&work, &partial) {
                drop(file);
                drop_copy();
                return Err(write(format!(
                    "renaming {} to {}: {e}",
                    work.display(),
                    partial.display()
                )));
            }
            super::sidecar::sync_dir(&partial);
        }
        let mark = || -> hdf5::Result<()> {
            set_str_attr(&file, "status", "running")?;
            if file.attr("status_reason").is_ok() {
                file.delete_attr("status_reason")?;
            }
            file.flush()
        };
        mark().map_err(|e| OutputError::Write {
            path: path.to_path_buf(),
            reason: hdf5_reason(&e),
        })?;
        let mut w = Self::from_file(path, partial, file, &text, every);
        w.written = rows as usize;
        w.resumed = true;
        w.resumed_hashes = hashes;
        Ok((w, cp))
    }

    /// The checkpoint of the run file at `path`, read only: a resume checks it against the
    /// model before [`Hdf5Writer::reopen`] moves the file.
    pub fn read_checkpoint(path: &Path) -> Result<Checkpoint, OutputError> {
        let read = || checkpoint_of(&hdf5::File::open(path)?);
        read().map_err(|e| OutputError::Write {
            path: path.to_path_buf(),
            reason: hdf5_reason(&e),
        })
    }

    fn from_file(path: &Path, partial: PathBuf, file: hdf5::File, text: &str, every: u64) -> Self {
        Self {
            path: path.to_path_buf(),
            partial,
            file: Some(file),
            scenario_text: text.to_string(),
            every: every.max(1),
            datasets: Vec::new(),
            buffers: vec![Vec::with_capacity(CHUNK); SIGNALS.len()],
            states: None,
            state_buf: Vec::new(),
            law_sets: Vec::new(),
            law_bufs: Vec::new(),
            n_states: 0,
            written: 0,
            run_options: String::new(),
            resumed: false,
            rows_lost: 0,
            shapes_every: None,
            shapes: None,
            finisher: None,
            hashes: Vec::new(),
            resumed_hashes: Vec::new(),
        }
    }

    // The datasets of a resumed file, cut back to the checkpoint's rows.
    fn init_resumed(&mut self, info: &RunInfo) -> hdf5::Result<()> {
        let f = self.file().clone();
        let rows = self.written;
        for s in SIGNALS {
            let ds = f.dataset(s.path)?;
            ds.resize(rows)?;
            self.datasets.push(ds);
        }
        self.n_states = info.state_count;
        if self.n_states > 0 {
            let ds = f.dataset("controller/states")?;
            ds.resize((rows, self.n_states))?;
            self.states = Some(ds);
        }
        for (name, _, _) in &info.law_signals {
            let ds = f.dataset(&format!("controller/{name}"))?;
            ds.resize(rows)?;
            self.law_sets.push(ds);
            self.law_bufs.push(Vec::with_capacity(CHUNK));
        }
        for (path, _, _) in &info.model_signals {
            let ds = f.dataset(path)?;
            ds.resize(rows)?;
            self.law_sets.push(ds);
            self.law_bufs.push(Vec::with_capacity(CHUNK));
        }
        let sets = self
            .datasets
            .iter()
            .chain(&self.law_sets)
            .chain(&self.states);
        self.hashes = sets
            .map(|ds| {
                let name = ds.name();
                self.resumed_hashes
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, h)| *h)
                    .ok_or_else(|| hdf5::Error::from(format!("{name} has no hash of its rows")))
            })
            .collect::<hdf5::Result<_>>()?;
        Ok(())
    }

    // The hash of every time series' rows so far, which a checkpoint records.
    fn rows_hash(&self) -> u64 {
        let sets = self
            .datasets
            .iter()
            .chain(&self.law_sets)
            .chain(&self.states);
        super::salvage::combine(
            sets.map(|ds| ds.name())
                .zip(self.hashes.iter().copied())
                .collect(),
        )
    }

    // Every saved row goes to the file, then the checkpoint replaces the last one, so that
    // the rows and the checkpoint on disk always agree.
    fn write_checkpoint(&mut self, c: &Checkpoint) -> hdf5::Result<()> {
        self.flush()?;
        let f = self.file().clone();
        if f.link_exists("checkpoint") {
            f.unlink("checkpoint")?;
        }
        let g = f.create_group("checkpoint")?;
        for (name, v) in &c.values {
            g.new_dataset::<f64>()
                .shape(v.len())
                .create(name.as_str())?
                .write_raw(v)?;
        }
        int_attr(&g, "step", c.step)?;
        int_attr(&g, "rows", self.written as u64)?;
        f.flush()
            .map_err(|e| hdf5::Error::from(format!("flushing the file: {}", hdf5_reason(&e))))
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, e: hdf5::Error) -> ObserverError {
        ObserverError(format!(
            "writing {}: {}",
            self.path.display(),
            hdf5_reason(&e)
        ))
    }

    fn file(&self) -> &hdf5::File {
        self.file
            .as_ref()
            .expect("the file is open until observe_final")
    }

    fn init(&mut self, info: &RunInfo) -> hdf5::Result<()> {
        let f = self.file().clone();
        str_attr(&f, "software", "slewlab")?;
        str_attr(&f, "version", env!("CARGO_PKG_VERSION"))?;
        str_attr(&f, "scenario", &self.scenario_text)?;
        str_attr(&f, "run_options", &self.run_options)?;
        str_attr(&f, "status", "running")?;
        str_attr(&f, "law", &info.law)?;
        str_attr(&f, "equation", info.equation)?;
        str_attr(&f, "integrator", &info.scheme)?;
        if let Some(stages) = info.stage_solve {
            str_attr(&f, "stage_solve", stages.word())?;
        }
        str_attr(&f, "ablation", &info.ablation.describe())?;
        str_attr(&f, "certificate", &info.certificate.to_string())?;
        let certified = match info.certificate.verdict {
            crate::control::Verdict::Holds => "yes",
            crate::control::Verdict::Fails => "no",
            crate::control::Verdict::NotCertified => "not certified by the theory",
        };
        str_attr(&f, "certified", certified)?;
        int_attr(&f, "elements", info.elements as u64)?;
        int_attr(&f, "dofs", info.dofs as u64)?;
        num_attr(&f, "dt", info.dt)?;
        int_attr(&f, "save_every", self.every)?;
        let mut groups: Vec<&str> = SIGNALS
            .iter()
            .filter_map(|s| s.path.rsplit_once('/').map(|(g, _)| g))
            .collect();
        groups.dedup();
        for g in groups.iter().chain(["mesh"].iter()) {
            if f.group(g).is_err() {
                f.create_group(g)?;
            }
        }
        let x = f
            .new_dataset::<f64>()
            .shape(info.node_x.len())
            .create("mesh/x")?;
        x.write(&info.node_x)?;
        str_attr(&x, "units", "m")?;
        str_attr(
            &x,
            "description",
            "node positions, measured from the hub centre O",
        )?;
        for s in SIGNALS {
            let ds = f
                .new_dataset::<f64>()
                .chunk(CHUNK)
                .shape(0..)
                .create(s.path)?;
            str_attr(&ds, "units", s.units)?;
            str_attr(&ds, "description", s.description)?;
            self.datasets.push(ds);
        }
        self.n_states = info.state_count;
        if self.n_states > 0 {
            let g = f.create_group("controller")?;
            let ds = g
                .new_dataset::<f64>()
                .chunk((CHUNK, self.n_states))
                .shape((0.., self.n_states))
                .create("states")?;
            str_attr(&ds, "units", "law-specific")?;
            str_attr(&ds, "description", "the law's states, one row per record")?;
            self.states = Some(ds);
        }
        for (name, units, description) in &info.law_signals {
            let g = match f.group("controller") {
                Ok(g) => g,
                Err(_) => f.create_group("controller")?,
            };
            let ds = g
                .new_dataset::<f64>()
                .chunk(CHUNK)
                .shape(0..)
                .create(*name)?;
            str_attr(&ds, "units", units)?;
            str_attr(&ds, "description", description)?;
            self.law_sets.push(ds);
            self.law_bufs.push(Vec::with_capacity(CHUNK));
        }
        // The model's signals go with the law's through the same buffers, after them.
        for (path, units, description) in &info.model_signals {
            let (group, name) = path.rsplit_once('/').unwrap_or(("", path));
            let g = match f.group(group) {
                Ok(g) => g,
                Err(_) => f.create_group(group)?,
            };
            let ds = g
                .new_dataset::<f64>()
                .chunk(CHUNK)
                .shape(0..)
                .create(name)?;
            str_attr(&ds, "units", units)?;
            str_attr(&ds, "description", description)?;
            self.law_sets.push(ds);
            self.law_bufs.push(Vec::with_capacity(CHUNK));
        }
        let series = self.datasets.len() + self.law_sets.len() + usize::from(self.states.is_some());
        self.hashes = vec![RowHash::default(); series];
        if let Some(every) = self.shapes_every {
            let (sets, attrs) = super::shapes::ShapeSets::create(&f, info, every)?;
            for (ds, units, description) in attrs {
                str_attr(&ds, "units", units)?;
                str_attr(&ds, "description", description)?;
            }
            self.shapes = Some(sets);
        }
        let g = f.group("lyapunov")?;
        str_attr(&g, "kind", info.lyapunov_kind)?;
        num_attr(&g, "a", info.weights.0)?;
        num_attr(&g, "b", info.weights.1)?;
        if let Some(bw) = &info.beam_weights {
            // `b` is then beam 1's.
            fresh(&g, "b_beams")?;
            g.new_attr::<f64>()
                .shape(bw.len())
                .create("b_beams")?
                .write(bw)?;
        }
        Ok(())
    }

    fn push(&mut self, s: &Snapshot) -> hdf5::Result<()> {
        for (b, sig) in self.buffers.iter_mut().zip(SIGNALS) {
            b.push((sig.get)(s));
        }
        self.state_buf.extend_from_slice(s.xi);
        for (b, v) in self
            .law_bufs
            .iter_mut()
            .zip(s.law_signals.iter().chain(s.model_signals))
        {
            b.push(*v);
        }
        if self.buffers[0].len() >= CHUNK {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> hdf5::Result<()> {
        let n = self.buffers[0].len();
        if n == 0 {
            return Ok(());
        }
        let (a, b) = (self.written, self.written + n);
        // A library error names the dataset it met.
        let named = |ds: &hdf5::Dataset, e: hdf5::Error| {
            hdf5::Error::from(format!("dataset {}: {}", ds.name(), hdf5_reason(&e)))
        };
        let mut hashes = self.hashes.iter_mut();
        for (ds, buf) in self
            .datasets
            .iter()
            .zip(self.buffers.iter_mut())
            .chain(self.law_sets.iter().zip(self.law_bufs.iter_mut()))
        {
            ds.resize(b)
                .and_then(|_| ds.write_slice(&buf[..], a..b))
                .map_err(|e| named(ds, e))?;
            hashes.next().expect("a hash a series").push(buf);
            buf.clear();
        }
        if let Some(ds) = &self.states {
            let arr = ndarray_view(&self.state_buf, n, self.n_states);
            ds.resize((b, self.n_states))
                .and_then(|_| ds.write_slice(arr, (a..b, 0..self.n_states)))
                .map_err(|e| named(ds, e))?;
            hashes
                .next()
                .expect("a hash a series")
                .push(&self.state_buf);
            self.state_buf.clear();
        }
        self.written = b;
        Ok(())
    }

    fn finish(&mut self, s: &RunSummary) -> hdf5::Result<()> {
        self.flush()?;
        if let Some(sh) = &mut self.shapes {
            sh.flush()?;
        }
        let f = self.file().clone();
        let g = f.group("lyapunov")?;
        num_attr(&g, "max_increase", s.max_increase)?;
        int_attr(&g, "violations", s.violations)?;
        num_attr(&g, "tolerance", s.tolerance)?;
        num_attr(&g, "max_identity_residual", s.max_identity_residual)?;
        num_attr(&g, "M0", s.m0)?;
        if s.sampled {
            num_attr(&g, "first_rise_time", s.first_rise_time.unwrap_or(f64::NAN))?;
            num_attr(&g, "sum_of_rises", s.sum_of_rises)?;
            num_attr(&g, "M_end_over_M0", s.m_end / s.m0)?;
        }
        int_attr(&f, "steps", s.steps)?;
        num_attr(&f, "wall_seconds", s.wall_seconds)?;
        int_attr(&f, "factorizations", s.factorizations as u64)?;
        if let crate::sim::Status::Diverged { reason, .. } = &s.status {
            str_attr(&f, "status_reason", reason)?;
        }
        if let crate::sim::Status::LyapunovViolation(v) = &s.status {
            str_attr(&f, "status_reason", &v.to_string())?;
        }
        if let crate::sim::Status::Interrupted { step, time } = &s.status {
            str_attr(
                &f,
                "status_reason",
                &format!("interrupted by a signal after step {step}, t = {time} s"),
            )?;
        }
        if self.rows_lost > 0 {
            int_attr(&f, "rows_lost", self.rows_lost)?;
        }
        let word = match s.status.word() {
            "complete" if self.rows_lost > 0 => "rebuilt",
            w => w,
        };
        set_str_attr(&f, "status", word)?;
        if let Some(finish) = self.finisher.take() {
            if s.status == crate::sim::Status::Complete {
                finish(&f)?;
            }
        }
        f.flush()?;
        Ok(())
    }
}

/// Whether a failed write ran out of room (a full disk, a quota or a file-size limit).
fn out_of_room(reason: &str) -> bool {
    ["No space left", "File too large", "Disk quota exceeded"]
        .iter()
        .any(|w| reason.contains(w))
}

fn ndarray_view(v: &[f64], rows: usize, cols: usize) -> ndarray::ArrayView2<'_, f64> {
    ndarray::ArrayView2::from_shape((rows, cols), v).expect("row-major buffer of rows x cols")
}

/// Refuses an existing `path` unless `force`, then creates `path.partial`, where a file is
/// written until it is complete and renamed.
pub(crate) fn create_partial(
    path: &Path,
    force: bool,
) -> Result<(PathBuf, hdf5::File), OutputError> {
    if path.exists() && !force {
        return Err(OutputError::Exists(path.to_path_buf()));
    }
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let file = hdf5::File::create(&partial).map_err(|e| OutputError::Create {
        path: path.to_path_buf(),
        reason: hdf5_reason(&e),
    })?;
    Ok((partial, file))
}

pub(crate) fn hdf5_reason(e: &hdf5::Error) -> String {
    // HDF5's error stack is long; its first line says what happened, up to a time stamp
    // that ends the line. A failed system call names its cause further on, as
    // `error message = '...'` (for example "No space left on device"): keep that.
    let full = e.to_string();
    let first = full.lines().next().unwrap_or("unknown HDF5 error");
    let first = first.split(": time = ").next().unwrap_or(first);
    let os = full
        .split("error message = '")
        .nth(1)
        .and_then(|rest| rest.split('\'').next());
    match os {
        Some(why) if !first.contains(why) => format!("{first}: {why}"),
        _ => first.to_string(),
    }
}

// The `checkpoint` group of a run file.
fn checkpoint_of(file: &hdf5::File) -> hdf5::Result<Checkpoint> {
    let g = file.group("checkpoint")?;
    let step: u64 = g.attr("step")?.read_scalar()?;
    let mut values = Vec::new();
    for name in g.member_names()? {
        values.push((name.clone(), g.dataset(&name)?.read_raw::<f64>()?));
    }
    Ok(Checkpoint { step, values })
}

impl Hdf5Writer {
    // The shape of a step on `--save-shapes`' interval.
    fn push_shape(&mut self, snap: &Snapshot) -> Result<(), ObserverError> {
        let r = match &mut self.shapes {
            Some(sh) => sh.push(snap),
            None => Ok(()),
        };
        r.map_err(|e| self.err(e))
    }
}

impl Observer for Hdf5Writer {
    fn observe_init(&mut self, info: &RunInfo, snap: &Snapshot) -> Result<(), ObserverError> {
        if self.resumed {
            // The header and the rows up to the checkpoint are already there.
            return self.init_resumed(info).map_err(|e| self.err(e));
        }
        self.init(info).map_err(|e| self.err(e))?;
        self.push_shape(snap)?;
        self.push(snap).map_err(|e| self.err(e))
    }

    fn observe_checkpoint(&mut self, c: &Checkpoint) -> Result<(), ObserverError> {
        self.write_checkpoint(c).map_err(|e| self.err(e))?;
        // The crash-safe copy, after the HDF5 file is flushed (`write_checkpoint`).
        let side = super::sidecar::Sidecar {
            step: c.step,
            rows: self.written as u64,
            save_every: self.every,
            rows_hash: Some(self.rows_hash()),
            scenario: self.scenario_text.clone(),
            run_options: self.run_options.clone(),
            values: c.values.clone(),
        };
        side.write(&self.path).map_err(|e| {
            ObserverError(format!(
                "writing checkpoint {}: {e}; the previous checkpoint is intact",
                super::sidecar::path_for(&self.path).display()
            ))
        })
    }

    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError> {
        self.push_shape(snap)?;
        if snap.step.is_multiple_of(self.every) {
            self.push(snap).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    fn observe_final(&mut self, summary: &RunSummary) -> Result<(), ObserverError> {
        self.finish(summary).map_err(|e| self.err(e))?;
        // Close before the rename so that the final name only ever holds a closed file.
        drop(self.file.take());
        std::fs::rename(&self.partial, &self.path).map_err(|e| {
            ObserverError(format!(
                "renaming {} to {}: {e}",
                self.partial.display(),
                self.path.display()
            ))
        })?;
        // A complete file needs no checkpoint; an interrupted or failed one keeps it.
        if summary.status == crate::sim::Status::Complete {
            super::sidecar::Sidecar::remove(&self.path);
        }
        Ok(())
    }
}
