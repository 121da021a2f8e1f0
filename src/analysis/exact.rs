//! Exact characteristic roots of the hybrid hub-beam model in the Laplace domain,
//! independent of the finite elements.
//!
//! In the absolute deflection `Y = w + x theta` the beam obeys
//! `mu Y'''' + rhoA s_a^2 Y = 0`, `mu = EI (1 + (eta + beta_R) s)`, `s_a^2 = s^2 + alpha_R s`,
//! so `Y(x) = Y0 K1 + Y0' K2 + Y0'' K3 + Y0''' K4` in the Krylov functions of
//! `beta^4 = -rhoA s_a^2 / mu` and `xi = x - l0`:
//!
//! ```text
//! K1 = (cosh + cos)/2,  K2 = (sinh + sin)/(2 beta),  K3 = (cosh - cos)/(2 beta^2),
//! K4 = (sinh - sin)/(2 beta^3)    (of beta xi);   K1' = beta^4 K4, K2' = K1, K3' = K2, K4' = K3
//! ```
//!
//! They are entire in `beta^4`, so the determinant below is analytic in `s` with no branch
//! of the fourth root to choose. The clamp gives `Y0 = l0 Theta`, `Y0' = Theta`; the root
//! moment and shear are `M0 = mu Y0''`, `S0 = mu Y0'''`. The unknowns `(Theta, Y0'', Y0''')`
//! meet the tip conditions `mu Y'' + s_a^2 (J Y' + m e Y_c) = 0`, `mu Y''' - m s_a^2 Y_c = 0`
//! (a tip body of mass m and inertia J about its centre, e beyond the tip: Y_c = Y + e Y') and the hub
//! equation `I_r s^2 Theta = tau - T`, `T = l0 S0 - M0`, with the law's transfer functions
//! `tau = G_theta(s) Theta + G_T(s) T` (from its [`LinearLaw`]), the hub row multiplied by
//! `det(sI - A)` of the law. A root of the 3 x 3 determinant is a closed-loop pole; complex
//! Newton iteration refines an FE pole to it.
//!
//! Several beams on the pinned hub (`[[beam]]`) each add their own two unknowns and two tip
//! rows, and their `T_i` sum in the hub row: the determinant is `(1 + 2 n)` square for `n`
//! beams. A beam's root angle enters no equation.

use crate::control::LinearLaw;
use crate::plant::PlantParams;
use nalgebra::{Complex, DMatrix};

type C = Complex<f64>;

/// Which boundary value problem.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The hub free and uncontrolled (`tau = 0`): the vehicle modes.
    FreeHub,
    /// The hub clamped (`Theta = 0`): the cantilever.
    Clamped,
    /// The closed loop of a law.
    ClosedLoop(LinearLaw),
}

/// The continuum model's parameters (the point force does not affect roots).
#[derive(Debug, Clone)]
pub struct ExactModel {
    /// The hub and beam 1.
    pub p: PlantParams,
    /// Beams 2, 3, ... (their `ir` unused).
    pub more: Vec<PlantParams>,
    pub problem: Problem,
}

