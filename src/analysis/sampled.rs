//! The sampled closed loop, exactly: the FE model discretized by the zero-order hold over a
//! sample period, closed with the law's discretization and the computation delay, and its
//! eigenvalues in the z-plane (issue 18).
//!
//! # The plant over a period
//! With `C = eta K` (Kelvin-Voigt damping, stiffness-proportional) the FE model stays modal:
//! `K phi = w^2 M phi` gives coordinates `X = Phi eta` with
//! `eta_i'' + eta w_i^2 eta_i' + w_i^2 eta_i = p_i tau`, `p_i = Phi[theta, i]`. Each mode's
//! exponential and its step response are closed forms, so the discretization does not
//! lose accuracy as the mesh is refined (a dense scaling-and-squaring exponential of the
//! whole model does). The frequencies come from the singular values of the stiffness
//! factor in the mass-normalized coordinates ([`super::modes::stiffness_factor`]), whose
//! round-off is `eps N^2`, not the `eps N^4` of the assembled stiffness. The dense SVD and
//! the dense (complex, balanced) eigenvalues of the transition matrix cost O(N^3) a period:
//! measured 0.06 s at 64 elements, 4 s at 256 and 39 s at 512, where [`MAX_ELEMENTS`]
//! stops it (a `study sampling` scans some 200-400 periods).
//!
//! # The loop
//! At `t_k` the law reads `y_k = (theta, thetadot, T)` at `t_k-`, where
//! `T = tau - I_r thetaddot = (1 - I_r sum p_i^2) tau_- + I_r sum p_i (c_i eta_i' + w_i^2 eta_i)`:
//! the first term is the FE model's direct feedthrough of the torque applied before the
//! sample, `tau_-`, O(h) and a discretization artifact. Its output `c_k` takes effect at
//! `t_k + d`, so over `[t_k, t_{k+1})` the plant sees `c_{k-1}` for `d` and `c_k` for
//! `Ts - d`:
//!
//! ```text
//! x_{k+1}  = Phi(Ts) x_k + Phi(Ts - d) Gamma(d) c_{k-1} + Gamma(Ts - d) c_k
//! xi_{k+1} = Ad xi_k + Gy By y_k + old c_{k-1} + new c_k          (control::DiscreteLaw)
//! c_k      = d_theta theta_k + d_rate thetadot_k + d_T T_k + c . xi_k
//! ```
//!
//! with `tau_- = c_{k-1}` for `d < Ts` and `c_{k-2}` for `d = Ts`. The state
//! `(x, xi, c_{k-1}[, c_{k-2}])` moves by one matrix; its eigenvalues are the sampled poles.
//! Saturation, quantization and noise are left out: the analysis is of the linear loop.
//!
//! Several beams (`[[beam]]`) enter through the same FE matrices over every beam's free
//! DOFs, and `T = tau - I_r thetaddot` is then the sum of their root torques. Their damping
//! stays modal only when they share one Kelvin-Voigt time, which the analysis requires.

use super::gains::{run_variant, GainRun};
use super::modes::{stiffness_factor, FeMatrices};
use super::AnalysisError;
use crate::control::{Controller, DiscreteLaw, Discretization};
use crate::plant::Plant;
use crate::scenario::{Overrides, PlantModel, Scenario};
use nalgebra::{Complex, DMatrix};
use rayon::prelude::*;

/// Largest mesh the dense analysis takes.
pub const MAX_ELEMENTS: usize = 512;

/// The FE model's modes, as the sampled analysis uses them.
#[derive(Debug, Clone)]
pub struct ModalPlant {
    /// `w_i` (rad/s), the rigid mode (0) first.
    pub omega: Vec<f64>,
    /// `p_i = Phi[theta, i]`, the torque's participation and the angle's output weight.
    pub p: Vec<f64>,
    /// Damping `c_i = eta w_i^2` of each mode.
    pub c: Vec<f64>,
    pub ir: f64,
}

