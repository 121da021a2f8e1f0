//! The simulation loop: one monolithic implicit linear solve per step.
//!
//! # Unknowns and equations
//! Each step solves for `z = (qddot_free, thetaddot, tau, xidot)` at `t_{n+1}`:
//!
//! ```text
//! beam rows, free DOFs:  M (r thetaddot + qddot) + s (C V + K q - F)_{n+1} - alpha (...)_n = 0
//! hub + beam (theta):    I_r thetaddot + r^T [same]                                 = tau
//! law (Eq. 71, ...):     tau = d_theta theta + d_rate thetadot + d_T T + c.xi + u(t),  T = tau - I_r thetaddot
//! law states:            xidot = A xi + b_theta theta + b_rate thetadot + b_T T + e(t)
//! ```
//!
//! Because `T = tau - I_r thetaddot` is written with the unknowns of the same step, the
//! algebraic loop of Eq. 71 through `S0` and `M0` is solved exactly, not lagged.
//!
//! The unknowns are accelerations and rates, not total displacements: the step matrix is
//! `M + gamma dt C + beta dt^2 K`, mass-dominated and well conditioned although `K` alone
//! has a condition number of order N^4. The matrix is constant for a fixed `dt`, so it is
//! factored once (plus once more for the consistent initial accelerations at `t = 0`), as a
//! banded LU without pivoting of the beam block with a dense Schur complement for the border
//! (hub, torque, law states), and each step then costs O(N) with no allocation.
//!
//! # Layout
//! - this file: [`Simulation`], the loop: the monitor, the observers, the stop flag and the
//!   checkpoints. It holds the [`Model`] and the [`State`] and steps them through a
//!   [`Stepper`], without knowing which scheme that is;
//! - [`stepper`]: the [`Stepper`] trait, the state, and the instantaneous (dt = 0) system
//!   that every scheme needs;
//! - [`newmark`]: the Newmark family (average acceleration, HHT-alpha);
//! - [`collocation`]: the two-stage collocation schemes (Gauss-Legendre, Radau IIA);
//! - [`config`]: the run's settings; [`observer`]: what observers see.
//!
//! # Output
//! Output is an observer ([`Observer`]): the HDF5 writer, an in-memory recorder
//! ([`record::Recorder`]) and the CLI's progress bar all watch the same loop. [`SIGNALS`]
//! lists the recorded signals once.

pub mod beams;
pub mod collocation;
pub mod config;
pub mod energy_momentum;
pub mod error;
pub mod newmark;
pub mod observer;
pub mod record;
pub mod stepper;

pub use config::{
    Ablation, AlgebraicLoop, InitialState, Integrator, RootForces, SimConfig, StageSolve,
};
pub use error::{ObserverError, SimError};
pub use observer::{Checkpoint, Observer, RunInfo, RunSummary, Signal, Snapshot, Status, SIGNALS};
pub use stepper::{Model, State, Stepper};

use crate::control::Controller;
use crate::lyapunov::Monitor;
use crate::plant::{EndOfStep, ExactPlant, Mechanics, Plant};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The energies that make up the monitored function at one time level.
#[derive(Debug, Clone, Copy)]
struct Energies {
    h_hub: f64,
    h_beam: f64,
    potential: f64,
    state_terms: f64,
    m: f64,
    scale: f64,
    /// The end state's energies from the stepper's own passes, when it formed them.
    end: Option<EndOfStep>,
}

/// A simulation: the model, its state, and the stepper that advances them.
pub struct Simulation {
    model: Model,
    stepper: Box<dyn Stepper>,
    cfg: SimConfig,
    st: State,
    /// Set from outside (a signal handler) to stop after the current step.
    stop: Option<Arc<AtomicBool>>,
    /// The law's named signals at the current state.
    sig_buf: Vec<f64>,
    /// The stepper's own signals ([`Stepper::signals`]) after the last step.
    model_buf: Vec<f64>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("elements", &self.model.plant.mesh.elements)
            .field("law", &self.model.controller.describe())
            .field("cfg", &self.cfg)
            .finish()
    }
}

