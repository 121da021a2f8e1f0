//! The Newmark family of one-step integrators for `M a + C v + K u = F`.
//!
//! ```text
//! u_{n+1} = u_n + dt v_n + dt^2 [(1/2 - beta) a_n + beta a_{n+1}]
//! v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}]
//! ```
//!
//! With HHT-alpha (Hilber, Hughes and Taylor 1977) the equation of motion is enforced at
//! `t_{n+1+alpha}` for the stiffness, damping and load terms:
//! `M a_{n+1} + (1+alpha)(C v_{n+1} + K u_{n+1} - F_{n+1}) - alpha (C v_n + K u_n - F_n) = 0`,
//! with `beta = (1 - alpha)^2 / 4`, `gamma = (1 - 2 alpha) / 2`, `alpha in [-1/3, 0]`.
//! `alpha = 0` is average acceleration, the trapezoidal rule, which preserves the discrete
//! work-energy identity exactly; `alpha < 0` damps high frequencies and loses it.

use crate::SolverError;

/// Parameters of a Newmark-family method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkParams {
    pub beta: f64,
    pub gamma: f64,
    /// HHT weight, in [-1/3, 0]; 0 for plain Newmark.
    pub alpha: f64,
}

impl NewmarkParams {
    /// Average acceleration (trapezoidal rule): beta = 1/4, gamma = 1/2. Unconditionally
    /// stable, second order, no numerical damping.
    pub fn average_acceleration() -> Self {
        Self {
            beta: 0.25,
            gamma: 0.5,
            alpha: 0.0,
        }
    }

    /// HHT-alpha with the parameters that keep second order and unconditional stability.
    pub fn hht(alpha: f64) -> Result<Self, SolverError> {
        let p = Self {
            beta: (1.0 - alpha) * (1.0 - alpha) / 4.0,
            gamma: 0.5 - alpha,
            alpha,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the ranges in which the method is defined and unconditionally stable.
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.alpha >= -1.0 / 3.0 && self.alpha <= 0.0) {
            return Err(SolverError::Parameter {
                name: "hht_alpha",
                value: self.alpha,
                rule: "must satisfy -1/3 <= alpha <= 0",
            });
        }
        if !(self.gamma >= 0.5) {
            return Err(SolverError::Parameter {
                name: "gamma",
                value: self.gamma,
                rule: "must satisfy gamma >= 1/2",
            });
        }
        if !(self.beta >= 0.25 * (self.gamma + 0.5).powi(2) - 1e-15) {
            return Err(SolverError::Parameter {
                name: "beta",
                value: self.beta,
                rule: "must satisfy beta >= (gamma + 1/2)^2 / 4",
            });
        }
        Ok(())
    }

    /// True for the trapezoidal rule, the member that keeps the energy identity exact.
    pub fn is_average_acceleration(&self) -> bool {
        self.alpha == 0.0 && self.beta == 0.25 && self.gamma == 0.5
    }

    /// The coefficients `(c_v, c_u)` with `v_{n+1} = v~ + c_v a_{n+1}`, `u_{n+1} = u~ + c_u a_{n+1}`.
    pub fn corrector(&self, dt: f64) -> (f64, f64) {
        (self.gamma * dt, self.beta * dt * dt)
    }

    /// `[dt, dt^2 (1/2 - beta), dt (1 - gamma)]`, rounded as [`NewmarkParams::predict`]
    /// forms them: `predict(dt, u, v, a)` is `((u + c0 v) + c1 a, v + c2 a)` to the bit.
    pub fn predictor_coefficients(&self, dt: f64) -> [f64; 3] {
        [dt, dt * dt * (0.5 - self.beta), dt * (1.0 - self.gamma)]
    }

    /// Predictors `u~ = u + dt v + dt^2 (1/2 - beta) a` and `v~ = v + dt (1 - gamma) a`.
    #[inline]
    pub fn predict(&self, dt: f64, u: f64, v: f64, a: f64) -> (f64, f64) {
        (
            u + dt * v + dt * dt * (0.5 - self.beta) * a,
            v + dt * (1.0 - self.gamma) * a,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The coefficient form that the fused predictor pass uses is `predict` to the bit.
    #[test]
    fn predictor_coefficients_round_as_predict() {
        for p in [
            NewmarkParams::average_acceleration(),
            NewmarkParams::hht(-0.1).unwrap(),
        ] {
            for (k, dt) in [1e-3, 3.7e-4, 0.02].into_iter().enumerate() {
                let c = p.predictor_coefficients(dt);
                for i in 0..100 {
                    let x = i as f64 + k as f64;
                    let (u, v, a) = (
                        (0.3 * x).sin(),
                        (1.1 * x).cos() * 7.0,
                        (0.7 * x).sin() * 1e3,
                    );
                    assert_eq!(
                        p.predict(dt, u, v, a),
                        (u + c[0] * v + c[1] * a, v + c[2] * a)
                    );
                }
            }
        }
    }

    #[test]
    fn hht_range_is_enforced() {
        assert!(NewmarkParams::hht(-0.1).is_ok());
        assert!(NewmarkParams::hht(0.0).unwrap().is_average_acceleration());
        let e = NewmarkParams::hht(-0.5).unwrap_err();
        assert!(e.to_string().contains("-1/3 <= alpha <= 0"), "{e}");
        assert!(NewmarkParams::hht(0.1).is_err());
        assert!(NewmarkParams::hht(f64::NAN).is_err());
    }

    #[test]
    fn average_acceleration_is_trapezoidal_in_u() {
        // u_{n+1} - u_n = dt (v_n + v_{n+1}) / 2 for beta = 1/4, gamma = 1/2.
        let p = NewmarkParams::average_acceleration();
        let (dt, u, v, a0, a1) = (0.1, 0.3, -0.7, 2.0, -1.3);
        let (cv, cu) = p.corrector(dt);
        let (ut, vt) = p.predict(dt, u, v, a0);
        let (u1, v1) = (ut + cu * a1, vt + cv * a1);
        assert!((u1 - u - dt * (v + v1) / 2.0).abs() < 1e-15);
        assert!((v1 - v - dt * (a0 + a1) / 2.0).abs() < 1e-15);
    }
}