impl ModalPlant {
    /// The modes of `plant`. Refuses Rayleigh mass damping, which acts on the beam alone and
    /// so does not stay modal.
    pub fn new(plant: &Plant) -> Result<Self, AnalysisError> {
        if plant.params.rayleigh_alpha != 0.0 {
            return Err(AnalysisError::Input(format!(
                "{} = {}: the sampled analysis needs stiffness-proportional damping (Kelvin-Voigt eta, rayleigh_beta), which stays modal; rayleigh_alpha acts on the beam and not the hub",
                if plant.more.is_empty() {
                    "plant.rayleigh_alpha"
                } else {
                    "`beam.1.rayleigh_alpha`"
                },
                plant.params.rayleigh_alpha
            )));
        }
        if plant.elements() > MAX_ELEMENTS {
            return Err(AnalysisError::Input(format!(
                "{}: the sampled analysis is dense, O(N^3) a period; at most {MAX_ELEMENTS} elements{}",
                plant.elements_setting(),
                if plant.more.is_empty() { "" } else { " over all beams" }
            )));
        }
        // Several beams stay modal only with one Kelvin-Voigt time: C = (eta + beta_R) K.
        let bk = plant.damp_stiff();
        for b in plant.parts().skip(1) {
            if b.damp_stiff() != bk {
                return Err(AnalysisError::Input(format!(
                    "`beam.{k}.eta` + `beam.{k}.rayleigh_beta` = {}: the sampled analysis with several beams needs every beam's eta + rayleigh_beta equal to beam 1's ({}), so that the damping stays modal",
                    crate::short(b.damp_stiff()),
                    crate::short(bk),
                    k = b.index + 1,
                )));
            }
        }
        let fe = FeMatrices::new(plant);
        let m = fe.mass();
        let n = m.nrows();
        let l = m
            .clone()
            .cholesky()
            .ok_or_else(|| AnalysisError::Input("the mass matrix is not positive definite".into()))?
            .l();
        // G = L^-1 C^T: K = C^T C, so L^-1 K L^-T = G G^T, whose eigenvectors are G's left
        // singular vectors.
        let cf = stiffness_factor(plant, true);
        let g = l
            .solve_lower_triangular(&cf.transpose())
            .expect("a Cholesky factor is invertible");
        let svd = g.svd(true, false);
        let u = svd.u.expect("asked for U");
        // The rigid rotation, orthogonal to G's range: L^T e_theta, normalized.
        let mut u0 = l.row(0).transpose().into_owned();
        u0 /= u0.norm();
        let lt = l.transpose();
        let mut omega = vec![0.0];
        let mut vecs = vec![u0];
        for (k, &s) in svd.singular_values.iter().enumerate() {
            omega.push(s);
            vecs.push(u.column(k).into_owned());
        }
        let mut p = Vec::with_capacity(n);
        for v in &vecs {
            let phi = lt
                .solve_upper_triangular(v)
                .expect("a Cholesky factor is invertible");
            p.push(phi[0]);
        }
        let c = omega.iter().map(|w| bk * w * w).collect();
        Ok(Self {
            omega,
            p,
            c,
            ir: fe.ir,
        })
    }

    /// Modes.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// The direct feedthrough of the torque to `T`, `1 - I_r sum p_i^2` (O(h)).
    pub fn feedthrough(&self) -> f64 {
        1.0 - self.ir * self.p.iter().map(|p| p * p).sum::<f64>()
    }
}

