//! Closed-loop tracking for any plant: a feedforward from any inverse and a feedback given by
//! the user (state feedback `K (x_d - x)`, or the paper's law (25) as the robot's preset),
//! simulated from a start time and state to an end time with the project's Dormand-Prince 5(4)
//! (the default) or, for stiff loops much faster, the Rosenbrock method RODAS4
//! ([`SimIntegrator`]).
//!
//! The closed-loop state is `(x, c)`: the plant state `x` and a controller state `c` (the
//! reference dynamics of [`CausalInversion`], none for the others). The simulated plant may
//! differ from the model the controller was designed on (model mismatch).

mod closed_loop;
mod controller;
mod controllers;
pub mod mimo;
mod run;
mod table;

pub use closed_loop::{
    run_closed_loop, ClosedLoop, ClosedLoopRun, ControllerKind, FeedbackSpec, RunRecord,
};

pub use controller::{Controller, Feedback, Feedforward, StateFeedback};
pub use controllers::{CausalInversion, FeedbackOnly, Tracking};
pub use mimo::{
    matrix_of, mimo_lqr_at_rest, simulate_mimo, MimoDesired, MimoDynamics, MimoFeedforward,
    MimoMetrics, MimoSimResult, Weight,
};
pub use run::{
    simulate, simulate_observed, simulate_recorded, Metrics, SimIntegrator, SimOptions, SimResult,
};
pub use table::{FeedforwardTable, Tabulated};

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, OMatrix, OVector};

use crate::integrate::IntegrateError;
use crate::inversion::InversionError;
use crate::linalg::lqr;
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
    #[error("invalid simulation option {name} = {}: {reason}", crate::display::Short(*value))]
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
    /// A matrix (the gains `K` of a plant with several inputs, an LQR weight) of the wrong
    /// shape.
    #[error("{what} is {rows} x {columns}, but the plant needs {want_rows} x {want_columns}{}", if note.is_empty() { String::new() } else { format!(" ({note})") })]
    MatrixShape {
        /// Which matrix (`"K"`, `"Q"`, `"R"`).
        what: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns (of the first row of another length).
        columns: usize,
        /// The rows it needs.
        want_rows: usize,
        /// The columns it needs.
        want_columns: usize,
        /// What the shape means.
        note: &'static str,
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
    /// A closed loop whose simulated plant is not of its model's type.
    #[error("the simulated plant ({plant}) is not of the model's type ({model}): model mismatch is a change of parameters, not of the plant")]
    PlantMismatch {
        /// The model's kind.
        model: String,
        /// The plant's kind.
        plant: String,
    },
    /// A feedback design failed.
    #[error("feedback design failed: {reason}")]
    Design {
        /// What failed.
        reason: String,
    },
    /// The observer stopped the run (an interrupt).
    #[error("the simulation was cancelled at t = {t}")]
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
    let (mut a, b) = rest_linearisation(plant, c)?;
    let n = k.len();
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] -= b[i] * k[j];
        }
    }
    Ok(a)
}

/// `(A, b)`: the Jacobians of `x' = f(x, u)`.
type Linearisation<X> = (OMatrix<f64, X, X>, OVector<f64, X>);

/// The exact Jacobians `(A, b)` of `x' = f(x, u)` at the rest state where `y = c`.
fn rest_linearisation<P: NormalForm>(
    plant: &P,
    c: f64,
) -> Result<Linearisation<P::State>, SystemError>
where
    DefaultAllocator: Allocator<P::State> + Allocator<P::State, P::State> + Allocator<P::Internal>,
{
    let jet = Jet::constant(c, plant.relative_degree());
    let w = plant.equilibrium(c).map_err(SystemError::new)?;
    let (_, u) = plant.internal(&w, &jet).map_err(SystemError::new)?;
    let x = plant.full_state(&w, &jet);
    jacobians(plant, &x, u).map_err(SystemError::new)
}

/// The LQR state feedback at the rest state where `y = c`: the gain `K` minimising
/// `int (dx' Q dx + r du^2) dt` for the exact linearisation there, `Q = diag(q)` (all ones when
/// `q` is empty), so that `u = u_d + K (x_d - x)` stabilises the tracking error locally.
///
/// # Errors
/// [`SimulationError::GainLength`] for a `q` of the wrong length, [`SimulationError::Design`]
/// where the Riccati equation has no stabilising solution (e.g. an uncontrollable unstable
/// mode, or `r <= 0`), [`SimulationError::System`] where the plant cannot be evaluated.
pub fn lqr_at_rest<P: NormalForm>(
    plant: &P,
    c: f64,
    q: &[f64],
    r: f64,
) -> Result<StateFeedback<P::State>, SimulationError>
where
    DefaultAllocator: Allocator<P::State> + Allocator<P::State, P::State> + Allocator<P::Internal>,
{
    let (a, b) = rest_linearisation(plant, c)?;
    let n = b.len();
    let k = lqr_gains(
        &DMatrix::from_fn(n, n, |i, j| a[(i, j)]),
        &DVector::from_fn(n, |i, _| b[i]),
        q,
        r,
    )?;
    Ok(StateFeedback::new(
        OVector::<f64, P::State>::from_fn_generic(b.shape_generic().0, nalgebra::U1, |i, _| k[i]),
    ))
}

/// The LQR gains of [`lqr_at_rest`] from the linearisation `(a, b)` itself (of a plant behind
/// `dyn`: [`DynSystem::rest_linearisation`](crate::system::DynSystem::rest_linearisation)):
/// the same numbers, computed once where many runs share the design.
///
/// # Errors
/// As [`lqr_at_rest`].
pub fn lqr_gains(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &[f64],
    r: f64,
) -> Result<Vec<f64>, SimulationError> {
    let n = b.len();
    if !q.is_empty() && q.len() != n {
        return Err(SimulationError::GainLength {
            got: q.len(),
            states: n,
        });
    }
    let qm = DMatrix::from_fn(n, n, |i, j| match (i == j, q.is_empty()) {
        (false, _) => 0.0,
        (true, true) => 1.0,
        (true, false) => q[i],
    });
    let k = lqr(a, b, &qm, r).map_err(|e| SimulationError::Design {
        reason: e.to_string(),
    })?;
    Ok(k.iter().copied().collect())
}
