//! The [`Controller`] trait: what a law of the paper states once (its linear coefficients,
//! [`LinearLaw`]), its Lyapunov function and the rate theory predicts for it, and the
//! certificate of its stability condition.

/// The coefficients of a linear law (see the module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinearLaw {
    pub d_theta: f64,
    pub d_rate: f64,
    pub d_t: f64,
    /// Output weights of the states.
    pub c: Vec<f64>,
    /// State matrix, row-major `n_states x n_states`.
    pub a: Vec<f64>,
    pub b_theta: Vec<f64>,
    pub b_rate: Vec<f64>,
    pub b_t: Vec<f64>,
    /// With a weight per beam (Eq. 4's `b_i`, issue 28): the further coefficients of beam
    /// 2's, 3's, ... own `T_i = l0_i S0_i - M0_i` in the output row, beyond `d_t` on the
    /// total `T`, so that `d_t T + sum_i t_beams[i] T_(i+2) = -(1/a) sum_i (b_i - a) T_i`.
    /// Empty with one weight. Only the output row takes them: no law with states has a
    /// weight per beam.
    pub t_beams: Vec<f64>,
    /// The law drives the hub along a prescribed motion instead: its output row is
    /// `thetaddot = u(t)`, and the hub's equation gives the torque the drive needs.
    pub drive: bool,
}

impl LinearLaw {
    /// The static core of Eq. 71, `tau = -(1/a) [c theta + k thetadot + (b - a) T]`, which
    /// every law of the example extends with its own states or inputs.
    pub fn eq71(a: f64, b: f64, c: f64, k: f64) -> Self {
        Self {
            d_theta: -c / a,
            d_rate: -k / a,
            d_t: -(b - a) / a,
            ..Default::default()
        }
    }

    /// Number of controller states.
    pub fn n_states(&self) -> usize {
        self.c.len()
    }
}

/// The point of a step at which the rate of the Lyapunov function is evaluated: the
/// midpoint (averages of the two ends) for the trapezoidal rule, a stage for collocation.
#[derive(Debug, Clone, Copy)]
pub struct Midpoint<'a> {
    pub t: f64,
    pub theta: f64,
    pub theta_dot: f64,
    pub tau: f64,
    /// `T = l0 S0 - M0` there.
    pub t_root: f64,
    pub xi: &'a [f64],
}

/// What a law's stability condition says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The condition holds: the monitored function cannot increase.
    Holds,
    /// The condition fails.
    Fails,
    /// The theory certifies nothing for this law (open loop with torque, integral action).
    NotCertified,
}

/// The stability condition a law was checked against, with the numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// The paper's condition, e.g. `Eq. 7`.
    pub condition: &'static str,
    pub verdict: Verdict,
    /// The numbers behind the verdict.
    pub detail: String,
}

impl std::fmt::Display for Certificate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = match self.verdict {
            Verdict::Holds => "holds",
            Verdict::Fails => "FAILS",
            Verdict::NotCertified => "not certified",
        };
        write!(f, "{} {}: {}", self.condition, v, self.detail)
    }
}

