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
//! # optional: rayleigh_alpha (1/s), rayleigh_beta (s), tip_mass (kg), tip_inertia (kg m^2,
//! # about the tip body's centre of mass), tip_offset (m: that centre beyond the tip)
//! model = "linear"            # the paper's linear hybrid model (the default), or
//!                             # "nonlinear": the geometrically exact beam, which needs
//! # EA (N) and takes eta_axial (s, Kelvin-Voigt time of the stretch, default 0); or
//! # "linear_softening", the classic linearization with centrifugal softening and no
//! # stiffening. Both step with integrator = "newmark" (their energy-consistent midpoint
//! # scheme) and have no rotary tip inertia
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
//! b = 21.0                    # with several beams, constant_gain: or one per beam, [21.0, 5.0]
//! c = 0.3
//! k = 0.55
//! # or kind = "prescribed" with profile = "spinup", Omega_s (rad/s), T_s (s): the hub
//! # follows Kane's spin-up (nonlinear model), and the torque recorded is the drive's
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

mod beams;
mod law;
mod spec;
pub mod uncertainty;
mod validator;

use crate::control::{Controller, Digital, Discretization, Implementation};
use crate::plant::{ExactPlant, Plant};
use crate::plant::{PlantParams, PointForce};
use crate::sim::{
    Ablation, AlgebraicLoop, InitialState, Integrator, RootForces, SimConfig, SimError, Simulation,
    StageSolve,
};
use slewlab_solvers::hermite::Mesh;
use slewlab_solvers::newmark::NewmarkParams;

pub use beams::MoreBeam;
use law::parse_law;
pub use law::LawChoice;
use spec::*;
pub use uncertainty::{Distribution, Uncertain};
pub use validator::Problem;
use validator::Validator;

/// The embedded default scenario, the paper's Fig. 4.
pub const DEFAULT_FIG4: &str = include_str!("../../data/scenarios/fig4_pd.toml");

/// Fig. 4 on the geometrically exact beam, embedded for `slewlab bench --model nonlinear`.
pub const FIG4_NONLINEAR: &str = include_str!("../../data/scenarios/fig4_nonlinear.toml");

pub use spec::MAX_ELEMENTS;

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

/// Command-line overrides of scenario keys.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overrides {
    pub elements: Option<i64>,
    pub dt: Option<f64>,
    pub t_end: Option<f64>,
    pub integrator: Option<String>,
}

/// Which model of the plant moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantModel {
    /// The paper's linear hybrid model.
    Linear,
    /// The geometrically exact beam ([`ExactPlant`]).
    Nonlinear { ea: f64, eta_axial: f64 },
    /// Centrifugal softening without stiffening ([`ExactPlant::softening`]).
    Softening,
}

impl PlantModel {
    /// Its name in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            PlantModel::Linear => "linear",
            PlantModel::Nonlinear { .. } => "nonlinear",
            PlantModel::Softening => "linear_softening",
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// The TOML text it came from, stored verbatim in the output.
    pub text: String,
    /// The hub and beam 1.
    pub plant: PlantParams,
    /// Beam 1's root angle in the hub frame (rad).
    pub root_angle: f64,
    /// Beams 2, 3, ... (`[[beam]]`); none for the paper's plant.
    pub more: Vec<MoreBeam>,
    pub model: PlantModel,
    pub elements: usize,
    /// First element's length relative to a uniform mesh (1 = uniform).
    pub grading: f64,
    pub config: SimConfig,
    pub initial: InitialState,
    pub law: LawChoice,
    /// `[implementation]`: the law on a digital controller; `None` runs it continuously.
    pub implementation: Option<Implementation>,
    /// `[uncertainty]`: the distributions a Monte Carlo study draws from (a run ignores
    /// them).
    pub uncertainty: Vec<Uncertain>,
    /// `[hub] free = true`: the hub's mass (kg), when it floats free (issue 28).
    pub free_hub: Option<f64>,
}

