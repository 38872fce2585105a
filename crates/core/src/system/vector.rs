//! Plants with several inputs and outputs: the normal form of a square nonlinear plant with a
//! vector relative degree.
//!
//! A square plant `x' = f(x, u)`, `y = h(x)` with `m` inputs and `m` outputs has the vector
//! relative degree `(r_1, .., r_m)` when output `i` first sees the input in its `r_i`-th
//! derivative and the decoupling matrix (the coefficients of `u` in
//! `(y_1^(r_1), .., y_m^(r_m))`) is invertible. With the outputs held on their references
//! the state is `x = phi^{-1}(xi, w)` with `xi = (y_i, .., y_i^(r_i - 1))_i` and the internal
//! state `w` of size `n - sum r_i`, and
//!
//! ```text
//! w' = p(w, jets),     u = u(w, jets)        (jets: y_i, .., y_i^(r_i) for every output i)
//! ```
//!
//! the multi-output forms of the paper's reference dynamics (16) and input (15)/(22)
//! (Devasia, Chen & Paden 1996, section 4). Everything is sized at run time (`DVector`):
//! the vector inversion ([`crate::inversion::vector`]) is written against this trait, as the
//! scalar one is against [`NormalForm`](super::NormalForm).

use nalgebra::{DMatrix, DVector};
use num_dual::Dual64;

use super::{Jet, SystemError};
use crate::linalg::Scalar;

/// A square plant with `m` inputs and `m` outputs in the normal form of stable inversion: the
/// internal state `w` of size `n - sum r_i` with `w' = p(w, jets)`, `u = u(w, jets)` (see the
/// [`system`](crate::system) module). `m = 1` is allowed (the scalar [`NormalForm`](super::NormalForm)
/// is the fast path there).
pub trait VectorNormalForm: Send + Sync {
    /// The number of states `n`.
    fn state_dim(&self) -> usize;

    /// The number of inputs and outputs `m`.
    fn outputs(&self) -> usize;

    /// The vector relative degree `(r_1, .., r_m)`.
    fn relative_degrees(&self) -> Vec<usize>;

    /// The internal dimension `n - sum r_i` (implementations must have `sum r_i <= n`; zero
    /// otherwise).
    fn internal_dim(&self) -> usize {
        self.state_dim()
            .saturating_sub(self.relative_degrees().iter().sum::<usize>())
    }

    /// `x' = f(x, u)`.
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate (a singular mass matrix, say).
    fn rhs<T: Scalar>(&self, x: &DVector<T>, u: &DVector<T>) -> Result<DVector<T>, SystemError>;

    /// The outputs `y = h(x)`.
    fn output(&self, x: &DVector<f64>) -> DVector<f64>;

    /// The reference dynamics and the input, `(w', u)`, at the internal state `w` with output
    /// `i` held on `jets[i] = (y_i, .., y_i^(r_i))`.
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate (a singular decoupling matrix, say).
    fn internal<T: Scalar>(
        &self,
        w: &DVector<T>,
        jets: &[Jet],
    ) -> Result<(DVector<T>, DVector<T>), SystemError>;

    /// The plant state `x = phi^{-1}(xi, w)`.
    fn full_state(&self, w: &DVector<f64>, jets: &[Jet]) -> DVector<f64>;

    /// The internal state of a plant state (the inverse of
    /// [`full_state`](VectorNormalForm::full_state) for its `w`).
    fn internal_state(&self, x: &DVector<f64>) -> DVector<f64>;

    /// The internal equilibrium `w*(c)` with the outputs held at `y = c`.
    ///
    /// # Errors
    /// When there is none the implementation can find.
    fn equilibrium(&self, c: &[f64]) -> Result<DVector<f64>, SystemError>;

    /// The names of the inputs (`u0, u1, ..` by default).
    fn input_names(&self) -> Vec<String> {
        (0..self.outputs()).map(|i| format!("u{i}")).collect()
    }

    /// The names of the outputs (`y0, y1, ..` by default).
    fn output_names(&self) -> Vec<String> {
        (0..self.outputs()).map(|i| format!("y{i}")).collect()
    }

    /// The names of the states (`x0, x1, ..` by default).
    fn state_names(&self) -> Vec<String> {
        (0..self.state_dim()).map(|i| format!("x{i}")).collect()
    }

    /// The names of the internal states (`w0, w1, ..` by default).
    fn internal_names(&self) -> Vec<String> {
        (0..self.internal_dim()).map(|i| format!("w{i}")).collect()
    }
}

/// The exact Jacobian `d w'/d w` of the reference dynamics at `(w, jets)`, by forward-mode
/// automatic differentiation (one dual-number pass per column).
///
/// # Errors
/// As [`VectorNormalForm::internal`].
pub fn vector_internal_jacobian<S: VectorNormalForm + ?Sized>(
    system: &S,
    w: &DVector<f64>,
    jets: &[Jet],
) -> Result<DMatrix<f64>, SystemError> {
    Ok(vector_internal_with_jacobian(system, w, jets)?.1)
}

/// The reference dynamics `w'` at `(w, jets)` and their exact Jacobian `d w'/d w` (see
/// [`vector_internal_jacobian`]), from the same dual-number passes (`w` itself for an empty
/// internal state).
///
/// # Errors
/// As [`VectorNormalForm::internal`].
pub fn vector_internal_with_jacobian<S: VectorNormalForm + ?Sized>(
    system: &S,
    w: &DVector<f64>,
    jets: &[Jet],
) -> Result<(DVector<f64>, DMatrix<f64>), SystemError> {
    let n = w.len();
    let mut jac = DMatrix::zeros(n, n);
    let mut value = DVector::zeros(n);
    for j in 0..n {
        let wd = DVector::from_fn(n, |i, _| Dual64::new(w[i], if i == j { 1.0 } else { 0.0 }));
        let (dw, _) = system.internal(&wd, jets)?;
        for i in 0..n {
            jac[(i, j)] = dw[i].eps;
            value[i] = dw[i].re;
        }
    }
    Ok((value, jac))
}

/// The constant jets `y_i = c_i` (all derivatives zero) of orders `degrees`.
pub fn constant_jets(c: &[f64], degrees: &[usize]) -> Vec<Jet> {
    c.iter()
        .zip(degrees)
        .map(|(&v, &r)| Jet::constant(v, r))
        .collect()
}

/// The linearised zero dynamics at the constant outputs `c`: the Jacobian of the reference
/// dynamics at `(w*(c), y = c)`, with the equilibrium.
///
/// # Errors
/// As [`VectorNormalForm::equilibrium`] and [`VectorNormalForm::internal`].
pub fn vector_linearisation<S: VectorNormalForm + ?Sized>(
    system: &S,
    c: &[f64],
) -> Result<(DVector<f64>, DMatrix<f64>), SystemError> {
    let w = system.equilibrium(c)?;
    let jets = constant_jets(c, &system.relative_degrees());
    let a = vector_internal_jacobian(system, &w, &jets)?;
    Ok((w, a))
}
