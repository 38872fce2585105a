//! The generic description of a plant and of its normal form: what every inversion, closed
//! loop and analysis in this crate is written against.
//!
//! * [`Plant`]: a SISO system `x' = f(x, u)`, `y = h(x, u)`, written once and generic over the
//!   scalar, so that its Jacobians are exact by forward-mode automatic differentiation (dual
//!   numbers) for every implementation ([`jacobians`]).
//! * [`NormalForm`]: the plant in the coordinates of stable inversion. With relative degree `r`
//!   (the first output derivative the input reaches) and a desired output `y_d`, the state is
//!   `x = phi^{-1}(y_d, .., y_d^(r-1), w)` with internal state `w`, and
//!
//!   ```text
//!   w' = p(w, y_d, .., y_d^(r)),     u = u(w, y_d, .., y_d^(r))
//!   ```
//!
//!   the reference dynamics (16), the input (15)/(22) and the coordinate change (21) of the
//!   paper, for any relative degree `r >= 1`. The constant-output equilibria `w*(c)` and the
//!   linearisation of `p` there (the zero dynamics (18), Table 2 for the robot) give the
//!   stable/unstable split of the boundary conditions (20).
//!
//! Dimensions are nalgebra dimension types: static (`Const<N>`, e.g. the robot's 10 states and
//! 8 internal states, on the stack) or known at run time (`Dyn`, e.g. a plant read from text).
//! Generic code carries the bounds `DefaultAllocator: Allocator<..>` for the dimensions it
//! uses; for `Const<N>` and `Dyn` they always hold.
//!
//! Implementations in this crate: the mechanical plants
//! ([`MechanicalPlant`](crate::plants::MechanicalPlant), with the robot and the cart-pole),
//! the linear test system [`LinearNmp`](crate::plants::LinearNmp). Bring your own by
//! implementing these traits, or, for a mechanical plant, just
//! [`Mechanical`](crate::plants::Mechanical).

mod erased;
mod error;
mod jet;
mod vector;

pub use erased::{DynInverse, DynSystem, Row, SampleGrid};
pub use error::{StateLengthError, SystemError, ZeroDynamicsSplitError};
pub use jet::{Jet, MAX_ORDER};
pub use vector::{
    constant_jets, vector_internal_jacobian, vector_internal_with_jacobian, vector_linearisation,
    VectorNormalForm,
};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, U1};
use num_dual::Dual64;

pub use crate::linalg::Scalar;

/// A single-input single-output plant `x' = f(x, u)`, `y = h(x, u)`.
///
/// Write [`rhs`](Plant::rhs) and [`output`](Plant::output) once, generic over the
/// [`Scalar`]: the crate evaluates them on `f64` and on dual numbers (exact Jacobians).
pub trait Plant {
    /// The state dimension (`Const<N>` or `Dyn`).
    type State: Dim;
    /// The implementation's own error type; its [`Diagnose`](crate::diagnostic::Diagnose)
    /// says what a failure means to a front end (`impl Diagnose for MyError {}`: numerical).
    type Error: std::error::Error + crate::diagnostic::Diagnose + Clone + Send + Sync + 'static;

    /// The state dimension's value.
    fn state_dim(&self) -> Self::State;

    /// `x' = f(x, u)`.
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate (a singular mass matrix, say).
    fn rhs<T: Scalar>(
        &self,
        x: &OVector<T, Self::State>,
        u: T,
    ) -> Result<OVector<T, Self::State>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::State>;

    /// The output `y = h(x, u)` (most plants ignore `u`; a linear plant with a feedthrough
    /// `D != 0` does not).
    fn output<T: Scalar>(&self, x: &OVector<T, Self::State>, u: T) -> T
    where
        DefaultAllocator: Allocator<Self::State>;

    /// The plant's kind as the front ends name it (`"robot"`, `"cart-pole"`, `"linear"`,
    /// `"mechanical"`); `"custom"` unless the implementation says otherwise.
    fn kind(&self) -> &'static str {
        "custom"
    }

    /// The names of the state components (CSV columns, Python's `state_names`); `x0, x1, ..`
    /// unless the implementation knows better.
    fn state_names(&self) -> Vec<String> {
        (0..self.state_dim().value())
            .map(|i| format!("x{i}"))
            .collect()
    }
}

/// A plant in the normal form of stable inversion (see the [module docs](self)).
pub trait NormalForm: Plant {
    /// The internal dimension `NW = NX - r` (`Const<N>` or `Dyn`).
    type Internal: Dim;

    /// The internal dimension's value.
    fn internal_dim(&self) -> Self::Internal;

    /// The relative degree `r >= 1`: jets passed to [`internal`](NormalForm::internal) have
    /// this order.
    fn relative_degree(&self) -> usize;

    /// The reference dynamics and the input: `(w', u)` at the internal state `w` with the
    /// output held on the jet `jet = (y_d, .., y_d^(r))`.
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate.
    #[allow(clippy::type_complexity)]
    fn internal<T: Scalar>(
        &self,
        w: &OVector<T, Self::Internal>,
        jet: &Jet,
    ) -> Result<(OVector<T, Self::Internal>, T), Self::Error>
    where
        DefaultAllocator: Allocator<Self::Internal>;

