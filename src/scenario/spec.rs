//! The scenario file as it is written: the serde structs of its tables, parsed with
//! unknown keys refused, and the rules each numeric key must meet.

use super::validator::Problem;
use serde::Deserialize;

/// Largest mesh accepted: beyond it memory, not accuracy, is what a run would measure.
pub const MAX_ELEMENTS: usize = 1 << 22;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct PlantSpec {
    #[serde(rename = "Ir")]
    pub(super) ir: f64,
    // The beam's keys: required without `[[beam]]`, refused with it.
    pub(super) l0: Option<f64>,
    pub(super) l: Option<f64>,
    #[serde(rename = "EI")]
    pub(super) ei: Option<f64>,
    #[serde(rename = "rhoA")]
    pub(super) rho_a: Option<f64>,
    pub(super) eta: Option<f64>,
    #[serde(default)]
    pub(super) rayleigh_alpha: f64,
    #[serde(default)]
    pub(super) rayleigh_beta: f64,
    #[serde(default)]
    pub(super) tip_mass: f64,
    #[serde(default)]
    pub(super) tip_inertia: f64,
    #[serde(default)]
    pub(super) tip_offset: f64,
    /// `"linear"` (the default), `"nonlinear"` or `"linear_softening"`.
    pub(super) model: Option<String>,
    #[serde(rename = "EA")]
    pub(super) ea: Option<f64>,
    pub(super) eta_axial: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct MeshSpec {
    pub(super) elements: i64,
    #[serde(default = "one")]
    pub(super) grading: f64,
}

pub(super) fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct TimeSpec {
    pub(super) dt: f64,
    pub(super) t_end: f64,
    #[serde(default = "default_integrator")]
    pub(super) integrator: String,
    pub(super) hht_alpha: Option<f64>,
}

pub(super) fn default_integrator() -> String {
    "newmark".into()
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct InitialSpec {
    pub(super) theta: f64,
    pub(super) theta_dot: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct LawSpec {
    pub(super) kind: String,
    pub(super) a: Option<f64>,
    /// One weight, or one per beam (`constant_gain` only).
    pub(super) b: Option<OneOrMany>,
    pub(super) c: Option<f64>,
    pub(super) k: Option<f64>,
    pub(super) k1: Option<f64>,
    #[serde(rename = "T")]
    pub(super) t: Option<f64>,
    #[serde(rename = "Lo")]
    pub(super) lo: Option<f64>,
    pub(super) z0: Option<f64>,
    pub(super) zeta: Option<f64>,
    pub(super) omega: Option<f64>,
    pub(super) r: Option<f64>,
    pub(super) c2: Option<f64>,
    pub(super) settle_rate: Option<f64>,
    pub(super) settle_time: Option<f64>,
    pub(super) torque: Option<f64>,
    #[serde(rename = "Omega_s")]
    pub(super) omega_s: Option<f64>,
    #[serde(rename = "T_s")]
    pub(super) t_s: Option<f64>,
    /// The prescribed hub motion's profile: `"spinup"`.
    pub(super) profile: Option<String>,
    pub(super) table: Option<Vec<[f64; 2]>>,
    pub(super) filter: Option<FilterSpec>,
    pub(super) observer: Option<ObserverSpec>,
    pub(super) prefilter: Option<PrefilterSpec>,
}

/// `[law.filter]`: a PR filter as matrices (`A`, `B`, `C`, `D`, `position_only`) or the
/// Eq. 72 preset (`k1`, `T`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct FilterSpec {
    #[serde(rename = "A")]
    pub(super) a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    pub(super) b: Option<Vec<f64>>,
    #[serde(rename = "C")]
    pub(super) c: Option<Vec<f64>>,
    #[serde(rename = "D")]
    pub(super) d: Option<f64>,
    pub(super) position_only: Option<bool>,
    pub(super) k1: Option<f64>,
    #[serde(rename = "T")]
    pub(super) t: Option<f64>,
}

/// `[law.observer]`: a Luenberger observer (`D`, `E`, `G`, `L1`, `L2`, `z0`) or the
/// minimal-order preset (`Lo`, `z0`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct ObserverSpec {
    #[serde(rename = "D")]
    pub(super) d: Option<Vec<Vec<f64>>>,
    #[serde(rename = "E")]
    pub(super) e: Option<Vec<f64>>,
    #[serde(rename = "G")]
    pub(super) g: Option<Vec<f64>>,
    #[serde(rename = "L1")]
    pub(super) l1: Option<Vec<Vec<f64>>>,
    #[serde(rename = "L2")]
    pub(super) l2: Option<Vec<f64>>,
    pub(super) z0: Option<OneOrMany>,
    #[serde(rename = "Lo")]
    pub(super) lo: Option<f64>,
}

/// `[law.prefilter]`: a stable prefilter (`A`, `B`, `C`, `D`, `r`, optional `x0`) or the
/// second-order preset (`zeta`, `omega`, `r`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct PrefilterSpec {
    #[serde(rename = "A")]
    pub(super) a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    pub(super) b: Option<Vec<f64>>,
    #[serde(rename = "C")]
    pub(super) c: Option<Vec<f64>>,
    #[serde(rename = "D")]
    pub(super) d: Option<f64>,
    pub(super) r: Option<f64>,
    pub(super) x0: Option<Vec<f64>>,
    pub(super) zeta: Option<f64>,
    pub(super) omega: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub(super) enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

impl OneOrMany {
    /// The number, or a list's first entry (NaN for an empty list, which breaks every rule).
    pub(super) fn first(&self) -> f64 {
        match self {
            OneOrMany::One(x) => *x,
            OneOrMany::Many(v) => v.first().copied().unwrap_or(f64::NAN),
        }
    }
}

impl LawSpec {
    // Every numeric key, by its name in the file.
    pub(super) fn numbers(&self) -> [(&'static str, Option<f64>); 17] {
        [
            ("a", self.a),
            // A list's first entry: its rule holds for every entry (`law::weights`).
            ("b", self.b.as_ref().map(OneOrMany::first)),
            ("c", self.c),
            ("k", self.k),
            ("k1", self.k1),
            ("T", self.t),
            ("Lo", self.lo),
            ("z0", self.z0),
            ("zeta", self.zeta),
            ("omega", self.omega),
            ("r", self.r),
            ("c2", self.c2),
            ("settle_rate", self.settle_rate),
            ("settle_time", self.settle_time),
            ("torque", self.torque),
            ("Omega_s", self.omega_s),
            ("T_s", self.t_s),
        ]
    }
}

/// `[numerics]`: the ablations of issue 4.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct NumericsSpec {
    pub(super) root_forces: Option<String>,
    pub(super) algebraic_loop: Option<String>,
    pub(super) stage_solve: Option<String>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct ForceSpec {
    pub(super) f: f64,
    pub(super) x_f: f64,
    /// The beam it acts on, 1-based (default 1).
    pub(super) beam: Option<i64>,
}

/// One `[[beam]]` entry: a beam's keys of `[plant]`, its root angle and its mesh.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct BeamSpec {
    #[serde(default)]
    pub(super) root_angle: f64,
    pub(super) l0: f64,
    pub(super) l: f64,
    #[serde(rename = "EI")]
    pub(super) ei: f64,
    #[serde(rename = "rhoA")]
    pub(super) rho_a: f64,
    pub(super) eta: f64,
    #[serde(default)]
    pub(super) rayleigh_alpha: f64,
    #[serde(default)]
    pub(super) rayleigh_beta: f64,
    #[serde(default)]
    pub(super) tip_mass: f64,
    #[serde(default)]
    pub(super) tip_inertia: f64,
    #[serde(default)]
    pub(super) tip_offset: f64,
    #[serde(rename = "EA")]
    pub(super) ea: Option<f64>,
    pub(super) eta_axial: Option<f64>,
    pub(super) elements: i64,
    #[serde(default = "one")]
    pub(super) grading: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioSpec {
    pub(super) name: Option<String>,
    pub(super) plant: PlantSpec,
    pub(super) mesh: Option<MeshSpec>,
    /// `[[beam]]`: the beams of a hub carrying several (issue 28).
    pub(super) beam: Option<Vec<BeamSpec>>,
    pub(super) time: TimeSpec,
    pub(super) initial: InitialSpec,
    pub(super) law: LawSpec,
    pub(super) force: Option<ForceSpec>,
    pub(super) numerics: Option<NumericsSpec>,
    pub(super) implementation: Option<ImplementationSpec>,
    pub(super) uncertainty: Option<std::collections::BTreeMap<String, DistSpec>>,
    /// `[hub]`: a hub that floats free (issue 28).
    pub(super) hub: Option<HubSpec>,
}

/// `[hub]`: `free = true` lets the hub translate in the plane; `mass` is then its mass (kg),
/// with its centre of mass at its centre, about which `plant.Ir` is taken.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct HubSpec {
    #[serde(default)]
    pub(super) free: bool,
    pub(super) mass: Option<f64>,
}

/// One entry of `[uncertainty]` (issue 20): `dist` and the parameters it takes.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct DistSpec {
    pub(super) dist: String,
    pub(super) mean: Option<f64>,
    pub(super) std: Option<f64>,
    pub(super) low: Option<f64>,
    pub(super) high: Option<f64>,
    pub(super) median: Option<f64>,
    pub(super) sigma: Option<f64>,
}

