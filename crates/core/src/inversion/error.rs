//! Errors of the inversion layer.

use crate::integrate::IntegrateError;
use crate::linalg::SplitError;
use crate::reference::ReferenceError;
use crate::system::SystemError;

/// Errors of stable inversion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InversionError {
    /// The reference is invalid, or not smooth enough for the system.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The system could not be evaluated: the implementation's own error, boxed (recover it
    /// with [`SystemError::downcast_ref`]).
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
    /// A zero-dynamics eigenvalue of a nonlinear plant so close to the imaginary axis, on the
    /// time scale of the largest padding, that its tail does not decay over the window: the
    /// boundary conditions at the window's ends (the linearised manifolds at rest) do not hold
    /// there, and the iteration would fail or converge to something else.
    #[error(
        "zero dynamics at y = {at}: the eigenvalue {re:.4e}{im:+.4e}j is too close to the imaginary axis for this window: over max_padding = {max_padding} s its tail decays only to {:.3} of its size (tails below tail_tol need {needed:.4e} s); raise max_padding to {needed:.4e}, or give window = [a, b]",
        (-re.abs() * max_padding).exp()
    )]
    SlowZeroDynamics {
        /// The constant output at which the eigenvalue was found.
        at: f64,
        /// Real part of the eigenvalue.
        re: f64,
        /// Its imaginary part.
        im: f64,
        /// The padding the option allows (s).
        max_padding: f64,
        /// The padding its tail needs to decay to `tail_tol` (s).
        needed: f64,
    },
    /// The solution window does not contain the transition `[t0, tf]`.
    #[error("window = [{t_start}, {t_end}] must contain the transition [{t0}, {tf}]")]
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
    #[error("invalid solver option {name} = {}: {reason}", crate::display::Short(*value))]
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
    /// A name (of a method, an integrator) that is not known.
    #[error(transparent)]
    UnknownName(#[from] crate::names::UnknownName),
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
    /// The plant grows so fast at rest that a replay would need more restarts than
    /// [`MAX_REPLAY_SEGMENTS`](super::MAX_REPLAY_SEGMENTS) (each segment may amplify the
    /// integration error by at most 10).
    #[error("the plant grows at rate {growth:e} 1/s at rest: replaying the inverse over the window would need {segments:.3e} restarts (at most {max}); check it another way, or pass replay = false")]
    ReplayTooUnstable {
        /// The largest real part of the plant's linearisation at rest (1/s).
        growth: f64,
        /// The restarts a replay would need.
        segments: f64,
        /// The limit.
        max: usize,
    },
    /// A uniform grid would have more than [`MAX_GRID_POINTS`](super::MAX_GRID_POINTS) points.
    #[error("{name} = {dt:e} s over the window [{t_start}, {t_end}] s would need {points:.3e} grid points (at most 1e7): widen {name} or narrow the window")]
    GridTooLarge {
        /// The option that set the spacing (`"dt"`, `"check_dt"`).
        name: &'static str,
        /// The spacing.
        dt: f64,
        /// Window start.
        t_start: f64,
        /// Window end.
        t_end: f64,
        /// The points it would need.
        points: f64,
    },
    /// The spectral method's refinement reached [`MAX_PIECES`](super::MAX_PIECES) pieces
    /// without resolving the solution.
    #[error("the spectral method did not resolve the solution with {pieces} pieces: the highest Chebyshev coefficients reach {tail:e} near t = {at} (threshold {threshold:e}); use method = \"exact\"")]
    Unresolved {
        /// Pieces of the last mesh.
        pieces: usize,
        /// The largest of the pieces' highest Chebyshev coefficients.
        tail: f64,
        /// The middle of the worst piece.
        at: f64,
        /// What they had to be below.
        threshold: f64,
    },
    /// The spectral method's initial mesh would exceed [`MAX_PIECES`](super::MAX_PIECES)
    /// pieces.
    #[error("the spectral method would need {pieces:.3e} pieces over the window (at most {max}) for the fastest zero-dynamics eigenvalue |lambda| = {fastest:e} and the reference's breakpoints; use method = \"exact\"")]
    TooManyPieces {
        /// The pieces it would need.
        pieces: f64,
        /// The fastest eigenvalue's modulus.
        fastest: f64,
        /// The limit.
        max: usize,
    },
    /// `method = "modal"` for a plant whose zero dynamics are not linear.
    #[error("method = \"modal\" solves linear zero dynamics (a continuous linear plant) only; the {kind} plant's are not: use auto, exact, spectral or paper")]
    NotLinear {
        /// The plant's kind.
        kind: String,
    },
    /// Linear zero dynamics whose exponential convolution needs too many pieces.
    #[error("the exponential convolution would need {pieces:.3e} pieces over the window (at most {max}) for the fastest zero |s| = {fastest:e} over the transition of {span:e} s; use a shorter window or fewer breakpoints")]
    TooManyModalPieces {
        /// The pieces needed.
        pieces: f64,
        /// The limit.
        max: usize,
        /// The largest modulus of the zeros.
        fastest: f64,
        /// The transition's length.
        span: f64,
    },
    /// A time that is not a number.
    #[error("time t = {t} is not a number")]
    InvalidTime {
        /// Requested time.
        t: f64,
    },
    /// A plant with several outputs was given a number of references other than its outputs.
    #[error("{given} references for a plant with {outputs} outputs: give one reference per output, in the order of the outputs")]
    ReferenceCount {
        /// References given.
        given: usize,
        /// The plant's outputs.
        outputs: usize,
    },
    /// The zero dynamics of a plant with several outputs could not be split at a rest.
    #[error("zero dynamics at y = {at:?}: {error}")]
    VectorSplit {
        /// The constant outputs whose linearisation failed.
        at: Vec<f64>,
        /// The cause (in the message; not an error `source`).
        error: SplitError,
    },
    /// The collocation of a plant with several outputs did not resolve the solution.
    #[error("the collocation needs {pieces} pieces ({unknowns} unknowns, at most {max}) to resolve the solution: the window is too long for the zero dynamics' fastest rate, or the references or the zero dynamics vary too fast on it")]
    CollocationUnresolved {
        /// The pieces of the last mesh.
        pieces: usize,
        /// Its unknowns.
        unknowns: usize,
        /// The most unknowns allowed.
        max: usize,
    },
    /// More sample times than one evaluation takes.
    #[error("{samples} sample times exceed the limit of {max} per evaluation")]
    TooManySamples {
        /// The times asked for.
        samples: usize,
        /// The limit.
        max: usize,
    },
    /// The system's relative degree exceeds what jets hold.
    #[error("relative degree {order} exceeds the largest supported, {max}")]
    RelativeDegree {
        /// The relative degree.
        order: usize,
        /// [`crate::system::MAX_ORDER`].
        max: usize,
    },
}

fn describe_change(change: f64) -> String {
    if change.is_finite() {
        format!("last change {change:e}")
    } else {
        "before any change was measured".to_string()
    }
}