impl Simulation {
    /// Assembles and factors the step matrix and solves for consistent initial accelerations.
    pub fn new(
        plant: Plant,
        controller: Box<dyn Controller>,
        init: InitialState,
        cfg: SimConfig,
    ) -> Result<Self, SimError> {
        Self::with_model(plant, None, controller, init, cfg)
    }

    /// [`Simulation::new`] for a plant model: with `exact`, the geometrically exact model
    /// moves under the energy-momentum step ([`energy_momentum`]), which the Newmark
    /// integrator's name selects; `plant` is then its linearization on the same mesh.
    pub fn with_model(
        plant: Plant,
        exact: Option<ExactPlant>,
        controller: Box<dyn Controller>,
        init: InitialState,
        cfg: SimConfig,
    ) -> Result<Self, SimError> {
        if exact.is_some() && cfg.integrator != Integrator::average_acceleration() {
            return Err(SimError::Unsupported(format!(
                "the geometrically exact model steps with integrator = \"newmark\" (its \
                 energy-consistent midpoint scheme) only, not {:?}",
                cfg.integrator
            )));
        }
        if exact.is_none()
            && controller.hub_motion().is_some()
            && !matches!(cfg.integrator, Integrator::Newmark(_))
        {
            return Err(SimError::Unsupported(
                "a prescribed hub motion runs with the Newmark family under the linear model, \
                 for now"
                    .into(),
            ));
        }
        if !matches!(cfg.integrator, Integrator::Newmark(_)) && cfg.ablation.any() {
            return Err(SimError::Unsupported(format!(
                "the ablations ({}) run with the Newmark family only",
                cfg.ablation.describe()
            )));
        }
        let law = controller.law();
        let ns = law.n_states();
        let xi = controller.initial_states(init.theta, init.theta_dot);
        assert_eq!(
            xi.len(),
            ns,
            "a law's initial states must match its state count"
        );
        let mut st = match &exact {
            Some(e) => State::at_rest_exact(e, ns, init.theta, init.theta_dot, xi),
            None => State::at_rest(&plant, ns, init.theta, init.theta_dot, xi),
        };
        let model = Model {
            plant,
            exact,
            controller,
            law,
        };
        let mut stepper: Box<dyn Stepper> = match cfg.integrator {
            _ if model.exact.is_some() => {
                Box::new(energy_momentum::EnergyMomentum::new(&model, cfg.dt)?)
            }
            Integrator::Newmark(p) => Box::new(newmark::Newmark::new(&model, p, &cfg)?),
            Integrator::GaussLegendre2 | Integrator::RadauIIA2 => {
                let tab = cfg.integrator.tableau().expect("a collocation scheme");
                Box::new(collocation::Collocation::new(&model, tab, &cfg)?)
            }
        };
        stepper.start(&model, &mut st);
        if let Some(f) = stepper.failure() {
            return Err(SimError::Step(f.to_string()));
        }
        let sig_buf = vec![0.0; model.controller.signals().len()];
        let sampled = usize::from(model.controller.implementation().is_some());
        let per_beam = match &model.exact {
            Some(e) => beams::signals(e).len(),
            None => beams::signals(&model.plant).len(),
        };
        let model_buf = vec![0.0; stepper.signals().len() + per_beam + sampled];
        Ok(Self {
            model,
            stepper,
            cfg,
            st,
            stop: None,
            sig_buf,
            model_buf,
        })
    }

    /// Advances `steps` steps with no observer and no monitor: the bare cost of stepping,
    /// for benchmarks. A run goes through [`Simulation::run`].
    pub fn advance(&mut self, steps: u64) {
        for _ in 0..steps {
            self.stepper.step(&self.model, &mut self.st);
        }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.model.plant
    }

    /// What the loop reads of the plant, whatever its model: the loop's own code goes
    /// through this, so that it uses nothing a second model would lack.
    fn mechanics(&self) -> &dyn Mechanics {
        match &self.model.exact {
            Some(e) => e,
            None => &self.model.plant,
        }
    }

