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

use nalgebra::{SMatrix, SVector};

use crate::model::OutputDerivatives;
use crate::system::{NormalForm, SystemError};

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

impl NormalForm<2, 4> for LinearNmp {
    fn internal(
        &self,
        w: &SVector<f64, 2>,
        yd: &OutputDerivatives,
    ) -> Result<(SVector<f64, 2>, f64), SystemError> {
        if self.g == 0.0 {
            return Err(SystemError::Other("input gain g is zero".into()));
        }
        let dw = self.q * w + self.p * yd.y;
        let u = (yd.ddy - self.a[0] * yd.y - self.a[1] * yd.dy - self.c.dot(w)) / self.g;
        Ok((dw, u))
    }

    fn full_state(&self, w: &SVector<f64, 2>, yd: &OutputDerivatives) -> SVector<f64, 4> {
        SVector::<f64, 4>::new(yd.y, yd.dy, w[0], w[1])
    }

    fn plant_rhs(&self, x: &SVector<f64, 4>, u: f64) -> Result<SVector<f64, 4>, SystemError> {
        let eta = SVector::<f64, 2>::new(x[2], x[3]);
        let ddy = self.a[0] * x[0] + self.a[1] * x[1] + self.c.dot(&eta) + self.g * u;
        let deta = self.q * eta + self.p * x[0];
        Ok(SVector::<f64, 4>::new(x[1], ddy, deta[0], deta[1]))
    }

    fn output(&self, x: &SVector<f64, 4>) -> f64 {
        x[0]
    }

    /// `w*(c) = -Q^{-1} p c` (zero when `Q` is singular, which a hyperbolic `Q` never is).
    fn equilibrium(&self, c: f64) -> SVector<f64, 2> {
        match self.q.try_inverse() {
            Some(qi) => -(qi * self.p) * c,
            None => SVector::<f64, 2>::zeros(),
        }
    }

    fn linearisation(&self, _c: f64) -> Result<SMatrix<f64, 2, 2>, SystemError> {
        Ok(self.q)
    }
}