/// `[implementation]`: the law on a digital controller (issue 18).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct ImplementationSpec {
    pub(super) sample_period: f64,
    pub(super) delay: Option<f64>,
    pub(super) torque_limit: Option<f64>,
    pub(super) angle_resolution: Option<f64>,
    pub(super) rate_noise: Option<f64>,
    pub(super) force_noise: Option<f64>,
    pub(super) seed: Option<i64>,
    pub(super) discretization: Option<String>,
}

/// Deserializes the file, collecting every unknown key rather than stopping at the first:
/// each is reported as a problem, its line set aside, and the file read again, so that a
/// misspelt key and a bad value show up in one message. Any other error (syntax, a wrong type,
/// a missing field) ends the reading, and is reported with the unknown keys found before it.
pub(super) fn parse_spec(text: &str) -> Result<(ScenarioSpec, Vec<Problem>), String> {
    const MAX_UNKNOWN: usize = 64;
    let mut t = text.to_string();
    let mut unknown = Vec::new();
    let mut messages = Vec::new();
    loop {
        let e = match toml::from_str::<ScenarioSpec>(&t) {
            Ok(spec) => return Ok((spec, unknown)),
            Err(e) => e,
        };
        let field = e
            .message()
            .strip_prefix("unknown field `")
            .and_then(|m| m.split('`').next())
            .map(str::to_string);
        match (field, e.span()) {
            (Some(field), Some(span)) if unknown.len() < MAX_UNKNOWN => {
                let start = t[..span.start].rfind('\n').map_or(0, |i| i + 1);
                let end = t[span.start..]
                    .find('\n')
                    .map_or(t.len(), |i| span.start + i);
                let line = t[..start].matches('\n').count() + 1;
                let header = t[..start]
                    .lines()
                    .rev()
                    .map(str::trim)
                    .find(|l| l.starts_with('['))
                    .unwrap_or("");
                let name_of = |l: &str| {
                    l.split(']')
                        .next()
                        .unwrap_or("")
                        .trim_start_matches('[')
                        .trim()
                        .to_string()
                };
                let name = name_of(header);
                // An entry of an array of tables (`[[beam]]`) is named by its number, from 1.
                let table = if header.starts_with("[[") {
                    let k = t[..start]
                        .lines()
                        .map(str::trim)
                        .filter(|l| l.starts_with("[[") && name_of(l) == name)
                        .count();
                    format!("{name}.{k}")
                } else {
                    name
                };
                let key = if table.is_empty() {
                    field
                } else {
                    format!("{table}.{field}")
                };
                let rule = e.message().replacen(
                    &format!("unknown field `{}`", key.rsplit('.').next().unwrap_or("")),
                    &format!("is not a key here (line {line})"),
                    1,
                );
                unknown.push(Problem {
                    key,
                    value: "(set)".into(),
                    rule,
                });
                // Blank the line, keeping the byte offsets (and so the line numbers) of the
                // rest for later errors.
                let blank: String = t[start..end].chars().map(|_| ' ').collect();
                t.replace_range(start..end, &blank);
            }
            _ => {
                messages.extend(unknown.iter().map(|p| p.to_string()));
                messages.push(e.to_string().trim_end().to_string());
                return Err(if messages.len() == 1 {
                    messages.remove(0)
                } else {
                    format!(
                        "{} problem(s):\n{}",
                        messages.len(),
                        messages
                            .iter()
                            .map(|m| format!("  - {}", m.replace('\n', "\n    ")))
                            .collect::<Vec<_>>()
                            .join("\n")
                    )
                });
            }
        }
    }
}

