//! What a design is made of: the varied keys and their boxes ([`Var`]), the metrics
//! ([`Metric`]), the objective and the constraints over them, and how a robust design
//! aggregates them over its samples ([`Aggregate`]).

/// A varied law key and its box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Var {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
}

/// The prefix of the gains of a general positive-real filter (`--vary filter:ORDER=SCALE`).
pub const FILTER: &str = "filter:";

impl Var {
    /// `KEY=LOW..HIGH`, or `filter:ORDER=SCALE`, a whole positive-real filter
    /// ([`filter_vars`]).
    pub fn parse_all(s: &str) -> Result<Vec<Self>, String> {
        let Some(rest) = s.strip_prefix(FILTER) else {
            return Self::parse(s).map(|v| vec![v]);
        };
        let rule = "the form is filter:ORDER=SCALE, ORDER 1-4, SCALE > 0, e.g. filter:2=5";
        let (n, scale) = rest
            .split_once('=')
            .ok_or_else(|| format!("`--vary` = {s}: no `=`; {rule}"))?;
        let n: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|n| (1..=4).contains(n))
            .ok_or_else(|| format!("`--vary` = {s}: ORDER `{n}` is not 1-4; {rule}"))?;
        let scale: f64 = scale
            .trim()
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite() && *x > 0.0)
            .ok_or_else(|| {
                format!("`--vary` = {s}: SCALE `{scale}` is not a number > 0; {rule}")
            })?;
        Ok(filter_vars(n, scale))
    }

    /// `KEY=LOW..HIGH`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let rule = "the form is KEY=LOW..HIGH with LOW < HIGH, e.g. k=0.01..3";
        let (key, range) = s
            .split_once('=')
            .ok_or_else(|| format!("`--vary` = {s}: no `=`; {rule}"))?;
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| format!("`--vary` = {s}: no `..` in the range; {rule}"))?;
        let num = |x: &str| {
            x.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`--vary` = {s}: `{x}` is not a finite number; {rule}"))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        let key = key.trim().trim_start_matches("law.").to_string();
        if key.is_empty() {
            return Err(format!("`--vary` = {s}: the key is empty; {rule}"));
        }
        if !(lo < hi) {
            return Err(format!(
                "`--vary` = {s}: LOW = {lo} is not below HIGH = {hi}; {rule}"
            ));
        }
        Ok(Self { key, lo, hi })
    }

    pub(super) fn at_z(&self, z: f64) -> f64 {
        (self.lo + (self.hi - self.lo) * 0.5 * (1.0 - z.cos())).clamp(self.lo, self.hi)
    }

    pub(super) fn to_z(&self, p: f64) -> f64 {
        let t = ((p - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0);
        (1.0 - 2.0 * t).acos()
    }
}

/// The gains of a general positive-real filter of order `n` in port-Hamiltonian form, with
/// `Q = I` (no loss of generality: any positive-real realization has one):
///
/// ```text
/// A = J - R,  B = b,  C = b^T,  D = d^2,   J = -J^T,   R = diag(r_i^2) + eps I,
/// ```
///
/// so every point is positive real by construction (`P = I` solves Eqs. 11-13) and `A` is
/// Hurwitz (`eps = 1e-3 SCALE`). The redundancy is removed as far as it is continuous: an
/// orthogonal change of the state keeps `Q = I` and diagonalizes `R`, and sign flips of the
/// states make `b >= 0`, so the gains are `r_i, b_i` (`n` each), `J`'s upper entries
/// (`n(n-1)/2`) and `d`. SCALE sets the box: `r_i` in `[0, sqrt SCALE]` and `|J_ij| <= SCALE`
/// (the filter's rates, 1/s), `b_i` in `[0, SCALE]` and `d` in `[0, sqrt SCALE]`, so that
/// its DC gain `b^T R^-1 b` and its high-frequency gain `D` reach about SCALE (N m s/rad).
/// Permutations of the states remain, a discrete redundancy the search does not mind.
pub fn filter_vars(n: usize, scale: f64) -> Vec<Var> {
    let mut v = Vec::new();
    let key = |k: String, lo: f64, hi: f64| Var {
        key: format!("{FILTER}{k}"),
        lo,
        hi,
    };
    for i in 1..=n {
        v.push(key(format!("r{i}"), 0.0, scale.sqrt()));
    }
    for i in 1..=n {
        v.push(key(format!("b{i}"), 0.0, scale));
    }
    for i in 1..=n {
        for j in i + 1..=n {
            v.push(key(format!("J{i}{j}"), -scale, scale));
        }
    }
    v.push(key("d".into(), 0.0, scale.sqrt()));
    v
}

