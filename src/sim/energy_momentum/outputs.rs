//! What the energy-consistent step records beyond the common signals (beams 2, 3, ...'s
//! axial ones, a free hub's position), the further roots' forces, and a free hub's bordered
//! rows in its matrices.

use crate::plant::{dot, ExactPlant};
use crate::sim::beams::MAX_BEAMS;
use crate::sim::stepper::State;
use slewlab_solvers::bordered::BorderedBuilder;

/// The signals this stepper records beside the common ones; with several beams, beams 2, 3,
/// ...'s axial ones follow ([`signals_for`]).
pub const SIGNALS: &[(&str, &str, &str)] = ALL_SIGNALS.split_at(4).0;

macro_rules! axial_signals {
    ([$($hub:expr),*] $($i:literal),*) => {
        [
    (
        "beam/tip_axial",
        "m",
        "u(l0 + l): the tip's axial displacement in the hub frame",
    ),
    (
        "beam/root_axial_force",
        "N",
        "axial root force N0, tension positive: minus the clamp's reaction on u_0 (mid-step)",
    ),
    (
        "lyapunov/force_power",
        "W",
        "the point force's power that U leaves out, f thetadot u(x_f) (mid-step)",
    ),
    (
        "newton/iterations",
        "1",
        "Newton iterations of the step (solves)",
    ),
    $($hub,)*
    $(
        (
            concat!("beam/", $i, "/tip_axial"),
            "m",
            "beam's u(l0 + l), along its own axis",
        ),
        (
            concat!("beam/", $i, "/root_axial_force"),
            "N",
            "beam's axial root force, tension positive (mid-step)",
        ),
    )*
        ]
    };
}

const ALL_SIGNALS: [(&str, &str, &str); 4 + 2 * (MAX_BEAMS - 1)] =
    axial_signals!([] 2, 3, 4, 5, 6, 7, 8);

/// A free hub's signals, after the first four.
pub(super) const HUB_SIGNALS: [(&str, &str, &str); 5] = [
    (
        "hub/x",
        "m",
        "the hub centre's inertial x (free hub; it starts at the origin)",
    ),
    (
        "hub/y",
        "m",
        "the hub centre's inertial y (free hub)",
    ),
    (
        "hub/vx",
        "m/s",
        "the hub centre's inertial velocity, x (free hub)",
    ),
    (
        "hub/vy",
        "m/s",
        "the hub centre's inertial velocity, y (free hub)",
    ),
    (
        "lyapunov/H_translation",
        "J",
        "the hub's translational kinetic energy 1/2 m_h |v_h|^2, part of lyapunov/H_beam (free hub)",
    ),
];

const FREE_SIGNALS: [(&str, &str, &str); 9 + 2 * (MAX_BEAMS - 1)] = axial_signals!(
    [HUB_SIGNALS[0], HUB_SIGNALS[1], HUB_SIGNALS[2], HUB_SIGNALS[3], HUB_SIGNALS[4]]
    2, 3, 4, 5, 6, 7, 8
);

/// The stepper's signals for a hub with `beams` beams, `free` or pinned.
pub fn signals_for(
    beams: usize,
    free: bool,
) -> &'static [(&'static str, &'static str, &'static str)] {
    if free {
        &FREE_SIGNALS[..9 + 2 * (beams - 1)]
    } else {
        &ALL_SIGNALS[..4 + 2 * (beams - 1)]
    }
}

