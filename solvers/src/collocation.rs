//! Two-stage collocation methods, their tableaux and derived weights.
//!
//! For `y' = f(y)` with stage derivatives `k_i`: `Y_i = y_n + h sum_j a_ij k_j`,
//! `y_{n+1} = y_n + h sum_i b_i k_i`. For a second-order system the positions at the stages
//! are `x_n + h c_i v_n + h^2 sum_j (A^2)_ij a_j`, and at the end
//! `x_n + h v_n + h^2 sum_j (b^T A)_j a_j`.
//!
//! - **Gauss-Legendre** (order 4) integrates the derivative of any quadratic function of the
//!   state along the collocation polynomial exactly, since that derivative has degree
//!   2s - 1. For a linear system and a quadratic Lyapunov function `M` it therefore gives
//!   `M(y_{n+1}) - M(y_n) = h sum_i b_i dM/dt(Y_i)`: the discrete identity, at order 4. Its
//!   stability function tends to +1 at infinity, so it does not damp stiff components.
//! - **Radau IIA** (order 3) is L-stable and stiffly accurate (`y_{n+1} = Y_2`). It is also
//!   algebraically stable: `m_ij = b_i a_ij + b_j a_ji - b_i b_j` is positive semidefinite,
//!   and `M(y_{n+1}) - M(y_n) = h sum_i b_i dM/dt(Y_i) - (h^2 / 2) sum_ij m_ij <k_i, k_j>_M`.
//!   So `M` still never increases, and the method also removes stiff, overdamped
//!   components as the exact flow does.

const R3: f64 = 0.577_350_269_189_625_8; // 1 / sqrt(3)

/// A two-stage Runge-Kutta tableau.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    pub a: [[f64; 2]; 2],
    pub b: [f64; 2],
    pub c: [f64; 2],
}

impl Tableau {
    /// Gauss-Legendre, order 4.
    pub const fn gauss_legendre() -> Self {
        Self {
            a: [[0.25, 0.25 - 0.5 * R3], [0.25 + 0.5 * R3, 0.25]],
            b: [0.5, 0.5],
            c: [0.5 - 0.5 * R3, 0.5 + 0.5 * R3],
        }
    }

    /// Radau IIA, order 3, L-stable.
    pub const fn radau_iia() -> Self {
        Self {
            a: [[5.0 / 12.0, -1.0 / 12.0], [0.75, 0.25]],
            b: [0.75, 0.25],
            c: [1.0 / 3.0, 1.0],
        }
    }

    /// `A^2`.
    pub fn a_squared(&self) -> [[f64; 2]; 2] {
        let mut s = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                s[i][j] = (0..2).map(|k| self.a[i][k] * self.a[k][j]).sum();
            }
        }
        s
    }

    /// `b^T A`.
    pub fn b_a(&self) -> [f64; 2] {
        [
            self.b[0] * self.a[0][0] + self.b[1] * self.a[1][0],
            self.b[0] * self.a[0][1] + self.b[1] * self.a[1][1],
        ]
    }

    /// Whether the last stage is the end point (`c_2 = 1`, `a_2j = b_j`), as for Radau IIA.
    pub fn is_stiffly_accurate(&self) -> bool {
        self.c[1] == 1.0 && self.a[1] == self.b
    }

    /// The algebraic-stability matrix `m_ij = b_i a_ij + b_j a_ji - b_i b_j`.
    pub fn algebraic_stability_matrix(&self) -> [[f64; 2]; 2] {
        let mut m = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                m[i][j] =
                    self.b[i] * self.a[i][j] + self.b[j] * self.a[j][i] - self.b[i] * self.b[j];
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order_conditions(t: &Tableau, order: i32) {
        // B(p): sum b_i c_i^(k-1) = 1/k; C(2): sum_j a_ij = c_i, sum_j a_ij c_j = c_i^2 / 2.
        for k in 1..=order {
            let s: f64 = (0..2).map(|i| t.b[i] * t.c[i].powi(k - 1)).sum();
            assert!((s - 1.0 / k as f64).abs() < 1e-15, "B({k})");
        }
        for i in 0..2 {
            assert!((t.a[i][0] + t.a[i][1] - t.c[i]).abs() < 1e-15);
            assert!(
                (t.a[i][0] * t.c[0] + t.a[i][1] * t.c[1] - t.c[i] * t.c[i] / 2.0).abs() < 1e-15
            );
        }
    }

    #[test]
    fn gauss_legendre_is_order_four_and_conservative() {
        let t = Tableau::gauss_legendre();
        order_conditions(&t, 4);
        let m = t.algebraic_stability_matrix();
        assert!(m.iter().flatten().all(|v| v.abs() < 1e-15), "{m:?}");
    }

    #[test]
    fn radau_iia_is_order_three_stiffly_accurate_and_algebraically_stable() {
        let t = Tableau::radau_iia();
        order_conditions(&t, 3);
        assert!(t.is_stiffly_accurate() && !Tableau::gauss_legendre().is_stiffly_accurate());
        let m = t.algebraic_stability_matrix();
        let (tr, det) = (m[0][0] + m[1][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]);
        assert!(
            tr > 0.0 && det >= -1e-16,
            "m = {m:?} must be positive semidefinite"
        );
    }
}
