//! The constant-gain law, Eq. 71.

use super::controller::{Certificate, Controller, LinearLaw, Midpoint, Verdict};

/// `tau = -(1/a) [c theta + k thetadot + (b - a)(l0 S0 - M0)]` (Eq. 71).
///
/// It makes the derivative of `M = a H_hub + b H_beam + (c/2) theta^2` (Eq. 67) equal to
/// `-k thetadot^2 - b D_beam` (Eqs. 68-70). For `b != a` it feeds back the root forces,
/// which depend on the accelerations: the simulation resolves that loop implicitly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantGain {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub k: f64,
}

impl ConstantGain {
    /// The gains of the paper's simulations (Sec. IV.B): a = 1, b = 21, c = 0.3, k = 0.55.
    pub fn paper() -> Self {
        Self {
            a: 1.0,
            b: 21.0,
            c: 0.3,
            k: 0.55,
        }
    }
}

impl Controller for ConstantGain {
    fn kind(&self) -> &'static str {
        "constant_gain"
    }

    fn equation(&self) -> &'static str {
        "Eq. 71"
    }

    fn law(&self) -> LinearLaw {
        LinearLaw::eq71(self.a, self.b, self.c, self.k)
    }

    fn weights(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    fn potential(&self, _t: f64, theta: f64, _theta_dot: f64, _xi: &[f64]) -> f64 {
        0.5 * self.c * theta * theta
    }

    fn rate(&self, mid: &Midpoint) -> f64 {
        -self.k * mid.theta_dot * mid.theta_dot
    }

    fn certifies_decrease(&self) -> bool {
        self.k >= 0.0
    }

    fn certificate(&self) -> Certificate {
        Certificate {
            condition: "Eq. 7",
            verdict: if self.k >= 0.0 {
                Verdict::Holds
            } else {
                Verdict::Fails
            },
            detail: format!(
                "K = k = {} >= 0, so dM/dt = -k thetadot^2 - b D_beam <= 0",
                self.k
            ),
        }
    }

    fn describe(&self) -> String {
        format!(
            "constant gain (Eq. 71): a = {}, b = {}, c = {}, k = {}",
            self.a, self.b, self.c, self.k
        )
    }
}
