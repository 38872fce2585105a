//! The five-degree-of-freedom model of the paper, section 2 and 3: a flexible-joint robot
//! mounted on a wobbly platform, as one instance of the mechanical plants
//! ([`Mechanical`](crate::plants::Mechanical)).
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
//! forward dynamics (7). That solve is the one every mechanical plant gets
//! ([`MechanicalPlant`]); the robot supplies a structured version of it (its inertia matrix is
//! block diagonal) and the generic one is its test.
//!
//! ```
//! use stinv::plants::robot::Robot;
//! use stinv::system::NormalForm;
//! let plant = Robot::default().plant(); // Table 1, (4) as printed, the paper's coordinates
//! assert_eq!(plant.relative_degree(), 2);
//! assert!((plant.decoupling(0.0)? - 1.0 / 5.0).abs() < 1e-15); // 1/I_p, equation (10)
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod control;
mod coordinates;
mod io_linearization;
mod model;
mod parameters;

pub use control::PdGains;
pub use coordinates::{from_normal, m_phi, to_normal, NormalCoordinates};
pub use io_linearization::{IoLinearization, IoOptions, LieData, ReducedModel};
pub use model::{RelativeDegree, Robot, COMPLEMENT_ROWS, OUTPUT_ROW};
pub use parameters::{Parameters, PARAMETER_NAMES};

use crate::plants::MechanicalPlant;

/// The robot's normal form: [`MechanicalPlant`] of [`Robot`], a [`NormalForm`] with 10 states
/// and 8 internal states.
///
/// [`NormalForm`]: crate::system::NormalForm
pub type RobotPlant = MechanicalPlant<Robot>;

impl Robot {
    /// The robot's normal form in the paper's coordinates (11)-(14).
    ///
    /// Infallible: the coordinates complete the output row exactly, and with validated
    /// parameters `d(y'')/du = 1/I_p` never vanishes.
    pub fn plant(self) -> RobotPlant {
        match MechanicalPlant::unchecked(self) {
            Ok(p) => p,
            // The rows of (11)-(14) and c form a unimodular integer matrix.
            Err(e) => unreachable!("the paper's coordinates complete its output: {e}"),
        }
    }
}

impl Default for RobotPlant {
    /// Table 1 with the printed model.
    fn default() -> Self {
        Robot::default().plant()
    }
}

/// Number of generalised coordinates.
pub const NQ: usize = 5;
/// Number of plant states `(psi, psi')`.
pub const NX: usize = 10;
/// Number of internal states `(eta, eta')`.
pub const NW: usize = 8;

crate::named_enum! {
    /// Which form of the link equation of (4) to use.
    #[derive(Default)]
    pub enum Variant: "model variant" {
        /// Equation (4) as printed, with the link-equation term
        /// `- m r theta_l' (x_p' cos theta_l + y_p' sin theta_l)` (what the paper simulated).
        #[default]
        Printed = "printed",
        /// The Lagrangian of (1)-(2): that term cancels. Conserves `T + P` without friction.
        Lagrangian = "lagrangian",
    }
}

/// Errors of the model layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter violates its physical constraint.
    #[error("invalid parameter {name} = {}: {reason}", crate::display::Short(*value))]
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
