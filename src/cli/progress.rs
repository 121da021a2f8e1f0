//! Progress bars (indicatif) for runs, studies and `figures`, as observers of the loop.
//!
//! A bar counts time steps, summed over every run it covers, and stays hidden for the first
//! second, so short runs print nothing extra. It is drawn on stderr, and only when both
//! stdout and stderr are terminals and `--quiet` is off, so piped or logged output stays
//! clean. Observers tick it in batches, so its cost per step is an increment.

use crate::sim::{Observer, ObserverError, RunInfo, RunSummary, Snapshot};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a job runs before its bar appears.
const DELAY: Duration = Duration::from_secs(1);
/// Steps between updates of the shared bar.
const BATCH: u64 = 256;

/// A progress bar over a number of time steps, shared by the runs that make them.
#[derive(Clone)]
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    enabled: bool,
    shown: Arc<AtomicBool>,
}

impl Progress {
    /// A bar over `total_steps`, labelled `label`; off when `quiet` or not on a terminal.
    pub fn new(total_steps: u64, label: &str, quiet: bool) -> Self {
        Self::counting(total_steps, label, "steps", quiet)
    }

    /// A bar over `total` of `units` (steps, samples, variants).
    pub fn counting(total: u64, label: &str, units: &str, quiet: bool) -> Self {
        let enabled = !quiet && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        let style = ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{percent:>3}}%  {{human_pos}}/{{human_len}} {units}  eta {{eta}}"
        ))
        .expect("a valid template")
        .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(label.to_string());
        Self {
            bar,
            start: Instant::now(),
            enabled,
            shown: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A bar that never draws (library calls, tests).
    pub fn hidden() -> Self {
        Self::new(0, "", true)
    }

    /// An observer that advances this bar as its run steps.
    pub fn ticker(&self) -> Ticker {
        Ticker {
            progress: self.clone(),
            pending: 0,
        }
    }

    fn advance(&self, steps: u64) {
        if !self.enabled {
            return;
        }
        self.bar.inc(steps);
        if !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() > DELAY
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Starts the bar over at 0 of `total`, labelled `label` (the stages of one job).
    pub fn restart(&self, total: u64, label: &str) {
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_message(label.to_string());
    }

    /// Advances the bar by `n` (callable from any thread).
    pub fn inc(&self, n: u64) {
        self.advance(n);
    }

    /// Moves the bar to `pos`.
    pub fn set_position(&self, pos: u64) {
        let now = self.bar.position();
        if pos > now {
            self.advance(pos - now);
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        if self.enabled {
            self.bar.finish_and_clear();
        }
    }
}

/// Advances a [`Progress`] from inside one run.
pub struct Ticker {
    progress: Progress,
    pending: u64,
}

impl Observer for Ticker {
    fn observe_init(&mut self, _info: &RunInfo, _snap: &Snapshot) -> Result<(), ObserverError> {
        Ok(())
    }
    fn observe_step(&mut self, _snap: &Snapshot) -> Result<(), ObserverError> {
        self.pending += 1;
        if self.pending == BATCH {
            self.progress.advance(BATCH);
            self.pending = 0;
        }
        Ok(())
    }
    fn observe_final(&mut self, _summary: &RunSummary) -> Result<(), ObserverError> {
        self.progress.advance(self.pending);
        self.pending = 0;
        Ok(())
    }
}
