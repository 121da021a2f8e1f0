//! The paper's model: the vehicle's exact free-hub modes truncated after the n-th flexible
//! mode, driven by the same laws. It exists to measure what the truncation costs against
//! the converged FE model (`slewlab compare-modal`).
//!
//! Mode `i` has the hub rotation `Theta_i`, the absolute deflection `Y_i(x)` (from the null
//! vector of [`super::exact`]'s characteristic matrix at `s = j w_i`), the modal mass
//! `M_i = I_r Theta_i^2 + int rhoA Y_i^2 + m Y_i(L)^2 + J Y_i'(L)^2` and stiffness
//! `w_i^2 M_i`; mode 0 is the rigid rotation. With Kelvin-Voigt damping, which is
//! stiffness-proportional and so stays modal, the coordinates `eta` obey
//!
//! ```text
//! M_i eta_i'' + (eta + beta_R) K_i eta_i' + K_i eta_i = Theta_i tau + f Y_i(x_f)
//! theta = sum Theta_i eta_i,   M0 = EI sum Y_i''(l0) (eta_i + eta eta_i'),   S0 likewise with Y_i'''
//! ```
//!
//! The root forces come from the modal sum, as in the paper, so `T = l0 S0 - M0` no longer
//! equals `tau - I_r thetaddot`: that is the truncation's error in the loop. The closed loop
//! is linear, `z' = F z + g(t)`, and is advanced with the exact matrix exponential of `F`
//! over each step (inputs held at the step's midpoint), so the comparison carries no time
//! discretization error beyond that of the inputs.
//!
//! Several beams on the pinned hub (`[[beam]]`): each mode has every beam's shape, from the
//! null vector of the several-beam characteristic matrix; the modal mass sums the hub's and
//! every beam's, and `T` the beams' `l0_k S0_k - M0_k`. The damping stays modal when the
//! beams share one Kelvin-Voigt time, which the model requires.

use super::exact::{krylov, refine_vehicle_omega, ExactModel, Problem};
use crate::control::{Controller, LinearLaw};
use crate::plant::PlantParams;
use nalgebra::{Complex, DMatrix, DVector};

/// One exact vehicle mode.
#[derive(Debug, Clone)]
pub struct VehicleMode {
    /// rad/s (0 for the rigid rotation).
    pub omega: f64,
    pub theta: f64,
    /// `Y''(l0)` and `Y'''(l0)`.
    pub curvature: f64,
    pub shear: f64,
    /// Those of beams 2, 3, ... (none for one beam).
    pub more: Vec<(f64, f64)>,
    pub mass: f64,
}

/// Why a modal model cannot be built.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ModalError {
    #[error(
        "mode {mode}: Newton did not converge to an exact vehicle frequency near {guess_hz} Hz"
    )]
    Root { mode: usize, guess_hz: f64 },
    #[error(
        "the modal model keeps damping modal only without Rayleigh alpha (rayleigh_alpha = {0})"
    )]
    RayleighAlpha(f64),
    #[error(
        "`beam.{beam}.eta` + `beam.{beam}.rayleigh_beta` = {value}: the modal model of several beams keeps damping modal only with every beam's equal to beam 1's ({first})"
    )]
    Damping {
        beam: usize,
        value: String,
        first: String,
    },
}

/// `Y`, `Y'` at `xi` of a mode with root values `(Theta, Y0'', Y0''')`, and `beta^4`.
fn shape(p: &PlantParams, b4: f64, v: [f64; 3], xi: f64) -> (f64, f64) {
    let k = krylov(Complex::new(b4, 0.0), xi).map(|z| z.re);
    let y = v[0] * (p.l0 * k[0] + k[1]) + v[1] * k[2] + v[2] * k[3];
    let y1 = v[0] * (p.l0 * b4 * k[3] + k[0]) + v[1] * k[1] + v[2] * k[2];
    (y, y1)
}

/// Gauss-Legendre nodes and weights (5 points) on [-1, 1].
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// The rigid rotation and the first `n` exact flexible vehicle modes (undamped), from
/// frequency guesses in Hz (FE values).
pub fn vehicle_modes_exact(
    p: &PlantParams,
    guesses_hz: &[f64],
    n: usize,
) -> Result<Vec<VehicleMode>, ModalError> {
    vehicle_modes_exact_beams(p, &[], guesses_hz, n)
}

