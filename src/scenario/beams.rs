//! `[[beam]]`: a hub carrying several beams (issue 28).
//!
//! ```toml
//! [plant]
//! Ir = 0.25                 # the hub (and, optionally, model)
//! [[beam]]                  # beam 1; the paper's plant is one beam in [plant] and [mesh]
//! root_angle = 0.0          # rad, in the hub frame (default 0)
//! l0 = 0.1                  # root radius, m
//! l = 1.0
//! EI = 0.045
//! rhoA = 0.2
//! eta = 0.005
//! elements = 64
//! grading = 0.25            # optional, as mesh.grading
//! # optional: rayleigh_alpha, rayleigh_beta, tip_mass, tip_inertia, tip_offset, as in [plant]
//! [[beam]]                  # beam 2, and so on
//! root_angle = 3.141592653589793
//! ...
//! ```
//!
//! Beam 1's entry takes the place of `[plant]`'s beam keys and `[mesh]`, and its problems
//! are reported as `beam.1.KEY`. Each beam's `w`, `S0` and `M0` are in its own frame: `x`
//! along the beam from the hub centre, `w` counterclockwise. `--elements N` sets beam 1's
//! count and scales the others' in proportion.

use super::law::LawChoice;
use super::spec::{BeamSpec, HubSpec, MeshSpec, ScenarioSpec, MAX_ELEMENTS};
use super::validator::{Problem, Validator};
use crate::plant::{PlantParams, PointForce};
use crate::sim::beams::MAX_BEAMS;

/// A beam after the first, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct MoreBeam {
    /// Its parameters (`ir` is the hub's, unused here).
    pub params: PlantParams,
    pub root_angle: f64,
    pub elements: usize,
    pub grading: f64,
    /// Its axial stiffness and Kelvin-Voigt time of the stretch (the nonlinear model's).
    pub ea: Option<f64>,
    pub eta_axial: f64,
}

/// The beam keys of `[plant]`, which `[[beam]]` takes over.
const BEAM_KEYS: [&str; 5] = ["l0", "l", "EI", "rhoA", "eta"];

/// Moves beam 1 of `[[beam]]` into `[plant]` and `[mesh]`, so that the rest of the parse
/// reads one beam as it always has; without `[[beam]]`, checks that `[plant]` and `[mesh]`
/// have the beam. Returns whether the file has `[[beam]]`, beam 1's root angle and the
/// other beams' entries.
pub(super) fn normalize(s: &mut ScenarioSpec, v: &mut Validator) -> (bool, f64, Vec<BeamSpec>) {
    let p = &mut s.plant;
    let given = [p.l0, p.l, p.ei, p.rho_a, p.eta];
    let Some(beams) = s.beam.take().filter(|b| !b.is_empty()) else {
        for (key, x) in BEAM_KEYS.iter().zip(given) {
            if x.is_none() {
                v.push(
                    &format!("plant.{key}"),
                    "(missing)",
                    "is required (or give the beams as [[beam]])",
                );
            }
        }
        if s.mesh.is_none() {
            v.push(
                "[mesh]",
                "(missing)",
                "is required (or give the beams as [[beam]], each with its elements)",
            );
        }
        return (false, 0.0, Vec::new());
    };
    for (key, x) in BEAM_KEYS.iter().zip(given) {
        if let Some(x) = x {
            v.push(
                &format!("plant.{key}"),
                x,
                "belongs to each [[beam]] when the file has [[beam]]",
            );
        }
    }
    if s.mesh.is_some() {
        v.push(
            "[mesh]",
            "(set)",
            "each [[beam]] has its own elements and grading when the file has [[beam]]",
        );
    }
    for (key, x) in [
        ("rayleigh_alpha", p.rayleigh_alpha),
        ("rayleigh_beta", p.rayleigh_beta),
        ("tip_mass", p.tip_mass),
        ("tip_inertia", p.tip_inertia),
        ("tip_offset", p.tip_offset),
    ] {
        if x != 0.0 {
            v.push(
                &format!("plant.{key}"),
                x,
                "belongs to each [[beam]] when the file has [[beam]]",
            );
        }
    }
    for (key, x) in [("EA", p.ea), ("eta_axial", p.eta_axial)] {
        if let Some(x) = x {
            v.push(
                &format!("plant.{key}"),
                x,
                "belongs to each [[beam]] when the file has [[beam]]",
            );
        }
    }
    let mut beams = beams.into_iter();
    let b1 = beams.next().expect("one beam at least");
    v.finite("beam.1.root_angle", b1.root_angle);
    (p.l0, p.l, p.ei, p.rho_a, p.eta) = (
        Some(b1.l0),
        Some(b1.l),
        Some(b1.ei),
        Some(b1.rho_a),
        Some(b1.eta),
    );
    (p.rayleigh_alpha, p.rayleigh_beta) = (b1.rayleigh_alpha, b1.rayleigh_beta);
    (p.tip_mass, p.tip_inertia, p.tip_offset) = (b1.tip_mass, b1.tip_inertia, b1.tip_offset);
    (p.ea, p.eta_axial) = (b1.ea, b1.eta_axial);
    s.mesh = Some(MeshSpec {
        elements: b1.elements,
        grading: b1.grading,
    });
    (true, b1.root_angle, beams.collect())
}

