//! The zero dynamics (18) of the robot at a constant output: relative degree, linearisation,
//! eigenvalues (Table 2) and the stable/unstable split (23)-(24), as one report.

use nalgebra::SMatrix;
use serde::Serialize;

use crate::linalg::split::Eigenvalue;
use crate::linalg::{Split, SplitError};
use crate::model::{ModelError, RelativeDegree, Robot, Variant, NW};

/// Errors of the zero-dynamics analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZeroDynamicsError {
    /// From the model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// From the split.
    #[error(transparent)]
    Split(#[from] SplitError),
    /// A non-finite output value.
    #[error("output value at = {value} is not finite")]
    NonFiniteOutput {
        /// The value.
        value: f64,
    },
}

/// The zero dynamics of the robot linearised at the equilibrium of `y = at`.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroDynamics {
    /// The constant output of the equilibrium.
    pub at: f64,
    /// The model variant.
    pub variant: Variant,
    /// Relative degree (9)-(10).
    pub relative_degree: RelativeDegree,
    /// The linearisation `A_eta` of (23) (8x8).
    pub a: SMatrix<f64, NW, NW>,
    /// The split of `a`.
    pub split: Split<NW>,
    /// `max |off-diagonal block of T^{-1} A T| / max |A|`.
    pub block_residual: f64,
}

/// A serialisable summary (what `stinv eig --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroDynamicsSummary {
    /// Model variant.
    pub variant: Variant,
    /// Output value of the equilibrium.
    pub at: f64,
    /// Relative degree.
    pub relative_degree: usize,
    /// `d(y'')/du`.
    pub decoupling: f64,
    /// Eigenvalues, stable first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Number of stable eigenvalues.
    pub stable: usize,
    /// Number of unstable eigenvalues.
    pub unstable: usize,
    /// 2-norm condition number of `T`.
    pub condition_number: f64,
    /// Residual of the block diagonalisation.
    pub block_residual: f64,
}

impl ZeroDynamics {
    /// Analyse the zero dynamics of `robot` at the constant output `at`, with the relative
    /// hyperbolicity tolerance `tol`.
    ///
    /// # Errors
    /// [`ZeroDynamicsError`], e.g. [`SplitError::NotHyperbolic`] naming the eigenvalue.
    pub fn new(robot: &Robot, at: f64, tol: f64) -> Result<Self, ZeroDynamicsError> {
        if !at.is_finite() {
            return Err(ZeroDynamicsError::NonFiniteOutput { value: at });
        }
        let relative_degree = robot.relative_degree()?;
        let a = robot.linearisation(at)?;
        let split = Split::new(&a, tol)?;
        let block_residual = split.off_diagonal_residual(&a);
        Ok(Self {
            at,
            variant: robot.variant(),
            relative_degree,
            a,
            split,
            block_residual,
        })
    }

    /// The serialisable summary.
    pub fn summary(&self) -> ZeroDynamicsSummary {
        ZeroDynamicsSummary {
            variant: self.variant,
            at: self.at,
            relative_degree: self.relative_degree.order,
            decoupling: self.relative_degree.decoupling,
            eigenvalues: self.split.eigenvalues.clone(),
            stable: self.split.n_stable,
            unstable: self.split.n_unstable(),
            condition_number: self.split.condition,
            block_residual: self.block_residual,
        }
    }
}
