//! The continuous-time linear plant as a [`Plant`] and [`NormalForm`]: any relative degree
//! (including 0), any dimension, inverted by the generic machinery with exact tails.

use std::sync::{Arc, OnceLock};

use nalgebra::{DMatrix, DVector, Dyn, OVector};

use super::normal_form::LinearNormalForm;
use super::{LinearError, StateSpace};
use crate::linalg::split::Eigenvalue;
use crate::linalg::Split;
use crate::system::{Jet, LinearZeroDynamics, NormalForm, Plant, Scalar, ZeroDynamicsSplitError};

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
    split: SplitCache,
}

/// The split of a linear plant's zero dynamics (one for every output), kept from its first
/// inversion and shared by its clones: the plant never changes. Not part of the plant's value
/// (two plants compare equal whatever their caches hold).
#[derive(Debug, Clone, Default)]
struct SplitCache(Arc<OnceLock<(f64, Split<Dyn>)>>);

impl PartialEq for SplitCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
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
    /// As [`LinearNormalForm::continuous`].
    pub fn new(ss: StateSpace) -> Result<Self, LinearError> {
        let nf = LinearNormalForm::continuous(&ss)?;
        Ok(Self {
            ss,
            nf,
            split: SplitCache::default(),
        })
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

    /// The split of `Q`, computed at the first call and kept (for the same `tol`).
    fn zero_dynamics_split(
        &self,
        _c: f64,
        tol: f64,
    ) -> Result<Split<Dyn>, ZeroDynamicsSplitError<LinearError>> {
        if let Some((kept, split)) = self.split.0.get() {
            if kept.to_bits() == tol.to_bits() {
                return Ok(split.clone());
            }
        }
        let split = Split::new(&self.nf.q, tol).map_err(ZeroDynamicsSplitError::Split)?;
        // A first caller keeps its split; another tolerance is split afresh every time.
        let _ = self.split.0.set((tol, split.clone()));
        Ok(split)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inversion::{invert, InversionError, InversionOptions, NoObserver};
    use crate::reference::Trajectory;

    /// The kept split: a second inversion of one plant (and of its clone) equals the first
    /// bit for bit, and a tolerance other than the kept one is split afresh: the one zero of
    /// `(s - 0.01)/(s + 1)^2` has `|Re| = rho = 0.01`, which a relative tolerance of 2 refuses
    /// and the default accepts.
    #[test]
    fn a_plant_keeps_its_split_for_its_tolerance_only() {
        let g = LinearPlant::from_tf(&[1.0, -0.01], &[1.0, 2.0, 1.0]).unwrap();
        let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
        let opts = InversionOptions::default();
        let first = invert(&g, &traj, &opts, &mut NoObserver).unwrap();
        let clone = g.clone();
        let again = invert(&clone, &traj, &opts, &mut NoObserver).unwrap();
        let fresh = LinearPlant::from_tf(&[1.0, -0.01], &[1.0, 2.0, 1.0]).unwrap();
        let cold = invert(&fresh, &traj, &opts, &mut NoObserver).unwrap();
        for t in [0.5, 1.3, 1.9, 2.5] {
            let u = first.eval(t).unwrap().u;
            assert_eq!(u.to_bits(), again.eval(t).unwrap().u.to_bits());
            assert_eq!(u.to_bits(), cold.eval(t).unwrap().u.to_bits());
        }
        // |Re| = 0.01 against rho = 0.01: refused at any relative tolerance >= 1.
        let strict = InversionOptions {
            hyperbolicity_tol: 2.0,
            ..opts
        };
        let refused = invert(&g, &traj, &strict, &mut NoObserver).unwrap_err();
        assert!(matches!(refused, InversionError::Split { .. }), "{refused}");
        // The kept split is still the default tolerance's.
        let third = invert(&g, &traj, &opts, &mut NoObserver).unwrap();
        assert_eq!(
            third.eval(1.3).unwrap().u.to_bits(),
            first.eval(1.3).unwrap().u.to_bits()
        );
    }
}
