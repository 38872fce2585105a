//! The five-degree-of-freedom model of the paper, section 2 and 3: a flexible-joint robot
//! mounted on a wobbly platform.
//!
//! Generalised coordinates `psi = (x_p, y_p, theta_l, theta_r, theta_p)`, ten states
//! `x = (psi, psi')`, equation (5)
//!
//! ```text
//! M1(psi) psi'' + H(psi, psi') + M2 psi' + M3 psi = D u,        y = h(psi) = theta_l - theta_p
//! ```
//!
//! Internal (normal-form) coordinates (11)-(14): `eta = (x_p, y_p, theta_l - theta_r, theta_p)`
//! and `w = (eta, eta')`. Given `w` and the output derivatives `(y, y', y'')`, equations (4)
//! with the constraint `theta_l'' - theta_p'' = y''` are linear in `(eta'', u)`; one 5x5 solve
//! gives the reference dynamics `p(.)` of (16) and the input (15)/(22) from the same code as the
//! forward dynamics (7).

mod coordinates;
mod dynamics;
mod parameters;

pub use coordinates::{from_normal, m_phi, to_normal, NormalCoordinates};
pub use dynamics::{OutputDerivatives, RelativeDegree, Robot};
pub use parameters::{Parameters, PARAMETER_NAMES};

use serde::{Deserialize, Serialize};

/// Number of generalised coordinates.
pub const NQ: usize = 5;
/// Number of plant states `(psi, psi')`.
pub const NX: usize = 10;
/// Number of internal states `(eta, eta')`.
pub const NW: usize = 8;

/// Which form of the link equation of (4) to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Equation (4) as printed, with the link-equation term
    /// `- m r theta_l' (x_p' cos theta_l + y_p' sin theta_l)` (what the paper simulated).
    #[default]
    Printed,
    /// The Lagrangian of (1)-(2): that term cancels. Conserves `T + P` without friction.
    Lagrangian,
}

impl Variant {
    /// The lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Printed => "printed",
            Variant::Lagrangian => "lagrangian",
        }
    }
}

impl std::str::FromStr for Variant {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "printed" => Ok(Variant::Printed),
            "lagrangian" => Ok(Variant::Lagrangian),
            other => Err(ModelError::UnknownVariant {
                name: other.to_string(),
            }),
        }
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors of the model layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter violates its physical constraint.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The paper's name of the parameter.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The constraint it violates.
        reason: &'static str,
    },
    /// The inertia matrix is not positive definite for every `theta_l`.
    #[error("inertia matrix not positive definite: M*I_l = {m_times_i_l} must exceed (m*r)^2 = {mr_squared}")]
    NotPositiveDefinite {
        /// `M I_l`.
        m_times_i_l: f64,
        /// `(m r)^2`.
        mr_squared: f64,
    },
    /// A parameter name that is not in Table 1.
    #[error("unknown parameter '{name}' (expected one of M, m, r, I_l, I_r, I_p, k1, k2, k3, b1, b2, b3, b4)")]
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// A model variant name that is neither `printed` nor `lagrangian`.
    #[error("unknown model variant '{name}' (expected 'printed' or 'lagrangian')")]
    UnknownVariant {
        /// The name given.
        name: String,
    },
    /// A state or input value that is not finite.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Its component.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The linear solve of (4) failed (cannot happen with validated parameters).
    #[error("singular {what} system at theta_l = {theta_l}")]
    Singular {
        /// Which solve.
        what: &'static str,
        /// The link angle.
        theta_l: f64,
    },
    /// The output's derivatives never depend on the input up to the state dimension.
    #[error("no relative degree: d(y^(k))/du = 0 for k <= {checked}")]
    NoRelativeDegree {
        /// The highest order checked.
        checked: usize,
    },
}
