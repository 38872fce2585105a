//! Error type of the integrators and of dense-output evaluation.

/// Everything that can go wrong when integrating or when evaluating a dense solution.
///
/// Every variant carries the offending values so that the message is self-contained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The span `t0 -> t1` is unusable: an end is non-finite or `t0 == t1`.
    ///
    /// Also returned by [`DenseSolution::extend`](super::DenseSolution::extend) when the
    /// continuation does not start where the solution ends (`t0` = current end,
    /// `t1` = start of the continuation) or runs in the other direction.
    #[error("invalid integration span: t0 = {t0}, t1 = {t1} (both must be finite and distinct, pieces contiguous and in one direction)")]
    InvalidSpan {
        /// Start of the span.
        t0: f64,
        /// End of the span.
        t1: f64,
    },

    /// An option of [`Options`](super::Options) is out of its domain (`rtol`/`atol` <= 0 or
    /// non-finite, `fixed_step`/`h_init`/`h_max` <= 0 or non-finite, `h_min` < 0 or
    /// non-finite, `max_steps == 0`, `h_max < h_min`).
    #[error("invalid option {name} = {value:e}")]
    InvalidTolerance {
        /// Name of the field of [`Options`](super::Options).
        name: &'static str,
        /// Its value (integer options converted to `f64`).
        value: f64,
    },

    /// A component of the initial state is NaN or infinite.
    #[error("initial state component {index} is not finite: {value}")]
    InvalidInitialState {
        /// Index of the first non-finite component.
        index: usize,
        /// Its value.
        value: f64,
    },

    /// The step size needed by the error controller fell below `h_min`, or became too
    /// small to advance `t` in floating point (`0.1 |h| <= |t| * f64::EPSILON`).
    #[error("step size {h:e} underflowed at t = {t}")]
    StepSizeTooSmall {
        /// Time reached.
        t: f64,
        /// Offending (signed) step size.
        h: f64,
    },

    /// `max_steps` step attempts (accepted plus rejected) were used up before `t1`.
    #[error("more than max_steps = {max_steps} step attempts needed, stopped at t = {t}")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The limit that was hit.
        max_steps: usize,
    },

    /// The right-hand side returned a NaN/infinite component, or the new state became
    /// non-finite.
    #[error("non-finite value {value} in component {index} at t = {t}")]
    NonFinite {
        /// Time at which the right-hand side was evaluated (or of the new state).
        t: f64,
        /// Index of the first non-finite component.
        index: usize,
        /// Its value.
        value: f64,
    },

    /// The iteration matrix `I/(hγ) - J` of the Rosenbrock method
    /// ([`rodas4`](super::rodas4)) was exactly singular at the step from `t` with step
    /// `h`, repeatedly (after halving the step 4 times; at once with fixed steps).
    #[error("singular iteration matrix I/(h gamma) - J at t = {t} with step h = {h:e}")]
    SingularMatrix {
        /// Time of the step.
        t: f64,
        /// Its (signed) step size at the last attempt.
        h: f64,
    },

    /// A dense solution was evaluated outside its span.
    #[error("dense output evaluated at t = {t}, outside the span [{t_start}, {t_end}]")]
    OutOfRange {
        /// Requested time.
        t: f64,
        /// Start of the span (in integration order).
        t_start: f64,
        /// End of the span (in integration order).
        t_end: f64,
    },
}

/// Index and value of the first non-finite component of `v`, if any.
///
/// The common all-finite case is a branch-free (vectorisable) scan.
#[inline(always)]
pub(crate) fn first_non_finite(v: &[f64]) -> Option<(usize, f64)> {
    let any_bad = v.iter().fold(false, |bad, x| bad | !x.is_finite());
    if any_bad {
        v.iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite())
            .map(|(i, &x)| (i, x))
    } else {
        None
    }
}