/// `m` plus a beam's rigid-rotation inertia about the hub centre: its own and its tip
/// body's.
fn add_rigid_inertia(m: f64, p: &PlantParams) -> f64 {
    m + p.rho_a * ((p.l0 + p.l).powi(3) - p.l0.powi(3)) / 3.0
        + p.tip_mass * (p.l0 + p.l + p.tip_offset).powi(2)
        + p.tip_inertia
}

/// `acc` plus a beam's share of a mode's modal mass, `int rhoA Y^2 + m Y_c(L)^2 + J Y'(L)^2`,
/// by composite Gauss-Legendre (40 panels, 5 points).
fn add_beam_mass(acc: f64, p: &PlantParams, b4: f64, v: [f64; 3]) -> f64 {
    let panels = 40;
    let h = p.l / panels as f64;
    let mut int = 0.0;
    for k in 0..panels {
        for (xg, wg) in GL5 {
            let xi = h * (k as f64 + 0.5 * (xg + 1.0));
            let (y, _) = shape(p, b4, v, xi);
            int += 0.5 * h * wg * y * y;
        }
    }
    let (yl, y1l) = shape(p, b4, v, p.l);
    // The tip body's centre, tip_offset beyond the tip, moves with Y + e Y'.
    let yc = if p.tip_offset == 0.0 {
        yl
    } else {
        yl + p.tip_offset * y1l
    };
    acc + p.rho_a * int + p.tip_mass * yc * yc + p.tip_inertia * y1l * y1l
}

/// A beam's tip deflection in the hub frame, `w(L) = Y(L) - (l0 + l) Theta`.
fn tip_w(p: &PlantParams, b4: f64, v: [f64; 3]) -> f64 {
    shape(p, b4, v, p.l).0 - (p.l0 + p.l) * v[0]
}

/// [`vehicle_modes_exact`] of the hub of `p` carrying beam 1 (of `p`) and the beams `more`.
pub fn vehicle_modes_exact_beams(
    p: &PlantParams,
    more: &[PlantParams],
    guesses_hz: &[f64],
    n: usize,
) -> Result<Vec<VehicleMode>, ModalError> {
    let still = |p: &PlantParams| PlantParams {
        eta: 0.0,
        rayleigh_beta: 0.0,
        rayleigh_alpha: 0.0,
        ..p.clone()
    };
    let undamped = still(p);
    let others: Vec<PlantParams> = more.iter().map(still).collect();
    let model = ExactModel::with_beams(&undamped, &others, Problem::FreeHub);
    let rigid_mass = more
        .iter()
        .fold(add_rigid_inertia(p.ir, p), add_rigid_inertia);
    let mut modes = vec![VehicleMode {
        omega: 0.0,
        theta: 1.0,
        curvature: 0.0,
        shear: 0.0,
        more: vec![(0.0, 0.0); more.len()],
        mass: rigid_mass,
    }];
    for (i, &g) in guesses_hz.iter().take(n).enumerate() {
        let w0 = 2.0 * std::f64::consts::PI * g;
        let omega = refine_vehicle_omega(&model, w0).ok_or(ModalError::Root {
            mode: i + 1,
            guess_hz: g,
        })?;
        if (omega - w0).abs() > 1e-3 * w0 {
            return Err(ModalError::Root {
                mode: i + 1,
                guess_hz: g,
            });
        }
        if !more.is_empty() {
            // Equal beams repeat a frequency (their hub-blind modes): each repeat takes the
            // next singular vector of the null space, orthogonal to the ones before.
            let repeat = modes
                .iter()
                .filter(|m| (m.omega - omega).abs() <= 1e-9 * omega)
                .count();
            modes.push(several_beams_mode(&model, omega, repeat));
            continue;
        }
        let m = model.matrix(Complex::new(0.0, omega));
        // The null vector: the cross product of the two tip rows (real at s = j w).
        let (r0, r1) = (
            [m[(0, 0)].re, m[(0, 1)].re, m[(0, 2)].re],
            [m[(1, 0)].re, m[(1, 1)].re, m[(1, 2)].re],
        );
        let mut v = [
            r0[1] * r1[2] - r0[2] * r1[1],
            r0[2] * r1[0] - r0[0] * r1[2],
            r0[0] * r1[1] - r0[1] * r1[0],
        ];
        let b4 = undamped.rho_a * omega * omega / undamped.ei;
        // Normalize to a unit tip deflection in the hub frame.
        let wl = tip_w(&undamped, b4, v);
        for x in v.iter_mut() {
            *x /= wl;
        }
        let mass = add_beam_mass(p.ir * v[0] * v[0], &undamped, b4, v);
        modes.push(VehicleMode {
            omega,
            theta: v[0],
            curvature: v[1],
            shear: v[2],
            more: vec![],
            mass,
        });
    }
    Ok(modes)
}