/// Mode `(w, c)` over `t`: `e^{A t}` as `[[f0, f1], [-w^2 f1, f0 - c f1]]` and the step
/// response to a unit force, `(x, v)`, with `A = [[0, 1], [-w^2, -c]]`.
pub fn mode_zoh(w: f64, c: f64, t: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let w2 = w * w;
    if w == 0.0 && c == 0.0 {
        return ([[1.0, t], [0.0, 1.0]], [0.5 * t * t, t]);
    }
    let h = 0.5 * c;
    let disc = h * h - w2;
    // f1 = (e^{l1 t} - e^{l2 t}) / (l1 - l2), f0 = e^{l1 t} - l1 f1, l = -h +- z.
    let (f0, f1) = if disc < 0.0 {
        let wd = (-disc).sqrt();
        let e = (-h * t).exp();
        let (s, co) = (wd * t).sin_cos();
        let sinc = if wd * t < 1e-8 { t } else { s / wd };
        (e * (co + h * sinc), e * sinc)
    } else {
        let z = disc.sqrt();
        // The slow root without cancellation: l+ l- = w^2.
        let lm = -h - z;
        let lp = if lm != 0.0 { w2 / lm } else { 0.0 };
        let (ep, em) = ((lp * t).exp(), (lm * t).exp());
        let f1 = if z * t > 1e-3 {
            (ep - em) / (lp - lm)
        } else {
            // sinh(z t)/z e^{-h t} by its series.
            let zt2 = (z * t) * (z * t);
            (-h * t).exp() * t * (1.0 + zt2 / 6.0 + zt2 * zt2 / 120.0)
        };
        (ep - lp * f1, f1)
    };
    let phi = [[f0, f1], [-w2 * f1, f0 - c * f1]];
    // x'' + c x' + w^2 x = 1 from rest: x = (1 - f0)/w^2, x' = f1.
    let x = if w2 > 0.0 { (1.0 - f0) / w2 } else { 0.0 };
    (phi, [x, f1])
}

/// The transition matrix of the sampled loop (see the module docs), and its dimension's
/// layout: `2 n` modal states, then the law's, then the held torques.
pub fn transition(
    mp: &ModalPlant,
    ctrl: &dyn Controller,
    ts: f64,
    delay: f64,
    how: Discretization,
) -> DMatrix<f64> {
    let law = ctrl.law();
    let ns = law.n_states();
    let n = mp.len();
    let full = delay >= ts;
    let nt = if full { 2 } else { 1 };
    let dim = 2 * n + ns + nt;
    let (ix, it1) = (2 * n, 2 * n + ns);
    let disc = DiscreteLaw::new(&law, &ctrl.torque_input(), ts, delay, how);
    // y = Y z: theta, thetadot, T.
    let mut y = DMatrix::zeros(3, dim);
    for i in 0..n {
        y[(0, 2 * i)] = mp.p[i];
        y[(1, 2 * i + 1)] = mp.p[i];
        y[(2, 2 * i)] = mp.ir * mp.p[i] * mp.omega[i] * mp.omega[i];
        y[(2, 2 * i + 1)] = mp.ir * mp.p[i] * mp.c[i];
    }
    let tau_minus = if full { it1 + 1 } else { it1 };
    y[(2, tau_minus)] = mp.feedthrough();
    // c_k = K z.
    let mut kz = y.row(0) * law.d_theta + y.row(1) * law.d_rate + y.row(2) * law.d_t;
    for j in 0..ns {
        kz[ix + j] += law.c[j];
    }
    let mut f = DMatrix::zeros(dim, dim);
    for i in 0..n {
        let (w, c, p) = (mp.omega[i], mp.c[i], mp.p[i]);
        let (phi, _) = mode_zoh(w, c, ts);
        let (phi_rest, g_rest) = mode_zoh(w, c, ts - delay);
        let (_, g_d) = mode_zoh(w, c, delay);
        let r = 2 * i;
        for a in 0..2 {
            for b in 0..2 {
                f[(r + a, r + b)] = phi[a][b];
            }
            // c_{k-1} over [t_k, t_k + d), then c_k.
            let old = p * (phi_rest[a][0] * g_d[0] + phi_rest[a][1] * g_d[1]);
            f[(r + a, it1)] += old;
            let new = p * g_rest[a];
            for j in 0..dim {
                f[(r + a, j)] += new * kz[j];
            }
        }
    }
    if ns > 0 {
        let gyby = &disc.gy * &disc.by * &y;
        for k in 0..ns {
            for j in 0..ns {
                f[(ix + k, ix + j)] += disc.ad[(k, j)];
            }
            for j in 0..dim {
                f[(ix + k, j)] += gyby[(k, j)] + disc.new[k] * kz[j];
            }
            f[(ix + k, it1)] += disc.old[k];
        }
    }
    for j in 0..dim {
        f[(it1, j)] = kz[j];
    }
    if full {
        f[(it1 + 1, it1)] = 1.0;
    }
    f
}