    /// The plant state `x = phi^{-1}(y_d, .., y_d^(r-1), w)` (21).
    fn full_state(&self, w: &OVector<f64, Self::Internal>, jet: &Jet) -> OVector<f64, Self::State>
    where
        DefaultAllocator: Allocator<Self::Internal> + Allocator<Self::State>;

    /// The internal state of a plant state, `w = phi(x)` restricted to the internal
    /// coordinates (the inverse of [`full_state`](NormalForm::full_state) for its `w`).
    fn internal_state(&self, x: &OVector<f64, Self::State>) -> OVector<f64, Self::Internal>
    where
        DefaultAllocator: Allocator<Self::Internal> + Allocator<Self::State>;

    /// A size of the internal state for the closed loop's metrics: `|w|_inf` by default
    /// (a mechanical plant measures its internal coordinates `eta` only, not their rates).
    fn internal_size(&self, w: &OVector<f64, Self::Internal>) -> f64
    where
        DefaultAllocator: Allocator<Self::Internal>,
    {
        w.amax()
    }

    /// The internal equilibrium `w*(c)` at the constant output `y = c`.
    ///
    /// # Errors
    /// When there is none the implementation can find.
    fn equilibrium(&self, c: f64) -> Result<OVector<f64, Self::Internal>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Internal>;

    /// The Jacobian of `p` with respect to `w` at `(w*(c), y = c)`: the linearised zero
    /// dynamics at the output `c`. The default differentiates
    /// [`internal`](NormalForm::internal) exactly with dual numbers.
    ///
    /// # Errors
    /// As [`internal`](NormalForm::internal) and [`equilibrium`](NormalForm::equilibrium).
    fn linearisation(
        &self,
        c: f64,
    ) -> Result<OMatrix<f64, Self::Internal, Self::Internal>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Internal> + Allocator<Self::Internal, Self::Internal>,
    {
        let w0 = self.equilibrium(c)?;
        internal_jacobian(self, &w0, &Jet::constant(c, self.relative_degree()))
    }

    /// The stable/unstable split of the linearised zero dynamics at the output `c`
    /// ([`Split::new`](crate::linalg::Split::new) of
    /// [`linearisation`](NormalForm::linearisation), refusing eigenvalues within `tol` of the
    /// imaginary axis): the boundary conditions (20). The default splits at every call; a
    /// system whose zero dynamics are linear (one linearisation for every `c`) may keep the
    /// split it computed first, as
    /// [`LinearPlant`](crate::plants::linear::LinearPlant) does, so that repeated inversions of
    /// one plant skip the eigendecomposition.
    ///
    /// # Errors
    /// [`ZeroDynamicsSplitError::System`] as [`linearisation`](NormalForm::linearisation);
    /// [`ZeroDynamicsSplitError::Split`] as [`Split::new`](crate::linalg::Split::new).
    fn zero_dynamics_split(
        &self,
        c: f64,
        tol: f64,
    ) -> Result<crate::linalg::Split<Self::Internal>, ZeroDynamicsSplitError<Self::Error>>
    where
        DefaultAllocator: Allocator<Self::Internal> + Allocator<Self::Internal, Self::Internal>,
    {
        let a = self
            .linearisation(c)
            .map_err(ZeroDynamicsSplitError::System)?;
        crate::linalg::Split::new(&a, tol).map_err(ZeroDynamicsSplitError::Split)
    }

    /// `d y^(r) / d u` at the equilibrium of `y = c` (the decoupling coefficient; `1/I_p` for
    /// the robot, equation (10)). The input is affine in `y^(r)`, so the default reads it off
    /// two evaluations of [`internal`](NormalForm::internal).
    ///
    /// # Errors
    /// As [`internal`](NormalForm::internal).
    fn decoupling(&self, c: f64) -> Result<f64, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Internal>,
    {
        let r = self.relative_degree();
        let w0 = self.equilibrium(c)?;
        let base = Jet::constant(c, r);
        let mut values = base.as_slice().to_vec();
        values[r] = 1.0;
        let (_, u0) = self.internal(&w0, &base)?;
        let (_, u1) = self.internal(&w0, &Jet::new(&values, r))?;
        Ok(1.0 / (u1 - u0))
    }

    /// Whether the tails along the linearised manifolds are exact (a linear plant): then the
    /// bounded solution is fixed by the transition alone, and the automatic window is the
    /// transition `[t0, tf]` itself instead of one padded until the tails have decayed.
    fn exact_tails(&self) -> bool {
        false
    }