    /// The geometrically exact model, when it is the one that moves.
    pub fn exact(&self) -> Option<&ExactPlant> {
        self.model.exact.as_ref()
    }

    /// The law.
    pub fn controller(&self) -> &dyn Controller {
        self.model.controller.as_ref()
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Static facts for observers.
    pub fn info(&self) -> RunInfo {
        let (p, c) = (self.mechanics(), &self.model.controller);
        RunInfo {
            elements: p.elements(),
            dofs: p.dofs(),
            dt: self.cfg.dt,
            steps: self.cfg.steps(),
            node_x: p.node_positions(),
            shape_dofs: p.deflection_dofs(),
            beam_nodes: self.model.plant.parts().map(|b| b.mesh.nodes()).collect(),
            root_angles: std::iter::once(self.model.plant.root_angle)
                .chain(self.model.plant.more.iter().map(|b| b.root_angle))
                .collect(),
            law: c.describe(),
            equation: c.equation(),
            lyapunov_kind: c.lyapunov_kind(),
            weights: c.weights(),
            beam_weights: c.beam_weights().map(<[f64]>::to_vec),
            state_count: self.model.law.n_states(),
            integrator: self.cfg.integrator,
            certificate: c.certificate(),
            law_signals: c.signals(),
            model_signals: self.model_signals(),
            scheme: self
                .stepper
                .describe()
                .map_or_else(|| self.cfg.integrator.describe(), str::to_string),
            ablation: self.cfg.ablation,
            stage_solve: self.stepper.stage_solve(),
        }
    }

    /// The stepper's signals, and a sampled run's record of where `M` rose.
    fn model_signals(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        let mut s = self.stepper.signals().to_vec();
        s.extend(beams::signals(self.mechanics()));
        if self.sampled() {
            s.push((
                "lyapunov/rose",
                "1",
                "1 where the step raised M beyond the round-off tolerance, else 0: with sampling, a finding about the loop, not round-off",
            ));
        }
        s
    }

    /// Whether the law runs as a sampled implementation.
    fn sampled(&self) -> bool {
        self.model.controller.implementation().is_some()
    }

    #[inline]
    fn update_law_signals(&mut self) {
        let st = &self.st;
        self.model
            .controller
            .signal_values(st.theta, st.theta_dot, &st.xi, &mut self.sig_buf);
        let n = self.stepper.signals().len();
        self.stepper.signal_values(&mut self.model_buf[..n]);
        if !self.model.plant.more.is_empty() {
            let fresh = self.stepper.end_energies(st.step).is_some();
            let p: &dyn Mechanics = match &self.model.exact {
                Some(e) => e,
                None => &self.model.plant,
            };
            beams::values(p, st, fresh, &mut self.model_buf[n..]);
        }
    }

    /// Shows a sampled law the sensors at the end of the step (`t_k-`). When it changes
    /// the torque or its states, the stepper restarts its accelerations from the present
    /// state, and the change of `M` (the law's states jump) is returned, to be added to
    /// the next step's prediction.
    fn sample(&mut self, m_before: f64) -> f64 {
        let st = &self.st;
        let sensors = crate::control::Sensors {
            step: st.step,
            t: st.step as f64 * self.cfg.dt,
            theta: st.theta,
            theta_dot: st.theta_dot,
            t_root: self.model.plant.hub_torque(st.s0, st.m0, &st.more_roots),
        };
        if !self.model.controller.sample(&sensors) {
            return 0.0;
        }
        self.stepper.restart(&self.model, &mut self.st);
        self.update_law_signals();
        self.energies().m - m_before
    }

    // Energies once per step: the monitor and the observers share them.
    fn energies(&self) -> Energies {
        let (p, c) = (self.mechanics(), &self.model.controller);
        let st = &self.st;
        let (a, b) = c.weights();
        let h_hub = p.h_hub(st.theta_dot);
        let end = self.stepper.end_energies(st.step);
        let e = end.unwrap_or_else(|| p.state_energies(st.theta_dot, &st.q, &st.qd));
        let (ke, se) = (e.kinetic, e.strain);
        let u = p.load_potential(st.theta, &st.q);
        let t = st.step as f64 * self.cfg.dt;
        let potential = c.potential(t, st.theta, st.theta_dot, &st.xi);
        let state_terms = c.state_terms(t, st.theta, st.theta_dot, &st.xi);
        // A weight per beam: sum_k b_k H_k = b H_beam + sum_(k>=1) (b_k - b) H_k.
        let (extra, extra_scale) = c.beam_weights().map_or((0.0, 0.0), |bw| {
            (1..bw.len()).fold((0.0, 0.0), |(x, y), k| {
                let hk = p.h_beam_of(k, st.theta, st.theta_dot, &st.q, &st.qd);
                (x + (bw[k] - b) * hk, y + (bw[k] - b).abs() * hk.abs())
            })
        });
        Energies {
            h_hub,
            h_beam: ke + se + u,
            potential,
            state_terms,
            m: a * h_hub + b * (ke + se + u) + potential + extra,
            // Size of the terms: M's round-off is relative to them, not to M.
            scale: a * h_hub + b * (ke + se + u.abs()) + potential.abs() + extra_scale,
            end,
        }
    }

    /// How far rounding the potential's absolute coordinates (`theta`, `theta_dot`, the law
    /// states) can move it, in units of their relative rounding: `sum_i |x_i| g_i`, with
    /// `g_i` bounding `|dV/dx_i|` over the run. For a positive semidefinite quadratic `V`,
    /// Cauchy-Schwarz in the `V`-norm gives `|dV/dx_i| <= sqrt(2 V_ii V)`, and a certified law
    /// keeps `V <= M <= M(0)`. Near an equilibrium the coordinates stay where they start, so
    /// their size at `t = 0` is the one that counts. Central differences are exact for a
    /// quadratic up to round-off, which the step `1e-3 max(|x_i|, 1)` keeps small.
    fn potential_rounding(&self, en: &Energies) -> f64 {
        let st = &self.st;
        let t = st.step as f64 * self.cfg.dt;
        let m_ref = en.m.abs().max(en.scale);
        let mut x = Vec::with_capacity(2 + st.xi.len());
        x.extend_from_slice(&[st.theta, st.theta_dot]);
        x.extend_from_slice(&st.xi);
        let v = |x: &[f64]| self.model.controller.potential(t, x[0], x[1], &x[2..]);
        let v0 = v(&x);
        let mut sum = 0.0;
        for i in 0..x.len() {
            let xi = x[i];
            let h = 1e-3 * xi.abs().max(1.0);
            x[i] = xi + h;
            let vp = v(&x);
            x[i] = xi - h;
            let vm = v(&x);
            x[i] = xi;
            let slope = ((vp - vm) / (2.0 * h)).abs();
            let curvature = ((vp - 2.0 * v0 + vm) / (h * h)).abs();
            sum += xi.abs() * slope.max((2.0 * curvature * m_ref).sqrt());
        }
        sum
    }

    fn snapshot(&self, en: &Energies, change: f64, predicted: f64) -> Snapshot<'_> {
        let p = self.mechanics();
        let st = &self.st;
        Snapshot {
            step: st.step,
            time: st.step as f64 * self.cfg.dt,
            theta: st.theta,
            theta_dot: st.theta_dot,
            theta_ddot: st.theta_ddot,
            tau: st.tau,
            root_shear: st.s0,
            root_moment: st.m0,
            tip_deflection: p.tip_deflection(&st.q),
            h_hub: en.h_hub,
            h_beam: en.h_beam,
            potential: en.potential,
            state_terms: en.state_terms,
            lyapunov: en.m,
            dv_dt: self.model.controller.dv_dt(st.theta, &st.xi),
            lyapunov_change: change,
            lyapunov_predicted: predicted,
            angular_momentum: p.angular_momentum(st.theta_dot, &st.q, &st.qd, en.end.as_ref()),
            xi: &st.xi,
            law_signals: &self.sig_buf,
            model_signals: &self.model_buf,
            q: &st.q,
            qd: &st.qd,
        }
    }

