//! Scenario files: TOML in, validated simulation inputs out.
//!
//! ```toml
//! name = "fig4_pd"            # optional; names the default output file
//! [plant]                     # SI units
//! Ir = 0.25                   # hub inertia (kg m^2)
//! l0 = 0.1                    # hub radius (m)
//! l = 1.0                     # beam length (m)
//! EI = 0.045                  # bending stiffness (N m^2)
//! rhoA = 0.2                  # mass per unit length (kg/m)
//! eta = 0.005                 # Kelvin-Voigt damping time (s)
//! # optional: rayleigh_alpha (1/s), rayleigh_beta (s), tip_mass (kg), tip_inertia (kg m^2)
//! [mesh]
//! elements = 64
//! grading = 1.0               # optional: first element's length relative to a uniform mesh,
//!                             # 0 < grading <= 1; nodes at l0 + l (g s + (1 - g) s^2)
//! [time]
//! dt = 0.001                  # s
//! t_end = 30.0                # s
//! integrator = "newmark"      # average acceleration; "hht" with optional hht_alpha in
//!                             # [-1/3, 0] (default -0.05); "gauss" (Gauss-Legendre, order 4);
//!                             # or "radau" (Radau IIA, order 3, L-stable)
//! [initial]
//! theta = -1.0471975511965976 # rad
//! theta_dot = 0.0             # rad/s
//! [law]
//! kind = "constant_gain"      # Eq. 71; or "open_loop" with torque = tau or table = [[t, tau], ...]
//! a = 1.0
//! b = 21.0
//! c = 0.3
//! k = 0.55
//! [force]                     # optional constant point force
//! f = -0.01                   # N, positive towards increasing theta
//! x_f = 0.6                   # m from the hub centre, l0 <= x_f <= l0 + l
//! ```
//!
//! Unknown keys are errors. Validation collects every problem in the file and reports
//! each with its key, its value and the rule it breaks.

use crate::control::{
    ConstantGain, Controller, DiscreteMultiplier, IntegralAction, LowPassRate, MinimalObserver,
    OpenLoop, Prefilter, TorqueTable,
};
use crate::plant::Plant;
use crate::plant::{PlantParams, PointForce};
use crate::sim::{InitialState, Integrator, SimConfig, SimError, Simulation};
use serde::Deserialize;
use slewlab_solvers::hermite::Mesh;
use slewlab_solvers::newmark::NewmarkParams;
use std::fmt;

/// The embedded default scenario, the paper's Fig. 4.
pub const DEFAULT_FIG4: &str = include_str!("../data/scenarios/fig4_pd.toml");

/// Largest mesh accepted: beyond it memory, not accuracy, is what a run would measure.
pub const MAX_ELEMENTS: usize = 1 << 22;

