//! Reference results with known solutions, shared by tests and benches.
//!
//! Each function computes its value from a closed form (to f64 accuracy), and
//! `data/reference/` keeps the published tables these closed forms are checked against,
//! with their sources.

/// The n-th root (n >= 1) of the clamped-free frequency equation `1 + cos x cosh x = 0`,
/// `x = beta_n l`, by Newton iteration from the asymptotic guess `(n - 1/2) pi`.
pub fn cantilever_root(n: usize) -> f64 {
    assert!(n >= 1);
    let mut x = if n == 1 {
        1.875
    } else {
        (n as f64 - 0.5) * std::f64::consts::PI
    };
    // Divided through by cosh x, the equation stays well scaled for large roots.
    for _ in 0..100 {
        let f = 1.0 / x.cosh() + x.cos();
        let df = -x.tanh() / x.cosh() - x.sin();
        let dx = f / df;
        x -= dx;
        if dx.abs() < 1e-15 * x {
            break;
        }
    }
    x
}

/// Natural circular frequency (rad/s) of the n-th clamped-free bending mode of a uniform
/// Euler-Bernoulli beam: `omega_n = (beta_n l)^2 sqrt(EI / (rhoA l^4))`.
pub fn cantilever_omega(n: usize, ei: f64, rho_a: f64, l: f64) -> f64 {
    let b = cantilever_root(n);
    b * b * (ei / (rho_a * l.powi(4))).sqrt()
}

/// Static tip deflection of a cantilever under a tip load P: `P L^3 / (3 EI)`.
pub fn cantilever_tip_deflection(p: f64, l: f64, ei: f64) -> f64 {
    p * l.powi(3) / (3.0 * ei)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_match_the_published_table() {
        // data/reference/cantilever_roots.toml, Blevins (1979) Table 8-1, 6 significant digits.
        let table: toml::Table =
            toml::from_str(include_str!("../data/reference/cantilever_roots.toml")).unwrap();
        let roots = table["beta_l"].as_array().unwrap();
        for (i, r) in roots.iter().enumerate() {
            let r = r.as_float().unwrap();
            assert!(
                (cantilever_root(i + 1) - r).abs() < 6e-6,
                "mode {}: {} vs {r}",
                i + 1,
                cantilever_root(i + 1)
            );
        }
    }
}
