//! Open loop: a prescribed torque history.

use super::controller::{Certificate, Controller, LinearLaw, Midpoint, Verdict};

/// A torque history `tau(t)`, linear between samples and held at the end values outside.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueTable {
    /// Sample times (s), strictly increasing.
    pub t: Vec<f64>,
    /// Torques (N m).
    pub tau: Vec<f64>,
}

impl TorqueTable {
    /// Interpolated torque at `t`.
    pub fn at(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.t, &self.tau);
        if ts.is_empty() {
            return 0.0;
        }
        if t <= ts[0] {
            return vs[0];
        }
        if t >= ts[ts.len() - 1] {
            return vs[vs.len() - 1];
        }
        let i = ts.partition_point(|&x| x <= t);
        let (t0, t1) = (ts[i - 1], ts[i]);
        vs[i - 1] + (vs[i] - vs[i - 1]) * (t - t0) / (t1 - t0)
    }
}

/// Prescribed torque; `tau = 0` for an empty table. The monitored function is the total
/// energy `H = H_hub + H_beam` (a = b = 1, no potential), whose rate is the supplied
/// power `tau thetadot` minus the dissipation.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoop {
    pub torque: TorqueTable,
}

impl Controller for OpenLoop {
    fn kind(&self) -> &'static str {
        "open_loop"
    }

    fn equation(&self) -> &'static str {
        "Eq. 66 (energy balance)"
    }

    fn law(&self) -> LinearLaw {
        LinearLaw::default()
    }

    fn exogenous(&self, t: f64, _e: &mut [f64]) -> f64 {
        self.torque.at(t)
    }

    fn weights(&self) -> (f64, f64) {
        (1.0, 1.0)
    }

    fn lyapunov_kind(&self) -> &'static str {
        "H"
    }

    fn potential(&self, _t: f64, _theta: f64, _theta_dot: f64, _xi: &[f64]) -> f64 {
        0.0
    }

    fn rate(&self, mid: &Midpoint) -> f64 {
        mid.tau * mid.theta_dot
    }

    fn certifies_decrease(&self) -> bool {
        self.torque.tau.iter().all(|&v| v == 0.0)
    }

    fn certificate(&self) -> Certificate {
        if self.certifies_decrease() {
            Certificate {
                condition: "Eq. 66",
                verdict: Verdict::Holds,
                detail: "tau = 0: dH/dt = -D_beam <= 0".into(),
            }
        } else {
            Certificate {
                condition: "Eq. 66",
                verdict: Verdict::NotCertified,
                detail: "a prescribed torque supplies power tau thetadot".into(),
            }
        }
    }

    fn describe(&self) -> String {
        if self.torque.t.is_empty() {
            "open loop, tau = 0".into()
        } else {
            format!(
                "open loop, tau(t) from a table of {} samples",
                self.torque.t.len()
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds() {
        let tab = TorqueTable {
            t: vec![0.0, 1.0, 3.0],
            tau: vec![0.0, 2.0, -2.0],
        };
        assert_eq!(tab.at(-1.0), 0.0);
        assert!((tab.at(0.5) - 1.0).abs() < 1e-15);
        assert!((tab.at(2.0) - 0.0).abs() < 1e-15);
        assert_eq!(tab.at(10.0), -2.0);
    }
}
