//! Errors of the inversion layer.

use crate::integrate::IntegrateError;
use crate::linalg::SplitError;
use crate::system::SystemError;
use crate::trajectory::TrajectoryError;

/// Errors of stable inversion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InversionError {
    /// The trajectory is invalid.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The system could not be evaluated.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The zero dynamics could not be split (e.g. not hyperbolic).
    #[error("zero dynamics at y = {at}: {error}")]
    Split {
        /// The constant output whose linearisation failed.
        at: f64,
        /// The cause (in the message; not an error `source`, so chains do not repeat it).
        error: SplitError,
    },
    /// The solution window does not contain the transition `[t0, tf]`.
    #[error("window [{t_start}, {t_end}] must contain the transition [{t0}, {tf}]")]
    InvalidWindow {
        /// Window start.
        t_start: f64,
        /// Window end.
        t_end: f64,
        /// Transition start.
        t0: f64,
        /// Transition end.
        tf: f64,
    },
    /// A solver option is out of range.
    #[error("invalid solver option {name} = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Constraint.
        reason: &'static str,
    },
    /// The iteration diverged (the change grew past the bound, became non-finite, or a sweep
    /// failed): the trajectory is too aggressive for the iteration.
    #[error("iteration diverged at iteration {iteration} ({}): {reason}", describe_change(*change))]
    Diverged {
        /// The iteration at which it was detected.
        iteration: usize,
        /// The last change `||z1 - z1^0||_inf` (may be infinite).
        change: f64,
        /// What was seen.
        reason: String,
    },
    /// The iteration cap was reached before the change fell below the threshold.
    #[error(
        "no convergence in {iterations} iterations: last change {change:e} > threshold {tol:e}"
    )]
    IterationCap {
        /// Iterations done.
        iterations: usize,
        /// The last change.
        change: f64,
        /// The threshold.
        tol: f64,
    },
    /// A sweep's integration failed (step size underflow, step limit, a non-finite value)
    /// without leaving the divergence bound.
    #[error("{sweep} sweep of iteration {iteration} failed: {error}")]
    Sweep {
        /// The iteration (0 for a single sweep run by itself).
        iteration: usize,
        /// `"backward"` or `"forward"`.
        sweep: &'static str,
        /// The integrator's error (in the message; not an error `source`).
        error: IntegrateError,
    },
    /// The observer asked to stop.
    #[error("cancelled by the observer after iteration {iteration}")]
    Cancelled {
        /// The last iteration done.
        iteration: usize,
    },
    /// A method name that is neither `exact` nor `paper`.
    #[error("unknown inversion method '{name}' (expected 'exact' or 'paper')")]
    UnknownMethod {
        /// The name given.
        name: String,
    },
    /// An integrator name that is not `auto`, `rk45` or `dop853`.
    #[error("unknown sweep integrator '{name}' (expected 'auto', 'rk45' or 'dop853')")]
    UnknownIntegrator {
        /// The name given.
        name: String,
    },
    /// The zero dynamics at the start and the end output have different numbers of stable
    /// eigenvalues, so no single split serves both boundary conditions.
    #[error("the zero dynamics have {start} stable eigenvalues at the start output but {end} at the end output")]
    SplitMismatch {
        /// Stable dimension at the start output.
        start: usize,
        /// Stable dimension at the end output.
        end: usize,
    },
    /// The replay integration of the plant failed.
    #[error("replay of the inverse failed: {0}")]
    Replay(IntegrateError),
    /// A time outside the solution window.
    #[error("t = {t} is outside the solution window [{t_start}, {t_end}]")]
    OutOfWindow {
        /// Requested time.
        t: f64,
        /// Window start.
        t_start: f64,
        /// Window end.
        t_end: f64,
    },
}

fn describe_change(change: f64) -> String {
    if change.is_finite() {
        format!("last change {change:e}")
    } else {
        "before any change was measured".to_string()
    }
}
