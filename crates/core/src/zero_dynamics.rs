//! The zero dynamics (18) of any normal-form system at a constant output: relative degree,
//! linearisation, eigenvalues (Table 2 for the robot) and the stable/unstable split
//! (23)-(24), with the plant's own poles, as one report.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix};
use serde::Serialize;

use crate::linalg::split::{eigenvalues, Eigenvalue};
use crate::linalg::{Split, SplitError};
use crate::system::{jacobians, Jet, NormalForm, SystemError};

/// Errors of the zero-dynamics analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZeroDynamicsError {
    /// From the system.
    #[error(transparent)]
    System(#[from] SystemError),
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

/// The zero dynamics of a system linearised at the equilibrium of `y = at`.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroDynamics<W: Dim>
where
    DefaultAllocator: Allocator<W, W>,
{
    /// The constant output of the equilibrium.
    pub at: f64,
    /// The relative degree `r`.
    pub relative_degree: usize,
    /// `d y^(r) / d u` at the equilibrium (`1/I_p` for the robot, equation (10)).
    pub decoupling: f64,
    /// The linearisation `A_eta` of (23).
    pub a: OMatrix<f64, W, W>,
    /// The split of `a`.
    pub split: Split<W>,
    /// `max |off-diagonal block of T^{-1} A T| / max |A|`.
    pub block_residual: f64,
    /// The plant's own poles: the eigenvalues of its linearisation at the rest state.
    pub poles: Vec<Eigenvalue>,
}

/// A serialisable summary (what `stinv eig --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroDynamicsSummary {
    /// The system's kind (`robot`, `cart-pole`, ...).
    pub system: String,
    /// The robot's model variant (robot only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Output value of the equilibrium.
    pub at: f64,
    /// Relative degree.
    pub relative_degree: usize,
    /// `d y^(r) / du`.
    pub decoupling: f64,
    /// Eigenvalues of the zero dynamics (the zeros), stable first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Number of stable eigenvalues.
    pub stable: usize,
    /// Number of unstable eigenvalues.
    pub unstable: usize,
    /// 2-norm condition number of `T`.
    pub condition_number: f64,
    /// Residual of the block diagonalisation.
    pub block_residual: f64,
    /// The plant's poles at rest.
    pub poles: Vec<Eigenvalue>,
    /// The names of the internal states.
    pub internal_names: Vec<String>,
}

impl<W: Dim> ZeroDynamics<W>
where
    DefaultAllocator: Allocator<W> + Allocator<W, W>,
{
    /// Analyse the zero dynamics of `system` at the constant output `at`, with the relative
    /// hyperbolicity tolerance `tol`.
    ///
    /// # Errors
    /// [`ZeroDynamicsError`], e.g. [`SplitError::NotHyperbolic`] naming the eigenvalue.
    pub fn new<S>(system: &S, at: f64, tol: f64) -> Result<Self, ZeroDynamicsError>
    where
        S: NormalForm<Internal = W>,
        DefaultAllocator: Allocator<S::State> + Allocator<S::State, S::State>,
    {
        if !at.is_finite() {
            return Err(ZeroDynamicsError::NonFiniteOutput { value: at });
        }
        let a = system.linearisation(at).map_err(SystemError::new)?;
        let split = Split::new(&a, tol)?;
        let block_residual = split.off_diagonal_residual(&a);
        let decoupling = system.decoupling(at).map_err(SystemError::new)?;
        let r = system.relative_degree();
        let w = system.equilibrium(at).map_err(SystemError::new)?;
        let jet = Jet::constant(at, r);
        let (_, u) = system.internal(&w, &jet).map_err(SystemError::new)?;
        let x = system.full_state(&w, &jet);
        let (ax, _) = jacobians(system, &x, u).map_err(SystemError::new)?;
        let mut poles = eigenvalues(&ax)?;
        poles.sort_by(|p, q| p.re.total_cmp(&q.re).then(q.im.total_cmp(&p.im)));
        Ok(Self {
            at,
            relative_degree: r,
            decoupling,
            a,
            split,
            block_residual,
            poles,
        })
    }

    /// The serialisable summary, with the system's kind, variant and internal state names.
    pub fn summary(
        &self,
        system: &str,
        variant: Option<&str>,
        internal_names: Vec<String>,
    ) -> ZeroDynamicsSummary {
        ZeroDynamicsSummary {
            system: system.to_string(),
            variant: variant.map(str::to_string),
            at: self.at,
            relative_degree: self.relative_degree,
            decoupling: self.decoupling,
            eigenvalues: self.split.eigenvalues.clone(),
            stable: self.split.n_stable,
            unstable: self.split.n_unstable(),
            condition_number: self.split.condition,
            block_residual: self.block_residual,
            poles: self.poles.clone(),
            internal_names,
        }
    }
}
