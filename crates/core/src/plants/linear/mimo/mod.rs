//! Square linear plants with several inputs and outputs: `x' = A x + B u` (or
//! `x[k+1] = A x[k] + B u[k]`), `y = C x + D u` with `m` inputs and `m` outputs, inverted
//! exactly for one reference per output.
//!
//! * [`MimoStateSpace`]: the checked matrices, the vector relative degree (scale-free, on the
//!   balanced model), the decoupling matrix, poles, static gain.
//! * [`MimoNormalForm`]: `u = D*^{-1} (y^(r) - C* x)`, `eta' = Q eta + R xi + b y^(r)`; the
//!   eigenvalues of `Q` are the transmission zeros.
//! * [`MimoPlant`]: the plant (continuous, or discrete with its `dt`), and
//!   [`MimoPlant::invert`]: the exact stable inverse ([`MimoInverse`]), sampled as
//!   [`MimoSamples`].
//!
//! A transmission zero in the right half plane makes a plant non-minimum phase even when
//! every element of its transfer matrix is minimum phase:
//!
//! ```
//! use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
//! use stinv::reference::RestToRest;
//! use stinv::InversionOptions;
//!
//! // G = [[1/(s+1), 2/(s+3)], [1/(s+1), 1/(s+1)]]: a transmission zero at s = +1.
//! let ss = MimoStateSpace::from_rows(
//!     &[vec![-1.0, 0.0, 0.0], vec![0.0, -3.0, 0.0], vec![0.0, 0.0, -1.0]],
//!     &[vec![1.0, 0.0], vec![0.0, 2.0], vec![0.0, 1.0]],
//!     &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
//!     &[],
//! )?;
//! let plant = MimoPlant::continuous(ss)?;
//! let zeros = plant.zeros()?;
//! assert_eq!(zeros.len(), 1);
//! assert!((zeros[0].re - 1.0).abs() < 1e-12);
//! // y_1 moves by 1 over [1, 2] s, y_2 is held at 0.
//! let refs = vec![RestToRest::septic(1.0, 2.0, 0.0, 1.0)?, RestToRest::septic(1.0, 2.0, 0.0, 0.0)?];
//! let inverse = plant.invert(refs, &InversionOptions::default())?;
//! let end = inverse.sample_at(&[20.0])?;
//! // The final input is G(0)^{-1} (1, 0) = (3, -3).
//! assert!((end.u[(0, 0)] - 3.0).abs() < 1e-9 && (end.u[(0, 1)] + 3.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod inverse;
mod normal_form;
mod state_space;

pub use inverse::{MimoInverse, MAX_SAMPLES};
pub use normal_form::MimoNormalForm;
pub use state_space::{MimoStateSpace, MAX_CHANNELS, MAX_DECOUPLING_CONDITION};

use nalgebra::{DMatrix, DVector};

use super::LinearError;
use crate::linalg::split::Eigenvalue;

/// A square linear plant, continuous or discrete, with its normal form.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoPlant {
    ss: MimoStateSpace,
    nf: MimoNormalForm,
    dt: Option<f64>,
}

impl MimoPlant {
    /// The continuous plant `x' = A x + B u`, `y = C x + D u`.
    ///
    /// # Errors
    /// As [`MimoNormalForm::new`].
    pub fn continuous(ss: MimoStateSpace) -> Result<Self, LinearError> {
        let nf = MimoNormalForm::new(&ss)?;
        Ok(Self { ss, nf, dt: None })
    }

    /// The discrete plant `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`, sampled at
    /// `dt` (each output's relative degree is its delay in samples).
    ///
    /// # Errors
    /// [`LinearError::InvalidDt`]; as [`MimoNormalForm::new`].
    pub fn discrete(ss: MimoStateSpace, dt: f64) -> Result<Self, LinearError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LinearError::InvalidDt { value: dt });
        }
        let nf = MimoNormalForm::new(&ss)?;
        Ok(Self {
            ss,
            nf,
            dt: Some(dt),
        })
    }

    /// The matrices.
    pub fn state_space(&self) -> &MimoStateSpace {
        &self.ss
    }

    /// The normal form.
    pub fn normal_form(&self) -> &MimoNormalForm {
        &self.nf
    }

    /// The sample time (`None` for a continuous plant).
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }

    /// The number of inputs (and outputs).
    pub fn m(&self) -> usize {
        self.ss.m()
    }

    /// The number of states.
    pub fn n(&self) -> usize {
        self.ss.n()
    }

    /// The vector relative degree (per-output delays in discrete time).
    pub fn relative_degrees(&self) -> &[usize] {
        &self.nf.r
    }

    /// The transmission zeros (the eigenvalues of the zero dynamics).
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn zeros(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.nf.zeros()
    }

    /// The poles.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.ss.poles()
    }

    /// The static gain `G(0)` (`G(1)` in discrete time), `m x m`.
    ///
    /// # Errors
    /// [`LinearError::PoleAtRest`].
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, LinearError> {
        self.ss.dc_gain(self.dt.is_some())
    }
}

/// The stable inverse at sample times: row `k` of each matrix is the time `t[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoSamples {
    /// The times.
    pub t: Vec<f64>,
    /// `u_d` (`N x m`).
    pub u: DMatrix<f64>,
    /// `y_d` (`N x m`).
    pub y: DMatrix<f64>,
    /// `x_d` (`N x n`).
    pub x: DMatrix<f64>,
    /// The internal state `eta_d` (`N x (n - sum r_i)`).
    pub eta: DMatrix<f64>,
    len: usize,
}

impl MimoSamples {
    fn with_capacity(count: usize, nf: &MimoNormalForm, n: usize) -> Self {
        Self::zeros(count, nf.m(), n, nf.internal_dim())
    }

    /// Room for `count` samples of `m` inputs and outputs, `n` states and `internal` internal
    /// states.
    pub(crate) fn zeros(count: usize, m: usize, n: usize, internal: usize) -> Self {
        Self {
            t: Vec::with_capacity(count),
            u: DMatrix::zeros(count, m),
            y: DMatrix::zeros(count, m),
            x: DMatrix::zeros(count, n),
            eta: DMatrix::zeros(count, internal),
            len: 0,
        }
    }

    pub(crate) fn push(
        &mut self,
        t: f64,
        u: &DVector<f64>,
        y: &DVector<f64>,
        x: &DVector<f64>,
        eta: &DVector<f64>,
    ) {
        let k = self.len;
        self.t.push(t);
        self.u.set_row(k, &u.transpose());
        self.y.set_row(k, &y.transpose());
        self.x.set_row(k, &x.transpose());
        self.eta.set_row(k, &eta.transpose());
        self.len += 1;
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}