/// Validates beams 2, 3, ... (`more`, in file order), with their problems as `beam.K.KEY`.
/// `elements` is beam 1's count as run and `elements_1` as written: `--elements` scales the
/// others in proportion.
pub(super) fn parse_more(
    more: &[BeamSpec],
    ir: f64,
    elements: i64,
    elements_1: i64,
    v: &mut Validator,
) -> Vec<MoreBeam> {
    if more.len() + 1 > MAX_BEAMS {
        v.push(
            "[[beam]]",
            more.len() + 1,
            &format!("a hub carries at most {MAX_BEAMS} beams"),
        );
    }
    more.iter()
        .enumerate()
        .map(|(i, b)| {
            let k = |key: &str| format!("beam.{}.{key}", i + 2);
            v.finite(&k("root_angle"), b.root_angle);
            v.non_negative(&k("l0"), b.l0);
            v.positive(&k("l"), b.l);
            v.positive(&k("EI"), b.ei);
            v.positive(&k("rhoA"), b.rho_a);
            v.non_negative(&k("eta"), b.eta);
            v.non_negative(&k("rayleigh_alpha"), b.rayleigh_alpha);
            v.non_negative(&k("rayleigh_beta"), b.rayleigh_beta);
            v.non_negative(&k("tip_mass"), b.tip_mass);
            v.non_negative(&k("tip_inertia"), b.tip_inertia);
            v.non_negative(&k("tip_offset"), b.tip_offset);
            // Whether the model takes them is `check_several`'s.
            if let Some(x) = b.ea {
                v.positive(&k("EA"), x);
            }
            v.non_negative(&k("eta_axial"), b.eta_axial.unwrap_or(0.0));
            if !(b.grading > 0.0 && b.grading <= 1.0) {
                v.push(
                    &k("grading"),
                    b.grading,
                    "must satisfy 0 < grading <= 1 (1 = uniform)",
                );
            }
            let mut n = b.elements;
            if !(1..=MAX_ELEMENTS as i64).contains(&n) {
                v.push(
                    &k("elements"),
                    n,
                    &format!("must be an integer with 1 <= elements <= {MAX_ELEMENTS}"),
                );
            } else if elements != elements_1 && elements_1 >= 1 {
                // --elements: the same refinement on every beam.
                n = ((n as f64 * elements as f64 / elements_1 as f64).round() as i64)
                    .clamp(1, MAX_ELEMENTS as i64);
            }
            MoreBeam {
                params: PlantParams {
                    ir,
                    l0: b.l0,
                    l: b.l,
                    ei: b.ei,
                    rho_a: b.rho_a,
                    eta: b.eta,
                    rayleigh_alpha: b.rayleigh_alpha,
                    rayleigh_beta: b.rayleigh_beta,
                    tip_mass: b.tip_mass,
                    tip_inertia: b.tip_inertia,
                    tip_offset: b.tip_offset,
                    force: None,
                },
                root_angle: b.root_angle,
                elements: n.max(1) as usize,
                grading: b.grading,
                ea: b.ea,
                eta_axial: b.eta_axial.unwrap_or(0.0),
            }
        })
        .collect()
}