/// The sampled closed loop's eigenvalues, largest modulus first.
pub fn sampled_poles(
    mp: &ModalPlant,
    ctrl: &dyn Controller,
    ts: f64,
    delay: f64,
    how: Discretization,
) -> Vec<Complex<f64>> {
    let f = transition(mp, ctrl, ts, delay, how);
    // Balanced, by faer: nalgebra's real Schur loses about 1e-8 here.
    let mut z = slewlab_solvers::eigen::eigenvalues(&f)
        .unwrap_or_else(|_| f.complex_eigenvalues().iter().copied().collect());
    z.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
    z
}

/// The spectral radius of the sampled loop.
pub fn spectral_radius(
    mp: &ModalPlant,
    ctrl: &dyn Controller,
    ts: f64,
    delay: f64,
    how: Discretization,
) -> f64 {
    sampled_poles(mp, ctrl, ts, delay, how)
        .first()
        .map_or(0.0, |z| z.norm())
}

/// How the search for the stability limit went.
#[derive(Debug, Clone)]
pub struct StabilityLimit {
    /// The smallest period at which the spectral radius reaches 1, to 1e-7 relative;
    /// `None` when the scan found none.
    pub period: Option<f64>,
    /// The scan: `(Ts, rho)`, through the end of the window with the crossing.
    pub scan: Vec<(f64, f64)>,
    /// Spectral-radius evaluations in the bisection.
    pub bisections: usize,
}

/// Periods per window of the scan in [`stability_limit`].
pub const SCAN_POINTS: usize = 200;

/// Windows the scan doubles through before it gives up: `[lo, H], [H, 2H], ...,
/// [2^(W-2) H, 2^(W-1) H]`.
pub const SCAN_WINDOWS: usize = 7;

/// The smallest period above `lo` at which the spectral radius reaches 1. rho is not
/// monotone in Ts, so the scan is uniform, not geometric: [`SCAN_POINTS`] periods in
/// `(lo, hi]`, then as many in each doubled window `(hi, 2 hi]`, ... up to
/// [`SCAN_WINDOWS`] windows, stopping at the first window with a crossing. A stable window
/// narrower than the spacing there could hide a crossing. Bisection on the bracketing pair
/// then narrows it to 1e-7 relative. The delay stays fixed; a period below it is not
/// scanned.
pub fn stability_limit(
    mp: &ModalPlant,
    ctrl: &dyn Controller,
    delay: f64,
    how: Discretization,
    lo: f64,
    hi: f64,
) -> StabilityLimit {
    let rho = |ts: f64| spectral_radius(mp, ctrl, ts, delay, how);
    let mut scan = Vec::new();
    let mut bracket = None;
    let (mut a, mut b) = (lo, hi);
    for _ in 0..SCAN_WINDOWS {
        let pts: Vec<f64> = (1..=SCAN_POINTS)
            .map(|i| a + (b - a) * i as f64 / SCAN_POINTS as f64)
            .collect();
        let r: Vec<f64> = pts.par_iter().map(|&t| rho(t)).collect();
        // The whole window is kept, past the crossing, for the picture.
        let mut prev = a;
        for (&t, &x) in pts.iter().zip(&r) {
            scan.push((t, x));
            if x >= 1.0 && bracket.is_none() {
                bracket = Some((prev, t));
            }
            prev = t;
        }
        if bracket.is_some() {
            break;
        }
        (a, b) = (b, 2.0 * b);
    }
    let mut bisections = 0;
    let period = bracket.map(|(mut a, mut b)| {
        while (b - a) > 1e-7 * b {
            let m = 0.5 * (a + b);
            bisections += 1;
            if rho(m) >= 1.0 {
                b = m;
            } else {
                a = m;
            }
        }
        b
    });
    StabilityLimit {
        period,
        scan,
        bisections,
    }
}

