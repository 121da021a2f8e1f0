//! The Lyapunov monitor: checks the monitored function at every step.
//!
//! With average acceleration for the mechanical part and the trapezoidal rule for the
//! controller states, a linear law that satisfies its design condition (Eq. 7, here
//! Eq. 70) makes the discrete scheme inherit the work-energy identity:
//!
//! ```text
//! M(n+1) - M(n) = dt * rate(midpoint),   rate = -k thetadot_mid^2 - b D_beam(mid) <= 0
//! ```
//!
//! exactly, up to round-off. Gauss-Legendre collocation keeps the same identity with the
//! rate summed over its two Gauss points; Radau IIA, being algebraically stable, can only
//! fall below it. So a step that increases `M` beyond round-off is a bug, not noise. The
//! monitor records the largest increase, counts the steps whose increase exceeds
//! `rel_tol * max(|M(0)|, scale)` (`rel_tol` is 1e-12 by default), and records how far each
//! step is from the identity. `scale` is what M's rounding error is proportional to: the
//! larger of the sum of its terms' sizes (they cancel when a point force's potential is
//! negative) and the sum, over the absolute coordinates of the law's potential (`theta`,
//! `theta_dot`, the law states), of `|x_i|` times a bound on `|dV/dx_i|`. The second matters
//! when a run starts next to its equilibrium: `M(0)` is then tiny while `theta` and a
//! prefilter's state are O(1), so each step rounds `V` by about `eps |dV/dx| |x|`, far more
//! than `eps M(0)`. For the benchmark scenarios the tolerance comes to 2-14 `|M(0)|`. In
//! strict mode an increase is an error, unless the integrator is HHT, whose numerical
//! damping does not keep the identity.

/// What one step did to the monitored function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCheck {
    /// `M(n+1) - M(n)`.
    pub change: f64,
    /// `dt * rate(midpoint)`: the change the theory predicts.
    pub predicted: f64,
    /// Whether the increase exceeded the tolerance.
    pub violation: bool,
}

/// A step increased a function that the theory says cannot increase.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "Lyapunov function {kind} increased by {increase:.3e} (tolerance {tolerance:.3e}) in step {step} ending at t = {time:.6} s"
)]
pub struct LyapunovViolation {
    pub kind: &'static str,
    pub step: u64,
    pub time: f64,
    pub increase: f64,
    pub tolerance: f64,
}

/// Running record of the monitored function.
#[derive(Debug, Clone)]
pub struct Monitor {
    kind: &'static str,
    m0: f64,
    last: f64,
    tolerance: f64,
    /// Largest `max(M(n+1) - M(n), 0)`.
    pub max_increase: f64,
    /// Steps whose increase exceeded the tolerance.
    pub violations: u64,
    /// Largest `|change - predicted|`, relative to `|M(0)|`.
    pub max_identity_residual: f64,
    /// The end of the first step whose increase exceeded the tolerance, `(step, time)`.
    pub first_rise: Option<(u64, f64)>,
    /// The sum of the increases that exceeded the tolerance.
    pub sum_of_rises: f64,
    strict: bool,
}

impl Monitor {
    /// Starts monitoring at `m0`; `rel_tol` scales `max(|M(0)|, scale)` into the increase
    /// tolerance, where `scale` is what M's rounding error is proportional to (see the
    /// module overview). `strict` makes an increase an error.
    pub fn new(kind: &'static str, m0: f64, scale: f64, rel_tol: f64, strict: bool) -> Self {
        // M's round-off is relative to its terms and to the O(1) coordinates they are
        // computed from, not to M itself: a start at rest (M(0) = 0) or next to the
        // equilibrium (M(0) tiny) would otherwise turn round-off into violations.
        let base = m0.abs().max(scale.abs()).max(f64::MIN_POSITIVE);
        Self {
            kind,
            m0,
            last: m0,
            tolerance: rel_tol * base,
            max_increase: 0.0,
            violations: 0,
            max_identity_residual: 0.0,
            first_rise: None,
            sum_of_rises: 0.0,
            strict,
        }
    }

    /// The monitored function's name.
    pub fn kind(&self) -> &'static str {
        self.kind
    }

    /// `M(0)`.
    pub fn m0(&self) -> f64 {
        self.m0
    }

    /// Tolerance on a single step's increase.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Starts the next step from `m`: the law changed the monitored function by design.
    pub fn rebase(&mut self, m: f64) {
        self.last = m;
    }

    /// The running record, `[last, max_increase, violations, max_identity_residual]`, for a
    /// checkpoint.
    pub fn record(&self) -> [f64; 4] {
        [
            self.last,
            self.max_increase,
            self.violations as f64,
            self.max_identity_residual,
        ]
    }

    /// Continues from a [`Monitor::record`].
    pub fn restore(&mut self, r: [f64; 4]) {
        self.last = r[0];
        self.max_increase = r[1];
        self.violations = r[2] as u64;
        self.max_identity_residual = r[3];
    }

    /// The rises' record, `[first step (or -1), its time, the sum]`, for a checkpoint.
    pub fn rises_record(&self) -> [f64; 3] {
        match self.first_rise {
            Some((k, t)) => [k as f64, t, self.sum_of_rises],
            None => [-1.0, 0.0, self.sum_of_rises],
        }
    }

    /// Continues from a [`Monitor::rises_record`].
    pub fn restore_rises(&mut self, r: [f64; 3]) {
        self.first_rise = (r[0] >= 0.0).then_some((r[0] as u64, r[1]));
        self.sum_of_rises = r[2];
    }

    /// Records the value after step `step` (ending at `time`) and the predicted change.
    pub fn check(
        &mut self,
        step: u64,
        time: f64,
        m: f64,
        predicted: f64,
    ) -> Result<StepCheck, LyapunovViolation> {
        let change = m - self.last;
        self.last = m;
        let increase = change.max(0.0);
        self.max_increase = self.max_increase.max(increase);
        let scale = if self.m0 != 0.0 { self.m0.abs() } else { 1.0 };
        self.max_identity_residual = self
            .max_identity_residual
            .max((change - predicted).abs() / scale);
        let violation = increase > self.tolerance;
        if violation {
            self.violations += 1;
            self.sum_of_rises += increase;
            self.first_rise.get_or_insert((step, time));
            if self.strict {
                return Err(LyapunovViolation {
                    kind: self.kind,
                    step,
                    time,
                    increase,
                    tolerance: self.tolerance,
                });
            }
        }
        Ok(StepCheck {
            change,
            predicted,
            violation,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_strict_mode() {
        let mut m = Monitor::new("M", 1.0, 1.0, 1e-12, false);
        assert!(!m.check(1, 0.1, 0.9, -0.1).unwrap().violation);
        assert!(m.check(2, 0.2, 0.9 + 1e-9, 0.0).unwrap().violation);
        assert_eq!(m.violations, 1);
        assert_eq!(m.first_rise, Some((2, 0.2)));
        assert!(m.check(3, 0.3, 0.9 + 3e-9, 0.0).unwrap().violation);
        assert!((m.sum_of_rises - 3e-9).abs() < 1e-15);
        assert_eq!(m.first_rise, Some((2, 0.2)));
        assert!((m.max_increase - 2e-9).abs() < 1e-15);
        let mut s = Monitor::new("M", 1.0, 1.0, 1e-12, true);
        let e = s.check(7, 0.7, 1.0 + 1e-6, 0.0).unwrap_err();
        assert_eq!(e.step, 7);
        assert!(e.to_string().contains("increased"));
    }
}
