//! The continuous-time linear plant as a [`Plant`] and [`NormalForm`]: any relative degree
//! (including 0), any dimension, inverted by the generic machinery with exact tails.

use nalgebra::{DMatrix, DVector, Dyn, OVector};

use super::normal_form::LinearNormalForm;
use super::{LinearError, StateSpace};
use crate::linalg::split::Eigenvalue;
use crate::system::{Jet, LinearZeroDynamics, NormalForm, Plant, Scalar};

/// A continuous-time SISO plant `x' = A x + B u`, `y = C x + D u` in normal form.
///
/// ```
/// use stinv::plants::linear::LinearPlant;
/// use stinv::system::NormalForm;
/// // G(s) = (1 - s) / ((s + 1)(s + 2)(s + 3)): relative degree 2, a zero at s = 1.
/// let g = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
/// assert_eq!(g.relative_degree(), 2);
/// let z = g.zeros().unwrap();
/// assert!((z[0].re - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlant {
    ss: StateSpace,
    nf: LinearNormalForm,
}

/// `y = sum_j m[i, j] x_j` over a generic scalar.
#[inline]
fn mat_vec<T: Scalar>(m: &DMatrix<f64>, x: &[T], out: &mut [T]) {
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = T::from(0.0);
        for (j, v) in x.iter().enumerate() {
            s += *v * m[(i, j)];
        }
        *o = s;
    }
}

impl LinearPlant {
    /// The plant of a state-space model.
    ///
    /// # Errors
    /// As [`LinearNormalForm::new`].
    pub fn new(ss: StateSpace) -> Result<Self, LinearError> {
        let nf = LinearNormalForm::new(&ss)?;
        Ok(Self { ss, nf })
    }

    /// The plant `G(s) = num(s) / den(s)` (highest power first), realised as
    /// [`StateSpace::from_tf`] does.
    ///
    /// # Errors
    /// As [`StateSpace::from_tf`] and [`LinearNormalForm::new`].
    pub fn from_tf(num: &[f64], den: &[f64]) -> Result<Self, LinearError> {
        Self::new(StateSpace::from_tf(num, den)?)
    }

    /// The state-space model.
    pub fn state_space(&self) -> &StateSpace {
        &self.ss
    }

    /// The normal form.
    pub fn normal_form(&self) -> &LinearNormalForm {
        &self.nf
    }

    /// The transmission zeros: the eigenvalues of the zero dynamics `Q`, sorted by real part.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn zeros(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.nf.zeros()
    }

    /// The poles: the eigenvalues of `A`, sorted by real part.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.ss.poles()
    }

    /// The static gain `G(0) = D - C A^{-1} B`.
    ///
    /// # Errors
    /// [`LinearError::PoleAtRest`] when `A` is singular (a pole at `s = 0`).
    pub fn dc_gain(&self) -> Result<f64, LinearError> {
        let x = self
            .ss
            .a()
            .clone()
            .lu()
            .solve(self.ss.b())
            .ok_or(LinearError::PoleAtRest { discrete: false })?;
        Ok(self.ss.d() - self.ss.c().dot(&x))
    }
}

impl Plant for LinearPlant {
    type State = Dyn;
    type Error = LinearError;

    fn kind(&self) -> &'static str {
        "linear"
    }

    fn state_dim(&self) -> Dyn {
        Dyn(self.ss.n())
    }

    fn rhs<T: Scalar>(&self, x: &OVector<T, Dyn>, u: T) -> Result<OVector<T, Dyn>, LinearError> {
        let n = self.ss.n();
        let mut dx = OVector::<T, Dyn>::from_element(n, T::from(0.0));
        mat_vec(self.ss.a(), x.as_slice(), dx.as_mut_slice());
        for (i, v) in dx.iter_mut().enumerate() {
            *v += u * self.ss.b()[i];
        }
        Ok(dx)
    }

    fn output<T: Scalar>(&self, x: &OVector<T, Dyn>, u: T) -> T {
        let mut y = u * self.ss.d();
        for (i, v) in x.iter().enumerate() {
            y += *v * self.ss.c()[i];
        }
        y
    }
}

impl NormalForm for LinearPlant {
    type Internal = Dyn;

    fn internal_dim(&self) -> Dyn {
        Dyn(self.nf.m())
    }

    fn relative_degree(&self) -> usize {
        self.nf.r
    }

    fn internal<T: Scalar>(
        &self,
        w: &OVector<T, Dyn>,
        jet: &Jet,
    ) -> Result<(OVector<T, Dyn>, T), LinearError> {
        let nf = &self.nf;
        let r = nf.r;
        let m = nf.m();
        let values = jet.as_slice();
        let top = values[r];
        let mut dw = OVector::<T, Dyn>::from_element(m, T::from(0.0));
        mat_vec(&nf.q, w.as_slice(), dw.as_mut_slice());
        let mut u = T::from(top / nf.g);
        for i in 0..m {
            let mut forcing = nf.b_top[i] * top;
            for (k, v) in values[..r].iter().enumerate() {
                forcing += nf.r_xi[(i, k)] * v;
            }
            dw[i] += T::from(forcing);
            u += w[i] * nf.u_eta[i];
        }
        for (k, v) in values[..r].iter().enumerate() {
            u += T::from(nf.u_xi[k] * v);
        }
        Ok((dw, u))
    }

    fn full_state(&self, w: &OVector<f64, Dyn>, jet: &Jet) -> OVector<f64, Dyn> {
        let r = self.nf.r;
        self.nf.state(&jet.as_slice()[..r], w.as_slice())
    }

    fn internal_state(&self, x: &OVector<f64, Dyn>) -> OVector<f64, Dyn> {
        let r = self.nf.r;
        self.nf.t.rows(r, self.nf.m()) * x
    }

    fn equilibrium(&self, c: f64) -> Result<OVector<f64, Dyn>, LinearError> {
        self.nf.equilibrium(c, false)
    }

    fn linearisation(&self, _c: f64) -> Result<DMatrix<f64>, LinearError> {
        Ok(self.nf.q.clone())
    }

    fn decoupling(&self, _c: f64) -> Result<f64, LinearError> {
        Ok(self.nf.g)
    }

    fn exact_tails(&self) -> bool {
        true
    }

    fn linear_zero_dynamics(&self) -> Option<LinearZeroDynamics> {
        Some(LinearZeroDynamics {
            q: self.nf.q.clone(),
            r_xi: self.nf.r_xi.clone(),
            b_top: self.nf.b_top.clone(),
        })
    }

    fn internal_names(&self) -> Vec<String> {
        (0..self.nf.m()).map(|i| format!("eta{i}")).collect()
    }
}

/// The plant's state at rest at `y = c`: `x = T^{-1} (xi*, eta*)`.
///
/// # Errors
/// As [`LinearNormalForm::equilibrium`].
pub fn rest_state(
    nf: &LinearNormalForm,
    c: f64,
    discrete: bool,
) -> Result<DVector<f64>, LinearError> {
    let eta = nf.equilibrium(c, discrete)?;
    Ok(nf.state(nf.rest_xi(c, discrete).as_slice(), eta.as_slice()))
}
