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

/// Eq. 71 with a weight per beam (Eq. 4 allows one per subsystem, issue 28):
/// `tau = -(1/a) [c theta + k thetadot + sum_i (b_i - a) T_i]`, `T_i = l0_i S0_i - M0_i` the
/// torque of the hub on beam i.
///
/// It makes the derivative of `M = a H_hub + sum_i b_i H_beam_i + (c/2) theta^2` equal to
/// `-k thetadot^2 - sum_i b_i D_i`: each beam's energy changes by `thetadot T_i - D_i`, the
/// hub's by `thetadot (tau - sum_i T_i)`. With every `b_i` equal it is [`ConstantGain`], and
/// the scenario parser makes it one, so that such a run is the one-weight run to the bit.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedGain {
    pub a: f64,
    /// One weight per beam, beam 1's first.
    pub b: Vec<f64>,
    pub c: f64,
    pub k: f64,
}

impl WeightedGain {
    // Eq. 71 with beam 1's weight: the parts of the law that no weight enters.
    fn one(&self) -> ConstantGain {
        ConstantGain {
            a: self.a,
            b: self.b[0],
            c: self.c,
            k: self.k,
        }
    }
}

impl Controller for WeightedGain {
    fn kind(&self) -> &'static str {
        "constant_gain"
    }

    fn equation(&self) -> &'static str {
        "Eq. 71"
    }

    fn law(&self) -> LinearLaw {
        let b1 = self.b[0];
        LinearLaw {
            // d_t T + sum_(i>=2) (d_t,i - d_t) T_i with d_t,i = -(b_i - a)/a.
            t_beams: self.b[1..].iter().map(|&bi| -(bi - b1) / self.a).collect(),
            ..self.one().law()
        }
    }

    fn weights(&self) -> (f64, f64) {
        (self.a, self.b[0])
    }

    fn beam_weights(&self) -> Option<&[f64]> {
        Some(&self.b)
    }

    fn potential(&self, t: f64, theta: f64, theta_dot: f64, xi: &[f64]) -> f64 {
        self.one().potential(t, theta, theta_dot, xi)
    }

    fn rate(&self, mid: &Midpoint) -> f64 {
        self.one().rate(mid)
    }

    fn certifies_decrease(&self) -> bool {
        self.one().certifies_decrease()
    }

    fn certificate(&self) -> Certificate {
        Certificate {
            detail: format!(
                "K = k = {} >= 0 and every b_i > 0, so dM/dt = -k thetadot^2 - sum_i b_i D_i <= 0",
                self.k
            ),
            ..self.one().certificate()
        }
    }

    fn describe(&self) -> String {
        let b: Vec<String> = self.b.iter().map(|x| x.to_string()).collect();
        format!(
            "constant gain (Eq. 71), a weight per beam: a = {}, b = [{}], c = {}, k = {}",
            self.a,
            b.join(", "),
            self.c,
            self.k
        )
    }
}
