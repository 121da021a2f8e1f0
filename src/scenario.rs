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
//! The general laws of Sec. III take their blocks as tables instead of presets (matrices as
//! lists of rows; `kind = "combined"` takes any of them together):
//!
//! ```toml
//! [law.filter]                # PR filter on the rate: A, B, C, D (or k1, T)
//! A = [[-2.0]]
//! B = [0.5]
//! C = [1.0]
//! D = 0.3
//! [law.observer]              # Luenberger observer: D, E, G, L1, L2, z0 (or Lo, z0)
//! [law.prefilter]             # prefilter: A, B, C, D, r, optional x0 (or zeta, omega, r)
//! ```
//!
//! `[numerics]` selects the ablations of issue 4, which show why the design matters:
//! `root_forces = "shape_derivatives"` (instead of `"reaction"`) and
//! `algebraic_loop = "lagged"` (instead of `"implicit"`); Newmark family only. It also
//! chooses how `"gauss"` and `"radau"` solve their stages: `stage_solve = "complex"` (one
//! complex system, the default, the fastest) or `"real"` (both stages as one real system,
//! with less round-off on meshes of thousands of elements; see the README).
//!
//! Unknown keys are errors. Validation collects every problem in the file and reports
//! each with its key, its value and the rule it breaks.

use crate::control::{
    CommandPrefilter, ConstantGain, Controller, DiscreteMultiplier, IntegralAction, LowPassRate,
    LuenbergerObserver, MinimalObserver, OpenLoop, PositiveRealFilter, Prefilter, StateSpaceLaw,
    StateSpaceSpec, TorqueTable,
};
use crate::plant::Plant;
use crate::plant::{PlantParams, PointForce};
use crate::sim::{
    Ablation, AlgebraicLoop, InitialState, Integrator, RootForces, SimConfig, SimError, Simulation,
    StageSolve,
};
use nalgebra::DMatrix;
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
    filter: Option<FilterSpec>,
    observer: Option<ObserverSpec>,
    prefilter: Option<PrefilterSpec>,
}

/// `[law.filter]`: a PR filter as matrices (`A`, `B`, `C`, `D`, `position_only`) or the
/// Eq. 72 preset (`k1`, `T`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct FilterSpec {
    #[serde(rename = "A")]
    a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    b: Option<Vec<f64>>,
    #[serde(rename = "C")]
    c: Option<Vec<f64>>,
    #[serde(rename = "D")]
    d: Option<f64>,
    position_only: Option<bool>,
    k1: Option<f64>,
    #[serde(rename = "T")]
    t: Option<f64>,
}

/// `[law.observer]`: a Luenberger observer (`D`, `E`, `G`, `L1`, `L2`, `z0`) or the
/// minimal-order preset (`Lo`, `z0`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ObserverSpec {
    #[serde(rename = "D")]
    d: Option<Vec<Vec<f64>>>,
    #[serde(rename = "E")]
    e: Option<Vec<f64>>,
    #[serde(rename = "G")]
    g: Option<Vec<f64>>,
    #[serde(rename = "L1")]
    l1: Option<Vec<Vec<f64>>>,
    #[serde(rename = "L2")]
    l2: Option<Vec<f64>>,
    z0: Option<OneOrMany>,
    #[serde(rename = "Lo")]
    lo: Option<f64>,
}

/// `[law.prefilter]`: a stable prefilter (`A`, `B`, `C`, `D`, `r`, optional `x0`) or the
/// second-order preset (`zeta`, `omega`, `r`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct PrefilterSpec {
    #[serde(rename = "A")]
    a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B")]
    b: Option<Vec<f64>>,
    #[serde(rename = "C")]
    c: Option<Vec<f64>>,
    #[serde(rename = "D")]
    d: Option<f64>,
    r: Option<f64>,
    x0: Option<Vec<f64>>,
    zeta: Option<f64>,
    omega: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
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