/// One period of `study sampling`.
#[derive(Debug, Clone)]
pub struct SamplingRow {
    pub period: f64,
    pub spectral_radius: f64,
    /// The decay rate of `M` the analysis predicts, `-2 ln(rho) / Ts` (1/s; negative when
    /// it grows): `M` is quadratic in the state.
    pub predicted_rate: f64,
    /// The simulated run at this period.
    pub run: GainRun,
}

/// The scenario text with `[implementation].sample_period = ts` (the table made if absent).
pub fn with_period(text: &str, ts: f64) -> Result<String, AnalysisError> {
    let mut doc: toml::Value = toml::from_str(text)
        .map_err(|e| AnalysisError::Input(format!("the scenario is not valid TOML: {e}")))?;
    let root = doc
        .as_table_mut()
        .ok_or_else(|| AnalysisError::Input("the scenario is not a TOML table".into()))?;
    let imp = root
        .entry("implementation")
        .or_insert_with(|| toml::Value::Table(Default::default()));
    let t = imp
        .as_table_mut()
        .ok_or_else(|| AnalysisError::Input("`implementation` is not a table".into()))?;
    t.insert("sample_period".into(), toml::Value::Float(ts));
    toml::to_string(&doc).map_err(|e| AnalysisError::Input(e.to_string()))
}

/// The variant of `sc` sampled at `ts`, parsed and validated.
pub fn variant(
    sc: &Scenario,
    source: &str,
    ts: f64,
    ov: &Overrides,
) -> Result<Scenario, AnalysisError> {
    let text = with_period(&sc.text, ts)?;
    Ok(Scenario::parse(
        &text,
        &format!("{source} with implementation.sample_period = {ts}"),
        &sc.name,
        ov,
    )?)
}

/// One period of `study sampling`: the exact spectral radius of `sc` sampled at `ts` and
/// the simulation of `variant` (that scenario, from [`variant`]).
pub fn row(
    sc: &Scenario,
    mp: &ModalPlant,
    variant: &Scenario,
    ts: f64,
) -> Result<SamplingRow, AnalysisError> {
    let (delay, how) = settings(sc);
    let rho = spectral_radius(mp, sc.law.controller().as_ref(), ts, delay, how);
    Ok(SamplingRow {
        period: ts,
        spectral_radius: rho,
        predicted_rate: -2.0 * rho.ln() / ts,
        run: run_variant(variant)?,
    })
}

/// The largest stable period of `sc`, scanned up to the longest of `periods`.
pub fn limit(sc: &Scenario, mp: &ModalPlant, periods: &[f64]) -> StabilityLimit {
    let (delay, how) = settings(sc);
    let hi = periods.iter().copied().fold(0.0, f64::max);
    stability_limit(
        mp,
        sc.law.controller().as_ref(),
        delay,
        how,
        delay,
        hi.max(delay),
    )
}

/// A scenario's sampled loop at one period: the law, its discretization and delay from
/// `[implementation]` (ZOH and no delay without one).
#[derive(Debug, Clone)]
pub struct SampledLoop {
    pub period: f64,
    pub delay: f64,
    pub discretization: Discretization,
    /// Largest modulus first.
    pub poles: Vec<Complex<f64>>,
    pub spectral_radius: f64,
    /// The FE model's torque feedthrough to `T`, `1 - I_r sum p_i^2`.
    pub feedthrough: f64,
}

