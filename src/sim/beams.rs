//! What a run records of each beam when the hub carries several (issue 28): its root
//! forces, its tip deflection and its `H_beam`, under `beam/<i>/` with `i` 1-based as in the
//! file. The one-beam plant keeps its paths (`beam/root_shear`, ...), which with several
//! beams are beam 1's.

use super::stepper::State;
use crate::plant::Mechanics;

/// Most beams a hub carries: the recorded paths are static.
pub const MAX_BEAMS: usize = 8;

macro_rules! beam_signals {
    ($($i:literal),*) => {
        [$([
            (
                concat!("beam/", $i, "/root_shear"),
                "N",
                "beam's root shear S0 in its own frame, by reaction recovery",
            ),
            (
                concat!("beam/", $i, "/root_moment"),
                "N m",
                "beam's root moment M0 in its own frame, by reaction recovery; T_i = l0_i S0_i - M0_i",
            ),
            (
                concat!("beam/", $i, "/tip_deflection"),
                "m",
                "beam's w(l0 + l), counterclockwise in its own frame",
            ),
            (
                concat!("beam/", $i, "/H_beam"),
                "J",
                "beam's Hamiltonian: kinetic, strain and point-force energy (lyapunov/H_beam is their sum)",
            ),
        ]),*]
    };
}

/// Each beam's signals, `(path, units, description)`.
pub const BEAM_SIGNALS: [[(&str, &str, &str); 4]; MAX_BEAMS] =
    beam_signals!(1, 2, 3, 4, 5, 6, 7, 8);

/// The signals recorded per beam: none for one beam.
pub fn signals(p: &dyn Mechanics) -> Vec<(&'static str, &'static str, &'static str)> {
    if p.beam_count() == 1 {
        return Vec::new();
    }
    BEAM_SIGNALS[..p.beam_count()]
        .iter()
        .flatten()
        .copied()
        .collect()
}

/// Their values at the state `st`, in the order of [`signals`]: four per beam. `fresh`
/// says the plant's last energy pass was of this state (a step's own); otherwise one is
/// made here, since each beam's `H_beam` comes from that pass's shares.
pub fn values(p: &dyn Mechanics, st: &State, fresh: bool, out: &mut [f64]) {
    if p.beam_count() == 1 {
        return;
    }
    if !fresh {
        p.state_energies(st.theta_dot, &st.q, &st.qd);
    }
    let roots = std::iter::once((st.s0, st.m0)).chain(st.more_roots.iter().copied());
    for (k, ((s0, m0), o)) in roots.zip(out.chunks_exact_mut(4)).enumerate() {
        o[0] = s0;
        o[1] = m0;
        o[2] = p.tip_deflection_of(k, &st.q);
        o[3] = p.h_beam_of(k, st.theta, st.theta_dot, &st.q, &st.qd);
    }
}