/// What a weight per beam ([`LawChoice::Weighted`]) runs with: the linear model's steps,
/// which give each beam's `T_i` from its root rows inside the implicit solve. The
/// geometrically exact step, a sampled law (its sensor reads the total `T`), the ablations
/// and mass-proportional damping (its dissipation is not split by beam) are refused.
pub(super) fn check_weights(
    law: Option<&LawChoice>,
    model: Option<&str>,
    sampled: bool,
    ablation: bool,
    beam_1: &PlantParams,
    v: &mut Validator,
) {
    if !matches!(law, Some(LawChoice::Weighted(_))) {
        return;
    }
    let why = "a weight per beam (law.b a list) runs with the linear model";
    if let Some(m) = model {
        v.push(
            "plant.model",
            format!("\"{m}\""),
            &format!("{why}; the geometrically exact step takes one weight b"),
        );
    }
    if sampled {
        v.push(
            "[implementation]",
            "(set)",
            &format!("{why}, continuous: a sampled law's sensor reads the total T"),
        );
    }
    if ablation {
        v.push(
            "[numerics]",
            "(set)",
            &format!("{why}, without the ablations"),
        );
    }
    if beam_1.rayleigh_alpha != 0.0 {
        v.push(
            "plant.rayleigh_alpha",
            beam_1.rayleigh_alpha,
            &format!(
                "{why}, without mass-proportional damping (its dissipation is not split by beam)"
            ),
        );
    }
}

/// What several beams cannot run with yet, each a problem naming its key: `more` holds
/// beams 2, ...; `beam_1` is beam 1's parameters. `nonlinear` is the plant's model name
/// when it is not the linear one.
pub(super) fn check_several(
    more: &[MoreBeam],
    beam_1: &PlantParams,
    model: Option<&str>,
    ablation: bool,
    v: &mut Validator,
) {
    if more.is_empty() {
        return;
    }
    for (i, b) in more.iter().enumerate() {
        let k = |key: &str| format!("beam.{}.{key}", i + 2);
        match model {
            Some("nonlinear") => {
                if b.ea.is_none() {
                    v.push(
                        &k("EA"),
                        "(missing)",
                        "the nonlinear model needs each beam's axial stiffness EA (N) > 0",
                    );
                }
            }
            _ => {
                let what = model.map_or("linear".to_string(), |m| format!("\"{m}\""));
                if let Some(x) = b.ea {
                    v.push(
                        &k("EA"),
                        x,
                        &format!("applies only with plant.model = \"nonlinear\", not {what}"),
                    );
                }
                if b.eta_axial != 0.0 {
                    v.push(
                        &k("eta_axial"),
                        b.eta_axial,
                        &format!("applies only with plant.model = \"nonlinear\", not {what}"),
                    );
                }
            }
        }
        // The geometrically exact model carries a tip body (a director with its constraints);
        // the softening model, the classic linearization, a point mass only.
        if let Some(m @ "linear_softening") = model {
            if b.params.tip_inertia != 0.0 {
                v.push(&k("tip_inertia"), b.params.tip_inertia, &format!("must be 0 with plant.model = \"{m}\": the model carries a point tip mass only"));
            }
            if b.params.tip_offset != 0.0 {
                v.push(&k("tip_offset"), b.params.tip_offset, &format!("must be 0 with plant.model = \"{m}\": the model carries a point tip mass only"));
            }
        }
    }
    if ablation {
        v.push(
            "[numerics]",
            "(set)",
            "the ablations belong to the one-beam plant",
        );
    }
    for (i, b) in std::iter::once(beam_1)
        .chain(more.iter().map(|b| &b.params))
        .enumerate()
    {
        if b.rayleigh_alpha != beam_1.rayleigh_alpha {
            v.push(
                &format!("beam.{}.rayleigh_alpha", i + 1),
                b.rayleigh_alpha,
                &format!(
                    "must equal beam 1's ({}): several beams take one mass-proportional damping",
                    crate::short(beam_1.rayleigh_alpha)
                ),
            );
        }
    }
}

