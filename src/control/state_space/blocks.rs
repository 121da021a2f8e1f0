//! The blocks a state-space law is built from (filter, observer, prefilter) and its
//! parameters.

use nalgebra::DMatrix;

/// A SISO filter on the rate (Eqs. 9-10), required to be positive real.
#[derive(Debug, Clone, PartialEq)]
pub struct PositiveRealFilter {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: f64,
    /// Eq. 16: run the strictly proper filter on `theta - theta(0)` through
    /// `(A_f, B_f, C_f A_f, C_f B_f)`, so that no rate sensor is needed.
    pub position_only: bool,
}

impl PositiveRealFilter {
    /// Eq. 72, `k1 / (1 + s T)`.
    pub fn low_pass(k1: f64, t: f64) -> Self {
        Self {
            a: DMatrix::from_element(1, 1, -1.0 / t),
            b: DMatrix::from_element(1, 1, k1 / t),
            c: DMatrix::from_element(1, 1, 1.0),
            d: 0.0,
            position_only: false,
        }
    }
    pub(super) fn n(&self) -> usize {
        self.a.nrows()
    }
}

/// A Luenberger observer (Eqs. 21-22) of `x = (thetadot, theta)` for the hub model
/// `thetaddot = u`, `u = (tau - T) / I_r` (Eq. 17 with `A_o = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct LuenbergerObserver {
    pub d: DMatrix<f64>,
    pub e: DMatrix<f64>,
    pub g: DMatrix<f64>,
    /// 2 x nz; its first row gives the rate estimate.
    pub l1: DMatrix<f64>,
    /// 2 x 1.
    pub l2: DMatrix<f64>,
    pub z0: Vec<f64>,
}

impl LuenbergerObserver {
    /// The minimal-order observer of Eqs. 38-41 with gain `L_o`.
    ///
    /// Eq. 41 prints `L2 = [L_o; 0]`, which breaks Eq. 24 in its second row
    /// (`L1 N + L2 C = diag(1, 0)`); the measured angle passes through as `L2 = [L_o; 1]`.
    pub fn minimal(lo: f64, z0: f64) -> Self {
        Self {
            d: DMatrix::from_element(1, 1, -lo),
            e: DMatrix::from_element(1, 1, -lo * lo),
            g: DMatrix::from_element(1, 1, 1.0),
            l1: DMatrix::from_column_slice(2, 1, &[1.0, 0.0]),
            l2: DMatrix::from_column_slice(2, 1, &[lo, 1.0]),
            z0: vec![z0],
        }
    }
    pub(super) fn n(&self) -> usize {
        self.d.nrows()
    }
}

/// A stable prefilter of a constant command `r` (Eqs. 42-43).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandPrefilter {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: f64,
    /// The command (its units make `q_r` an angle).
    pub r: f64,
    /// Initial state; `None` starts at rest with `q_r(0) = theta(0)`.
    pub x0: Option<Vec<f64>>,
}

impl CommandPrefilter {
    /// Eqs. 79-80: `omega^2 / (s^2 + 2 zeta omega s + omega^2)` driven by
    /// `theta(0) + step`, starting at rest at `theta(0)`.
    pub fn second_order(zeta: f64, omega: f64, step: f64, theta0: f64) -> Self {
        Self {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, -2.0 * zeta * omega]),
            b: DMatrix::from_column_slice(2, 1, &[0.0, omega * omega]),
            c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            d: 0.0,
            r: theta0 + step,
            x0: Some(vec![theta0, 0.0]),
        }
    }
    pub(super) fn n(&self) -> usize {
        self.a.nrows()
    }
}

/// The parameters of a [`super::StateSpaceLaw`].
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpaceSpec {
    pub a: f64,
    pub b: f64,
    /// `Q` of Eq. 46, the angle gain.
    pub c: f64,
    /// The static rate gain `K`, used when there is no filter.
    pub k: f64,
    pub filter: Option<PositiveRealFilter>,
    pub observer: Option<LuenbergerObserver>,
    pub prefilter: Option<CommandPrefilter>,
    /// The hub inertia the observer is designed with (kg m^2).
    pub ir: f64,
    /// `theta(0)`, where Eq. 16's position form and a resting prefilter start.
    pub theta0: f64,
}

/// Relative tolerance of the equality checks of Eqs. 23-25 and the PSD test of `Pi`.
pub(super) const CHECK_TOL: f64 = 1e-9;
