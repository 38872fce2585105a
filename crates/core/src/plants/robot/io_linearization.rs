//! The paper's comparison controller (Figure 3): input/output linearisation designed on the
//! reduced model that neglects the platform's rotation (`theta_p = 0`, order 10 - 2 = 8),
//! applied with full-state feedback to the full plant.
//!
//! Reduced model: equations (4) one to four with `theta_p = theta_p' = 0`, states
//! `xr = (x_p, y_p, theta_l, theta_r, x_p', y_p', theta_l', theta_r')`, output `y = theta_l`.
//! Its relative degree is computed like the full model's: `y'' = theta_l''(xr)` does not depend
//! on `u` (the inertia matrix is block diagonal); `y''' = L_f y'' + (L_g y'') u` does whenever
//! the link-rotor friction `b3 > 0` (`theta_l''` depends on `theta_r'` through `b3`), so the
//! relative degree is 3 for Table 1 (4 if `b3 = 0`, which is refused). The zero dynamics (the
//! platform and the zero `-k3/b3`) are stable: the reduced model is minimum phase.
//! The Lie derivatives are directional derivatives, computed exactly with dual numbers.
//!
//! On the full plant the reduced angles are taken relative to the platform
//! (`theta_l - theta_p`, `theta_r - theta_p`), so the reduced output is the true output.

use nalgebra::{SVector, U0, U10};
use num_dual::Dual64;
use serde::{Deserialize, Serialize};

use super::{Robot, NX};
use crate::linalg::Scalar;
use crate::reference::Reference;
use crate::simulate::{Controller, SimulationError};

/// The reduced (platform rotation neglected) model.
#[derive(Debug, Clone, Copy)]
pub struct ReducedModel {
    robot: Robot,
}

/// Lie-derivative data at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LieData {
    /// `y, y', .., y^(r-1)` of the reduced model (unused entries zero).
    pub y: [f64; 3],
    /// `L_f^r h`.
    pub alpha: f64,
    /// `L_g L_f^(r-1) h`.
    pub beta: f64,
}

impl ReducedModel {
    /// The reduced model of `robot`.
    pub fn new(robot: Robot) -> Self {
        Self { robot }
    }

    /// Accelerations `(x_p'', y_p'', theta_l'', theta_r'')` of the reduced model.
    #[inline]
    fn accel<T: Scalar>(&self, xr: &[T; 8], u: T) -> [T; 4] {
        let z = T::from(0.0);
        let psi = [xr[0], xr[1], xr[2], xr[3], z];
        let dpsi = [xr[4], xr[5], xr[6], xr[7], z];
        match self.robot.accelerations(&psi, &dpsi, u) {
            Ok(a) => [a[0], a[1], a[2], a[3]],
            Err(_) => [T::from(f64::NAN); 4],
        }
    }

    /// The reduced state of a full plant state (angles relative to the platform).
    #[inline]
    pub fn reduce(x: &SVector<f64, NX>) -> [f64; 8] {
        [
            x[0],
            x[1],
            x[2] - x[4],
            x[3] - x[4],
            x[5],
            x[6],
            x[7] - x[9],
            x[8] - x[9],
        ]
    }

    /// `L_f^r h` and `L_g L_f^(r-1) h` for `r = 2` or `3`, and the output derivatives.
    #[inline]
    pub fn lie(&self, xr: &[f64; 8], order: usize) -> LieData {
        let y2 = |x: &[Dual64; 8], u: Dual64| self.accel(x, u)[2];
        let xd = xr.map(Dual64::from);
        if order == 2 {
            let alpha = y2(&xd, Dual64::from(0.0)).re;
            let beta = y2(&xd, Dual64::new(0.0, 1.0)).eps;
            return LieData {
                y: [xr[2], xr[6], 0.0],
                alpha,
                beta,
            };
        }
        // f0(x) = (velocities, accelerations at u = 0), g(x) = d f / d u.
        let a0 = self.accel(xr, 0.0);
        let ag = self.accel(&xd, Dual64::new(0.0, 1.0)).map(|v| v.eps);
        let f0 = [xr[4], xr[5], xr[6], xr[7], a0[0], a0[1], a0[2], a0[3]];
        let g = [0.0, 0.0, 0.0, 0.0, ag[0], ag[1], ag[2], ag[3]];
        let along = |dir: &[f64; 8]| -> f64 {
            let x: [Dual64; 8] = std::array::from_fn(|i| Dual64::new(xr[i], dir[i]));
            y2(&x, Dual64::from(0.0)).eps
        };
        LieData {
            y: [xr[2], xr[6], a0[2]],
            alpha: along(&f0),
            beta: along(&g),
        }
    }

