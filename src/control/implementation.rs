//! The `[implementation]` table as the laws see it: how a law runs on a digital controller
//! ([`super::digital::Digital`] carries it out).

/// How the law's own states are discretized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discretization {
    /// The exact zero-order hold: the inputs held over the period.
    Zoh,
    /// The trapezoidal rule on the states, the inputs held (the bilinear map of `A`).
    Tustin,
}

impl Discretization {
    pub fn name(&self) -> &'static str {
        match self {
            Discretization::Zoh => "zoh",
            Discretization::Tustin => "tustin",
        }
    }
}

/// The `[implementation]` table: how the law runs on a digital controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Implementation {
    /// `Ts` (s), a multiple of `dt`.
    pub sample_period: f64,
    /// Computation delay (s), `0 <= delay <= Ts`, a multiple of `dt`.
    pub delay: f64,
    /// Saturation of the applied torque (N m); `None` for none.
    pub torque_limit: Option<f64>,
    /// Encoder step of the sampled `theta` (rad); `None` for exact readings.
    pub angle_resolution: Option<f64>,
    /// Standard deviation of the noise on the sampled `thetadot` (rad/s).
    pub rate_noise: f64,
    /// Standard deviation of the noise on the sampled `T` (N m).
    pub force_noise: f64,
    pub seed: u64,
    pub discretization: Discretization,
}

impl Implementation {
    /// One line for run headers.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "sampled at Ts = {} s, delay {} s, {}",
            self.sample_period,
            self.delay,
            self.discretization.name()
        );
        if let Some(l) = self.torque_limit {
            s += &format!(", |tau| <= {l} N m");
        }
        if let Some(q) = self.angle_resolution {
            s += &format!(", theta in steps of {q:.6e} rad");
        }
        if self.rate_noise > 0.0 || self.force_noise > 0.0 {
            s += &format!(
                ", noise {} rad/s on thetadot and {} N m on T (seed {})",
                self.rate_noise, self.force_noise, self.seed
            );
        }
        s
    }

    /// `Ts` and the delay in steps of `dt` (the scenario has checked that they are
    /// multiples).
    pub fn steps(&self, dt: f64) -> (u64, u64) {
        (
            (self.sample_period / dt).round() as u64,
            (self.delay / dt).round() as u64,
        )
    }
}