/// The numeric keys each kind takes, and the rule for each.
pub(super) const LAW_KEYS: &[(&str, &[(&str, Rule)])] = &[
    (
        "constant_gain",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::NonNegative),
            // k < 0 is admitted: its certificate (Eq. 7) fails, so it runs only with
            // --allow-uncertified.
            ("k", Rule::Finite),
        ],
    ),
    (
        "pr_filter",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::NonNegative),
            // k1 <= 0 is admitted: the certificate then refuses the filter as not positive real.
            ("k1", Rule::Finite),
            ("T", Rule::Positive),
        ],
    ),
    (
        "observer",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::NonNegative),
            ("k", Rule::Positive),
            ("Lo", Rule::Positive),
            ("z0", Rule::Finite),
        ],
    ),
    (
        "prefilter",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::NonNegative),
            ("k", Rule::Positive),
            ("zeta", Rule::Positive),
            ("omega", Rule::Positive),
            ("r", Rule::Finite),
        ],
    ),
    (
        "integral",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::NonNegative),
            ("c2", Rule::NonNegative),
            ("k", Rule::NonNegative),
        ],
    ),
    (
        "multiplier",
        &[
            ("a", Rule::Positive),
            ("b", Rule::Positive),
            ("c", Rule::Positive),
            ("k", Rule::NonNegative),
            ("settle_rate", Rule::Positive),
            ("settle_time", Rule::Positive),
        ],
    ),
    ("open_loop", &[("torque", Rule::OptionalFinite)]),
    // The hub follows a profile (issue 17); `profile = "spinup"` takes these two.
    (
        "prescribed",
        &[("Omega_s", Rule::Finite), ("T_s", Rule::Positive)],
    ),
    // Sec. III.D: the blocks come from [law.filter], [law.observer] and [law.prefilter].
    ("combined", GENERAL_KEYS),
];

/// The law-level keys of a law whose blocks are given as tables. `k` is the static rate
/// gain, required exactly when there is no filter (checked in `parse_state_space`).
pub(super) const GENERAL_KEYS: &[(&str, Rule)] = &[
    ("a", Rule::Positive),
    ("b", Rule::Positive),
    ("c", Rule::NonNegative),
    ("k", Rule::OptionalFinite),
];

/// Largest order of a controller block: the Kronecker solves cost O(n^6).
pub const MAX_BLOCK_ORDER: usize = 20;

#[derive(Clone, Copy)]
pub(super) enum Rule {
    Positive,
    NonNegative,
    Finite,
    OptionalFinite,
}
