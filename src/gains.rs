//! `slewlab study gains`: one law parameter swept over a list of values, the variants run
//! in parallel (rayon). Each variant is the scenario file with `[law].KEY` replaced, parsed
//! and validated like any scenario, so a bad value gets the usual error with its key.

use crate::cli::{load, CliError, GainArgs};
use crate::control::Verdict;
use crate::decay::log_slope;
use crate::io::TableFile;
use crate::sim::record::Recorder;
use crate::scenario::{Overrides, Scenario};
use rayon::prelude::*;
use std::path::PathBuf;

/// The scenario text with `[law].key` (dotted for a law table, e.g. `filter.D`) set to `v`.
fn with_gain(text: &str, key: &str, v: f64) -> Result<String, CliError> {
    let mut doc: toml::Value = toml::from_str(text)
        .map_err(|e| CliError::Input(format!("the scenario is not valid TOML: {e}")))?;
    let mut node = doc
        .get_mut("law")
        .ok_or_else(|| CliError::Input("the scenario has no [law] table".into()))?;
    let parts: Vec<&str> = key.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        node = node.get_mut(*p).ok_or_else(|| {
            CliError::Input(format!(
                "`--key` = {key}: the scenario has no [law.{p}] table"
            ))
        })?;
    }
    let table = node
        .as_table_mut()
        .ok_or_else(|| CliError::Input(format!("`--key` = {key}: not a key of a table")))?;
    let last = parts[parts.len() - 1];
    if !table.contains_key(last) {
        return Err(CliError::Input(format!(
            "`--key` = {key}: the scenario's law has no key `{last}` to sweep"
        )));
    }
    table.insert(last.to_string(), toml::Value::Float(v));
    toml::to_string(&doc).map_err(|e| CliError::Input(e.to_string()))
}

pub fn run(a: &GainArgs) -> Result<(), CliError> {
    let values: Vec<f64> = a
        .values
        .split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                CliError::Input(format!(
                    "`--values` = {}: `{}` is not a number",
                    a.values,
                    v.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let ov = Overrides {
        elements: a.elements,
        t_end: a.t_end,
        ..Default::default()
    };
    let base = load(Some(&a.scenario), &ov)?;
    let source = a.scenario.display().to_string();
    let variants: Vec<Scenario> = values
        .iter()
        .map(|&v| {
            let text = with_gain(&base.text, &a.key, v)?;
            Ok(Scenario::parse(
                &text,
                &format!("{source} with law.{} = {v}", a.key),
                &base.name,
                &ov,
            )?)
        })
        .collect::<Result<_, CliError>>()?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("slewlab-study-gains-{}.h5", base.name)));
    let table = TableFile::create(&out, a.force)?;
    type Row = (String, f64, f64, f64, f64);
    let rows: Vec<Result<Row, CliError>> = variants
        .par_iter()
        .map(|sc| {
            let cert = sc.law.controller().certificate();
            let mut sim = sc.simulation()?;
            let mut rec = Recorder::every(10);
            let s = sim.run(&mut [&mut rec])?;
            let (t, m) = (rec.signal("time"), rec.signal("lyapunov/M"));
            let half = t.len() / 2;
            let verdict = match cert.verdict {
                Verdict::Holds => "holds",
                Verdict::Fails => "FAILS",
                Verdict::NotCertified => "not certified",
            };
            Ok((
                format!("{} {verdict}", cert.condition),
                s.final_theta,
                s.peak_tau,
                s.m_end / s.m0,
                -log_slope(&t[half..], &m[half..]),
            ))
        })
        .collect();
    println!(
        "gain sweep of law.{} in {} to t = {} s (variants run in parallel)",
        a.key, base.name, base.config.t_end
    );
    println!(
        "{:>12} {:>30} {:>16} {:>12} {:>12} {:>12}",
        a.key, "certificate", "final theta", "peak tau", "M(end)/M(0)", "decay rate"
    );
    let mut cols = vec![Vec::new(); 4];
    for (v, r) in values.iter().zip(rows) {
        let (cert, th, tau, ratio, rate) = r?;
        println!("{v:>12} {cert:>30} {th:>16.6e} {tau:>12.5e} {ratio:>12.4e} {rate:>12.5e}");
        for (c, x) in cols.iter_mut().zip([th, tau, ratio, rate]) {
            c.push(x);
        }
    }
    table.attr("/", "software", "slewlab")?;
    table.attr("/", "scenario", &base.text)?;
    table.attr("/", "key", &format!("law.{}", a.key))?;
    table.dataset("values", &values, "law units", "the swept values")?;
    table.dataset("final_theta", &cols[0], "rad", "theta at t_end")?;
    table.dataset("peak_tau", &cols[1], "N m", "max |tau|")?;
    table.dataset("lyapunov_ratio", &cols[2], "1", "M(t_end) / M(0)")?;
    table.dataset(
        "decay_rate",
        &cols[3],
        "1/s",
        "-slope of ln M over the second half",
    )?;
    let p = table.finish()?;
    println!("wrote {}", p.display());
    Ok(())
}