/// Every root's forces `(S0, M0)` from its clamped rows of `g` into `st` (beam 1's as
/// `st.s0`, `st.m0`), with the levers `jr` (`J r_m` in a step, `J r` at an instant): the
/// moment's lever on `w'_0` is `1 + u'_0`. And the stepper's further signals at `st`: a free
/// hub's, then beams 2, 3, ...'s axial ones.
pub(super) fn root_forces(
    p: &ExactPlant,
    g: &[f64],
    jr: &[f64],
    st: &mut State,
    signals: &mut [f64],
) {
    st.s0 = g[2];
    st.m0 = -jr[3] * g[3];
    let (theta, q, qd) = (st.theta, &st.q, &st.qd);
    let signals = match &p.free_hub {
        Some(f) => {
            let x = p.hub_position(theta, q);
            let v = p.hub_velocity(qd);
            let e = 0.5 * f.hub_mass * (v[0] * v[0] + v[1] * v[1]);
            // Hub components to inertial.
            let (sn, cs) = theta.sin_cos();
            let vi = [cs * v[0] - sn * v[1], sn * v[0] + cs * v[1]];
            signals[..5].copy_from_slice(&[x[0], x[1], vi[0], vi[1], e]);
            &mut signals[5..]
        }
        None => signals,
    };
    for (k, (r, s)) in st
        .more_roots
        .iter_mut()
        .zip(signals.chunks_exact_mut(2))
        .enumerate()
    {
        let o = p.offset_of(k + 1);
        *r = (g[o + 2], -jr[o + 3] * g[o + 3]);
        s[0] = p.tip_of(k + 1, q).1;
        s[1] = -g[o];
    }
}

/// The border's unknowns of the frozen Newton matrix: the hub rate, the torque, the law's
/// `ns` states and a free hub's two rows. The tip bodies' multipliers follow them in the
/// instantaneous system; the step eliminates them apart (`tips`).
pub(super) fn border(p: &ExactPlant, ns: usize) -> usize {
    2 + ns + free_rows(p)
}

/// Each tip body's constraint rows and multiplier columns from `first` on, with the
/// gradients at `q`: `G^T lambda` in the force rows, `G dq` (or `G V_t`) in its own.
pub(super) fn tip_rows(
    p: &ExactPlant,
    b: &mut BorderedBuilder,
    band_of: &[Option<usize>],
    q: &[f64],
    first: usize,
) {
    for (j, t) in p.tips.iter().enumerate() {
        for (c, row) in t.gradients(q).iter().enumerate() {
            let r = first + 2 * j + c;
            for (&i, &gi) in t.dofs().iter().zip(row) {
                let bi = band_of[i].expect("a tip body's DOFs are free");
                b.add(bi, r, gi);
                b.add(r, bi, gi);
            }
        }
    }
}

/// The bordered rows of a free hub: 0 or 2.
pub(super) fn free_rows(p: &ExactPlant) -> usize {
    if p.free_hub.is_some() {
        2
    } else {
        0
    }
}

/// The free hub's rank-2 mass term `-B B^T / m` in a bordered matrix (see
/// [`crate::plant::exact::FreeHub`]), through two unknowns `s = B^T (the mass's argument)`:
/// rows `s - sum_j coef(B_j, (J B)_j) x_j - (B . col) x_hub = 0` over the free DOFs `j`, and
/// columns `-B_i / m` in the beam rows (`-(J r)_c B_c / m` summed in the hub row over the
/// constrained ones). `at = (first row of s, hub)`; `col` is the hub column's argument.
#[allow(clippy::too_many_arguments)]
pub(super) fn free_hub_rows(
    p: &ExactPlant,
    b: &mut BorderedBuilder,
    free: &[usize],
    band_of: &[Option<usize>],
    constrained: &[usize],
    jr: &[f64],
    at: (usize, usize),
    coef: impl Fn((f64, f64)) -> f64,
    col: &[f64],
) {
    let Some(f) = &p.free_hub else { return };
    let (s0, hub) = at;
    for k in 0..2 {
        let (bk, jbk) = (&f.b[k], &f.jb[k]);
        let row = s0 + k;
        b.add(row, row, 1.0);
        for (band, &i) in free.iter().enumerate() {
            b.add(band, row, -bk[i] / f.total);
            b.add(row, band, -coef((bk[i], jbk[i])));
        }
        let lever: f64 = constrained.iter().map(|&c| jr[c] * bk[c]).sum();
        b.add(hub, row, -lever / f.total);
        b.add(row, hub, -dot(bk, col));
    }
    debug_assert!(free.iter().all(|&i| band_of[i].is_some()));
}
