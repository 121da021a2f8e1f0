//! `slewlab bench`: the cost of a step against the mesh size.
//!
//! Each level is the scenario (default: the embedded fig4) at N elements for `--steps`
//! steps, with the Lyapunov monitor on and no output. `us_per_step` is the median over
//! `--blocks` equal blocks of those steps, timed by an observer: on a shared machine one
//! slow stretch then moves the figure no more than it moves one block, and the first block
//! (cold caches, first touch of the work vectors) does not count for more than the others.
//! `factor_ms` is the set-up: assembly, both factorizations and the consistent initial
//! solve. `peak_rss_mb` is the process's high-water mark (`VmHWM`) after the level; the
//! levels run in ascending N, so it is that level's peak. The scaling exponent is the
//! least-squares slope of `ln(us_per_step)` against `ln N`.

use crate::cli::{load, BenchArgs, CliError};
use crate::io::TableFile;
use crate::scenario::Overrides;
use crate::sim::{Observer, ObserverError, RunInfo, RunSummary, Snapshot};
use std::time::Instant;

/// Times every block of `every` steps of a run.
struct BlockTimer {
    every: u64,
    last: Instant,
    seconds: Vec<f64>,
}

impl Observer for BlockTimer {
    fn observe_init(&mut self, _: &RunInfo, _: &Snapshot) -> Result<(), ObserverError> {
        self.last = Instant::now();
        Ok(())
    }

    fn observe_step(&mut self, snap: &Snapshot) -> Result<(), ObserverError> {
        if snap.step.is_multiple_of(self.every) {
            let now = Instant::now();
            self.seconds.push((now - self.last).as_secs_f64());
            self.last = now;
        }
        Ok(())
    }

    fn observe_final(&mut self, _: &RunSummary) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// The median of `x` (the mean of the middle two for an even count); NaN when empty.
pub fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The process's peak resident set (MB), from `/proc/self/status`; NaN where unavailable.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Least-squares slope of `ln y` against `ln x`.
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let p: Vec<(f64, f64)> = x.iter().zip(y).map(|(a, b)| (a.ln(), b.ln())).collect();
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    sxy / sxx
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    let mut levels: Vec<i64> = a
        .elements
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<i64>()
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| {
                    CliError::Input(format!(
                        "`--elements` = {}: `{}` is not a positive integer",
                        a.elements,
                        v.trim()
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    levels.sort_unstable();
    levels.dedup();
    if a.blocks > a.steps {
        return Err(CliError::Input(format!(
            "`--blocks` = {}: must not exceed `--steps` = {}, since each block times at least one step",
            a.blocks, a.steps
        )));
    }
    let block = a.steps / a.blocks;
    // Refuse a clobber or an unwritable path before the work.
    let table = match &a.out {
        Some(p) => Some(TableFile::create(p, a.force)?),
        None => None,
    };
    let mut rows = Vec::new();
    if !a.json {
        println!(
            "{:>9} {:>9} {:>12} {:>11} {:>12} {:>16}",
            "elements", "dofs", "us/step", "factor ms", "peak RSS MB", "DOF-steps/s"
        );
    }
    for &n in &levels {
        let probe = load(a.scenario.as_deref(), &Overrides::default())?;
        let ov = Overrides {
            elements: Some(n),
            t_end: Some((block * a.blocks) as f64 * probe.config.dt),
            integrator: a.integrator.clone(),
            ..Default::default()
        };
        let sc = load(a.scenario.as_deref(), &ov)?;
        let t0 = Instant::now();
        let mut sim = sc.simulation()?;
        let factor_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut timer = BlockTimer {
            every: block,
            last: Instant::now(),
            seconds: Vec::with_capacity(a.blocks as usize),
        };
        sim.run(&mut [&mut timer])?;
        let us = median(&timer.seconds) * 1e6 / block as f64;
        let dofs = sim.plant().dofs();
        let rss = peak_rss_mb();
        if !a.json {
            println!(
                "{n:>9} {dofs:>9} {us:>12.3} {factor_ms:>11.3} {rss:>12.1} {:>16.3e}",
                dofs as f64 / us * 1e6
            );
        }
        rows.push((n, dofs, us, factor_ms, rss));
    }
    let x: Vec<f64> = rows.iter().map(|r| r.0 as f64).collect();
    let y: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let exponent = if rows.len() >= 2 {
        loglog_slope(&x, &y)
    } else {
        f64::NAN
    };
    if a.json {
        let j = serde_json::json!({
            "rows": rows.iter().map(|r| serde_json::json!({
                "elements": r.0, "dofs": r.1, "us_per_step": r.2, "factor_ms": r.3, "peak_rss_mb": r.4,
            })).collect::<Vec<_>>(),
            "scaling_exponent": exponent,
            "steps": block * a.blocks,
            "blocks": a.blocks,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&j).expect("JSON of numbers")
        );
    } else if exponent.is_nan() {
        println!("scaling exponent of the step time in N: needs two or more sizes");
    } else {
        println!("scaling exponent of the step time in N: {exponent:.3}");
    }
    if let Some(table) = table {
        type Row = (i64, usize, f64, f64, f64);
        let col = |f: &dyn Fn(&Row) -> f64| -> Vec<f64> { rows.iter().map(f).collect() };
        table.attr("/", "software", "slewlab")?;
        table.attr("/", "version", env!("CARGO_PKG_VERSION"))?;
        table.attr(
            "/",
            "bench",
            a.integrator
                .as_deref()
                .unwrap_or("the scenario's integrator"),
        )?;
        table.num("/", "steps", (block * a.blocks) as f64)?;
        table.num("/", "blocks", a.blocks as f64)?;
        table.num("/", "scaling_exponent", exponent)?;
        table.dataset(
            "bench/elements",
            &col(&|r| r.0 as f64),
            "1",
            "beam elements N",
        )?;
        table.dataset(
            "bench/dofs",
            &col(&|r| r.1 as f64),
            "1",
            "degrees of freedom",
        )?;
        table.dataset(
            "bench/us_per_step",
            &col(&|r| r.2),
            "us",
            "wall time per step, monitor on, no output: the median over the blocks",
        )?;
        table.dataset(
            "bench/factor_ms",
            &col(&|r| r.3),
            "ms",
            "set-up: assembly, both factorizations, initial solve",
        )?;
        table.dataset(
            "bench/peak_rss_mb",
            &col(&|r| r.4),
            "MB",
            "peak resident memory of the process so far",
        )?;
        let path = table.finish()?;
        if !a.json {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_empty_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        // One slow block does not move it.
        assert_eq!(median(&[1.0, 1.0, 50.0]), 1.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn loglog_slope_recovers_a_power() {
        let x = [1024.0, 4096.0, 16384.0];
        let y: Vec<f64> = x.iter().map(|n: &f64| 3.0 * n.powf(1.1)).collect();
        assert!((loglog_slope(&x, &y) - 1.1).abs() < 1e-12);
    }
}
