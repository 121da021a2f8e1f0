//! `run --error-budget`: the companions of [`crate::analysis::budget`] on rayon's pool beside
//! the main run, an observer that records the main run and, at its end, compares, and the
//! table it prints. The observer goes ahead of the writer, which writes what it found into the
//! file before the file takes its final name.

use super::input::CliError;
use crate::analysis::budget::{self, Budget, Companion, Entry, Part, Runs, Trace, SIGNALS};
use crate::io::{BudgetGroup, BudgetTable};
use crate::scenario::{Overrides, Scenario};
use crate::sim::Status;
use crate::sim::{Checkpoint, Observer, ObserverError, RunInfo, RunSummary, Snapshot};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

/// Records the main run and, at its end, compares it with the companions.
pub(super) struct BudgetObserver {
    main: Trace,
    companions: Option<JoinHandle<(Vec<Companion>, Runs)>>,
    skipped: budget::Skipped,
    slot: Arc<Mutex<Option<BudgetTable>>>,
    result: Option<Budget>,
    /// Why the budget could not be made, once the run is complete.
    failure: Option<String>,
    started: Instant,
    main_seconds: f64,
}

impl BudgetObserver {
    /// Starts the companions of `sc` (parsed with `ov` from `source`).
    pub(super) fn start(sc: &Scenario, ov: &Overrides, source: &str) -> Result<Self, CliError> {
        let (cs, skipped) = budget::companions(sc, ov, source)?;
        let companions = std::thread::spawn(move || {
            let runs = budget::run_all(&cs);
            (cs, runs)
        });
        Ok(Self {
            main: Trace::new(),
            companions: Some(companions),
            skipped,
            slot: Arc::new(Mutex::new(None)),
            result: None,
            failure: None,
            started: Instant::now(),
            main_seconds: 0.0,
        })
    }

    /// What the writer writes at the run's end.
    pub(super) fn slot(&self) -> Arc<Mutex<Option<BudgetTable>>> {
        Arc::clone(&self.slot)
    }

    /// Prints the table (unless `quiet`); an error if the budget could not be made.
    pub(super) fn report(&self, quiet: bool) -> Result<(), CliError> {
        let Some(b) = &self.result else {
            let why = self
                .failure
                .as_deref()
                .unwrap_or("the run did not complete");
            return Err(CliError::Run(format!(
                "the error budget was not made: {why}; the run's file is complete without /error_budget"
            )));
        };
        if !quiet {
            print_budget(b, self.main_seconds);
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), String> {
        self.main_seconds = self.started.elapsed().as_secs_f64();
        let (cs, runs) = self
            .companions
            .take()
            .ok_or("the companions were already collected")?
            .join()
            .map_err(|_| "a companion of the error budget panicked".to_string())?;
        let b = budget::make(&cs, runs, &self.main, self.skipped.clone());
        let mut groups: Vec<BudgetGroup> = b.entries.iter().map(group).collect();
        if let Some(n) = b.numerical() {
            groups.push(BudgetGroup {
                part: "numerical",
                companion: "numerical_time + numerical_space".into(),
                seconds: 0.0,
                values: values(n),
                observed_order: None,
                warning: None,
            });
        }
        let skipped = b.skipped.iter().map(|(p, why)| (p.name(), why.clone()));
        *self
            .slot
            .lock()
            .map_err(|_| "the budget's slot is poisoned")? = Some(BudgetTable {
            groups,
            skipped: skipped.collect(),
        });
        self.result = Some(b);
        Ok(())
    }
}

fn values(v: [f64; 4]) -> Vec<(&'static str, f64, &'static str)> {
    SIGNALS
        .iter()
        .zip(v)
        .map(|((n, _, u), x)| (*n, x, *u))
        .collect()
}

fn group(e: &Entry) -> BudgetGroup {
    BudgetGroup {
        part: e.part.name(),
        companion: e.what.clone(),
        seconds: e.seconds,
        values: values(e.max_abs),
        observed_order: e.observed_order,
        warning: e.warning.clone(),
    }
}

impl Observer for BudgetObserver {
    fn observe_init(&mut self, info: &RunInfo, snap: &Snapshot) -> Result<(), ObserverError> {
        self.started = Instant::now();
        self.main.observe_init(info, snap)
    }

    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError> {
        self.main.observe_step(snap)
    }

    fn observe_final(&mut self, summary: &RunSummary) -> Result<(), ObserverError> {
        // An interrupted or failed run has no budget; its companions are left to the exit.
        // A budget that cannot be made does not fail the run: the writer, next, still
        // completes the file, and `report` says why.
        if summary.status == Status::Complete {
            if let Err(e) = self.finish() {
                self.failure = Some(e);
            }
        }
        Ok(())
    }

    fn observe_checkpoint(&mut self, _c: &Checkpoint) -> Result<(), ObserverError> {
        Ok(())
    }
}

// The budget's table, with each companion's cost against the main run's.
fn print_budget(b: &Budget, main_seconds: f64) {
    println!(
        "  error budget       the largest estimated error over the run, compared at every step:"
    );
    print!("    {:<18}", "part");
    for (n, _, u) in SIGNALS {
        print!(" {:>12}", format!("{n} ({u})"));
    }
    println!("  companion (wall s; main run {main_seconds:.2} s)");
    let row = |label: &str, values: [f64; 4], what: String| {
        print!("    {label:<18}");
        for v in values {
            print!(" {v:>12.3e}");
        }
        println!("  {what}");
    };
    for e in &b.entries {
        let order = e
            .observed_order
            .map_or(String::new(), |p| format!(", observed order {p:.2}"));
        row(
            e.part.label(),
            e.max_abs,
            format!("{}{order} ({:.2} s)", e.what, e.seconds),
        );
        if let Some(w) = &e.warning {
            println!("    WARNING            {w}");
        }
        if let (Part::Space, Some(n)) = (e.part, b.numerical()) {
            row("numerical (sum)", n, "time + space".into());
        }
    }
    for (p, why) in &b.skipped {
        println!("    {:<18} (none: {why})", p.label());
    }
}