/// Krylov functions `K1..K4` of `beta^4` at `xi` (entire in `beta^4`).
pub fn krylov(b4: C, xi: f64) -> [C; 4] {
    let z4 = b4 * xi.powi(4);
    if z4.norm() < 1.0 {
        // Power series in z = (beta xi)^4: K_{j+1} = sum_k z^k xi^j / (4k + j)!.
        let mut out = [C::new(0.0, 0.0); 4];
        for (j, o) in out.iter_mut().enumerate() {
            let mut term = C::new(xi.powi(j as i32) / factorial(j), 0.0);
            let mut k = 0;
            while term.norm() > 1e-18 * o.norm().max(f64::MIN_POSITIVE) || k < 2 {
                *o += term;
                k += 1;
                let denom: f64 = ((4 * k - 3 + j)..=(4 * k + j)).map(|d| d as f64).product();
                term *= z4 / denom;
                if k > 60 {
                    break;
                }
            }
        }
        return out;
    }
    let b = b4.sqrt().sqrt();
    let x = b * xi;
    let (ch, sh, c, s) = (x.cosh(), x.sinh(), x.cos(), x.sin());
    [
        (ch + c) * 0.5,
        (sh + s) / (b * 2.0),
        (ch - c) / (b * b * 2.0),
        (sh - s) / (b * b * b * 2.0),
    ]
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

impl ExactModel {
    pub fn new(p: &PlantParams, problem: Problem) -> Self {
        Self::with_beams(p, &[], problem)
    }

    /// The hub of `p` carrying beam 1 (of `p`) and the beams `more`.
    pub fn with_beams(p: &PlantParams, more: &[PlantParams], problem: Problem) -> Self {
        Self {
            p: p.clone(),
            more: more.to_vec(),
            problem,
        }
    }

    /// The law's `(p G_theta(s), p G_T(s), p)` with `p = det(sI - A)`, which clears the
    /// denominators: the modes that the loop cannot see (a prefilter's, driven by the command
    /// alone) then remain roots of the determinant.
    fn law_tf(law: &LinearLaw, s: C) -> (C, C, C) {
        let ns = law.n_states();
        let m = DMatrix::from_fn(ns, ns, |i, j| {
            let d = if i == j { s } else { C::new(0.0, 0.0) };
            d - law.a[i * ns + j]
        });
        let rhs = DMatrix::from_fn(ns, 2, |i, j| {
            if j == 0 {
                C::new(law.b_theta[i], 0.0) + s * law.b_rate[i]
            } else {
                C::new(law.b_t[i], 0.0)
            }
        });
        let p = if ns > 0 {
            m.determinant()
        } else {
            C::new(1.0, 0.0)
        };
        let mut pgth = p * (C::new(law.d_theta, 0.0) + s * law.d_rate);
        let mut pgt = p * law.d_t;
        // p (sI - A)^-1 rhs = adj(sI - A) rhs by Cramer's rule: finite at the law's poles.
        for i in 0..ns {
            for (col, g) in [(0, &mut pgth), (1, &mut pgt)] {
                let mut mi = m.clone();
                for r in 0..ns {
                    mi[(r, i)] = rhs[(r, col)];
                }
                *g += mi.determinant() * law.c[i];
            }
        }
        (pgth, pgt, p)
    }

    /// The characteristic matrix at `s`: unknowns `Theta` and each beam's `(Y0'', Y0''')`,
    /// rows each beam's two tip conditions and the hub's equation, whose `T` is the sum of
    /// the beams' `l0_i S0_i - M0_i` (a beam's root angle enters no equation of a pinned hub).
    /// Clamped, the hub row and `Theta` drop out and the beams decouple.
    pub fn matrix(&self, s: C) -> DMatrix<C> {
        let nb = 1 + self.more.len();
        let n = 1 + 2 * nb;
        let mut m = DMatrix::from_element(n, n, C::new(0.0, 0.0));
        // Hub row: (I_r s^2 - G_theta) Theta + (1 - G_T) sum_i mu_i (l0_i Y0'''_i - Y0''_i)
        // = 0, multiplied by det(sI - A) of the law (see `law_tf`).
        let (pgth, pgt, pd) = match &self.problem {
            Problem::ClosedLoop(law) => Self::law_tf(law, s),
            _ => (C::new(0.0, 0.0), C::new(0.0, 0.0), C::new(1.0, 0.0)),
        };
        let hub = 2 * nb;
        m[(hub, 0)] = pd * s * s * self.p.ir - pgth;
        for (i, p) in std::iter::once(&self.p).chain(&self.more).enumerate() {
            let (rows, mu) = tip_rows(p, s);
            for (r, row) in rows.iter().enumerate() {
                m[(2 * i + r, 0)] = row[0];
                m[(2 * i + r, 1 + 2 * i)] = row[1];
                m[(2 * i + r, 2 + 2 * i)] = row[2];
            }
            m[(hub, 1 + 2 * i)] = -(pd - pgt) * mu;
            m[(hub, 2 + 2 * i)] = (pd - pgt) * mu * p.l0;
        }
        if self.problem == Problem::Clamped {
            // Theta = 0: drop the hub row and the Theta column.
            return m.view((0, 1), (n - 1, n - 1)).into_owned();
        }
        m
    }

    /// The characteristic determinant. It is left unscaled: any scaling by magnitudes
    /// would not be analytic in `s`, and Newton's step `D / D'` needs no scale.
    pub fn determinant(&self, s: C) -> C {
        self.matrix(s).determinant()
    }

    /// Refines `s0` to a root by complex Newton iteration with a central-difference
    /// derivative. Returns the root and the number of iterations, or `None` when it does not
    /// converge: to `|ds| <= 1e-14 |s|`, or to a round-off floor where the steps, already
    /// below `1e-9 |s|`, stop shrinking. The floor rises with the mode: the determinant
    /// cancels terms of size `cosh(beta l) ~ e^(beta l)`, so it keeps about
    /// `eps e^(beta l)` relative precision (1e-9 near the sixth vehicle mode).
    pub fn refine(&self, s0: C) -> Option<(C, usize)> {
        let mut s = s0;
        let mut last = f64::INFINITY;
        for it in 1..=60 {
            let h = 1e-6 * s.norm().max(1e-3);
            let d = self.determinant(s);
            let dp = (self.determinant(s + h) - self.determinant(s - h)) / (2.0 * h);
            if !(dp.norm() > 0.0) {
                return None;
            }
            let step = d / dp;
            s -= step;
            if !(s.re.is_finite() && s.im.is_finite()) {
                return None;
            }
            let size = step.norm() / s.norm().max(1e-12);
            if size <= 1e-14 || (size <= 1e-9 && size >= last) {
                return Some((s, it));
            }
            last = size;
        }
        None
    }
}

/// One beam's two tip conditions at `s`, per unknown `(Theta, Y0'', Y0''')`, and its
/// complex modulus `mu`.
fn tip_rows(p: &PlantParams, s: C) -> ([[C; 3]; 2], C) {
    let mu = (s * (p.eta + p.rayleigh_beta) + 1.0) * p.ei;
    let sa2 = s * s + s * p.rayleigh_alpha;
    let b4 = -sa2 * p.rho_a / mu;
    let [k1, k2, k3, k4] = krylov(b4, p.l);
    let l0 = p.l0;
    // Y, Y', Y'', Y''' at the tip, per unknown.
    let y = [k1 * l0 + k2, k3, k4];
    let y1 = [b4 * k4 * l0 + k1, k2, k3];
    let y2 = [b4 * (k3 * l0 + k4), k1, k2];
    let y3 = [b4 * (k2 * l0 + k3), b4 * k4, k1];
    let mut rows = [[C::new(0.0, 0.0); 3]; 2];
    for j in 0..3 {
        if p.tip_offset == 0.0 {
            rows[0][j] = mu * y2[j] + sa2 * p.tip_inertia * y1[j];
            rows[1][j] = mu * y3[j] - sa2 * p.tip_mass * y[j];
        } else {
            // The tip body's centre of mass e beyond the tip moves with Y + e Y'.
            let e = p.tip_offset;
            let yc = y[j] + y1[j] * e;
            rows[0][j] = mu * y2[j] + sa2 * (y1[j] * p.tip_inertia + yc * (p.tip_mass * e));
            rows[1][j] = mu * y3[j] - sa2 * p.tip_mass * yc;
        }
    }
    (rows, mu)
}

/// Refines an undamped vehicle frequency (rad/s, free hub) from `w0`. A frequency that two
/// or more beams share when clamped is one whose modes the hub does not see (`Theta = 0`,
/// `sum_i c_i T_i = 0`): a multiple root of the vehicle determinant for three or more equal
/// beams, where Newton crawls or fails. Such a root is taken from the beams' own simple
/// clamped roots (equal to 1e-12), unless Newton on the vehicle determinant finds another
/// root from `w0` (high modes, where vehicle and clamped frequencies draw together).
pub fn refine_vehicle_omega(free: &ExactModel, w0: f64) -> Option<f64> {
    let full = free.refine(C::new(0.0, w0)).map(|(s, _)| s.im.abs());
    if free.more.is_empty() {
        return full;
    }
    let roots: Vec<f64> = std::iter::once(&free.p)
        .chain(&free.more)
        .filter_map(|p| ExactModel::new(p, Problem::Clamped).refine(C::new(0.0, w0)))
        .map(|(s, _)| s.im.abs())
        .filter(|w| (w - w0).abs() <= 1e-3 * w0)
        .collect();
    let shared = roots.iter().enumerate().find_map(|(a, &x)| {
        roots[a + 1..]
            .iter()
            .any(|&y| (x - y).abs() <= 1e-12 * x)
            .then_some(x)
    });
    match (shared, full) {
        (Some(c), Some(f)) if (f - c).abs() > 1e-6 * c => Some(f),
        (Some(c), _) => Some(c),
        (None, f) => f,
    }
}

/// Refines undamped frequencies (Hz) on the imaginary axis.
pub fn refine_hz(model: &ExactModel, hz: f64) -> Option<f64> {
    let w = 2.0 * std::f64::consts::PI * hz;
    model
        .refine(C::new(0.0, w))
        .map(|(s, _)| s.im.abs() / (2.0 * std::f64::consts::PI))
}