    /// Makes [`Simulation::run`] stop, with status `Interrupted`, after the first step that
    /// ends with `flag` set; the observers have seen that step.
    pub fn stop_when(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    fn checkpoint(
        &self,
        mon: &Monitor,
        m0: f64,
        scale: f64,
        peak_tau: f64,
        updates: u64,
        carry: f64,
    ) -> Checkpoint {
        let st = &self.st;
        let v = |n: &str, x: &[f64]| (n.to_string(), x.to_vec());
        let r = mon.record();
        let h = self.stepper.history();
        let mut c = Checkpoint {
            step: st.step,
            values: vec![
                v("q", &st.q),
                v("qd", &st.qd),
                v("qdd", &st.qdd[..st.q.len()]),
                v("xi", &st.xi),
                v("xid", &st.xid),
                v(
                    "hub",
                    &[st.theta, st.theta_dot, st.theta_ddot, st.tau, st.s0, st.m0],
                ),
                v("fint_prev", &h.fint_prev),
                v("history", &[h.moment_prev, h.root_prev[0], h.root_prev[1]]),
                v("controller", &self.model.controller.save_state()),
                v(
                    "monitor",
                    &[m0, scale, r[0], r[1], r[2], r[3], peak_tau, updates as f64],
                ),
            ],
        };
        if !h.extra.is_empty() {
            c.values.push(v("scheme", &h.extra));
        }
        if !st.more_roots.is_empty() {
            let roots: Vec<f64> = st.more_roots.iter().flat_map(|&(s, m)| [s, m]).collect();
            c.values.push(v("more_roots", &roots));
        }
        if self.sampled() {
            let r = mon.rises_record();
            c.values.push(v("sampled", &[carry, r[0], r[1], r[2]]));
        }
        c
    }

    /// Checks that `c` fits this simulation: every vector there and of the model's size, and
    /// the clamped root at rest. It changes nothing, so a resume can refuse a checkpoint
    /// before it touches the file.
    pub fn check_checkpoint(&self, c: &Checkpoint) -> Result<(), SimError> {
        let (n, ns) = (self.st.q.len(), self.st.xi.len());
        let extra = self.stepper.history().extra.len();
        if extra > 0 {
            let x = c.get("scheme")?;
            if x.len() != extra {
                return Err(SimError::Resume(format!(
                    "checkpoint `scheme` has {} values, the model needs {extra}",
                    x.len()
                )));
            }
        }
        let sizes = [
            ("q", n),
            ("qd", n),
            ("qdd", n),
            ("xi", ns),
            ("xid", ns),
            ("hub", 6),
            ("fint_prev", n),
            ("history", 3),
            ("controller", self.model.controller.save_state().len()),
            ("monitor", 8),
            ("sampled", if self.sampled() { 4 } else { 0 }),
        ];
        for (name, len) in sizes {
            if len == 0 && name == "sampled" {
                continue;
            }
            let x = c.get(name)?;
            if x.len() != len {
                return Err(SimError::Resume(format!(
                    "checkpoint `{name}` has {} values, the model needs {len}",
                    x.len()
                )));
            }
        }
        // The root is clamped: its DOFs are zero in every state a run writes, and the steps
        // rely on it (the accelerations' buffer serves as the next right-hand side).
        for name in ["q", "qd", "qdd"] {
            let x = c.get(name)?;
            let clamped = if name == "q" {
                self.mechanics().clamped_dofs()
            } else {
                self.mechanics().clamped_rate_dofs()
            };
            if let Some(&i) = clamped.iter().find(|&&i| x[i] != 0.0) {
                return Err(SimError::Resume(format!(
                    "checkpoint `{name}` has {} at clamped DOF {i}; the root's DOFs must be 0",
                    x[i]
                )));
            }
        }
        Ok(())
    }

    fn restore(&mut self, c: &Checkpoint) -> Result<(), SimError> {
        // Every vector is there and of its size from here.
        self.check_checkpoint(c)?;
        let n = self.st.q.len();
        let st = &mut self.st;
        st.q.copy_from_slice(c.get("q")?);
        st.qd.copy_from_slice(c.get("qd")?);
        st.qdd[..n].copy_from_slice(c.get("qdd")?);
        st.xi.copy_from_slice(c.get("xi")?);
        st.xid.copy_from_slice(c.get("xid")?);
        let h = c.get("hub")?;
        (st.theta, st.theta_dot, st.theta_ddot, st.tau, st.s0, st.m0) =
            (h[0], h[1], h[2], h[3], h[4], h[5]);
        st.step = c.step;
        if !st.more_roots.is_empty() {
            let roots = c.get("more_roots")?;
            if roots.len() != 2 * st.more_roots.len() {
                return Err(SimError::Resume(format!(
                    "checkpoint `more_roots` holds {} values, not {} (two per beam after the first)",
                    roots.len(),
                    2 * st.more_roots.len()
                )));
            }
            for (r, sm) in st.more_roots.iter_mut().zip(roots.chunks_exact(2)) {
                *r = (sm[0], sm[1]);
            }
        }
        self.stepper.forget();
        let hist = c.get("history")?;
        self.stepper.set_history(stepper::History {
            fint_prev: c.get("fint_prev")?.to_vec(),
            extra: if self.stepper.history().extra.is_empty() {
                Vec::new()
            } else {
                c.get("scheme")?.to_vec()
            },
            moment_prev: hist[0],
            root_prev: [hist[1], hist[2]],
        });
        self.model.controller.load_state(c.get("controller")?);
        Ok(())
    }

    /// Runs to `t_end`, feeding every observer. Returns the summary; a divergence or a
    /// strict Lyapunov violation ends the run early with that status.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<RunSummary, SimError> {
        self.run_from(observers, None)
    }