/// The filter `(A, B, C, D)` of [`filter_vars`]' gains `p` (in their order) of order `n`,
/// with `scale` for `eps`.
pub fn filter_matrices(
    n: usize,
    scale: f64,
    p: &[f64],
) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>, f64) {
    let eps = 1e-3 * scale;
    let (r, b) = (&p[..n], &p[n..2 * n]);
    let mut a = vec![vec![0.0; n]; n];
    let mut k = 2 * n;
    for i in 0..n {
        a[i][i] = -(r[i] * r[i] + eps);
        for j in i + 1..n {
            a[i][j] = p[k];
            a[j][i] = -p[k];
            k += 1;
        }
    }
    let d = p[k];
    (a, b.to_vec(), b.to_vec(), d * d)
}

/// What a point is measured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Metric {
    /// `-max Re s` over the FE closed loop's poles, certified by counting (1/s).
    DecayRate,
    /// The last exit of theta from `SETTLING_BAND |theta(0)|` around 0, crossings
    /// interpolated (s).
    SettlingTime,
    /// `max |tau|` (N m).
    PeakTorque,
    /// `int theta^2 dt` (rad^2 s).
    Ise,
    /// `int w_tip^2 dt` (m^2 s).
    TipIse,
    /// The least phase distance from -1 over the gain crossovers of the loop broken at the torque
    /// input (deg; [`crate::analysis::margins`], over [`LOOP_RANGE`]).
    PhaseMargin,
    /// `min |1 + L(i omega)|`.
    ModulusMargin,
    /// The least delay whose lag takes `L` to -1 at a crossover (s).
    DelayMargin,
    /// The sampled loop's spectral radius at the period of the constraint
    /// `spectral_radius(TS)` ([`crate::analysis::sampled`]: ZOH, the scenario's delay).
    SpectralRadius,
}

/// The frequencies (rad/s) over which the margins are sought, on 400 log-spaced points.
pub const LOOP_RANGE: (f64, f64) = (1e-2, 1e3);

/// Every metric, in the order of the history's columns.
pub const METRICS: [Metric; 9] = [
    Metric::DecayRate,
    Metric::SettlingTime,
    Metric::PeakTorque,
    Metric::Ise,
    Metric::TipIse,
    Metric::PhaseMargin,
    Metric::ModulusMargin,
    Metric::DelayMargin,
    Metric::SpectralRadius,
];

impl Metric {
    pub fn parse(s: &str) -> Option<Self> {
        METRICS.into_iter().find(|m| m.name() == s)
    }
    pub fn name(self) -> &'static str {
        match self {
            Metric::DecayRate => "decay_rate",
            Metric::SettlingTime => "settling_time",
            Metric::PeakTorque => "peak_torque",
            Metric::Ise => "ise",
            Metric::TipIse => "tip_ise",
            Metric::PhaseMargin => "phase_margin",
            Metric::ModulusMargin => "modulus_margin",
            Metric::DelayMargin => "delay_margin",
            Metric::SpectralRadius => "spectral_radius",
        }
    }
    pub fn units(self) -> &'static str {
        match self {
            Metric::DecayRate => "1/s",
            Metric::SettlingTime => "s",
            Metric::PeakTorque => "N m",
            Metric::Ise => "rad^2 s",
            Metric::TipIse => "m^2 s",
            Metric::PhaseMargin => "deg",
            Metric::ModulusMargin => "1",
            Metric::DelayMargin => "s",
            Metric::SpectralRadius => "1",
        }
    }
    /// Whether it needs a simulation (else the poles alone).
    pub fn needs_run(self) -> bool {
        matches!(
            self,
            Metric::SettlingTime | Metric::PeakTorque | Metric::Ise | Metric::TipIse
        )
    }
    /// The sign it enters a minimized sum with: rates and margins are maximized.
    pub(super) fn sense(self) -> f64 {
        match self {
            Metric::DecayRate
            | Metric::PhaseMargin
            | Metric::ModulusMargin
            | Metric::DelayMargin => -1.0,
            _ => 1.0,
        }
    }
}

