//! Closed-loop tracking for any plant: a feedforward from any inverse and a feedback given by
//! the user (state feedback `K (x_d - x)`, or the paper's law (25) as the robot's preset),
//! simulated from a start time and state to an end time with the project's Dormand-Prince 5(4)
//! (the default) or, for stiff loops much faster, the Rosenbrock method RODAS4
//! ([`SimIntegrator`]).
//!
//! The closed-loop state is `(x, c)`: the plant state `x` and a controller state `c` (the
//! reference dynamics of [`CausalInversion`], none for the others). The simulated plant may
//! differ from the model the controller was designed on (model mismatch).

mod controller;
mod controllers;
mod run;

pub use controller::{Controller, Feedback, Feedforward, StateFeedback};
pub use controllers::{CausalInversion, FeedbackOnly, Tracking};
pub use run::{simulate, Metrics, SimIntegrator, SimOptions, SimResult};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, OMatrix};

use crate::integrate::IntegrateError;
use crate::inversion::InversionError;
use crate::system::{jacobians, Jet, NormalForm, SystemError};

/// Errors of the simulation layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// From the plant or the controller's model.
    #[error(transparent)]
    System(#[from] SystemError),
    /// From the inversion (the stable-inversion controller's inverse).
    #[error(transparent)]
    Inversion(#[from] InversionError),
    /// The integration failed.
    #[error("closed-loop integration failed: {0}")]
    Integrate(#[from] IntegrateError),
    /// An invalid option.
    #[error("invalid simulation option {name} = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Constraint.
        reason: &'static str,
    },
    /// An initial state of the wrong length.
    #[error("x0 has {got} values, but the plant has {states} states")]
    StateLength {
        /// The length given.
        got: usize,
        /// The plant's state dimension.
        states: usize,
    },
    /// A gain row of the wrong length.
    #[error("the feedback gains have {got} values, but the plant has {states} states")]
    GainLength {
        /// The length given.
        got: usize,
        /// The plant's state dimension.
        states: usize,
    },
    /// The output grid would be too large.
    #[error("dt = {dt:e} s over [{t_start}, {t_end}] s would need {points:.3e} output points (at most 1e7): widen dt or shorten the run")]
    GridTooLarge {
        /// The spacing.
        dt: f64,
        /// Start time.
        t_start: f64,
        /// End time.
        t_end: f64,
        /// The points it would need.
        points: f64,
    },
    /// The reduced model of the input/output linearisation has a relative degree the controller
    /// does not handle.
    #[error("reduced model has relative degree {order}; input/output linearisation supports 2 or 3 (is b3 = 0?)")]
    UnsupportedRelativeDegree {
        /// The relative degree found (4 means none up to 3).
        order: usize,
    },
    /// A name (of an integrator, a controller) that is not known.
    #[error(transparent)]
    UnknownName(#[from] crate::names::UnknownName),
    /// A controller that is not available for the plant.
    #[error("controller '{name}' is not available for the {system} (it is the robot's)")]
    UnavailableController {
        /// The controller.
        name: String,
        /// The system's kind.
        system: String,
    },
    /// A feedback design failed.
    #[error("feedback design failed: {reason}")]
    Design {
        /// What failed.
        reason: String,
    },
    /// The observer asked to stop.
    #[error("cancelled at t = {t}")]
    Cancelled {
        /// The time reached.
        t: f64,
    },
}

/// The linearisation at rest (`y = c`) of `plant` under the state feedback `u = -k . x` (the set
/// point and the feedforward only shift the equilibrium): `A_cl = A - b k^T` with the plant's
/// exact Jacobians `(A, b)` at the rest state. Its eigenvalues decide local stability of the
/// closed loop.
///
/// # Errors
/// [`SystemError`] if the plant cannot be evaluated there.
pub fn closed_loop_matrix<P: NormalForm>(
    plant: &P,
    k: &nalgebra::OVector<f64, P::State>,
    c: f64,
) -> Result<OMatrix<f64, P::State, P::State>, SystemError>
where
    DefaultAllocator: Allocator<P::State> + Allocator<P::State, P::State> + Allocator<P::Internal>,
{
    let jet = Jet::constant(c, plant.relative_degree());
    let w = plant.equilibrium(c).map_err(SystemError::new)?;
    let (_, u) = plant.internal(&w, &jet).map_err(SystemError::new)?;
    let x = plant.full_state(&w, &jet);
    let (mut a, b) = jacobians(plant, &x, u).map_err(SystemError::new)?;
    let n = k.len();
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] -= b[i] * k[j];
        }
    }
    Ok(a)
}
