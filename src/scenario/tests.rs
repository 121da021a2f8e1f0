use super::*;
use crate::control::ConstantGain;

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

const NONLINEAR: &str = include_str!("../../data/scenarios/fig4_nonlinear.toml");

fn problems(text: &str) -> Vec<Problem> {
    match Scenario::parse(text, "t.toml", "t", &Overrides::default()) {
        Err(ScenarioError::Invalid { problems, .. }) => problems,
        other => panic!("expected problems, got {other:?}"),
    }
}

#[test]
fn the_nonlinear_model_is_read_with_its_keys() {
    let s = Scenario::parse(NONLINEAR, "t.toml", "t", &Overrides::default()).unwrap();
    assert_eq!(
        s.model,
        PlantModel::Nonlinear {
            ea: 1e4,
            eta_axial: 0.0
        }
    );
    assert!(s.exact_plant().is_some());
    let d = Scenario::default_fig4(&Overrides::default()).unwrap();
    assert_eq!(d.model, PlantModel::Linear);
    assert!(d.exact_plant().is_none());
}

#[test]
fn the_nonlinear_model_refuses_what_it_cannot_carry() {
    let p = problems(
        &NONLINEAR
            .replace("EA = 1.0e4 ", "")
            .replace("eta_axial = 0.0", "eta_axial = -1.0")
            .replace("integrator = \"newmark\"", "integrator = \"radau\""),
    );
    let keys: Vec<_> = p.iter().map(|p| p.key.as_str()).collect();
    assert_eq!(
        keys,
        ["plant.EA", "plant.eta_axial", "time.integrator"],
        "{p:?}"
    );
    // EA means nothing to the linear model, whose prescribed hub needs the Newmark family.
    let p = problems(&DEFAULT_FIG4.replace("eta = 0.005", "eta = 0.005\nEA = 1.0"));
    assert_eq!(p[0].key, "plant.EA");
    let kane = include_str!("../../data/scenarios/spinup_kane.toml");
    let p = problems(
        &kane
            .replace("model = \"nonlinear\"", "model = \"linear\"")
            .replace("EA = 2.8e7", "")
            .replace("integrator = \"newmark\"", "integrator = \"radau\""),
    );
    assert_eq!(p[0].key, "law.kind", "{p:?}");
    assert!(p[0].rule.contains("\"newmark\" or \"hht\""), "{}", p[0]);
    let p = problems(&kane.replace("profile = \"spinup\"", "profile = \"ramp\""));
    assert_eq!(p[0].key, "law.profile", "{p:?}");
    let p = problems(&kane.replace("model = \"nonlinear\"", "model = \"exact\""));
    assert_eq!(p[0].key, "plant.model", "{p:?}");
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
