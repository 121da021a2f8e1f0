//! The `[law]` table: one parser per law of the paper, each checking its keys and building
//! the [`crate::control::Controller`].

use super::spec::*;
use super::validator::Validator;
use crate::control::{
    CommandPrefilter, ConstantGain, Controller, DiscreteMultiplier, HubProfile, IntegralAction,
    LowPassRate, LuenbergerObserver, MinimalObserver, OpenLoop, PositiveRealFilter, Prefilter,
    Prescribed, StateSpaceLaw, StateSpaceSpec, TorqueTable, WeightedGain,
};
use nalgebra::DMatrix;

/// The law a scenario asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum LawChoice {
    ConstantGain(ConstantGain),
    OpenLoop(OpenLoop),
    LowPass(LowPassRate),
    Observer(MinimalObserver),
    Prefilter(Prefilter),
    /// Eq. 71 with a weight per beam (`b` a list whose entries differ).
    Weighted(WeightedGain),
    Integral(IntegralAction),
    Multiplier(DiscreteMultiplier),
    /// A general state-space law of Sec. III (filter, observer, prefilter or a combination).
    StateSpace(Box<StateSpaceLaw>),
    /// The hub driven along a profile.
    Prescribed(Prescribed),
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
            LawChoice::Weighted(c) => Box::new(c.clone()),
            LawChoice::Integral(c) => Box::new(*c),
            LawChoice::Multiplier(c) => Box::new(*c),
            LawChoice::StateSpace(c) => Box::new((**c).clone()),
            LawChoice::Prescribed(c) => Box::new(c.clone()),
        }
    }
}

// `theta0` (the initial angle) is where the prefilter starts; `ir` is the hub inertia the
// observer is designed with; `beams` is how many beams a list of weights `b` must cover.
pub(super) fn parse_law(
    l: &LawSpec,
    ir: f64,
    theta0: f64,
    beams: usize,
    v: &mut Validator,
) -> Option<LawChoice> {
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
        // A list of weights: `weights` checks every entry and the length.
        if let (true, Some(OneOrMany::Many(_)), Some(x)) = (name == "b", &l.b, value) {
            got.insert(name, x);
            continue;
        }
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
    if l.profile.is_some() && l.kind != "prescribed" {
        v.push(
            "law.profile",
            "(set)",
            &format!("is not a parameter of kind \"{}\"", l.kind),
        );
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
    // Before the general laws' return: they refuse a list here.
    let weights = weights(l, beams, v);
    if general || l.kind == "combined" {
        return parse_state_space(l, (a, b, c, got.get("k").copied()), ir, theta0, v);
    }
    Some(match l.kind.as_str() {
        "constant_gain" => match weights {
            Some(b) if b.iter().any(|&x| x != b[0]) => {
                LawChoice::Weighted(WeightedGain { a, b, c, k })
            }
            _ => LawChoice::ConstantGain(ConstantGain { a, b, c, k }),
        },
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
        "prescribed" => {
            match l.profile.as_deref() {
                Some("spinup") => {}
                other => {
                    v.push(
                        "law.profile",
                        other.map_or("(missing)".into(), |p| format!("\"{p}\"")),
                        "must be \"spinup\" (with Omega_s and T_s); tables of (t, theta, \
                         thetadot, thetaddot) are not available yet",
                    );
                    return None;
                }
            }
            LawChoice::Prescribed(Prescribed {
                profile: HubProfile::Spinup {
                    omega_s: g("Omega_s"),
                    t_s: g("T_s"),
                },
            })
        }
        other => unreachable!("kind {other} is listed in LAW_KEYS but has no constructor"),
    })
}

/// `b` as a list, one weight per beam (Eq. 4, issue 28), checked: only Eq. 71 takes one,
/// since its `T` enters the output row alone; every entry follows `b`'s rule. `None` for one
/// number. A list whose entries are all equal is one weight: [`parse_law`] makes it one.
fn weights(l: &LawSpec, beams: usize, v: &mut Validator) -> Option<Vec<f64>> {
    let Some(OneOrMany::Many(list)) = &l.b else {
        return None;
    };
    let shown = format!(
        "[{}]",
        list.iter()
            .map(|x| crate::short(*x))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let general = l.filter.is_some() || l.observer.is_some() || l.prefilter.is_some();
    if l.kind != "constant_gain" || general {
        v.push(
            "law.b",
            shown.as_str(),
            &format!(
                "a list (one weight per beam) is taken by kind \"constant_gain\" only, whose T enters the torque alone; kind \"{}\" takes one number",
                l.kind
            ),
        );
        return None;
    }
    if list.len() != beams {
        v.push(
            "law.b",
            shown.as_str(),
            &format!(
                "must have one weight per beam: {beams} entr{} for the {beams} beam{} here",
                if beams == 1 { "y" } else { "ies" },
                if beams == 1 { "" } else { "s" }
            ),
        );
        return None;
    }
    for (i, &x) in list.iter().enumerate() {
        if !(x > 0.0 && x.is_finite()) {
            v.push(
                "law.b",
                shown.as_str(),
                &format!(
                    "entry {} = {}: every weight must be a finite number > 0",
                    i + 1,
                    x
                ),
            );
            return None;
        }
    }
    Some(list.clone())
}

/// Which blocks each kind may have.
pub(super) fn blocks_allowed(kind: &str) -> Option<[bool; 3]> {
    match kind {
        "pr_filter" => Some([true, false, false]),
        "observer" => Some([false, true, false]),
        "prefilter" => Some([false, false, true]),
        "combined" => Some([true, true, true]),
        _ => None,
    }
}

pub(super) fn parse_state_space(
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
pub(super) fn square(key: &str, rows: &[Vec<f64>], v: &mut Validator) -> Option<DMatrix<f64>> {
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

pub(super) fn matrix(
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

pub(super) fn vector(key: &str, x: &[f64], n: usize, v: &mut Validator) -> Option<Vec<f64>> {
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

pub(super) fn required<'a, T>(
    key: &str,
    x: &'a Option<T>,
    what: &str,
    v: &mut Validator,
) -> Option<&'a T> {
    if x.is_none() {
        v.push(key, "(missing)", &format!("is required {what}"));
    }
    x.as_ref()
}

/// Refuses keys of the other form of a block (a preset key in a matrix block, or the reverse).
pub(super) fn refuse(key: &str, set: bool, why: &str, v: &mut Validator) {
    if set {
        v.push(key, "(set)", why);
    }
}

pub(super) fn parse_filter(f: &FilterSpec, v: &mut Validator) -> Option<PositiveRealFilter> {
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

pub(super) fn parse_observer(o: &ObserverSpec, v: &mut Validator) -> Option<LuenbergerObserver> {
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

pub(super) fn parse_prefilter(
    p: &PrefilterSpec,
    theta0: f64,
    v: &mut Validator,
) -> Option<CommandPrefilter> {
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

pub(super) fn open_loop_table(l: &LawSpec, v: &mut Validator) -> TorqueTable {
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
