//! A linear non-minimum-phase SISO system of relative degree 2, written in normal form.
//!
//! States `x = (y, y', eta1, eta2)`:
//!
//! ```text
//! y''  = a0 y + a1 y' + c . eta + g u
//! eta' = Q eta + p y
//! ```
//!
//! The zero dynamics `eta' = Q eta` have the eigenvalues of `Q` (the transmission zeros). With the
//! default `Q = [[0, 1], [6, -1]]` they are `2` (a right-half-plane zero) and `-3`.
//! The bounded internal solution for a bounded `y_d` is the convolution with the dichotomy
//! kernel: `eta(t) = int G(t - s) p y_d(s) ds`, `G(s) = e^{Qs} P_s` for `s > 0` and
//! `-e^{Qs} P_u` for `s < 0`.

use nalgebra::{DimName, SMatrix, SVector, U2, U4};

use crate::system::{Jet, NormalForm, Plant, Scalar};

/// Errors of [`LinearNmp`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearNmpError {
    /// The input gain is zero: no relative degree.
    #[error("input gain g is zero")]
    ZeroGain,
    /// `Q` is singular: no equilibrium.
    #[error("Q is singular: no equilibrium at a constant output")]
    SingularQ,
}

impl crate::diagnostic::Diagnose for LinearNmpError {
    /// A description that has no relative degree or no equilibrium.
    fn diagnose(&self) -> crate::diagnostic::Diagnosis {
        crate::diagnostic::Diagnosis::new(crate::diagnostic::Category::Parameter, self)
    }
}

/// The linear test system (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearNmp {
    /// `Q`, the zero-dynamics matrix.
    pub q: SMatrix<f64, 2, 2>,
    /// `p`, how the output drives the internal state.
    pub p: SVector<f64, 2>,
    /// `c`, how the internal state enters `y''`.
    pub c: SVector<f64, 2>,
    /// `(a0, a1)`, how `(y, y')` enter `y''`.
    pub a: [f64; 2],
    /// Input gain `g` (nonzero).
    pub g: f64,
}

impl Default for LinearNmp {
    /// `Q = [[0, 1], [6, -1]]` (zeros `2`, `-3`), `p = (0, 1)`, `c = (1, -0.5)`,
    /// `a = (-4, -2)`, `g = 2`.
    fn default() -> Self {
        Self {
            q: SMatrix::<f64, 2, 2>::new(0.0, 1.0, 6.0, -1.0),
            p: SVector::<f64, 2>::new(0.0, 1.0),
            c: SVector::<f64, 2>::new(1.0, -0.5),
            a: [-4.0, -2.0],
            g: 2.0,
        }
    }
}

impl Plant for LinearNmp {
    type State = U4;
    type Error = LinearNmpError;

    fn kind(&self) -> &'static str {
        "linear"
    }

    fn state_dim(&self) -> U4 {
        U4::name()
    }

    fn rhs<T: Scalar>(&self, x: &SVector<T, 4>, u: T) -> Result<SVector<T, 4>, LinearNmpError> {
        let eta = [x[2], x[3]];
        let ddy = x[0] * self.a[0]
            + x[1] * self.a[1]
            + eta[0] * self.c[0]
            + eta[1] * self.c[1]
            + u * self.g;
        let deta0 = eta[0] * self.q[(0, 0)] + eta[1] * self.q[(0, 1)] + x[0] * self.p[0];
        let deta1 = eta[0] * self.q[(1, 0)] + eta[1] * self.q[(1, 1)] + x[0] * self.p[1];
        Ok(SVector::<T, 4>::new(x[1], ddy, deta0, deta1))
    }

    fn output<T: Scalar>(&self, x: &SVector<T, 4>, _u: T) -> T {
        x[0]
    }

    fn state_names(&self) -> Vec<String> {
        ["y", "dy", "eta1", "eta2"].map(String::from).to_vec()
    }
}

impl NormalForm for LinearNmp {
    type Internal = U2;

    fn internal_dim(&self) -> U2 {
        U2::name()
    }

    fn relative_degree(&self) -> usize {
        2
    }

    fn internal<T: Scalar>(
        &self,
        w: &SVector<T, 2>,
        jet: &Jet,
    ) -> Result<(SVector<T, 2>, T), LinearNmpError> {
        if self.g == 0.0 {
            return Err(LinearNmpError::ZeroGain);
        }
        let y = jet.y();
        let dw = SVector::<T, 2>::new(
            w[0] * self.q[(0, 0)] + w[1] * self.q[(0, 1)] + T::from(self.p[0] * y),
            w[0] * self.q[(1, 0)] + w[1] * self.q[(1, 1)] + T::from(self.p[1] * y),
        );
        let cw = w[0] * self.c[0] + w[1] * self.c[1];
        let u = (-cw + (jet.d(2) - self.a[0] * y - self.a[1] * jet.d(1))) / self.g;
        Ok((dw, u))
    }

    fn full_state(&self, w: &SVector<f64, 2>, jet: &Jet) -> SVector<f64, 4> {
        SVector::<f64, 4>::new(jet.y(), jet.d(1), w[0], w[1])
    }

    fn internal_state(&self, x: &SVector<f64, 4>) -> SVector<f64, 2> {
        SVector::<f64, 2>::new(x[2], x[3])
    }

    /// `w*(c) = -Q^{-1} p c`.
    fn equilibrium(&self, c: f64) -> Result<SVector<f64, 2>, LinearNmpError> {
        let qi = self.q.try_inverse().ok_or(LinearNmpError::SingularQ)?;
        Ok(-(qi * self.p) * c)
    }

    fn linearisation(&self, _c: f64) -> Result<SMatrix<f64, 2, 2>, LinearNmpError> {
        Ok(self.q)
    }

    fn internal_names(&self) -> Vec<String> {
        ["eta1", "eta2"].map(String::from).to_vec()
    }
}