/// The delay and discretization a scenario's analysis uses.
pub fn settings(sc: &Scenario) -> (f64, Discretization) {
    sc.implementation
        .map_or((0.0, Discretization::Zoh), |i| (i.delay, i.discretization))
}

/// Checks that the sampled analysis applies to `sc` and builds its modes.
pub fn modal_plant(sc: &Scenario) -> Result<ModalPlant, AnalysisError> {
    if sc.model != PlantModel::Linear {
        return Err(AnalysisError::Input(format!(
            "plant.model = \"{}\": the sampled analysis is of the linear model",
            sc.model.name()
        )));
    }
    let ctrl = sc.law.controller();
    if ctrl.hub_motion().is_some() || ctrl.kind() == "open_loop" || ctrl.kind() == "multiplier" {
        return Err(AnalysisError::Input(format!(
            "law.kind = \"{}\": the sampled analysis needs a linear feedback law",
            ctrl.kind()
        )));
    }
    ModalPlant::new(&sc.plant())
}

/// The sampled loop of `sc` at the period `ts`.
pub fn sampled_loop(sc: &Scenario, ts: f64) -> Result<SampledLoop, AnalysisError> {
    let (delay, how) = settings(sc);
    if !(ts.is_finite() && ts > 0.0 && ts >= delay) {
        return Err(AnalysisError::Input(format!(
            "`--sample-period` = {}: must be a finite period > 0 and >= the scenario's implementation.delay = {} s",
            crate::short(ts),
            crate::short(delay)
        )));
    }
    let mp = modal_plant(sc)?;
    let ctrl = sc.law.controller();
    let poles = sampled_poles(&mp, ctrl.as_ref(), ts, delay, how);
    Ok(SampledLoop {
        period: ts,
        delay,
        discretization: how,
        spectral_radius: poles.first().map_or(0.0, |z| z.norm()),
        poles,
        feedthrough: mp.feedthrough(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed forms against a fine numerical integration of each regime.
    #[test]
    fn mode_zoh_matches_integration() {
        for &(w, c) in &[
            (3.0, 0.1),
            (5.0, 10.0),
            (2.0, 4.0),
            (0.0, 0.0),
            (1e3, 5e3),
            (1e4, 5e5),
        ] {
            let t = 0.02;
            let (phi, g) = mode_zoh(w, c, t);
            // RK4 on x'' = -w^2 x - c x' + f, from (1, 0), (0, 1) and rest with f = 1.
            let run = |x0: f64, v0: f64, f: f64| {
                let steps = 200_000;
                let h = t / steps as f64;
                let (mut x, mut v) = (x0, v0);
                let acc = |x: f64, v: f64| -w * w * x - c * v + f;
                for _ in 0..steps {
                    let (k1x, k1v) = (v, acc(x, v));
                    let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
                    let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
                    let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
                    x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
                    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
                }
                (x, v)
            };
            if c * t / 200_000.0 > 1.0 {
                continue; // RK4 would be unstable; the closed form's regime is covered above.
            }
            let (x1, v1) = run(1.0, 0.0, 0.0);
            let (x2, v2) = run(0.0, 1.0, 0.0);
            let (x3, v3) = run(0.0, 0.0, 1.0);
            let tol = 1e-10;
            assert!(
                (phi[0][0] - x1).abs() < tol
                    && (phi[1][0] - v1).abs() < tol * w.max(1.0) * w.max(1.0),
                "{w} {c}"
            );
            assert!(
                (phi[0][1] - x2).abs() < tol && (phi[1][1] - v2).abs() < tol,
                "{w} {c}"
            );
            assert!(
                (g[0] - x3).abs() < tol * t * t && (g[1] - v3).abs() < tol,
                "{w} {c}: {g:?} {x3} {v3}"
            );
        }
    }
}