    /// Continues a run from `checkpoint` to `t_end`: the same steps, to the bit, as the run
    /// that wrote it would have taken. Observers get `observe_init` with the restored state.
    pub fn resume(
        &mut self,
        observers: &mut [&mut dyn Observer],
        checkpoint: &Checkpoint,
    ) -> Result<RunSummary, SimError> {
        self.restore(checkpoint)?;
        self.run_from(observers, Some(checkpoint))
    }

    fn run_from(
        &mut self,
        observers: &mut [&mut dyn Observer],
        resumed: Option<&Checkpoint>,
    ) -> Result<RunSummary, SimError> {
        let start = Instant::now();
        let info = self.info();
        self.update_law_signals();
        let en0 = self.energies();
        let (m0, scale) = match resumed {
            Some(c) => {
                let r = c.get("monitor")?;
                (r[0], r[1])
            }
            None => (en0.m, en0.scale.max(self.potential_rounding(&en0))),
        };
        let strict = self.cfg.strict_lyapunov
            && self.cfg.integrator.keeps_decrease()
            && self.model.controller.certifies_decrease();
        let mut mon = Monitor::new(
            self.model.controller.lyapunov_kind(),
            m0,
            scale,
            self.cfg.lyapunov_rel_tol,
            strict,
        );
        let mut peak_tau = self.st.tau.abs();
        let mut m_last = m0;
        let mut law_updates = 0u64;
        // A sampled law's jump of M at a sample, which the next step's prediction carries.
        let mut carry = 0.0;
        if let Some(c) = resumed {
            let r = c.get("monitor")?;
            mon.restore([r[2], r[3], r[4], r[5]]);
            m_last = r[2];
            peak_tau = r[6];
            law_updates = r[7] as u64;
            if self.sampled() {
                let r = c.get("sampled")?;
                carry = r[0];
                mon.restore_rises([r[1], r[2], r[3]]);
            }
        }
        {
            let snap = self.snapshot(&en0, 0.0, 0.0);
            for o in observers.iter_mut() {
                o.observe_init(&info, &snap)?;
            }
        }
        if resumed.is_none() {
            // The first sample, at t = 0, after the first row: rows hold t_k-.
            carry = self.sample(m0);
            peak_tau = peak_tau.max(self.st.tau.abs());
        }
        let dt = self.cfg.dt;
        let nsteps = self.cfg.steps();
        let mut status = Status::Complete;
        // A certified law cannot let M grow, so a huge M is divergence; other laws (open
        // loop, HHT) are judged by NaN and Inf only.
        let runaway = if self.model.controller.certifies_decrease() && m0.abs().max(scale) > 0.0 {
            1e8 * m0.abs().max(scale)
        } else {
            f64::INFINITY
        };
        while self.st.step < nsteps {
            let predicted = self.stepper.step(&self.model, &mut self.st) + carry;
            let t1 = self.st.step as f64 * dt;
            if let Some(f) = self.stepper.failure() {
                status = Status::Diverged {
                    step: self.st.step + 1,
                    time: t1 + dt,
                    reason: f.to_string(),
                };
                break;
            }
            self.update_law_signals();
            let en = self.energies();
            let m = en.m;
            peak_tau = peak_tau.max(self.st.tau.abs());
            if !m.is_finite()
                || !self.st.theta.is_finite()
                || !self.st.tau.is_finite()
                || m.abs() > runaway
            {
                status = Status::Diverged {
                    step: self.st.step,
                    time: t1,
                    reason: if m.is_finite() {
                        format!("the Lyapunov function grew to {m:.3e}, 1e8 times its initial size")
                    } else {
                        "the state became NaN or infinite".into()
                    },
                };
                break;
            }
            let check = mon.check(self.st.step, t1, m, predicted);
            if self.sampled() {
                let rose = check.as_ref().is_ok_and(|c| c.violation);
                *self.model_buf.last_mut().expect("sized") = f64::from(u8::from(rose));
            }
            let snap = self.snapshot(&en, m - m_last, predicted);
            m_last = m;
            for o in observers.iter_mut() {
                o.observe_step(&snap)?;
            }
            if let Err(v) = check {
                status = Status::LyapunovViolation(v);
                break;
            }
            let st = &self.st;
            if self.model.controller.update(t1, dt, st.theta, st.theta_dot) {
                // A restart from the current state with the law's new parameters.
                self.stepper.restart(&self.model, &mut self.st);
                law_updates += 1;
                m_last = self.energies().m;
                mon.rebase(m_last);
            }
            carry = self.sample(m_last);
            peak_tau = peak_tau.max(self.st.tau.abs());
            // The step is complete, law update included: a checkpoint here continues it
            // exactly.
            let stop = self
                .stop
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed));
            let every = self.cfg.checkpoint_every;
            if stop || (every > 0 && self.st.step.is_multiple_of(every)) {
                let c = self.checkpoint(&mon, m0, scale, peak_tau, law_updates, carry);
                for o in observers.iter_mut() {
                    o.observe_checkpoint(&c)?;
                }
            }
            if stop {
                status = Status::Interrupted {
                    step: self.st.step,
                    time: t1,
                };
                break;
            }
        }
        let summary = RunSummary {
            status,
            steps: self.st.step,
            final_time: self.st.step as f64 * dt,
            final_theta: self.st.theta,
            peak_tau,
            lyapunov_kind: mon.kind(),
            m0,
            m_end: m_last,
            max_increase: mon.max_increase,
            violations: mon.violations,
            tolerance: mon.tolerance(),
            max_identity_residual: mon.max_identity_residual,
            first_rise_time: mon.first_rise.map(|r| r.1),
            sum_of_rises: mon.sum_of_rises,
            sampled: self.sampled(),
            factorizations: self.stepper.factorizations(),
            law_updates,
            wall_seconds: start.elapsed().as_secs_f64(),
        };
        for o in observers.iter_mut() {
            o.observe_final(&summary)?;
        }
        Ok(summary)
    }
}
