//! The cart-pole: a cart on a rail pushed by a force, a pendulum on it, the cart's position as
//! the output. Its zero dynamics are the inverted pendulum, a saddle: non-minimum phase.
//!
//! Coordinates `q = (x, theta)`: the cart position and the rod angle from upright, with the bob
//! (a point mass `m_p` on a massless rod of length `l`) at `(x + l sin theta, l cos theta)`.
//! From the Lagrangian `T - V`, `T = (m_c + m_p) x'^2 / 2 + m_p l cos(theta) x' theta' +
//! m_p l^2 theta'^2 / 2`, `V = m_p g l cos theta`, with viscous friction `b_c` on the cart and
//! `b_p` at the pivot:
//!
//! ```text
//! (m_c + m_p) x'' + m_p l cos(theta) theta'' - m_p l sin(theta) theta'^2 + b_c x' = F
//! m_p l cos(theta) x''  + m_p l^2 theta''    - m_p g l sin(theta)       + b_p theta' = 0
//! ```
//!
//! With `y = x` held on `y_d`, the second line is the zero dynamics
//! `theta'' = (g sin(theta) - cos(theta) y_d'') / l - b_p theta' / (m_p l^2)`: at rest a saddle
//! with eigenvalues `+-sqrt(g / l)` without friction. `c M^{-1} B = 1 / (m_c + m_p sin^2 theta)`
//! never vanishes.

use nalgebra::{Const, OMatrix, OVector, U2};
use serde::{Deserialize, Serialize};

use crate::plants::{Mechanical, MechanicalPlant};
use crate::system::Scalar;

/// Errors of the cart-pole's parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CartPoleError {
    /// A parameter out of its range.
    #[error("invalid cart-pole parameter {name} = {}: {reason}", crate::display::Short(*value))]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The constraint.
        reason: &'static str,
    },
    /// A name that is not a cart-pole parameter.
    #[error("unknown cart-pole parameter '{name}' (expected m_c, m_p, l, g, b_c or b_p)")]
    UnknownParameter {
        /// The name given.
        name: String,
    },
}

/// The cart-pole's parameters (SI units), see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CartPole {
    /// Cart mass `m_c` (kg). Default 1.
    pub m_c: f64,
    /// Bob mass `m_p` (kg). Default 0.1.
    pub m_p: f64,
    /// Rod length `l` (m). Default 0.5.
    pub l: f64,
    /// Gravity `g` (m/s^2). Default 9.81.
    pub g: f64,
    /// Viscous friction on the cart `b_c` (N s/m). Default 0.
    pub b_c: f64,
    /// Viscous friction at the pivot `b_p` (N m s/rad). Default 0.
    pub b_p: f64,
}

impl Default for CartPole {
    /// `m_c = 1`, `m_p = 0.1`, `l = 0.5`, `g = 9.81`, no friction.
    fn default() -> Self {
        Self {
            m_c: 1.0,
            m_p: 0.1,
            l: 0.5,
            g: 9.81,
            b_c: 0.0,
            b_p: 0.0,
        }
    }
}

/// The parameter names, in field order.
pub const CART_POLE_PARAMETERS: [&str; 6] = ["m_c", "m_p", "l", "g", "b_c", "b_p"];

impl CartPole {
    /// Check the parameters: masses and length finite and `> 0`, `g` and the frictions finite
    /// and `>= 0`.
    ///
    /// # Errors
    /// [`CartPoleError::InvalidParameter`] naming the first offending one.
    pub fn validated(self) -> Result<Self, CartPoleError> {
        for (name, value, positive) in [
            ("m_c", self.m_c, true),
            ("m_p", self.m_p, true),
            ("l", self.l, true),
            ("g", self.g, false),
            ("b_c", self.b_c, false),
            ("b_p", self.b_p, false),
        ] {
            if !value.is_finite() {
                return Err(CartPoleError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
            if positive && value <= 0.0 {
                return Err(CartPoleError::InvalidParameter {
                    name,
                    value,
                    reason: "must be > 0",
                });
            }
            if !positive && value < 0.0 {
                return Err(CartPoleError::InvalidParameter {
                    name,
                    value,
                    reason: "must be >= 0",
                });
            }
        }
        Ok(self)
    }

    /// Set a parameter by name (not validated).
    ///
    /// # Errors
    /// [`CartPoleError::UnknownParameter`].
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), CartPoleError> {
        let slot = match name {
            "m_c" => &mut self.m_c,
            "m_p" => &mut self.m_p,
            "l" => &mut self.l,
            "g" => &mut self.g,
            "b_c" => &mut self.b_c,
            "b_p" => &mut self.b_p,
            _ => {
                return Err(CartPoleError::UnknownParameter {
                    name: name.to_string(),
                })
            }
        };
        *slot = value;
        Ok(())
    }

    /// The values in [`CART_POLE_PARAMETERS`] order, with their names.
    pub fn entries(&self) -> [(&'static str, f64); 6] {
        let v = [self.m_c, self.m_p, self.l, self.g, self.b_c, self.b_p];
        std::array::from_fn(|i| (CART_POLE_PARAMETERS[i], v[i]))
    }

    /// The normal form (output: the cart position).
    ///
    /// # Errors
    /// [`CartPoleError`] for invalid parameters (the normal form itself cannot fail:
    /// `c M^{-1} B = 1 / (m_c + m_p sin^2 theta)`).
    pub fn plant(self) -> Result<MechanicalPlant<CartPole>, CartPoleError> {
        let model = self.validated()?;
        MechanicalPlant::unchecked(model).map_err(|e| match e {
            crate::plants::MechanicalError::Model(e) => e,
            other => unreachable!("the cart position completes (x, theta): {other}"),
        })
    }
}

impl Mechanical for CartPole {
    type Dof = U2;
    type Error = CartPoleError;

    fn kind(&self) -> &'static str {
        "cart-pole"
    }

    fn dof(&self) -> U2 {
        Const
    }

    fn mass<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OMatrix<T, U2, U2>, CartPoleError> {
        let off = q[1].cos() * (self.m_p * self.l);
        Ok(OMatrix::<T, U2, U2>::new(
            T::from(self.m_c + self.m_p),
            off,
            off,
            T::from(self.m_p * self.l * self.l),
        ))
    }

    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, U2>,
        dq: &OVector<T, U2>,
    ) -> Result<OVector<T, U2>, CartPoleError> {
        let s = q[1].sin();
        Ok(OVector::<T, U2>::new(
            -(s * dq[1] * dq[1]) * (self.m_p * self.l) + dq[0] * self.b_c,
            -s * (self.m_p * self.g * self.l) + dq[1] * self.b_p,
        ))
    }

    fn input<T: Scalar>(&self, _q: &OVector<T, U2>) -> Result<OVector<T, U2>, CartPoleError> {
        Ok(OVector::<T, U2>::new(T::from(1.0), T::from(0.0)))
    }

    fn output(&self) -> OVector<f64, U2> {
        OVector::<f64, U2>::new(1.0, 0.0)
    }

    fn coordinate_names(&self) -> Vec<String> {
        vec!["x".into(), "theta".into()]
    }
}