/// A vehicle mode of several beams at its exact `omega`: a null vector of the (real, at
/// `s = j omega`) characteristic matrix, the right singular vector of its smallest singular
/// value (of its `repeat + 1`-th smallest, for a frequency that equal beams repeat), scaled to
/// a unit tip deflection (hub frame) on the beam that moves most. Equal beams have equal
/// masses per shape, so singular vectors orthogonal in the root unknowns are modes orthogonal
/// in the mass.
fn several_beams_mode(model: &ExactModel, omega: f64, repeat: usize) -> VehicleMode {
    let m = model.matrix(Complex::new(0.0, omega)).map(|z| z.re);
    let svd = m.svd(false, true);
    let vt = svd.v_t.expect("asked for V^T");
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    let k = order[repeat.min(order.len() - 1)];
    let x: Vec<f64> = vt.row(k).iter().copied().collect();
    let beams: Vec<&PlantParams> = std::iter::once(&model.p).chain(&model.more).collect();
    let b4 = |p: &PlantParams| p.rho_a * omega * omega / p.ei;
    let v = |i: usize| [x[0], x[1 + 2 * i], x[2 + 2 * i]];
    let big = beams
        .iter()
        .enumerate()
        .map(|(i, p)| tip_w(p, b4(p), v(i)))
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .expect("a beam");
    let x: Vec<f64> = x.iter().map(|c| c / big).collect();
    let v = |i: usize| [x[0], x[1 + 2 * i], x[2 + 2 * i]];
    let mass = beams
        .iter()
        .enumerate()
        .fold(model.p.ir * x[0] * x[0], |m, (i, p)| {
            add_beam_mass(m, p, b4(p), v(i))
        });
    VehicleMode {
        omega,
        theta: x[0],
        curvature: x[1],
        shear: x[2],
        more: (1..beams.len())
            .map(|i| (x[1 + 2 * i], x[2 + 2 * i]))
            .collect(),
        mass,
    }
}

/// Whether the damping of the hub of `p` with beam 1 (of `p`) and the beams `more` stays
/// modal: stiffness-proportional only, with one Kelvin-Voigt time for all beams.
pub fn check_damping(p: &PlantParams, more: &[PlantParams]) -> Result<(), ModalError> {
    if p.rayleigh_alpha != 0.0 {
        return Err(ModalError::RayleighAlpha(p.rayleigh_alpha));
    }
    let first = p.eta + p.rayleigh_beta;
    for (k, b) in more.iter().enumerate() {
        let value = b.eta + b.rayleigh_beta;
        if value != first {
            return Err(ModalError::Damping {
                beam: k + 2,
                value: crate::short(value),
                first: crate::short(first),
            });
        }
    }
    Ok(())
}

/// A truncated modal model closed by a law.
pub struct ModalModel {
    pub p: PlantParams,
    /// Beams 2, 3, ...
    pub more: Vec<PlantParams>,
    pub modes: Vec<VehicleMode>,
    /// `Y_i(x_f)` of each mode (absolute deflection at the force).
    load_shape: Vec<f64>,
}

/// One saved sample of a modal run.
#[derive(Debug, Clone, Default)]
pub struct ModalTrace {
    pub time: Vec<f64>,
    pub theta: Vec<f64>,
    pub theta_dot: Vec<f64>,
    pub tau: Vec<f64>,
    pub root_shear: Vec<f64>,
    pub root_moment: Vec<f64>,
    /// `(S0, M0)` of beams 2, 3, ... (none for one beam).
    pub more_roots: Vec<(Vec<f64>, Vec<f64>)>,
    pub lyapunov: Vec<f64>,
}

impl ModalModel {
    pub fn new(p: &PlantParams, modes: Vec<VehicleMode>) -> Result<Self, ModalError> {
        Self::with_beams(p, &[], modes)
    }