/// `[numerics]`: the ablations of issue 4.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct NumericsSpec {
    root_forces: Option<String>,
    algebraic_loop: Option<String>,
    stage_solve: Option<String>,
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
    numerics: Option<NumericsSpec>,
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
    /// A general state-space law of Sec. III (filter, observer, prefilter or a combination).
    StateSpace(Box<StateSpaceLaw>),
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
            LawChoice::StateSpace(c) => Box::new((**c).clone()),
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
        let (spec, unknown) = parse_spec(text).map_err(|message| ScenarioError::Parse {
            source_name: source_name.into(),
            message,
        })?;
        let mut v = Validator::default();
        v.problems.extend(unknown);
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
        let mut ablation = Ablation::default();
        let mut stage_solve = StageSolve::Complex;
        if let Some(nu) = &s.numerics {
            match nu.stage_solve.as_deref() {
                None | Some("complex") => {}
                Some("real") => stage_solve = StageSolve::Real,
                Some(other) => v.push(
                    "numerics.stage_solve",
                    format!("\"{other}\""),
                    "must be \"complex\" (the stages as one complex system, the default) or \"real\" (both stages as one real system)",
                ),
            }
            if nu.stage_solve.is_some() && !matches!(integrator_name.as_str(), "gauss" | "radau") {
                v.push(
                    "numerics.stage_solve",
                    format!("\"{}\"", nu.stage_solve.as_deref().unwrap_or_default()),
                    &format!("applies only with integrator = \"gauss\" or \"radau\", not \"{integrator_name}\""),
                );
            }
            match nu.root_forces.as_deref() {
                None | Some("reaction") => {}
                Some("shape_derivatives") => ablation.root_forces = RootForces::ShapeDerivatives,
                Some(other) => v.push(
                    "numerics.root_forces",
                    format!("\"{other}\""),
                    "must be \"reaction\" (consistent reaction recovery) or \"shape_derivatives\" (the ablation)",
                ),
            }
            match nu.algebraic_loop.as_deref() {
                None | Some("implicit") => {}
                Some("lagged") => ablation.algebraic_loop = AlgebraicLoop::Lagged,
                Some(other) => v.push(
                    "numerics.algebraic_loop",
                    format!("\"{other}\""),
                    "must be \"implicit\" or \"lagged\" (the ablation)",
                ),
            }
            if ablation.any() && !matches!(integrator, Some(Integrator::Newmark(_))) {
                v.push(
                    "[numerics]",
                    ablation.describe(),
                    &format!("the ablations run with integrator = \"newmark\" or \"hht\" only, not \"{integrator_name}\""),
                );
            }
        }
        if !v.problems.is_empty() {
            return Err(ScenarioError::Invalid {
                source_name: source_name.into(),
                problems: v.problems,
            });
        }
        let mut config = SimConfig::new(dt, t_end);
        config.integrator = integrator.expect("validated");
        config.ablation = ablation;
        config.stage_solve = stage_solve;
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

/// Deserializes the file, collecting every unknown key rather than stopping at the first:
/// each is reported as a problem, its line set aside, and the file read again, so that a
/// misspelt key and a bad value show up in one message. Any other error (syntax, a wrong type,
/// a missing field) ends the reading, and is reported with the unknown keys found before it.
fn parse_spec(text: &str) -> Result<(ScenarioSpec, Vec<Problem>), String> {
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
                let table = t[..start]
                    .lines()
                    .rev()
                    .map(str::trim)
                    .find(|l| l.starts_with('['))
                    .map(|l| {
                        l.split(']')
                            .next()
                            .unwrap_or("")
                            .trim_start_matches('[')
                            .trim()
                    })
                    .unwrap_or("")
                    .to_string();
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
    // Sec. III.D: the blocks come from [law.filter], [law.observer] and [law.prefilter].
    ("combined", GENERAL_KEYS),
];

/// The law-level keys of a law whose blocks are given as tables. `k` is the static rate
/// gain, required exactly when there is no filter (checked in `parse_state_space`).
const GENERAL_KEYS: &[(&str, Rule)] = &[
    ("a", Rule::Positive),
    ("b", Rule::Positive),
    ("c", Rule::NonNegative),
    ("k", Rule::OptionalFinite),
];

/// Largest order of a controller block: the Kronecker solves cost O(n^6).
pub const MAX_BLOCK_ORDER: usize = 20;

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
    let general = l.filter.is_some() || l.observer.is_some() || l.prefilter.is_some();
    let keys: &[(&str, Rule)] = if general { GENERAL_KEYS } else { keys };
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
    if general || l.kind == "combined" {
        return parse_state_space(l, (a, b, c, got.get("k").copied()), ir, theta0, v);
    }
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

/// Which blocks each kind may have.
fn blocks_allowed(kind: &str) -> Option<[bool; 3]> {
    match kind {
        "pr_filter" => Some([true, false, false]),
        "observer" => Some([false, true, false]),
        "prefilter" => Some([false, false, true]),
        "combined" => Some([true, true, true]),
        _ => None,
    }
}