    /// The relative degree of the reduced model: the first `r` with `L_g L_f^(r-1) h != 0` at a
    /// set of sample states (2 or 3; 4 is reported as 4 when `b3 = 0`).
    pub fn relative_degree(&self) -> usize {
        for order in 2..=3 {
            let mut nonzero = false;
            for k in 0..5 {
                let s = k as f64;
                let xr: [f64; 8] = std::array::from_fn(|i| 0.2 * (1.1 * s + 0.7 * i as f64).sin());
                if self.lie(&xr, order).beta.abs() > 1e-12 {
                    nonzero = true;
                }
            }
            if nonzero {
                return order;
            }
        }
        4
    }
}

/// Options of the input/output linearising controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IoOptions {
    /// Poles of the tracking-error dynamics (real, negative); as many as the relative degree.
    pub poles: Vec<f64>,
}

impl Default for IoOptions {
    /// Three poles at -5 rad/s (somewhere between -10 and -20 the full plant is destabilised).
    fn default() -> Self {
        Self {
            poles: vec![-5.0; 3],
        }
    }
}

/// Input/output linearisation on the reduced model: `u = (y_d^(r) + sum_k c_k e^(k) - alpha) / beta`
/// with `e = y_d - y` and `s^r + c_{r-1} s^{r-1} + .. + c_0 = prod (s - p_i)`.
#[derive(Debug, Clone)]
pub struct IoLinearization<R> {
    model: ReducedModel,
    trajectory: R,
    order: usize,
    coeffs: [f64; 3],
}

impl<R: Reference> IoLinearization<R> {
    /// Design on the reduced model of `robot` with the given error poles.
    ///
    /// # Errors
    /// [`SimulationError::UnsupportedRelativeDegree`], or
    /// [`SimulationError::InvalidOption`] if the number of poles differs from the relative
    /// degree or a pole is not finite and negative.
    pub fn new(robot: Robot, trajectory: R, poles: &[f64]) -> Result<Self, SimulationError> {
        let model = ReducedModel::new(robot);
        let order = model.relative_degree();
        if order > 3 {
            return Err(SimulationError::UnsupportedRelativeDegree { order });
        }
        if poles.len() != order {
            return Err(SimulationError::InvalidOption {
                name: "poles (count)",
                value: poles.len() as f64,
                reason: "must equal the reduced model's relative degree",
            });
        }
        for &p in poles {
            if !(p.is_finite() && p < 0.0) {
                return Err(SimulationError::InvalidOption {
                    name: "pole",
                    value: p,
                    reason: "must be finite and < 0",
                });
            }
        }
        // Expand prod (s - p_i) = s^r + c_{r-1} s^{r-1} + ... + c_0.
        let mut poly = vec![1.0];
        for &p in poles {
            let mut next = vec![0.0; poly.len() + 1];
            for (i, &a) in poly.iter().enumerate() {
                next[i] += a;
                next[i + 1] -= p * a;
            }
            poly = next;
        }
        // poly[0] s^r + poly[1] s^(r-1) + ... + poly[r]; c_k multiplies e^(k) = poly[r - k].
        let mut coeffs = [0.0; 3];
        for (k, c) in coeffs.iter_mut().enumerate().take(order) {
            *c = poly[order - k];
        }
        Ok(Self {
            model,
            trajectory,
            order,
            coeffs,
        })
    }

    /// The relative degree of the reduced model.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The error-polynomial coefficients `c_0 .. c_{r-1}`.
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs[..self.order]
    }
}

fn empty() -> SVector<f64, 0> {
    SVector::<f64, 0>::zeros()
}

impl<R: Reference> Controller<U10> for IoLinearization<R> {
    type State = U0;

    fn name(&self) -> String {
        "io-linearization".to_string()
    }

    fn state_dim(&self) -> U0 {
        nalgebra::Const::<0>
    }

    /// `c` is not used and `dc = 0`.
    fn is_static(&self) -> bool {
        true
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        _c: &SVector<f64, 0>,
    ) -> (f64, SVector<f64, 0>) {
        let xr = ReducedModel::reduce(x);
        let lie = self.model.lie(&xr, self.order);
        let jet = self.trajectory.jet(t, self.order);
        let mut v = jet.d(self.order);
        for (k, (c, y)) in self.coeffs.iter().zip(&lie.y).take(self.order).enumerate() {
            v += c * (jet.d(k) - y);
        }
        ((v - lie.alpha) / lie.beta, empty())
    }

    fn initial_state(&self, _t0: f64) -> SVector<f64, 0> {
        empty()
    }

    fn reference(&self, t: f64) -> f64 {
        self.trajectory.y(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        crate::reference::integration_breakpoints(&self.trajectory, self.order)
    }
}
