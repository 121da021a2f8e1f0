//! `[uncertainty]`: distributions over plant and law keys, for Monte Carlo robustness
//! studies (`slewlab study montecarlo`, issue 20).
//!
//! ```toml
//! [uncertainty]
//! EI = { dist = "normal", mean = 0.045, std = 0.0045 }
//! eta = { dist = "uniform", low = 0.0045, high = 0.0055 }
//! Ir = { dist = "lognormal", median = 0.5, sigma = 0.05 }
//! ```
//!
//! Each name is a key of `[plant]` or of `[law]` (dotted for a law table, e.g.
//! `filter.D`), or `"beam.K.KEY"` for beam K's key in `[[beam]]` (issue 28), with a number
//! there; a run of the scenario itself ignores the table.
//! Sample `i` draws from its own ChaCha20 stream, `(seed, stream = i)`, so its values
//! depend on the seed and its index alone, never on which machine or shard draws it.

use super::spec::DistSpec;
use super::validator::Validator;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// A distribution of one uncertain key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    Normal {
        mean: f64,
        std: f64,
    },
    Uniform {
        low: f64,
        high: f64,
    },
    /// `median exp(sigma z)`, z standard normal.
    LogNormal {
        median: f64,
        sigma: f64,
    },
}

impl Distribution {
    /// The value for a standard normal draw `z` and a uniform draw `u` in [0, 1).
    pub fn at(&self, z: f64, u: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, std } => mean + std * z,
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::LogNormal { median, sigma } => median * (sigma * z).exp(),
        }
    }

    pub fn describe(&self) -> String {
        let s = crate::short;
        match *self {
            Distribution::Normal { mean, std } => format!("normal({}, {})", s(mean), s(std)),
            Distribution::Uniform { low, high } => format!("uniform({}, {})", s(low), s(high)),
            Distribution::LogNormal { median, sigma } => {
                format!("lognormal(median {}, sigma {})", s(median), s(sigma))
            }
        }
    }
}

/// One uncertain key: where it lives and how it is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertain {
    /// `plant`, `law` or `beam` (an entry of `[[beam]]`).
    pub table: &'static str,
    /// The key in that table (dotted for a law table; `2.EI` for beam 2's in `beam`).
    pub key: String,
    pub dist: Distribution,
}

impl Uncertain {
    /// `plant.EI`, `law.filter.D`, `beam.2.EI`.
    pub fn path(&self) -> String {
        format!("{}.{}", self.table, self.key)
    }
}

/// The values of sample `index` under `seed`, one per key in order. Each key takes two
/// 64-bit words of the sample's stream: a Box-Muller normal and a uniform, both always
/// drawn, so that a key's distribution does not shift the others' draws.
pub fn draw(keys: &[Uncertain], seed: u64, index: u64) -> Vec<f64> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let unit = |w: u64| (w >> 11) as f64 / (1u64 << 53) as f64;
    keys.iter()
        .map(|k| {
            let (a, b) = (unit(rng.next_u64()), unit(rng.next_u64()));
            let z = (-2.0 * (1.0 - a).ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos();
            k.dist.at(z, a)
        })
        .collect()
}