fn parse_state_space(
    l: &LawSpec,
    (a, b, c, k): (f64, f64, f64, Option<f64>),
    ir: f64,
    theta0: f64,
    v: &mut Validator,
) -> Option<LawChoice> {
    let present = [
        l.filter.is_some(),
        l.observer.is_some(),
        l.prefilter.is_some(),
    ];
    let names = ["law.filter", "law.observer", "law.prefilter"];
    let Some(allowed) = blocks_allowed(&l.kind) else {
        for (i, name) in names.iter().enumerate() {
            if present[i] {
                v.push(
                    name,
                    "(set)",
                    &format!("is not a block of kind \"{}\"", l.kind),
                );
            }
        }
        return None;
    };
    for i in 0..3 {
        if present[i] && !allowed[i] {
            v.push(
                names[i],
                "(set)",
                &format!(
                    "is not a block of kind \"{}\"; use kind = \"combined\" to combine blocks (Sec. III.D)",
                    l.kind
                ),
            );
        }
    }
    if !present.iter().any(|p| *p) {
        v.push(
            "law",
            format!("kind = \"{}\"", l.kind),
            "needs at least one of [law.filter], [law.observer] and [law.prefilter]",
        );
    }
    let filter = l.filter.as_ref().and_then(|f| parse_filter(f, v));
    let observer = l.observer.as_ref().and_then(|o| parse_observer(o, v));
    let prefilter = l
        .prefilter
        .as_ref()
        .and_then(|p| parse_prefilter(p, theta0, v));
    match (l.filter.is_some(), k) {
        (false, None) => v.push(
            "law.k",
            "(missing)",
            "is required without [law.filter]: it is the static rate gain",
        ),
        (true, Some(x)) => v.push(
            "law.k",
            x,
            "is not used with [law.filter]: the filter is the rate gain",
        ),
        _ => {}
    }
    if let (Some(f), Some(_)) = (&filter, &l.observer) {
        if f.position_only {
            v.push(
                "law.filter.position_only",
                "true",
                "Eq. 16's position-only form replaces the rate sensor and cannot take an observer's estimate",
            );
        }
    }
    let ok = present
        .iter()
        .zip([filter.is_some(), observer.is_some(), prefilter.is_some()])
        .all(|(p, parsed)| !p || parsed);
    if !ok || !v.problems.is_empty() {
        return None;
    }
    Some(LawChoice::StateSpace(Box::new(StateSpaceLaw::new(
        StateSpaceSpec {
            a,
            b,
            c,
            k: k.unwrap_or(0.0),
            filter,
            observer,
            prefilter,
            ir,
            theta0,
        },
    ))))
}

/// A square matrix given as rows; `None` (with problems recorded) when it is not.
fn square(key: &str, rows: &[Vec<f64>], v: &mut Validator) -> Option<DMatrix<f64>> {
    let n = rows.len();
    if n == 0 || n > MAX_BLOCK_ORDER {
        v.push(
            key,
            format!("{n} rows"),
            &format!(
                "must be a square matrix of order 1 to {MAX_BLOCK_ORDER}, given as a list of rows"
            ),
        );
        return None;
    }
    matrix(key, rows, n, n, v)
}

fn matrix(
    key: &str,
    rows: &[Vec<f64>],
    nr: usize,
    nc: usize,
    v: &mut Validator,
) -> Option<DMatrix<f64>> {
    let shape_ok = rows.len() == nr && rows.iter().all(|r| r.len() == nc);
    if !shape_ok {
        let got: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
        v.push(
            key,
            format!("{} rows of lengths [{}]", rows.len(), got.join(", ")),
            &format!("must be {nr} x {nc} (a list of {nr} rows of {nc} numbers)"),
        );
        return None;
    }
    let mut ok = true;
    for (i, r) in rows.iter().enumerate() {
        for (j, x) in r.iter().enumerate() {
            ok &= v.finite(&format!("{key}[{i}][{j}]"), *x);
        }
    }
    ok.then(|| DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}

fn vector(key: &str, x: &[f64], n: usize, v: &mut Validator) -> Option<Vec<f64>> {
    if x.len() != n {
        v.push(
            key,
            format!("{} numbers", x.len()),
            &format!("must have {n} entries, one per state"),
        );
        return None;
    }
    let mut ok = true;
    for (i, xi) in x.iter().enumerate() {
        ok &= v.finite(&format!("{key}[{i}]"), *xi);
    }
    ok.then(|| x.to_vec())
}

fn required<'a, T>(key: &str, x: &'a Option<T>, what: &str, v: &mut Validator) -> Option<&'a T> {
    if x.is_none() {
        v.push(key, "(missing)", &format!("is required {what}"));
    }
    x.as_ref()
}