fn known() -> String {
    METRICS.map(Metric::name).join(", ")
}

/// A weighted sum of metrics, minimized (`decay_rate` with a minus sign).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Objective {
    pub terms: Vec<(f64, Metric)>,
    pub text: String,
}

impl Objective {
    /// `decay_rate`, `settling_time + 2*peak_torque`, `0.5*ise - tip_ise`, ...
    pub fn parse(s: &str) -> Result<Self, String> {
        let objectives: Vec<&str> = METRICS
            .iter()
            .filter(|m| **m != Metric::SpectralRadius)
            .map(|m| m.name())
            .collect();
        let rule = format!(
            "the objective is a sum of [WEIGHT*]METRIC terms, METRIC one of {}",
            objectives.join(", ")
        );
        let mut terms = Vec::new();
        let t = s.replace(' ', "");
        if t.is_empty() {
            return Err(format!("`--objective` is empty; {rule}"));
        }
        // Split at each '+' or '-' that is not the sign of a number's exponent (2e-3).
        let chars: Vec<char> = t.chars().collect();
        let mut pieces: Vec<(f64, String)> = Vec::new();
        let (mut sign, mut cur) = (1.0, String::new());
        for (i, &ch) in chars.iter().enumerate() {
            let exponent = i >= 2
                && matches!(chars[i - 1], 'e' | 'E')
                && (chars[i - 2].is_ascii_digit() || chars[i - 2] == '.');
            if (ch == '+' || ch == '-') && !exponent {
                if !cur.is_empty() {
                    pieces.push((sign, std::mem::take(&mut cur)));
                    sign = 1.0;
                }
                if ch == '-' {
                    sign = -sign;
                }
            } else {
                cur.push(ch);
            }
        }
        if cur.is_empty() {
            return Err(format!("`--objective` = {s}: it ends in a sign; {rule}"));
        }
        pieces.push((sign, cur));
        for (sign, term) in pieces {
            let (w, name) = match term.split_once('*') {
                Some((w, n)) => (
                    w.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            format!("`--objective` = {s}: weight `{w}` is not a number; {rule}")
                        })?,
                    n,
                ),
                None => (1.0, term.as_str()),
            };
            if name.starts_with("spectral_radius") {
                return Err(format!(
                    "`--objective` = {s}: spectral_radius(TS) is a constraint's metric (`--constraint 'spectral_radius(0.02) <= 0.99'`)"
                ));
            }
            let m = Metric::parse(name).ok_or_else(|| {
                if name.is_empty() {
                    format!("`--objective` = {s}: a term has a weight but no metric; {rule}")
                } else {
                    format!("`--objective` = {s}: `{name}` is no metric; {rule}")
                }
            })?;
            terms.push((sign * w, m));
        }
        Ok(Self {
            terms,
            text: s.to_string(),
        })
    }

    /// The value to minimize. A margin without a crossover is infinite; it counts as 1e6
    /// (deg or s), so that maximizing a margin prefers such a loop instead of rejecting it.
    pub fn value(&self, m: &Metrics) -> f64 {
        self.terms
            .iter()
            .map(|&(w, k)| w * k.sense() * m.get(k).min(1e6))
            .sum()
    }
}

/// A bound on a metric.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Constraint {
    pub metric: Metric,
    /// The sample period of `spectral_radius(TS)` (s).
    pub period: Option<f64>,
    /// `true` for `<=`, `false` for `>=`.
    pub upper: bool,
    pub bound: f64,
    pub text: String,
}