/// The point force on its beam: `force.beam` (1-based) names it. Returns the beam's index
/// (0-based) when it is valid.
pub(super) fn force_beam(beam: Option<i64>, beams: usize, v: &mut Validator) -> Option<usize> {
    match beam {
        None => Some(0),
        Some(k) if k >= 1 && k as usize <= beams => Some(k as usize - 1),
        Some(k) => {
            v.push(
                "force.beam",
                k,
                &format!("must name a beam, 1 <= beam <= {beams}"),
            );
            None
        }
    }
}

/// With `[[beam]]`, beam 1's problems name it as `beam.1.KEY`, as written in the file.
pub(super) fn rename_beam_1(problems: &mut [Problem]) {
    for p in problems {
        let key = p.key.as_str();
        let renamed = match key.strip_prefix("plant.") {
            Some(k) if !matches!(k, "Ir" | "model") => Some(format!("beam.1.{k}")),
            _ => key.strip_prefix("mesh.").map(|k| format!("beam.1.{k}")),
        };
        if let Some(r) = renamed {
            p.key = r;
        }
    }
}

/// `(f, x_f)` as the plant's point force on beam 1 or on another.
pub(super) fn place_force(
    force: Option<PointForce>,
    on: Option<usize>,
    beam_1: &mut PlantParams,
    more: &mut [MoreBeam],
) {
    match (force, on) {
        (Some(f), Some(k)) if k >= 1 && k <= more.len() => {
            beam_1.force = None;
            more[k - 1].params.force = Some(f);
        }
        _ => {}
    }
}

/// Validates `[hub]`: a free hub needs its mass, the geometrically exact model, and no
/// external force on the system (no point force, no drag on the absolute velocity), so
/// that its centre of mass stays put. Returns the free hub's mass.
pub(super) fn parse_hub(
    hub: Option<&HubSpec>,
    model: Option<&str>,
    beam_1: &PlantParams,
    more: &[MoreBeam],
    v: &mut Validator,
) -> Option<f64> {
    let h = hub?;
    if !h.free {
        if let Some(m) = h.mass {
            v.push("hub.mass", m, "applies only with hub.free = true");
        }
        return None;
    }
    let before = v.problems.len();
    match h.mass {
        Some(m) => v.positive("hub.mass", m),
        None => v.push(
            "hub.mass",
            "(missing)",
            "a free hub needs its mass (kg) > 0",
        ),
    }
    if let Some(m) = model.filter(|m| *m != "nonlinear") {
        v.push(
            "hub.free",
            "true",
            &format!("a free hub belongs to the geometrically exact model (plant.model = \"nonlinear\"), not \"{m}\": the rigid rotation of unequal beams moves the hub nonlinearly in theta"),
        );
    }
    let forced = beam_1.force.is_some() || more.iter().any(|b| b.params.force.is_some());
    if forced {
        v.push("[force]", "(set)", "a free hub takes no point force: it would move the system's centre of mass, which the free hub's model holds fixed");
    }
    for (i, a) in std::iter::once(beam_1.rayleigh_alpha)
        .chain(more.iter().map(|b| b.params.rayleigh_alpha))
        .enumerate()
    {
        if a != 0.0 {
            let key = if more.is_empty() {
                "plant.rayleigh_alpha".to_string()
            } else {
                format!("beam.{}.rayleigh_alpha", i + 1)
            };
            v.push(
                &key,
                a,
                "must be 0 with a free hub: a drag on the absolute velocity is an external force",
            );
        }
    }
    (v.problems.len() == before).then(|| h.mass.unwrap_or(0.0))
}