/// Refuses keys of the other form of a block (a preset key in a matrix block, or the reverse).
fn refuse(key: &str, set: bool, why: &str, v: &mut Validator) {
    if set {
        v.push(key, "(set)", why);
    }
}

fn parse_filter(f: &FilterSpec, v: &mut Validator) -> Option<PositiveRealFilter> {
    let preset = f.k1.is_some() || f.t.is_some();
    if preset {
        let why = "is not a key of the k1/T preset (Eq. 72); give either k1 and T or A, B, C, D";
        refuse("law.filter.A", f.a.is_some(), why, v);
        refuse("law.filter.B", f.b.is_some(), why, v);
        refuse("law.filter.C", f.c.is_some(), why, v);
        refuse("law.filter.D", f.d.is_some(), why, v);
        let k1 = *required("law.filter.k1", &f.k1, "by the k1/T preset", v)?;
        let t = *required("law.filter.T", &f.t, "by the k1/T preset", v)?;
        v.finite("law.filter.k1", k1);
        v.positive("law.filter.T", t);
        let mut out = PositiveRealFilter::low_pass(k1, t);
        out.position_only = f.position_only.unwrap_or(false);
        return (k1.is_finite() && t > 0.0 && t.is_finite()).then_some(out);
    }
    let what = "by a filter given as matrices (or give the preset k1, T)";
    let a = required("law.filter.A", &f.a, what, v);
    let b = required("law.filter.B", &f.b, what, v);
    let c = required("law.filter.C", &f.c, what, v);
    let d = required("law.filter.D", &f.d, what, v);
    let a = square("law.filter.A", a?, v)?;
    let n = a.nrows();
    let b = vector("law.filter.B", b?, n, v)?;
    let c = vector("law.filter.C", c?, n, v)?;
    let d = *d?;
    if !v.finite("law.filter.D", d) {
        return None;
    }
    Some(PositiveRealFilter {
        a,
        b: DMatrix::from_column_slice(n, 1, &b),
        c: DMatrix::from_row_slice(1, n, &c),
        d,
        position_only: f.position_only.unwrap_or(false),
    })
}

fn parse_observer(o: &ObserverSpec, v: &mut Validator) -> Option<LuenbergerObserver> {
    if let Some(lo) = o.lo {
        let why =
            "is not a key of the minimal-order preset (Lo, z0); give either Lo or D, E, G, L1, L2";
        refuse("law.observer.D", o.d.is_some(), why, v);
        refuse("law.observer.E", o.e.is_some(), why, v);
        refuse("law.observer.G", o.g.is_some(), why, v);
        refuse("law.observer.L1", o.l1.is_some(), why, v);
        refuse("law.observer.L2", o.l2.is_some(), why, v);
        v.positive("law.observer.Lo", lo);
        let z0 = match &o.z0 {
            Some(OneOrMany::One(z)) => *z,
            Some(OneOrMany::Many(z)) if z.len() == 1 => z[0],
            Some(OneOrMany::Many(z)) => {
                v.push(
                    "law.observer.z0",
                    format!("{} numbers", z.len()),
                    "must be one number for the minimal-order observer",
                );
                return None;
            }
            None => {
                v.push(
                    "law.observer.z0",
                    "(missing)",
                    "is required: the observer's initial state",
                );
                return None;
            }
        };
        return (v.finite("law.observer.z0", z0) && lo > 0.0 && lo.is_finite())
            .then(|| LuenbergerObserver::minimal(lo, z0));
    }
    let what = "by an observer given as matrices (or give the preset Lo, z0)";
    let d = required("law.observer.D", &o.d, what, v);
    let e = required("law.observer.E", &o.e, what, v);
    let g = required("law.observer.G", &o.g, what, v);
    let l1 = required("law.observer.L1", &o.l1, what, v);
    let l2 = required("law.observer.L2", &o.l2, what, v);
    let z0 = required(
        "law.observer.z0",
        &o.z0,
        "(the observer's initial state)",
        v,
    );
    let d = square("law.observer.D", d?, v)?;
    let n = d.nrows();
    let e = vector("law.observer.E", e?, n, v)?;
    let g = vector("law.observer.G", g?, n, v)?;
    let l1 = matrix("law.observer.L1", l1?, 2, n, v)?;
    let l2 = vector("law.observer.L2", l2?, 2, v)?;
    let z0 = match z0? {
        OneOrMany::One(z) => vec![*z],
        OneOrMany::Many(z) => z.clone(),
    };
    let z0 = vector("law.observer.z0", &z0, n, v)?;
    Some(LuenbergerObserver {
        d,
        e: DMatrix::from_column_slice(n, 1, &e),
        g: DMatrix::from_column_slice(n, 1, &g),
        l1,
        l2: DMatrix::from_column_slice(2, 1, &l2),
        z0,
    })
}