    /// The zero dynamics when they are linear in the internal state and the output's jet, as
    /// for a linear plant: `w' = Q w + R (y, .., y^(r-1)) + b y^(r)`. Then [`Method::Auto`]
    /// solves them by exponential convolution ([`Method::Modal`]), without iteration. `None`
    /// (the default) for any other plant.
    ///
    /// [`Method::Auto`]: crate::inversion::Method::Auto
    /// [`Method::Modal`]: crate::inversion::Method::Modal
    fn linear_zero_dynamics(&self) -> Option<LinearZeroDynamics> {
        None
    }

    /// The names of the internal states; `w0, w1, ..` unless the implementation knows better.
    fn internal_names(&self) -> Vec<String> {
        (0..self.internal_dim().value())
            .map(|i| format!("w{i}"))
            .collect()
    }
}

/// Zero dynamics linear in the internal state and the output's jet (see
/// [`NormalForm::linear_zero_dynamics`]): `w' = Q w + R (y, .., y^(r-1)) + b y^(r)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearZeroDynamics {
    /// `Q` (`m x m`): its eigenvalues are the zeros.
    pub q: nalgebra::DMatrix<f64>,
    /// `R` (`m x r`): the coefficients of `y, .., y^(r-1)`.
    pub r_xi: nalgebra::DMatrix<f64>,
    /// `b` (`m`): the coefficient of `y^(r)`.
    pub b_top: nalgebra::DVector<f64>,
}

impl LinearZeroDynamics {
    /// The forcing `f = R (y, .., y^(r-1)) + b y^(r)` of the jet `jet`, written into `f`.
    pub fn forcing(&self, jet: &Jet, f: &mut nalgebra::DVector<f64>) {
        let values = jet.as_slice();
        let r = self.r_xi.ncols();
        f.copy_from(&self.b_top);
        *f *= values[r];
        for (k, v) in values[..r].iter().enumerate() {
            f.axpy(*v, &self.r_xi.column(k), 1.0);
        }
    }
}

/// The exact Jacobian `d w'/d w` of the reference dynamics at `(w, jet)`, by forward-mode
/// automatic differentiation (one dual-number pass per column).
///
/// # Errors
/// As [`NormalForm::internal`].
pub fn internal_jacobian<S: NormalForm + ?Sized>(
    system: &S,
    w: &OVector<f64, S::Internal>,
    jet: &Jet,
) -> Result<OMatrix<f64, S::Internal, S::Internal>, S::Error>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let dim = w.shape_generic().0;
    let n = w.len();
    let mut jac = OMatrix::<f64, S::Internal, S::Internal>::zeros_generic(dim, dim);
    for j in 0..n {
        let wd = OVector::<Dual64, S::Internal>::from_fn_generic(dim, U1, |i, _| {
            Dual64::new(w[i], if i == j { 1.0 } else { 0.0 })
        });
        let (dw, _) = system.internal(&wd, jet)?;
        for i in 0..n {
            jac[(i, j)] = dw[i].eps;
        }
    }
    Ok(jac)
}

/// The exact Jacobians `(A, b) = (df/dx, df/du)` of the plant at `(x, u)`, by forward-mode
/// automatic differentiation (one dual-number pass per state and one for the input).
///
/// # Errors
/// As [`Plant::rhs`].
#[allow(clippy::type_complexity)]
pub fn jacobians<P: Plant + ?Sized>(
    plant: &P,
    x: &OVector<f64, P::State>,
    u: f64,
) -> Result<(OMatrix<f64, P::State, P::State>, OVector<f64, P::State>), P::Error>
where
    DefaultAllocator: Allocator<P::State> + Allocator<P::State, P::State>,
{
    let dim = x.shape_generic().0;
    let n = x.len();
    let mut a = OMatrix::<f64, P::State, P::State>::zeros_generic(dim, dim);
    for j in 0..n {
        let xd = OVector::<Dual64, P::State>::from_fn_generic(dim, U1, |i, _| {
            Dual64::new(x[i], if i == j { 1.0 } else { 0.0 })
        });
        let dx = plant.rhs(&xd, Dual64::from(u))?;
        for i in 0..n {
            a[(i, j)] = dx[i].eps;
        }
    }
    let xd = x.map(Dual64::from);
    let dx = plant.rhs(&xd, Dual64::new(u, 1.0))?;
    Ok((a, dx.map(|v| v.eps)))
}

/// The exact gradients `(dh/dx, dh/du)` of the output at `(x, u)`.
pub fn output_gradient<P: Plant + ?Sized>(
    plant: &P,
    x: &OVector<f64, P::State>,
    u: f64,
) -> (OVector<f64, P::State>, f64)
where
    DefaultAllocator: Allocator<P::State>,
{
    let dim = x.shape_generic().0;
    let n = x.len();
    let mut g = OVector::<f64, P::State>::zeros_generic(dim, U1);
    for j in 0..n {
        let xd = OVector::<Dual64, P::State>::from_fn_generic(dim, U1, |i, _| {
            Dual64::new(x[i], if i == j { 1.0 } else { 0.0 })
        });
        g[j] = plant.output(&xd, Dual64::from(u)).eps;
    }
    let du = plant.output(&x.map(Dual64::from), Dual64::new(u, 1.0)).eps;
    (g, du)
}
