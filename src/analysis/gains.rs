//! Gain sweeps: one law parameter (or a plant's: `plant.KEY`, `beam.K.KEY`, `hub.mass`) over
//! a list of values (`slewlab study gains`, whose driver runs the variants in parallel or in
//! shards). Each variant is the scenario file with the key replaced, parsed and validated
//! like any scenario, so a bad value gets the usual error with its key.

use super::decay::fitted_rate;
use super::AnalysisError;
use crate::control::Verdict;
use crate::scenario::{Overrides, Scenario};
use crate::sim::record::Recorder;

/// The scenario text with `table.key` (dotted for a key of a sub-table, e.g.
/// `law.filter.D`, or for an entry of a list, e.g. `law.b.2`) set to `v`; the key must be
/// there already. The error says what is
/// missing, for the caller to put before it the flag or table that named the key.
pub fn with_value(text: &str, table: &str, key: &str, v: f64) -> Result<String, String> {
    let mut doc: toml::Value =
        toml::from_str(text).map_err(|e| format!("the scenario is not valid TOML: {e}"))?;
    let mut node = doc
        .get_mut(table)
        .ok_or_else(|| format!("the scenario has no [{table}] table"))?;
    let parts: Vec<&str> = key.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        // `beam.2.EI`: an entry of the `[[beam]]` array, 1-based as in the file.
        if node.is_array() {
            let list = node.as_array_mut().expect("an array");
            let n = list.len();
            node = p
                .parse::<usize>()
                .ok()
                .filter(|&k| k >= 1)
                .and_then(|k| list.get_mut(k - 1))
                .ok_or_else(|| {
                    format!("the scenario's [[{table}]] has no entry {p} (it has {n})")
                })?;
            continue;
        }
        node = node
            .get_mut(*p)
            .ok_or_else(|| format!("the scenario has no [{table}.{p}] table"))?;
    }
    let last = parts[parts.len() - 1];
    if node.is_float() || node.is_integer() {
        return Err(format!(
            "`{}` is one number, not a list: sweep it as `{}`",
            parts[..parts.len() - 1].join("."),
            parts[..parts.len() - 1].join(".")
        ));
    }
    // `b.2`: an entry of a list of numbers (a weight per beam), 1-based.
    if let Some(list) = node.as_array_mut() {
        let n = list.len();
        let slot = last
            .parse::<usize>()
            .ok()
            .filter(|&k| k >= 1)
            .and_then(|k| list.get_mut(k - 1))
            .ok_or_else(|| format!("the scenario's list has no entry {last} (it has {n})"))?;
        *slot = toml::Value::Float(v);
        return toml::to_string(&doc).map_err(|e| e.to_string());
    }
    let t = node
        .as_table_mut()
        .ok_or_else(|| "not a key of a table".to_string())?;
    if !t.contains_key(last) {
        return Err(format!("the scenario's {table} has no key `{last}`"));
    }
    // A list (a weight per beam) is swept an entry at a time.
    if t.get(last).is_some_and(|x| x.is_array()) {
        return Err(format!(
            "`{last}` is a list here (one entry per beam): sweep an entry, `{last}.K`"
        ));
    }
    t.insert(last.to_string(), toml::Value::Float(v));
    toml::to_string(&doc).map_err(|e| e.to_string())
}

/// The number at a swept `key` ([`split_key`]) of a parsed scenario, entries of arrays
/// (`beam.2.EI`, `law.b.2`) 1-based; `None` where there is no number.
pub fn value_in(doc: &toml::Value, key: &str) -> Option<f64> {
    let (table, rest) = split_key(key);
    let mut node = doc.get(table)?;
    for part in rest.split('.') {
        node = match node.as_array() {
            Some(list) => list.get(part.parse::<usize>().ok()?.checked_sub(1)?)?,
            None => node.get(part)?,
        };
    }
    node.as_float()
        .or_else(|| node.as_integer().map(|i| i as f64))
}

/// The table a swept key belongs to and the key in it: `plant.EI`, `beam.2.EI` (a `[[beam]]`
/// entry, 1-based) and `hub.mass` name a key of the plant; any other key is the law's.
pub fn split_key(key: &str) -> (&str, &str) {
    match key.split_once('.') {
        Some((t @ ("plant" | "beam" | "hub"), rest)) => (t, rest),
        _ => ("law", key),
    }
}

/// A swept key with its table, `law.k` or `beam.2.EI`, as the sweep's output names it.
pub fn qualified(key: &str) -> String {
    let (table, rest) = split_key(key);
    format!("{table}.{rest}")
}

/// The scenario text with the swept `key` ([`split_key`]) set to `v`.
pub fn with_gain(text: &str, key: &str, v: f64) -> Result<String, AnalysisError> {
    let (table, rest) = split_key(key);
    with_value(text, table, rest, v)
        .map_err(|e| AnalysisError::Input(format!("`--key` = {key}: {e} to sweep")))
}

/// The variants of `base` with `[law].key` set to each of `values`, each parsed and
/// validated; `source` names the file in their errors.
pub fn variants(
    base: &Scenario,
    source: &str,
    key: &str,
    values: &[f64],
    ov: &Overrides,
) -> Result<Vec<Scenario>, AnalysisError> {
    values
        .iter()
        .map(|&v| {
            let text = with_gain(&base.text, key, v)?;
            Ok(Scenario::parse(
                &text,
                &format!("{source} with {} = {v}", qualified(key)),
                &base.name,
                ov,
            )?)
        })
        .collect()
}

/// One variant's outcome.
#[derive(Debug, Clone)]
pub struct GainRun {
    /// The stability condition and its verdict (`holds`, `FAILS`, `not certified`).
    pub certificate: String,
    pub final_theta: f64,
    pub peak_tau: f64,
    /// `M(t_end) / M(0)`.
    pub lyapunov_ratio: f64,
    /// `-d ln M / dt` over the second half of the run (1/s).
    pub decay_rate: f64,
}

/// Runs one variant of a sweep (`study gains` runs them in parallel, or in shards). A
/// variant whose stability condition fails still runs: the sweep reports its certificate.
pub fn run_variant(sc: &Scenario) -> Result<GainRun, AnalysisError> {
    let cert = sc.law.controller().certificate();
    let mut sim = sc.simulation()?;
    let mut rec = Recorder::every(10);
    let s = sim.run(&mut [&mut rec])?;
    let verdict = match cert.verdict {
        Verdict::Holds => "holds",
        Verdict::Fails => "FAILS",
        Verdict::NotCertified => "not certified",
    };
    Ok(GainRun {
        certificate: format!("{} {verdict}", cert.condition),
        final_theta: s.final_theta,
        peak_tau: s.peak_tau,
        lyapunov_ratio: s.m_end / s.m0,
        decay_rate: fitted_rate(&rec),
    })
}