fn parse_prefilter(p: &PrefilterSpec, theta0: f64, v: &mut Validator) -> Option<CommandPrefilter> {
    if p.zeta.is_some() || p.omega.is_some() {
        let why = "is not a key of the second-order preset (zeta, omega, r); give either those or A, B, C, D, r";
        refuse("law.prefilter.A", p.a.is_some(), why, v);
        refuse("law.prefilter.B", p.b.is_some(), why, v);
        refuse("law.prefilter.C", p.c.is_some(), why, v);
        refuse("law.prefilter.D", p.d.is_some(), why, v);
        refuse("law.prefilter.x0", p.x0.is_some(), why, v);
        let what = "by the second-order preset";
        let zeta = *required("law.prefilter.zeta", &p.zeta, what, v)?;
        let omega = *required("law.prefilter.omega", &p.omega, what, v)?;
        let r = *required("law.prefilter.r", &p.r, what, v)?;
        v.positive("law.prefilter.zeta", zeta);
        v.positive("law.prefilter.omega", omega);
        let ok = v.finite("law.prefilter.r", r)
            && zeta > 0.0
            && omega > 0.0
            && zeta.is_finite()
            && omega.is_finite();
        return ok.then(|| CommandPrefilter::second_order(zeta, omega, r, theta0));
    }
    let what = "by a prefilter given as matrices (or give the preset zeta, omega, r)";
    let a = required("law.prefilter.A", &p.a, what, v);
    let b = required("law.prefilter.B", &p.b, what, v);
    let c = required("law.prefilter.C", &p.c, what, v);
    let d = required("law.prefilter.D", &p.d, what, v);
    let r = required("law.prefilter.r", &p.r, "(the command)", v);
    let a = square("law.prefilter.A", a?, v)?;
    let n = a.nrows();
    let b = vector("law.prefilter.B", b?, n, v)?;
    let c = vector("law.prefilter.C", c?, n, v)?;
    let (d, r) = (*d?, *r?);
    let x0 = match &p.x0 {
        Some(x) => Some(vector("law.prefilter.x0", x, n, v)?),
        None => None,
    };
    if !(v.finite("law.prefilter.D", d) & v.finite("law.prefilter.r", r)) {
        return None;
    }
    let out = CommandPrefilter {
        a,
        b: DMatrix::from_column_slice(n, 1, &b),
        c: DMatrix::from_row_slice(1, n, &c),
        d,
        r,
        x0,
    };
    if out.x0.is_none() {
        // Starting at rest at theta(0) needs a nonzero DC gain C (-A^-1) B + D.
        let dc = out
            .a
            .clone()
            .try_inverse()
            .map(|ai| (&out.c * (-ai) * &out.b)[(0, 0)] + out.d);
        if !dc.is_some_and(|g| g != 0.0 && g.is_finite()) {
            v.push(
                "law.prefilter.x0",
                "(missing)",
                "is required when the DC gain C (-A)^-1 B + D is zero or undefined: the prefilter cannot start at rest at theta(0)",
            );
            return None;
        }
    }
    Some(out)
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
    fn stage_solve_is_read_from_numerics() {
        let default = Scenario::default_fig4(&Overrides::default()).unwrap();
        assert_eq!(default.config.stage_solve, StageSolve::Complex);
        let text = DEFAULT_FIG4.replace(
            "[initial]",
            "[numerics]\nstage_solve = \"real\"\n\n[initial]",
        );
        let s = Scenario::parse(&text, "t.toml", "t", &Overrides::default()).unwrap();
        assert_eq!(s.config.stage_solve, StageSolve::Real);
    }

    #[test]
    fn unknown_key_is_refused_with_its_name() {
        let text = DEFAULT_FIG4.replace("eta = 0.005", "eta = 0.005\nzeta = 1.0");
        let e = Scenario::parse(&text, "t.toml", "t", &Overrides::default()).unwrap_err();
        // Reported as a problem of its table, alongside any others.
        let ScenarioError::Invalid { problems, .. } = &e else {
            panic!("expected a list of problems, got {e}");
        };
        assert_eq!(problems.len(), 1, "{e}");
        assert_eq!(problems[0].key, "plant.zeta");
    }
}