/// The table's entries, validated: each name must be a number of `[plant]` or `[law]`
/// (not both), each distribution well formed.
pub(super) fn parse(
    specs: &std::collections::BTreeMap<String, DistSpec>,
    text: &str,
    v: &mut Validator,
) -> Vec<Uncertain> {
    let doc: toml::Value = toml::from_str(text).unwrap_or(toml::Value::Integer(0));
    let number_in = |table: &str, key: &str| {
        let mut node = doc.get(table);
        for part in key.split('.') {
            node = node.and_then(|n| match n.as_array() {
                // An entry of `[[beam]]`, 1-based.
                Some(list) => part
                    .parse::<usize>()
                    .ok()
                    .filter(|&k| k >= 1)
                    .and_then(|k| list.get(k - 1)),
                None => n.get(part),
            });
        }
        node.is_some_and(|n| n.is_float() || n.is_integer())
    };
    let mut out = Vec::new();
    for (name, d) in specs {
        let at = |p: &str| format!("uncertainty.{name}.{p}");
        // `"beam.2.EI"`: beam 2's EI in `[[beam]]`.
        // A count is not a number to draw: a beam's `elements` is refused below.
        let in_beam = name
            .strip_prefix("beam.")
            .filter(|k| number_in("beam", k) && !k.ends_with(".elements"));
        let table = match (number_in("plant", name), number_in("law", name)) {
            _ if in_beam.is_some() => "beam",
            (true, false) => "plant",
            (false, true) => "law",
            (true, true) => {
                v.push(
                    &format!("uncertainty.{name}"),
                    name.as_str(),
                    "names a number in both [plant] and [law]: ambiguous",
                );
                continue;
            }
            (false, false) => {
                let beams = doc
                    .get("beam")
                    .and_then(|b| b.as_array())
                    .map_or(0, Vec::len);
                v.push(
                    &format!("uncertainty.{name}"),
                    name.as_str(),
                    &format!(
                        "must name a number of [plant] or [law] (dotted for a law table), or of a [[beam]] entry as \"beam.K.KEY\" (K from 1 to the {beams} entries here)"
                    ),
                );
                continue;
            }
        };
        // Each distribution's two parameters, and its rule on them.
        type Make = fn(f64, f64) -> Result<Distribution, (&'static str, f64, String)>;
        let (params, make): ([&str; 2], Make) = match d.dist.as_str() {
            "normal" => (["mean", "std"], |mean, std| {
                if std >= 0.0 {
                    Ok(Distribution::Normal { mean, std })
                } else {
                    Err(("std", std, "must be >= 0".into()))
                }
            }),
            "uniform" => (["low", "high"], |low, high| {
                if low < high {
                    Ok(Distribution::Uniform { low, high })
                } else {
                    let rule = format!("must exceed low = {}", crate::short(low));
                    Err(("high", high, rule))
                }
            }),
            "lognormal" => (["median", "sigma"], |median, sigma| {
                if median <= 0.0 {
                    Err(("median", median, "must be > 0".into()))
                } else if sigma < 0.0 {
                    Err(("sigma", sigma, "must be >= 0".into()))
                } else {
                    Ok(Distribution::LogNormal { median, sigma })
                }
            }),
            other => {
                v.push(
                    &at("dist"),
                    format!("\"{other}\""),
                    "must be \"normal\", \"uniform\" or \"lognormal\"",
                );
                continue;
            }
        };
        let given = [
            ("mean", d.mean),
            ("std", d.std),
            ("low", d.low),
            ("high", d.high),
            ("median", d.median),
            ("sigma", d.sigma),
        ];
        let mut got = [None; 2];
        for (p, x) in given {
            match (params.iter().position(|q| *q == p), x) {
                (None, Some(x)) => {
                    let rule = format!("does not apply to dist = \"{}\"", d.dist);
                    v.push(&at(p), x, &rule);
                }
                (Some(k), Some(x)) if x.is_finite() => got[k] = Some(x),
                (Some(_), Some(x)) => v.push(&at(p), x, "must be finite"),
                (Some(_), None) => {
                    let rule = format!("is required by dist = \"{}\"", d.dist);
                    v.push(&at(p), "missing", &rule);
                }
                (None, None) => {}
            }
        }
        let dist = match got {
            [Some(a), Some(b)] => match make(a, b) {
                Ok(dist) => Some(dist),
                Err((p, x, rule)) => {
                    v.push(&at(p), x, &rule);
                    None
                }
            },
            _ => None,
        };
        if let Some(dist) = dist {
            out.push(Uncertain {
                table,
                key: in_beam.map_or_else(|| name.clone(), str::to_string),
                dist,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(dist: Distribution) -> Uncertain {
        Uncertain {
            table: "plant",
            key: "EI".into(),
            dist,
        }
    }

    #[test]
    fn a_sample_depends_on_the_seed_and_its_index_alone() {
        let keys = [
            key(Distribution::Normal {
                mean: 1.0,
                std: 0.1,
            }),
            key(Distribution::Uniform {
                low: 2.0,
                high: 3.0,
            }),
        ];
        assert_eq!(draw(&keys, 7, 41), draw(&keys, 7, 41));
        assert_ne!(draw(&keys, 7, 41), draw(&keys, 7, 42));
        assert_ne!(draw(&keys, 7, 41), draw(&keys, 8, 41));
    }

    #[test]
    fn the_draws_have_their_distributions_moments() {
        // 20,000 samples: the standard error of a mean is std / 141; bounds at 4 of those.
        let n = 20_000u64;
        let keys = [
            key(Distribution::Normal {
                mean: 1.0,
                std: 0.1,
            }),
            key(Distribution::Uniform {
                low: 2.0,
                high: 3.0,
            }),
            key(Distribution::LogNormal {
                median: 0.5,
                sigma: 0.2,
            }),
        ];
        let draws: Vec<Vec<f64>> = (0..n).map(|i| draw(&keys, 2026, i)).collect();
        let mean = |k: usize| draws.iter().map(|d| d[k]).sum::<f64>() / n as f64;
        let var = |k: usize| {
            let m = mean(k);
            draws.iter().map(|d| (d[k] - m).powi(2)).sum::<f64>() / (n - 1) as f64
        };
        let se = 1.0 / (n as f64).sqrt();
        assert!((mean(0) - 1.0).abs() < 4.0 * 0.1 * se, "{}", mean(0));
        assert!(
            (var(0).sqrt() - 0.1).abs() < 0.1 * 0.03,
            "{}",
            var(0).sqrt()
        );
        assert!((mean(1) - 2.5).abs() < 4.0 * 0.289 * se, "{}", mean(1));
        assert!(draws.iter().all(|d| (2.0..3.0).contains(&d[1])));
        // The median of the lognormal: half the draws below 0.5.
        let below = draws.iter().filter(|d| d[2] < 0.5).count() as f64 / n as f64;
        assert!((below - 0.5).abs() < 4.0 * 0.5 * se, "{below}");
    }
}
