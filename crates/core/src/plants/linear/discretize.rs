//! Sampling a continuous plant: [`LinearPlant::discretize`] with a zero-order hold, exact by
//! the matrix exponential of the augmented matrix `[[A, B], [0, 0]] dt`.
//!
//! A zero-order hold adds sampling zeros: a plant of relative degree `r` sampled fast gets
//! `r - 1` zeros near the roots of the Euler-Frobenius polynomial (Astrom, Hagander and
//! Sternby 1984): `-1` for `r = 2`, `-2 +- sqrt 3` (`-3.732`, `-0.268`) for `r = 3`, always one
//! outside the unit circle for `r >= 3`. The discrete plant is then non-minimum-phase even when
//! the continuous one is not; its stable inverse ([`DiscretePlant::invert`], the streaming
//! [`PreviewInverse`](crate::preview::PreviewInverse)) handles those zeros like any other.

use nalgebra::DMatrix;

use super::{DiscretePlant, LinearError, LinearPlant, StateSpace};

/// How the input is held between samples when a continuous plant is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Hold {
    /// Zero-order hold: `u(t) = u[k]` on `[k dt, (k + 1) dt)`, the digital-to-analogue
    /// converter's hold; the samples `y[k] = y(k dt)` are exact.
    #[default]
    Zoh,
}

impl LinearPlant {
    /// The discrete plant seen through a hold and a sampler of period `dt`.
    ///
    /// With [`Hold::Zoh`]: `A_d = e^(A dt)`, `B_d = int_0^dt e^(A s) ds B` (both blocks of
    /// `exp([[A, B], [0, 0]] dt)`), `C` and `D` unchanged.
    ///
    /// ```
    /// use stinv::plants::linear::{Hold, LinearPlant};
    /// // 1/s^3 sampled: dt^3/6 (z^2 + 4 z + 1)/(z - 1)^3, zeros -2 +- sqrt 3, whatever dt.
    /// let g = LinearPlant::from_tf(&[1.0], &[1.0, 0.0, 0.0, 0.0]).unwrap();
    /// let z = g.discretize(0.1, Hold::Zoh).unwrap().zeros().unwrap();
    /// assert!((z[0].re + 2.0 + 3f64.sqrt()).abs() < 1e-8);
    /// assert!((z[1].re + 2.0 - 3f64.sqrt()).abs() < 1e-8);
    /// ```
    ///
    /// # Errors
    /// [`LinearError::InvalidDt`] for a `dt` that is not finite and positive;
    /// [`LinearError::DiscretizationOverflow`] when `e^(A dt)` overflows (an unstable pole
    /// times `dt` beyond the floating-point range); as [`DiscretePlant::new`] otherwise.
    pub fn discretize(&self, dt: f64, hold: Hold) -> Result<DiscretePlant, LinearError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LinearError::InvalidDt { value: dt });
        }
        let ss = self.state_space();
        let n = ss.n();
        let (a_d, b_d) = match hold {
            Hold::Zoh => {
                let mut m = DMatrix::zeros(n + 1, n + 1);
                m.view_mut((0, 0), (n, n)).copy_from(&(ss.a() * dt));
                m.view_mut((0, n), (n, 1)).copy_from(&(ss.b() * dt));
                let e = m.exp();
                (
                    e.view((0, 0), (n, n)).into_owned(),
                    e.view((0, n), (n, 1)).column(0).into_owned(),
                )
            }
        };
        if a_d.iter().chain(b_d.iter()).any(|v| !v.is_finite()) {
            return Err(LinearError::DiscretizationOverflow { dt });
        }
        let mut plant = DiscretePlant::new(StateSpace::new(a_d, b_d, ss.c().clone(), ss.d())?, dt)?;
        plant.continuous = Some(Box::new(self.clone()));
        Ok(plant)
    }
}
