//! The generic description of a system for stable inversion: its internal dynamics in normal
//! form.
//!
//! A SISO system with relative degree `r`, full state `x` (dimension `NX`) and internal state
//! `w` (dimension `NW = NX - r`) is, given a desired output `y_d` and its derivatives,
//!
//! ```text
//! w' = p(w, y_d, y_d', .., y_d^(r)),     u = u(w, y_d, .., y_d^(r)),     x = phi^{-1}(y_d, .., w)
//! ```
//!
//! (the reference dynamics (16), the input (15)/(22) and the coordinate change (21)). The
//! constant-output equilibria `w*(c)` and the linearisation of `p` there give the
//! stable/unstable split used by the boundary conditions (20). The robot of the paper is one
//! implementation ([`crate::model::Robot`]); [`crate::systems::LinearNmp`] is another. Bring your
//! own by implementing this trait.

use nalgebra::{SMatrix, SVector};

use crate::model::{ModelError, OutputDerivatives, Robot, NW as ROBOT_NW, NX as ROBOT_NX};

/// Errors a system implementation reports.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SystemError {
    /// From the robot model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// From any other implementation.
    #[error("{0}")]
    Other(String),
}

/// A SISO system described by its internal dynamics in normal form.
///
/// The desired output enters through [`OutputDerivatives`] (`y, y', y''`), which covers relative
/// degrees 1 and 2.
pub trait NormalForm<const NW: usize, const NX: usize> {
    /// Internal dynamics `w' = p(w, y_d)` and the input `u(w, y_d)` that holds the output on `y_d`.
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate.
    fn internal(
        &self,
        w: &SVector<f64, NW>,
        yd: &OutputDerivatives,
    ) -> Result<(SVector<f64, NW>, f64), SystemError>;

    /// The full plant state from the internal state and the output derivatives (21).
    fn full_state(&self, w: &SVector<f64, NW>, yd: &OutputDerivatives) -> SVector<f64, NX>;

    /// The plant's own right-hand side `x' = f(x, u)` (used to replay an inverse).
    ///
    /// # Errors
    /// Whatever the implementation cannot evaluate.
    fn plant_rhs(&self, x: &SVector<f64, NX>, u: f64) -> Result<SVector<f64, NX>, SystemError>;

    /// The output `y = h(x)`.
    fn output(&self, x: &SVector<f64, NX>) -> f64;

    /// The internal equilibrium `w*(c)` at the constant output `y = c`.
    fn equilibrium(&self, c: f64) -> SVector<f64, NW>;

    /// The Jacobian of `p` with respect to `w` at `(w*(c), y = c)`.
    ///
    /// The default uses central differences with step `1e-6 (1 + |w_j|)`; implementations with
    /// exact derivatives should override it.
    ///
    /// # Errors
    /// As [`NormalForm::internal`].
    fn linearisation(&self, c: f64) -> Result<SMatrix<f64, NW, NW>, SystemError> {
        let w0 = self.equilibrium(c);
        let yd = OutputDerivatives::constant(c);
        let mut a = SMatrix::<f64, NW, NW>::zeros();
        for j in 0..NW {
            let h = 1e-6 * (1.0 + w0[j].abs());
            let mut wp = w0;
            let mut wm = w0;
            wp[j] += h;
            wm[j] -= h;
            let fp = self.internal(&wp, &yd)?.0;
            let fm = self.internal(&wm, &yd)?.0;
            a.set_column(j, &((fp - fm) / (2.0 * h)));
        }
        Ok(a)
    }
}

impl NormalForm<ROBOT_NW, ROBOT_NX> for Robot {
    #[inline(always)]
    fn internal(
        &self,
        w: &SVector<f64, ROBOT_NW>,
        yd: &OutputDerivatives,
    ) -> Result<(SVector<f64, ROBOT_NW>, f64), SystemError> {
        Ok(self.reference_rhs(w, yd)?)
    }

    #[inline]
    fn full_state(
        &self,
        w: &SVector<f64, ROBOT_NW>,
        yd: &OutputDerivatives,
    ) -> SVector<f64, ROBOT_NX> {
        crate::model::from_normal(yd.y, yd.dy, w)
    }

    #[inline]
    fn plant_rhs(
        &self,
        x: &SVector<f64, ROBOT_NX>,
        u: f64,
    ) -> Result<SVector<f64, ROBOT_NX>, SystemError> {
        Ok(self.rhs(x, u)?)
    }

    #[inline]
    fn output(&self, x: &SVector<f64, ROBOT_NX>) -> f64 {
        Robot::output(x)
    }

    fn equilibrium(&self, c: f64) -> SVector<f64, ROBOT_NW> {
        Robot::equilibrium(self, c)
    }

    /// Exact, by automatic differentiation ([`Robot::linearisation`]).
    fn linearisation(&self, c: f64) -> Result<SMatrix<f64, ROBOT_NW, ROBOT_NW>, SystemError> {
        Ok(Robot::linearisation(self, c)?)
    }
}