    /// The model of the hub of `p` carrying beam 1 (of `p`) and the beams `more`, with modes
    /// from [`vehicle_modes_exact_beams`].
    pub fn with_beams(
        p: &PlantParams,
        more: &[PlantParams],
        modes: Vec<VehicleMode>,
    ) -> Result<Self, ModalError> {
        check_damping(p, more)?;
        // The point force's beam (`more` holds it when not beam 1) and its shape there.
        let on = std::iter::once(p)
            .chain(more)
            .enumerate()
            .find(|(_, b)| b.force.is_some());
        let load_shape = modes
            .iter()
            .map(|m| match on {
                Some((k, b)) if m.omega > 0.0 => {
                    let f = b.force.expect("found by its force");
                    let (curv, shear) = if k == 0 {
                        (m.curvature, m.shear)
                    } else {
                        m.more[k - 1]
                    };
                    let b4 = b.rho_a * m.omega * m.omega / b.ei;
                    shape(b, b4, [m.theta, curv, shear], f.x_f - b.l0).0
                }
                Some((_, b)) => b.force.expect("found by its force").x_f,
                None => 0.0,
            })
            .collect();
        Ok(Self {
            p: p.clone(),
            more: more.to_vec(),
            modes,
            load_shape,
        })
    }

    /// The point force's magnitude, on whichever beam carries it.
    fn force(&self) -> Option<f64> {
        std::iter::once(&self.p)
            .chain(&self.more)
            .find_map(|b| b.force.map(|f| f.f))
    }

    fn n(&self) -> usize {
        self.modes.len()
    }

    /// `T = sum_k (l0_k S0_k - M0_k)` as coefficients of `(eta, eta')`, and `(S0, M0)`
    /// coefficients of beam 1.
    fn root_rows(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let bk = self.p.eta + self.p.rayleigh_beta;
        let ei = self.p.ei;
        let s: Vec<f64> = self.modes.iter().map(|m| ei * m.shear).collect();
        let mo: Vec<f64> = self.modes.iter().map(|m| ei * m.curvature).collect();
        let mut t: Vec<f64> = s.iter().zip(&mo).map(|(a, b)| self.p.l0 * a - b).collect();
        for (k, (srow, mrow)) in self.more_root_rows().into_iter().enumerate() {
            let l0 = self.more[k].l0;
            for (ti, (a, b)) in t.iter_mut().zip(srow.iter().zip(&mrow)) {
                *ti += l0 * a - b;
            }
        }
        let tv: Vec<f64> = t.iter().map(|x| x * bk).collect();
        (t, tv, s, mo)
    }