impl Constraint {
    /// `peak_torque <= 0.5`, `decay_rate >= 0.2`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let rule = format!(
            "a constraint is `METRIC <= VALUE` or `METRIC >= VALUE`, METRIC one of {} (spectral_radius with its period: spectral_radius(0.02))",
            known()
        );
        let (lhs, rhs, upper) = if let Some((l, r)) = s.split_once("<=") {
            (l, r, true)
        } else if let Some((l, r)) = s.split_once(">=") {
            (l, r, false)
        } else {
            return Err(format!("`--constraint` = {s}: no `<=` or `>=`; {rule}"));
        };
        let name = lhs.trim();
        let mut period = None;
        let metric = if let Some(arg) = name
            .strip_prefix("spectral_radius(")
            .and_then(|r| r.strip_suffix(')'))
        {
            let ts = arg
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite() && *t > 0.0)
                .ok_or_else(|| {
                    format!(
                        "`--constraint` = {s}: the period `{arg}` is not a number > 0 (s); {rule}"
                    )
                })?;
            period = Some(ts);
            Metric::SpectralRadius
        } else {
            Metric::parse(name)
                .filter(|m| *m != Metric::SpectralRadius)
                .ok_or_else(|| format!("`--constraint` = {s}: `{name}` is no metric; {rule}"))?
        };
        let bound = rhs
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                format!(
                    "`--constraint` = {s}: `{}` is not a finite number; {rule}",
                    rhs.trim()
                )
            })?;
        Ok(Self {
            metric,
            period,
            upper,
            bound,
            text: s.to_string(),
        })
    }

    /// How far `v` breaks the bound (0 when it holds; NaN breaks it by infinity).
    pub(super) fn violation(&self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::INFINITY;
        }
        if self.upper {
            (v - self.bound).max(0.0)
        } else {
            (self.bound - v).max(0.0)
        }
    }
}

/// How a robust design aggregates a metric over the `[uncertainty]` samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Aggregate {
    /// The worst sample: the least decay rate, the largest of the others.
    Worst,
    /// The 95% quantile in the bad direction (nearest rank): the 5% quantile of the decay
    /// rate, the 95% of the others. With 19 samples or fewer it is the worst.
    Q95,
}

impl Aggregate {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "worst" => Ok(Self::Worst),
            "q95" => Ok(Self::Q95),
            _ => Err(format!("`--robust` = {s}: the choices are worst and q95")),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Worst => "worst",
            Self::Q95 => "q95",
        }
    }
    /// The aggregate of `v` for a metric entering with `sense` (see [`Metric`]); NaN if
    /// any is.
    pub(super) fn of(self, v: &mut [f64], sense: f64) -> f64 {
        if v.iter().any(|x| x.is_nan()) {
            return f64::NAN;
        }
        // Sorted from best to worst.
        v.sort_by(|a, b| (sense * a).total_cmp(&(sense * b)));
        let n = v.len();
        match self {
            Self::Worst => v[n - 1],
            Self::Q95 => v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1],
        }
    }
}

/// The samples a robust design evaluates every point on: the same draws at every point,
/// so that the optimizer sees a deterministic function.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    pub aggregate: Aggregate,
    pub seed: u64,
    /// One value per `[uncertainty]` key, per sample.
    pub samples: Vec<Vec<f64>>,
}

/// A point's metrics; NaN where not computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics([f64; 9]);

impl Default for Metrics {
    fn default() -> Self {
        Self([f64::NAN; 9])
    }
}

impl Metrics {
    pub fn get(&self, m: Metric) -> f64 {
        self.0[METRICS.iter().position(|x| *x == m).unwrap()]
    }
    pub(super) fn set(&mut self, m: Metric, v: f64) {
        self.0[METRICS.iter().position(|x| *x == m).unwrap()] = v;
    }
}

/// Why a point is infeasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Feasible,
    /// The scenario with these values is invalid, or its run failed.
    Invalid,
    /// The law's stability condition fails.
    Uncertified,
    /// The decay rate could not be certified by counting.
    DecayUncertified,
    /// A constraint is violated.
    Violated,
}

impl Status {
    pub fn code(self) -> f64 {
        match self {
            Status::Feasible => 0.0,
            Status::Invalid => 1.0,
            Status::Uncertified => 2.0,
            Status::DecayUncertified => 3.0,
            Status::Violated => 4.0,
        }
    }
}
