//! Control laws, each a [`Controller`].
//!
//! Every law of the paper is linear in the measured hub angle `theta`, its rate
//! `thetadot`, the constraint torque `T = l0 S0 - M0` and its own first-order states `xi`:
//!
//! ```text
//! tau    = d_theta theta + d_rate thetadot + d_T T + c . xi + u(t)
//! dxi/dt = A xi + b_theta theta + b_rate thetadot + b_T T + e(t)
//! ```
//!
//! A law states these coefficients once ([`LinearLaw`]); the simulation then solves the
//! law, its states and the algebraic loop through `T` together with the plant in one
//! implicit linear solve per step. A law also names its Lyapunov function (Eq. 4's
//! weights `a`, `b` and the potential it adds) and the rate at which theory says that
//! function changes, so that the monitor can hold each step to the exact discrete identity.

mod constant_gain;
mod controller;
mod digital;
mod dynamic;
mod implementation;
mod open_loop;
mod prescribed;
mod profile;
mod state_space;

pub use constant_gain::{ConstantGain, WeightedGain};
pub use controller::{Certificate, Controller, LinearLaw, Midpoint, Sensors, Verdict};
pub use digital::{zoh_pair, Digital, DiscreteLaw, Discretization, Implementation};
pub use dynamic::{DiscreteMultiplier, IntegralAction, LowPassRate, MinimalObserver, Prefilter};
pub use open_loop::{OpenLoop, TorqueTable};
pub use prescribed::Prescribed;
pub use profile::HubProfile;
pub use state_space::{
    CommandPrefilter, LuenbergerObserver, PositiveRealFilter, StateSpaceLaw, StateSpaceSpec,
};

/// Re-exported for laws that check Theorem 1.
pub use slewlab_solvers::theorem1;