    /// `(S0, M0)` coefficients of beams 2, 3, ...
    fn more_root_rows(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        self.more
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let s = self.modes.iter().map(|m| b.ei * m.more[k].1).collect();
                let mo = self.modes.iter().map(|m| b.ei * m.more[k].0).collect();
                (s, mo)
            })
            .collect()
    }

    /// Runs the law from rest in the hub frame at `theta0`, `theta_dot0`, for `steps` of `dt`,
    /// saving every `every`-th step (and t = 0).
    pub fn run(
        &self,
        law: &mut dyn Controller,
        theta0: f64,
        theta_dot0: f64,
        dt: f64,
        steps: u64,
        every: u64,
    ) -> ModalTrace {
        let n = self.n();
        let ll: LinearLaw = law.law();
        let ns = ll.n_states();
        let dim = 2 * n + ns;
        let (t, tv, srow, mrow) = self.root_rows();
        let more_rows = self.more_root_rows();
        let force = self.force();
        let bk = self.p.eta + self.p.rayleigh_beta;
        let th: Vec<f64> = self.modes.iter().map(|m| m.theta).collect();
        // tau = d_theta theta + d_rate thetadot + d_T T + c.xi + u: a row over z.
        let mut tau_row = DVector::zeros(dim);
        for i in 0..n {
            tau_row[i] = ll.d_theta * th[i] + ll.d_t * t[i];
            tau_row[n + i] = ll.d_rate * th[i] + ll.d_t * tv[i];
        }
        for k in 0..ns {
            tau_row[2 * n + k] = ll.c[k];
        }
        let mut f = DMatrix::zeros(dim, dim);
        for i in 0..n {
            f[(i, n + i)] = 1.0;
            let m = &self.modes[i];
            let k = m.omega * m.omega * m.mass;
            f[(n + i, i)] -= k / m.mass;
            f[(n + i, n + i)] -= bk * k / m.mass;
            for j in 0..dim {
                f[(n + i, j)] += m.theta * tau_row[j] / m.mass;
            }
        }
        for k in 0..ns {
            let r = 2 * n + k;
            for j in 0..ns {
                f[(r, 2 * n + j)] += ll.a[k * ns + j];
            }
            for i in 0..n {
                f[(r, i)] += ll.b_theta[k] * th[i] + ll.b_t[k] * t[i];
                f[(r, n + i)] += ll.b_rate[k] * th[i] + ll.b_t[k] * tv[i];
            }
        }
        // exp([[F, I], [0, 0]] dt) = [[Phi, Gamma], [0, I]]: Gamma integrates a held input.
        let mut aug = DMatrix::zeros(2 * dim, 2 * dim);
        aug.view_mut((0, 0), (dim, dim)).copy_from(&(&f * dt));
        aug.view_mut((0, dim), (dim, dim))
            .copy_from(&(DMatrix::identity(dim, dim) * dt));
        let ex = aug.exp();
        let phi = ex.view((0, 0), (dim, dim)).into_owned();
        let gamma = ex.view((0, dim), (dim, dim)).into_owned();

        let mut z = DVector::zeros(dim);
        // The beam at rest in the hub frame: all motion in the rigid coordinate.
        z[0] = theta0;
        z[n] = theta_dot0;
        let xi0 = law.initial_states(theta0, theta_dot0);
        for k in 0..ns {
            z[2 * n + k] = xi0[k];
        }
        let mut e = vec![0.0; ns];
        let input = |law: &dyn Controller, time: f64, e: &mut [f64]| {
            let u = law.exogenous(time, e);
            let mut g = DVector::zeros(dim);
            for i in 0..n {
                let m = &self.modes[i];
                let q = force.map_or(0.0, |f| f * self.load_shape[i]);
                g[n + i] = (m.theta * u + q) / m.mass;
            }
            for k in 0..ns {
                g[2 * n + k] = e[k];
            }
            (g, u)
        };
        let (a, b) = law.weights();
        let mut tr = ModalTrace {
            more_roots: vec![(vec![], vec![]); self.more.len()],
            ..Default::default()
        };
        let record = |tr: &mut ModalTrace,
                      z: &DVector<f64>,
                      time: f64,
                      law: &dyn Controller,
                      e: &mut [f64]| {
            let (_, u) = input(law, time, e);
            let theta: f64 = (0..n).map(|i| th[i] * z[i]).sum();
            let rate: f64 = (0..n).map(|i| th[i] * z[n + i]).sum();
            let tau = tau_row.dot(z) + u;
            let s0: f64 = (0..n).map(|i| srow[i] * (z[i] + bk * z[n + i])).sum();
            let m0: f64 = (0..n).map(|i| mrow[i] * (z[i] + bk * z[n + i])).sum();
            let xi: Vec<f64> = (0..ns).map(|k| z[2 * n + k]).collect();
            let mut energy = 0.0;
            for i in 0..n {
                let m = &self.modes[i];
                energy += 0.5 * m.mass * (z[n + i] * z[n + i] + m.omega * m.omega * z[i] * z[i]);
            }
            let h_hub = 0.5 * self.p.ir * rate * rate;
            let u_load: f64 = -(0..n)
                .map(|i| force.map_or(0.0, |f| f * self.load_shape[i]) * z[i])
                .sum::<f64>();
            let h_beam = energy - h_hub + u_load;
            tr.time.push(time);
            tr.theta.push(theta);
            tr.theta_dot.push(rate);
            tr.tau.push(tau);
            tr.root_shear.push(s0);
            tr.root_moment.push(m0);
            for ((srow, mrow), (s, m)) in more_rows.iter().zip(&mut tr.more_roots) {
                s.push((0..n).map(|i| srow[i] * (z[i] + bk * z[n + i])).sum());
                m.push((0..n).map(|i| mrow[i] * (z[i] + bk * z[n + i])).sum());
            }
            tr.lyapunov
                .push(a * h_hub + b * h_beam + law.potential(time, theta, rate, &xi));
        };
        record(&mut tr, &z, 0.0, law, &mut e);
        for step in 1..=steps {
            let tm = (step as f64 - 0.5) * dt;
            let (g, _) = input(law, tm, &mut e);
            z = &phi * &z + &gamma * g;
            let time = step as f64 * dt;
            let theta: f64 = (0..n).map(|i| th[i] * z[i]).sum();
            let rate: f64 = (0..n).map(|i| th[i] * z[n + i]).sum();
            law.update(time, dt, theta, rate);
            if step % every == 0 {
                record(&mut tr, &z, time, law, &mut e);
            }
        }
        tr
    }
}