/// A control law of the paper.
pub trait Controller: Send + Sync + std::fmt::Debug {
    /// Short identifier, as in scenario files (`constant_gain`).
    fn kind(&self) -> &'static str;
    /// The paper's equation(s) it implements.
    fn equation(&self) -> &'static str;
    /// The law's linear coefficients.
    fn law(&self) -> LinearLaw;
    /// Exogenous inputs at time `t`: returns `u(t)` and writes `e(t)` into `e`.
    fn exogenous(&self, _t: f64, e: &mut [f64]) -> f64 {
        e.iter_mut().for_each(|v| *v = 0.0);
        0.0
    }
    /// Initial controller states, given the initial hub state.
    fn initial_states(&self, _theta: f64, _theta_dot: f64) -> Vec<f64> {
        Vec::new()
    }
    /// The weights `(a, b)` of `H_hub` and `H_beam` in the Lyapunov function (Eq. 4); with a
    /// weight per beam, `b` is beam 1's ([`Controller::beam_weights`]).
    fn weights(&self) -> (f64, f64);
    /// Eq. 4's weight of each beam's `H_beam_i`, when they are not all `b`: one per beam,
    /// beam 1's first. `None` means `b` for every beam.
    fn beam_weights(&self) -> Option<&[f64]> {
        None
    }
    /// Name of the monitored function (`M`, `M_f`, ...).
    fn lyapunov_kind(&self) -> &'static str {
        "M"
    }
    /// The law's part of the Lyapunov function: `V(q)` and any controller-state terms
    /// (which may involve the rate, as the observer's error does).
    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64;
    /// The controller-state terms of [`Controller::potential`] alone (the filter's
    /// `x_f^T P_f x_f / 2`, the observer's `e^T S e / 2`, the prefilter's term, the integral
    /// state's coupling), so that a plot can show them apart from `V(q)`.
    fn state_terms(&self, _t: f64, _theta: f64, _theta_dot: f64, _xi: &[f64]) -> f64 {
        0.0
    }
    /// `dV/dt` at fixed coordinates (Eq. 63); nonzero only for the multiplier method.
    fn dv_dt(&self, _theta: f64, _xi: &[f64]) -> f64 {
        0.0
    }
    /// The rate of change of the Lyapunov function, minus the beam dissipation
    /// `b D_beam`, that the theory predicts over a step, evaluated at the midpoint.
    /// For Eq. 71 this is `-k thetadot^2`.
    fn rate(&self, mid: &Midpoint) -> f64;
    /// Whether the theory guarantees that the monitored function never increases.
    fn certifies_decrease(&self) -> bool;
    /// A one-line description with its parameters.
    fn describe(&self) -> String;
    /// The stability condition of the law, checked with its parameters.
    fn certificate(&self) -> Certificate;
    /// Named signals of the law, `(name, units, description)`, written to
    /// `controller/<name>`.
    fn signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        Vec::new()
    }
    /// Values of [`Controller::signals`] for a state, in the same order.
    fn signal_values(&self, _theta: f64, _theta_dot: f64, _xi: &[f64], _out: &mut [f64]) {}
    /// Called after every step with the time step. A law that changes its own parameters
    /// (the discrete multiplier method) returns true; the simulation then restarts from the
    /// current state with consistent accelerations, and the monitor rebases, because the
    /// monitored function changes there by design.
    /// Parameters the law changes while it runs (the discrete multiplier's lambda), for a
    /// checkpoint; empty for laws whose state lives in the controller states alone.
    fn save_state(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Restores what [`Controller::save_state`] returned.
    fn load_state(&mut self, _s: &[f64]) {}
    fn update(&mut self, _t: f64, _dt: f64, _theta: f64, _theta_dot: f64) -> bool {
        false
    }
    /// The prescribed hub motion, for a law that drives the hub along one instead of
    /// computing a torque ([`crate::control::Prescribed`]).
    fn hub_motion(&self) -> Option<&super::profile::HubProfile> {
        None
    }
    /// How the law's state rates depend on the torque, `b_tau` in
    /// `dxi/dt = ... + b_tau tau`, before the law's own output is substituted for `tau`
    /// (an observer's model of the hub, `(tau - T)/I_r`): the coefficients of
    /// [`Controller::law`] include `b_tau` times the output row. A digital implementation
    /// feeds `b_tau` the torque actually applied instead. Zeros for the laws whose states
    /// never see the torque.
    fn torque_input(&self) -> Vec<f64> {
        vec![0.0; self.law().n_states()]
    }
    /// Called at `t = 0` and after every step with what the sensors read at the end of the
    /// step (`t_k-`). A sampled implementation ([`crate::control::Digital`]) returns true
    /// when the torque applied from now on changes: the simulation then restarts its
    /// accelerations from the present state with the new torque, and the monitor keeps
    /// counting (the change is physics, not a change of the monitored function).
    fn sample(&mut self, _s: &Sensors) -> bool {
        false
    }
    /// The sampled implementation, when the law runs as one.
    fn implementation(&self) -> Option<&super::implementation::Implementation> {
        None
    }
}

/// What the sensors read at the end of a step (`t_k-`): the torque of the step is still
/// applied, so `T = l0 S0 - M0` is its reaction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensors {
    /// The step that has just ended (0 before the first).
    pub step: u64,
    pub t: f64,
    pub theta: f64,
    pub theta_dot: f64,
    /// `T = l0 S0 - M0` by reaction recovery.
    pub t_root: f64,
}