impl Scenario {
    /// The element count for a summary: `N`, or with several beams
    /// `total (N_1 + N_2 on beams 1-2)`.
    pub fn elements_label(&self) -> String {
        if self.more.is_empty() {
            return self.elements.to_string();
        }
        let each: Vec<String> = std::iter::once(self.elements)
            .chain(self.more.iter().map(|b| b.elements))
            .map(|e| e.to_string())
            .collect();
        let total = self.elements + self.more.iter().map(|b| b.elements).sum::<usize>();
        format!("{total} ({} on beams 1-{})", each.join(" + "), each.len())
    }

    /// Parses and validates `text`; `source_name` names it in errors; `fallback_name` is
    /// used when the file has no `name`.
    pub fn parse(
        text: &str,
        source_name: &str,
        fallback_name: &str,
        ov: &Overrides,
    ) -> Result<Self, ScenarioError> {
        let (mut spec, unknown) = parse_spec(text).map_err(|message| ScenarioError::Parse {
            source_name: source_name.into(),
            message,
        })?;
        let mut v = Validator::default();
        v.problems.extend(unknown);
        let (has_beams, root_angle, more_specs) = beams::normalize(&mut spec, &mut v);
        let first_beam_problem = v.problems.len();
        let s = &spec;
        let p = &s.plant;
        // Missing beam keys were reported by `normalize`.
        let one = |x: Option<f64>| x.unwrap_or(1.0);
        let (l0, l, ei, rho_a, eta) = (one(p.l0), one(p.l), one(p.ei), one(p.rho_a), one(p.eta));
        let mesh = s.mesh.clone().unwrap_or(MeshSpec {
            elements: 1,
            grading: 1.0,
        });
        v.positive("plant.Ir", p.ir);
        v.non_negative("plant.l0", l0);
        v.positive("plant.l", l);
        v.positive("plant.EI", ei);
        v.positive("plant.rhoA", rho_a);
        v.non_negative("plant.eta", eta);
        v.non_negative("plant.rayleigh_alpha", p.rayleigh_alpha);
        v.non_negative("plant.rayleigh_beta", p.rayleigh_beta);
        v.non_negative("plant.tip_mass", p.tip_mass);
        v.non_negative("plant.tip_inertia", p.tip_inertia);
        v.non_negative("plant.tip_offset", p.tip_offset);

        let model = match p.model.as_deref().unwrap_or("linear") {
            "linear" => {
                for (key, x) in [("plant.EA", p.ea), ("plant.eta_axial", p.eta_axial)] {
                    if let Some(x) = x {
                        v.push(key, x, "applies only with plant.model = \"nonlinear\"");
                    }
                }
                Some(PlantModel::Linear)
            }
            "nonlinear" => {
                let ea = p.ea.unwrap_or(f64::NAN);
                if p.ea.is_none() {
                    v.push(
                        "plant.EA",
                        "(missing)",
                        "the nonlinear model needs the axial stiffness EA (N) > 0",
                    );
                } else {
                    v.positive("plant.EA", ea);
                }
                let eta_axial = p.eta_axial.unwrap_or(0.0);
                v.non_negative("plant.eta_axial", eta_axial);
                Some(PlantModel::Nonlinear { ea, eta_axial })
            }
            "linear_softening" => {
                for (key, x) in [("plant.EA", p.ea), ("plant.eta_axial", p.eta_axial)] {
                    if let Some(x) = x {
                        v.push(key, x, "applies only with plant.model = \"nonlinear\"");
                    }
                }
                if p.tip_inertia != 0.0 {
                    v.push(
                        "plant.tip_inertia",
                        p.tip_inertia,
                        "must be 0 with plant.model = \"linear_softening\", which carries no rotary inertia",
                    );
                }
                if p.tip_offset != 0.0 {
                    v.push("plant.tip_offset", p.tip_offset, "must be 0 with plant.model = \"linear_softening\", which carries a point tip mass only");
                }
                Some(PlantModel::Softening)
            }
            other => {
                v.push(
                    "plant.model",
                    format!("\"{other}\""),
                    "must be \"linear\", \"nonlinear\" or \"linear_softening\"",
                );
                None
            }
        };
        let elements = ov.elements.unwrap_or(mesh.elements);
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
        let g = mesh.grading;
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
            if dt > t_end {
                v.push(
                    if ov.dt.is_some() { "--dt" } else { "time.dt" },
                    dt,
                    &format!(
                        "must not exceed t_end = {}: a run takes whole steps",
                        crate::short(t_end)
                    ),
                );
            }
            if steps > 1e10 {
                v.push(
                    if ov.dt.is_some() { "--dt" } else { "time.dt" },
                    dt,
                    &format!(
                        "gives {steps:.3e} steps to t_end = {}; at most 1e10",
                        crate::short(t_end)
                    ),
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

        let law = parse_law(&s.law, p.ir, s.initial.theta, 1 + more_specs.len(), &mut v);
        let mut more = beams::parse_more(&more_specs, p.ir, elements, mesh.elements, &mut v);
        let force_on = s
            .force
            .as_ref()
            .and_then(|f| beams::force_beam(f.beam, 1 + more.len(), &mut v));
        let force = s.force.as_ref().map(|f| {
            v.finite("force.f", f.f);
            let (l0, l) = match force_on {
                Some(k) if k >= 1 => (more[k - 1].params.l0, more[k - 1].params.l),
                _ => (l0, l),
            };
            let (lo, hi) = (l0, l0 + l);
            if !(f.x_f >= lo && f.x_f <= hi) {
                v.push(
                    "force.x_f",
                    f.x_f,
                    &format!(
                        "must lie on the beam, l0 <= x_f <= l0 + l = [{}, {}]",
                        crate::short(lo),
                        crate::short(hi)
                    ),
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
        if let Some(m @ (PlantModel::Nonlinear { .. } | PlantModel::Softening)) = model {
            if integrator_name != "newmark" {
                v.push(
                    ikey,
                    format!("\"{integrator_name}\""),
                    &format!(
                        "must be \"newmark\" with plant.model = \"{}\" (its energy-consistent midpoint scheme)",
                        m.name()
                    ),
                );
            }
            if ablation.any() {
                v.push(
                    "[numerics]",
                    ablation.describe(),
                    "the ablations belong to the linear model's steps",
                );
            }
        }
        if matches!(law, Some(LawChoice::Prescribed(_)))
            && model == Some(PlantModel::Linear)
            && !matches!(integrator, Some(Integrator::Newmark(_)))
        {
            v.push(
                "law.kind",
                "\"prescribed\"",
                &format!("runs with integrator = \"newmark\" or \"hht\" under the linear model, not \"{integrator_name}\""),
            );
        }
        let dt_key = if ov.dt.is_some() { "--dt" } else { "time.dt" };
        let implementation = s
            .implementation
            .as_ref()
            .and_then(|spec| parse_implementation(spec, dt, dt_key, model, &s.law.kind, &mut v));
        let uncertainty = s
            .uncertainty
            .as_ref()
            .map_or_else(Vec::new, |u| uncertainty::parse(u, text, &mut v));
        let mut plant = PlantParams {
            ir: p.ir,
            l0,
            l,
            ei,
            rho_a,
            eta,
            rayleigh_alpha: p.rayleigh_alpha,
            rayleigh_beta: p.rayleigh_beta,
            tip_mass: p.tip_mass,
            tip_inertia: p.tip_inertia,
            tip_offset: p.tip_offset,
            force,
        };
        let model_name = model.map(|m| m.name());
        let free_hub = beams::parse_hub(s.hub.as_ref(), model_name, &plant, &more, &mut v);
        let nonlinear = model.filter(|m| *m != PlantModel::Linear).map(|m| m.name());
        beams::check_several(&more, &plant, nonlinear, ablation.any(), &mut v);
        let sampled = implementation.is_some();
        beams::check_weights(
            law.as_ref(),
            nonlinear,
            sampled,
            ablation.any(),
            &plant,
            &mut v,
        );
        beams::place_force(force, force_on, &mut plant, &mut more);
        if has_beams {
            beams::rename_beam_1(&mut v.problems[first_beam_problem..]);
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
            plant,
            root_angle,
            more,
            model: model.expect("validated"),
            elements: elements as usize,
            grading: mesh.grading,
            config,
            initial: InitialState {
                theta: s.initial.theta,
                theta_dot: s.initial.theta_dot,
            },
            law: law.expect("validated"),
            implementation,
            uncertainty,
            free_hub,
        })
    }

    /// The law as it runs: the scenario's, wrapped in its digital implementation when the
    /// scenario has one.
    pub fn controller(&self) -> Box<dyn Controller> {
        let inner = self.law.controller();
        match self.implementation {
            Some(imp) => Box::new(Digital::new(
                inner,
                imp,
                self.config.dt,
                self.plant.ir,
                self.initial.theta,
                self.initial.theta_dot,
            )),
            None => inner,
        }
    }

    /// The plant on the scenario's (possibly graded) mesh.
    pub fn plant(&self) -> Plant {
        let more = self
            .more_meshes()
            .map(|(b, m)| (b.params.clone(), m, b.root_angle));
        Plant::with_beams(
            self.plant.clone(),
            self.mesh(),
            self.root_angle,
            more.collect(),
        )
    }

    /// Beam 1's (possibly graded) mesh.
    fn mesh(&self) -> Mesh {
        Mesh::graded(self.plant.l0, self.plant.l, self.elements, self.grading)
    }

    /// Beams 2, 3, ... with their meshes.
    fn more_meshes(&self) -> impl Iterator<Item = (&MoreBeam, Mesh)> {
        self.more.iter().map(|b| {
            let p = &b.params;
            (b, Mesh::graded(p.l0, p.l, b.elements, b.grading))
        })
    }

    /// The geometrically exact plant on the scenario's mesh, when the scenario asks for it.
    pub fn exact_plant(&self) -> Option<ExactPlant> {
        let mut e = self.exact_plant_pinned()?;
        e.root_angle = self.root_angle;
        if let Some(m) = self.free_hub {
            e.set_free_hub(m, self.initial.theta);
        }
        Some(e)
    }

    // The geometrically exact plant on a pinned hub.
    fn exact_plant_pinned(&self) -> Option<ExactPlant> {
        match self.model {
            PlantModel::Linear => None,
            PlantModel::Nonlinear { ea, eta_axial } => {
                let more = self.more_meshes().map(|(b, m)| {
                    let ea =
                        b.ea.expect("validated: every beam has EA under the nonlinear model");
                    (b.params.clone(), ea, b.eta_axial, m, b.root_angle)
                });
                let p = self.plant.clone();
                Some(ExactPlant::with_beams(
                    p,
                    ea,
                    eta_axial,
                    self.mesh(),
                    more.collect(),
                ))
            }
            PlantModel::Softening => {
                let more = self
                    .more_meshes()
                    .map(|(b, m)| (b.params.clone(), m, b.root_angle));
                Some(ExactPlant::softening_beams(
                    self.plant.clone(),
                    self.mesh(),
                    more.collect(),
                ))
            }
        }
    }

    /// A simulation of the scenario with its own configuration: set up and factored.
    pub fn simulation(&self) -> Result<Simulation, SimError> {
        Simulation::with_model(
            self.plant(),
            self.exact_plant(),
            self.controller(),
            self.initial,
            self.config,
        )
    }

    /// The embedded default scenario (Fig. 4).
    pub fn default_fig4(ov: &Overrides) -> Result<Self, ScenarioError> {
        Self::parse(DEFAULT_FIG4, "embedded fig4_pd.toml", "fig4_pd", ov)
    }
}

/// `k` with `x = k y` to a relative 1e-9 (so that 0.3 / 0.1 passes), if there is one.
fn multiple_of(x: f64, y: f64) -> Option<u64> {
    let r = x / y;
    let k = r.round();
    ((r - k).abs() <= 1e-9 * r.abs().max(1.0) && (0.0..1e15).contains(&k)).then_some(k as u64)
}

/// Validates `[implementation]` against the step `dt` (named `dt_key`).
fn parse_implementation(
    spec: &ImplementationSpec,
    dt: f64,
    dt_key: &str,
    model: Option<PlantModel>,
    kind: &str,
    v: &mut Validator,
) -> Option<Implementation> {
    let before = v.problems.len();
    let ts = spec.sample_period;
    v.positive("implementation.sample_period", ts);
    let dt_ok = dt.is_finite() && dt > 0.0;
    let not_a_multiple = |v: &mut Validator, key: &str, x: f64| {
        v.push(
            key,
            x,
            &format!(
                "must be an integer multiple of {dt_key} = {} (it is {} steps)",
                crate::short(dt),
                crate::short(x / dt)
            ),
        )
    };
    if ts.is_finite() && ts > 0.0 && dt_ok && multiple_of(ts, dt).is_none_or(|k| k == 0) {
        not_a_multiple(v, "implementation.sample_period", ts);
    }
    let delay = spec.delay.unwrap_or(0.0);
    if v.finite("implementation.delay", delay) {
        if !(delay >= 0.0 && delay <= ts * (1.0 + 1e-9)) {
            v.push(
                "implementation.delay",
                delay,
                &format!(
                    "must satisfy 0 <= delay <= sample_period = {}",
                    crate::short(ts)
                ),
            );
        } else if dt_ok && delay > 0.0 && multiple_of(delay, dt).is_none() {
            not_a_multiple(v, "implementation.delay", delay);
        }
    }
    if let Some(l) = spec.torque_limit {
        v.positive("implementation.torque_limit", l);
    }
    if let Some(q) = spec.angle_resolution {
        v.positive("implementation.angle_resolution", q);
    }
    let rate_noise = spec.rate_noise.unwrap_or(0.0);
    let force_noise = spec.force_noise.unwrap_or(0.0);
    v.non_negative("implementation.rate_noise", rate_noise);
    v.non_negative("implementation.force_noise", force_noise);
    let noisy = rate_noise > 0.0 || force_noise > 0.0;
    let seed = match spec.seed {
        Some(s) if s < 0 => {
            v.push("implementation.seed", s, "must be an integer >= 0");
            0
        }
        Some(s) => s as u64,
        None if noisy => {
            v.push(
                "implementation.seed",
                "(missing)",
                "is required with rate_noise or force_noise > 0, so that the run can be reproduced",
            );
            0
        }
        None => 0,
    };
    let discretization = match spec.discretization.as_deref() {
        None | Some("zoh") => Discretization::Zoh,
        Some("tustin") => Discretization::Tustin,
        Some(other) => {
            v.push(
                "implementation.discretization",
                format!("\"{other}\""),
                "must be \"zoh\" (the exact zero-order hold, the default) or \"tustin\"",
            );
            Discretization::Zoh
        }
    };
    if let Some(m) = model.filter(|m| *m != PlantModel::Linear) {
        v.push(
            "[implementation]",
            "(set)",
            &format!(
                "runs with plant.model = \"linear\" for now, not \"{}\": the geometrically exact step records mid-step root forces, not the T at t_k- a sample needs",
                m.name()
            ),
        );
    }
    if matches!(kind, "multiplier" | "prescribed" | "open_loop") {
        v.push(
            "[implementation]",
            "(set)",
            &format!("applies to a feedback law; law.kind = \"{kind}\" reads no sensors or changes its own parameters"),
        );
    }
    (v.problems.len() == before).then_some(Implementation {
        sample_period: ts,
        delay,
        torque_limit: spec.torque_limit,
        angle_resolution: spec.angle_resolution,
        rate_noise,
        force_noise,
        seed,
        discretization,
    })
}

#[cfg(test)]
mod tests;
