//! Run settings: the time integrator, the step, the ablations of issue 4 and the initial
//! hub state. Plain data, validated where the scenario is read.

use slewlab_solvers::collocation::Tableau;
use slewlab_solvers::newmark::NewmarkParams;

/// The time integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// A Newmark-family member: average acceleration (the default) or HHT-alpha.
    Newmark(NewmarkParams),
    /// Two-stage Gauss-Legendre collocation, order 4, for the mechanical unknowns and the
    /// law's states alike. Like average acceleration it keeps the exact discrete Lyapunov
    /// identity, with the rate evaluated at the two Gauss points, but at fourth order.
    GaussLegendre2,
    /// Two-stage Radau IIA collocation, order 3, L-stable: it damps the stiff, overdamped
    /// Kelvin-Voigt components that the trapezoidal and Gauss rules leave ringing. `M`
    /// never increases; each step loses a further non-negative numerical dissipation.
    RadauIIA2,
}

impl Integrator {
    /// Average acceleration.
    pub fn average_acceleration() -> Self {
        Integrator::Newmark(NewmarkParams::average_acceleration())
    }

    /// Whether the scheme keeps the discrete Lyapunov identity exactly (so the monitor may
    /// hold every step to round-off).
    pub fn keeps_identity(&self) -> bool {
        match self {
            Integrator::Newmark(p) => p.is_average_acceleration(),
            Integrator::GaussLegendre2 => true,
            Integrator::RadauIIA2 => false,
        }
    }

    /// A human-readable name with its parameters.
    pub fn describe(&self) -> String {
        match self {
            Integrator::Newmark(p) if p.is_average_acceleration() => {
                "Newmark average acceleration (beta = 1/4, gamma = 1/2)".into()
            }
            Integrator::Newmark(p) => format!(
                "HHT alpha = {} (beta = {}, gamma = {})",
                p.alpha, p.beta, p.gamma
            ),
            Integrator::GaussLegendre2 => "Gauss-Legendre collocation, 2 stages (order 4)".into(),
            Integrator::RadauIIA2 => "Radau IIA collocation, 2 stages (order 3, L-stable)".into(),
        }
    }

    /// Whether the scheme guarantees that a certified law's `M` never increases.
    pub fn keeps_decrease(&self) -> bool {
        self.keeps_identity() || matches!(self, Integrator::RadauIIA2)
    }

    /// The tableau of a collocation scheme.
    pub fn tableau(&self) -> Option<Tableau> {
        match self {
            Integrator::Newmark(_) => None,
            Integrator::GaussLegendre2 => Some(Tableau::gauss_legendre()),
            Integrator::RadauIIA2 => Some(Tableau::radau_iia()),
        }
    }
}

/// How the root forces that the law feeds back are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootForces {
    /// Consistent reaction recovery from the root rows of the FE equations (the method).
    #[default]
    Reaction,
    /// Ablation (issue 4): differentiated shape functions of the first element.
    ShapeDerivatives,
}

/// How the algebraic loop of Eq. 71 through `T = l0 S0 - M0` is closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlgebraicLoop {
    /// Solved in the same linear solve as the step (the method).
    #[default]
    Implicit,
    /// Ablation (issue 4): the law uses the previous step's `T`.
    Lagged,
}

/// The two design choices that the ablations of issue 4 undo, to show why they matter.
/// Both run only with the Newmark family, whose exact identity makes their effect visible
/// in the monitor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Ablation {
    pub root_forces: RootForces,
    pub algebraic_loop: AlgebraicLoop,
}

impl Ablation {
    /// Whether anything is ablated.
    pub fn any(&self) -> bool {
        *self != Ablation::default()
    }

    /// A description for logs and output attributes.
    pub fn describe(&self) -> String {
        let mut v = Vec::new();
        if self.root_forces == RootForces::ShapeDerivatives {
            v.push("root forces from shape-function derivatives");
        }
        if self.algebraic_loop == AlgebraicLoop::Lagged {
            v.push("algebraic loop lagged by one step");
        }
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    }
}

/// Time-stepping settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Fixed time step (s).
    pub dt: f64,
    /// End time (s); the run takes `round(t_end / dt)` steps.
    pub t_end: f64,
    /// The time integrator.
    pub integrator: Integrator,
    /// Turn a Lyapunov increase into an error (ignored under HHT).
    pub strict_lyapunov: bool,
    /// Tolerance on one step's increase, relative to `|M(0)|`.
    pub lyapunov_rel_tol: f64,
    /// Ablations (default: none).
    pub ablation: Ablation,
    /// Offer observers a [`Checkpoint`](super::Checkpoint) every this many steps (0: never; an interrupted run
    /// always offers one).
    pub checkpoint_every: u64,
    /// How the collocation schemes solve their stages (default: one complex system).
    pub stage_solve: StageSolve,
}

/// How a two-stage collocation step solves for its stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StageSolve {
    /// Through the tableau's complex eigenvalues: one complex symmetric band of the beam's
    /// half-bandwidth, a third of the factor bytes of the real system
    /// ([`slewlab_solvers::csym`]).
    #[default]
    Complex,
    /// Both stages as one real system, interleaved per DOF at twice the half-bandwidth: the
    /// reference the complex solve is checked against, with less round-off on fine meshes.
    Real,
}

impl StageSolve {
    /// `complex` or `real`, as the scenario key and the HDF5 attribute spell it.
    pub fn word(&self) -> &'static str {
        match self {
            Self::Complex => "complex",
            Self::Real => "real",
        }
    }
}

impl SimConfig {
    /// Average acceleration with the default tolerance 1e-12.
    pub fn new(dt: f64, t_end: f64) -> Self {
        Self {
            dt,
            t_end,
            integrator: Integrator::average_acceleration(),
            strict_lyapunov: false,
            lyapunov_rel_tol: 1e-12,
            ablation: Ablation::default(),
            checkpoint_every: 0,
            stage_solve: StageSolve::Complex,
        }
    }

    /// Number of steps.
    pub fn steps(&self) -> u64 {
        ((self.t_end / self.dt).round() as u64).max(1)
    }
}

/// Initial hub state; the beam starts undeformed and at rest in the hub frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    pub theta: f64,
    pub theta_dot: f64,
}