/// One broken rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub value: String,
    pub rule: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` = {}: {}", self.key, self.value, self.rule)
    }
}

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// Not valid TOML, or keys and types that do not match the format.
    #[error("{source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// Well-formed but breaks rules; every problem is listed.
    #[error("{source_name}: {} problem(s):\n{}", problems.len(), problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        source_name: String,
        problems: Vec<Problem>,
    },
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct PlantSpec {
    #[serde(rename = "Ir")]
    ir: f64,
    l0: f64,
    l: f64,
    #[serde(rename = "EI")]
    ei: f64,
    #[serde(rename = "rhoA")]
    rho_a: f64,
    eta: f64,
    #[serde(default)]
    rayleigh_alpha: f64,
    #[serde(default)]
    rayleigh_beta: f64,
    #[serde(default)]
    tip_mass: f64,
    #[serde(default)]
    tip_inertia: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct MeshSpec {
    elements: i64,
    #[serde(default = "one")]
    grading: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct TimeSpec {
    dt: f64,
    t_end: f64,
    #[serde(default = "default_integrator")]
    integrator: String,
    hht_alpha: Option<f64>,
}

fn default_integrator() -> String {
    "newmark".into()
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct InitialSpec {
    theta: f64,
    theta_dot: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct LawSpec {
    kind: String,
    a: Option<f64>,
    b: Option<f64>,
    c: Option<f64>,
    k: Option<f64>,
    k1: Option<f64>,
    #[serde(rename = "T")]
    t: Option<f64>,
    #[serde(rename = "Lo")]
    lo: Option<f64>,
    z0: Option<f64>,
    zeta: Option<f64>,
    omega: Option<f64>,
    r: Option<f64>,
    c2: Option<f64>,
    settle_rate: Option<f64>,
    settle_time: Option<f64>,
    torque: Option<f64>,
    table: Option<Vec<[f64; 2]>>,
}

impl LawSpec {
    // Every numeric key, by its name in the file.
    fn numbers(&self) -> [(&'static str, Option<f64>); 15] {
        [
            ("a", self.a),
            ("b", self.b),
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
        ]
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ForceSpec {
    f: f64,
    x_f: f64,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ScenarioSpec {
    name: Option<String>,
    plant: PlantSpec,
    mesh: MeshSpec,
    time: TimeSpec,
    initial: InitialSpec,
    law: LawSpec,
    force: Option<ForceSpec>,
}

/// Command-line overrides of scenario keys.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    pub elements: Option<i64>,
    pub dt: Option<f64>,
    pub t_end: Option<f64>,
    pub integrator: Option<String>,
}

/// The law a scenario asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum LawChoice {
    ConstantGain(ConstantGain),
    OpenLoop(OpenLoop),
    LowPass(LowPassRate),
    Observer(MinimalObserver),
    Prefilter(Prefilter),
    Integral(IntegralAction),
    Multiplier(DiscreteMultiplier),
}

impl LawChoice {
    /// A boxed controller.
    pub fn controller(&self) -> Box<dyn Controller> {
        match self {
            LawChoice::ConstantGain(c) => Box::new(*c),
            LawChoice::OpenLoop(o) => Box::new(o.clone()),
            LawChoice::LowPass(c) => Box::new(*c),
            LawChoice::Observer(c) => Box::new(*c),
            LawChoice::Prefilter(c) => Box::new(*c),
            LawChoice::Integral(c) => Box::new(*c),
            LawChoice::Multiplier(c) => Box::new(*c),
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// The TOML text it came from, stored verbatim in the output.
    pub text: String,
    pub plant: PlantParams,
    pub elements: usize,
    /// First element's length relative to a uniform mesh (1 = uniform).
    pub grading: f64,
    pub config: SimConfig,
    pub initial: InitialState,
    pub law: LawChoice,
}

impl Scenario {
    /// Parses and validates `text`; `source_name` names it in errors; `fallback_name` is
    /// used when the file has no `name`.
    pub fn parse(
        text: &str,
        source_name: &str,
        fallback_name: &str,
        ov: &Overrides,
    ) -> Result<Self, ScenarioError> {
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            source_name: source_name.into(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let mut v = Validator::default();
        let s = &spec;
        let p = &s.plant;
        v.positive("plant.Ir", p.ir);
        v.non_negative("plant.l0", p.l0);
        v.positive("plant.l", p.l);
        v.positive("plant.EI", p.ei);
        v.positive("plant.rhoA", p.rho_a);
        v.non_negative("plant.eta", p.eta);
        v.non_negative("plant.rayleigh_alpha", p.rayleigh_alpha);
        v.non_negative("plant.rayleigh_beta", p.rayleigh_beta);
        v.non_negative("plant.tip_mass", p.tip_mass);
        v.non_negative("plant.tip_inertia", p.tip_inertia);

        let elements = ov.elements.unwrap_or(s.mesh.elements);
        let ekey = if ov.elements.is_some() {
            "--elements"
        } else {
            "mesh.elements"
        };
        if elements < 1 || elements as u64 > MAX_ELEMENTS as u64 {
            v.push(
                ekey,
                elements,
                &format!("must be an integer with 1 <= elements <= {MAX_ELEMENTS}"),
            );
        }
        let g = s.mesh.grading;
        if v.finite("mesh.grading", g) && !(g > 0.0 && g <= 1.0) {
            v.push(
                "mesh.grading",
                g,
                "must satisfy 0 < grading <= 1 (1 = uniform)",
            );
        }
        let dt = ov.dt.unwrap_or(s.time.dt);
        let t_end = ov.t_end.unwrap_or(s.time.t_end);
        v.positive(if ov.dt.is_some() { "--dt" } else { "time.dt" }, dt);
        v.positive(
            if ov.t_end.is_some() {
                "--t-end"
            } else {
                "time.t_end"
            },
            t_end,
        );
        if dt > 0.0 && t_end > 0.0 && dt.is_finite() && t_end.is_finite() {
            let steps = t_end / dt;
            if steps > 1e10 {
                v.push(
                    "time.dt",
                    dt,
                    &format!("gives {steps:.3e} steps to t_end = {t_end}; at most 1e10"),
                );
            }
        }
        let integrator_name = ov
            .integrator
            .clone()
            .unwrap_or_else(|| s.time.integrator.clone());
        let ikey = if ov.integrator.is_some() {
            "--integrator"
        } else {
            "time.integrator"
        };
        let integrator = match integrator_name.as_str() {
            "newmark" => {
                if let Some(a) = s.time.hht_alpha {
                    v.push(
                        "time.hht_alpha",
                        a,
                        "applies only with integrator = \"hht\"",
                    );
                }
                Some(Integrator::average_acceleration())
            }
            "gauss" | "radau" => {
                if let Some(a) = s.time.hht_alpha {
                    v.push(
                        "time.hht_alpha",
                        a,
                        "applies only with integrator = \"hht\"",
                    );
                }
                Some(if integrator_name == "gauss" {
                    Integrator::GaussLegendre2
                } else {
                    Integrator::RadauIIA2
                })
            }
            "hht" => {
                let a = s.time.hht_alpha.unwrap_or(-0.05);
                match NewmarkParams::hht(a) {
                    Ok(p) => Some(Integrator::Newmark(p)),
                    Err(_) => {
                        v.push("time.hht_alpha", a, "must satisfy -1/3 <= alpha <= 0");
                        None
                    }
                }
            }
            other => {
                v.push(
                    ikey,
                    format!("\"{other}\""),
                    "must be \"newmark\", \"hht\", \"gauss\" or \"radau\"",
                );
                None
            }
        };
        v.finite("initial.theta", s.initial.theta);
        v.finite("initial.theta_dot", s.initial.theta_dot);

        let law = parse_law(&s.law, p.ir, s.initial.theta, &mut v);
        let force = s.force.as_ref().map(|f| {
            v.finite("force.f", f.f);
            let (lo, hi) = (p.l0, p.l0 + p.l);
            if !(f.x_f >= lo && f.x_f <= hi) {
                v.push(
                    "force.x_f",
                    f.x_f,
                    &format!("must lie on the beam, l0 <= x_f <= l0 + l = [{lo}, {hi}]"),
                );
            }
            PointForce { f: f.f, x_f: f.x_f }
        });
        if !v.problems.is_empty() {
            return Err(ScenarioError::Invalid {
                source_name: source_name.into(),
                problems: v.problems,
            });
        }
        let mut config = SimConfig::new(dt, t_end);
        config.integrator = integrator.expect("validated");
        Ok(Scenario {
            name: s.name.clone().unwrap_or_else(|| fallback_name.to_string()),
            text: text.to_string(),
            plant: PlantParams {
                ir: p.ir,
                l0: p.l0,
                l: p.l,
                ei: p.ei,
                rho_a: p.rho_a,
                eta: p.eta,
                rayleigh_alpha: p.rayleigh_alpha,
                rayleigh_beta: p.rayleigh_beta,
                tip_mass: p.tip_mass,
                tip_inertia: p.tip_inertia,
                force,
            },
            elements: elements as usize,
            grading: s.mesh.grading,
            config,
            initial: InitialState {
                theta: s.initial.theta,
                theta_dot: s.initial.theta_dot,
            },
            law: law.expect("validated"),
        })
    }

    /// The plant on the scenario's (possibly graded) mesh.
    pub fn plant(&self) -> Plant {
        let mesh = Mesh::graded(self.plant.l0, self.plant.l, self.elements, self.grading);
        Plant::with_mesh(self.plant.clone(), mesh)
    }

    /// A simulation of the scenario with its own configuration: set up and factored.
    pub fn simulation(&self) -> Result<Simulation, SimError> {
        Simulation::new(
            self.plant(),
            self.law.controller(),
            self.initial,
            self.config,
        )
    }

    /// The embedded default scenario (Fig. 4).
    pub fn default_fig4(ov: &Overrides) -> Result<Self, ScenarioError> {
        Self::parse(DEFAULT_FIG4, "embedded fig4_pd.toml", "fig4_pd", ov)
    }
}

/// The numeric keys each kind takes, and the rule for each.
const LAW_KEYS: &[(&str, &[(&str, Rule)])] = &[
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
];

#[derive(Clone, Copy)]
enum Rule {
    Positive,
    NonNegative,
    Finite,
    OptionalFinite,
}

// `theta0` (the initial angle) is where the prefilter starts; `ir` is the hub inertia the
// observer is designed with.
fn parse_law(l: &LawSpec, ir: f64, theta0: f64, v: &mut Validator) -> Option<LawChoice> {
    let kinds: Vec<&str> = LAW_KEYS.iter().map(|(k, _)| *k).collect();
    let Some((_, keys)) = LAW_KEYS.iter().find(|(k, _)| *k == l.kind) else {
        v.push(
            "law.kind",
            format!("\"{}\"", l.kind),
            &format!("must be one of {}", kinds.join(", ")),
        );
        return None;
    };
    let mut got = std::collections::HashMap::new();
    for (name, value) in l.numbers() {
        let rule = keys.iter().find(|(k, _)| *k == name).map(|(_, r)| *r);
        let key = format!("law.{name}");
        match (rule, value) {
            (None, Some(_)) => v.push(
                &key,
                "(set)",
                &format!("is not a parameter of kind \"{}\"", l.kind),
            ),
            (None, None) | (Some(Rule::OptionalFinite), None) => {}
            (Some(_), None) => v.push(
                &key,
                "(missing)",
                &format!("is required by kind \"{}\"", l.kind),
            ),
            (Some(rule), Some(x)) => {
                match rule {
                    Rule::Positive => v.positive(&key, x),
                    Rule::NonNegative => v.non_negative(&key, x),
                    Rule::Finite | Rule::OptionalFinite => {
                        v.finite(&key, x);
                    }
                }
                got.insert(name, x);
            }
        }
    }
    if l.table.is_some() && l.kind != "open_loop" {
        v.push(
            "law.table",
            "(set)",
            &format!("is not a parameter of kind \"{}\"", l.kind),
        );
    }
    let g = |name: &str| got.get(name).copied().unwrap_or(f64::NAN);
    let (a, b, c, k) = (g("a"), g("b"), g("c"), g("k"));
    Some(match l.kind.as_str() {
        "constant_gain" => LawChoice::ConstantGain(ConstantGain { a, b, c, k }),
        "pr_filter" => LawChoice::LowPass(LowPassRate {
            a,
            b,
            c,
            k1: g("k1"),
            t: g("T"),
        }),
        "observer" => LawChoice::Observer(MinimalObserver {
            a,
            b,
            c,
            k,
            lo: g("Lo"),
            z0: g("z0"),
            ir,
        }),
        "prefilter" => LawChoice::Prefilter(Prefilter {
            a,
            b,
            c,
            k,
            zeta: g("zeta"),
            omega: g("omega"),
            r: g("r"),
            theta0,
        }),
        "integral" => LawChoice::Integral(IntegralAction {
            a,
            b,
            c1: c,
            c2: g("c2"),
            k,
        }),
        "multiplier" => LawChoice::Multiplier(DiscreteMultiplier {
            a,
            b,
            c1: c,
            k,
            lambda: 0.0,
            settle_rate: g("settle_rate"),
            settle_time: g("settle_time"),
            settled_for: 0.0,
            updates: 0,
        }),
        "open_loop" => LawChoice::OpenLoop(OpenLoop {
            torque: open_loop_table(l, v),
        }),
        other => unreachable!("kind {other} is listed in LAW_KEYS but has no constructor"),
    })
}

fn open_loop_table(l: &LawSpec, v: &mut Validator) -> TorqueTable {
    match (l.torque, &l.table) {
        (Some(_), Some(_)) => {
            v.push(
                "law.torque",
                "(set)",
                "give either torque or table, not both",
            );
            TorqueTable {
                t: vec![],
                tau: vec![],
            }
        }
        (Some(tau), None) => TorqueTable {
            t: vec![0.0],
            tau: vec![tau],
        },
        (None, Some(rows)) => {
            if rows.is_empty() {
                v.push("law.table", "[]", "needs at least one [t, tau] row");
            }
            for (i, r) in rows.iter().enumerate() {
                v.finite(&format!("law.table[{i}][0]"), r[0]);
                v.finite(&format!("law.table[{i}][1]"), r[1]);
                if i > 0 && !(r[0] > rows[i - 1][0]) {
                    v.push(
                        &format!("law.table[{i}][0]"),
                        r[0],
                        "times must increase strictly",
                    );
                }
            }
            TorqueTable {
                t: rows.iter().map(|r| r[0]).collect(),
                tau: rows.iter().map(|r| r[1]).collect(),
            }
        }
        (None, None) => TorqueTable {
            t: vec![],
            tau: vec![],
        },
    }
}

#[derive(Default)]
struct Validator {
    problems: Vec<Problem>,
}

impl Validator {
    fn push(&mut self, key: &str, value: impl fmt::Display, rule: &str) {
        self.problems.push(Problem {
            key: key.into(),
            value: value.to_string(),
            rule: rule.into(),
        });
    }

    fn finite(&mut self, key: &str, x: f64) -> bool {
        if x.is_finite() {
            true
        } else {
            self.push(key, x, "must be a finite number");
            false
        }
    }

    fn positive(&mut self, key: &str, x: f64) {
        if self.finite(key, x) && x <= 0.0 {
            self.push(key, x, "must be > 0");
        }
    }

    fn non_negative(&mut self, key: &str, x: f64) {
        if self.finite(key, x) && x < 0.0 {
            self.push(key, x, "must be >= 0");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_parses_to_the_benchmark() {
        let s = Scenario::default_fig4(&Overrides::default()).unwrap();
        assert_eq!(s.plant, PlantParams::benchmark());
        assert_eq!(s.law, LawChoice::ConstantGain(ConstantGain::paper()));
        assert_eq!(s.name, "fig4_pd");
        assert!((s.initial.theta + std::f64::consts::FRAC_PI_3).abs() < 1e-15);
    }

    #[test]
    fn every_problem_is_reported() {
        let text = DEFAULT_FIG4
            .replace("EI = 0.045", "EI = -1.0")
            .replace("elements = 64", "elements = 0")
            .replace("b = 21.0", "b = 0.0");
        let e = Scenario::parse(&text, "t.toml", "t", &Overrides::default()).unwrap_err();
        let ScenarioError::Invalid { problems, .. } = &e else {
            panic!("{e}")
        };
        let keys: Vec<_> = problems.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["plant.EI", "mesh.elements", "law.b"], "{e}");
        assert!(
            e.to_string().contains("`plant.EI` = -1: must be > 0"),
            "{e}"
        );
    }

    #[test]
    fn unknown_key_is_refused_with_its_name() {
        let text = DEFAULT_FIG4.replace("eta = 0.005", "eta = 0.005\nzeta = 1.0");
        let e = Scenario::parse(&text, "t.toml", "t", &Overrides::default()).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { .. }));
        assert!(e.to_string().contains("zeta"), "{e}");
    }
}
