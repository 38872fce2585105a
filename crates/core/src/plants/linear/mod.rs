//! Linear SISO plants, continuous and discrete: `x' = A x + B u` (or `x[k+1] = A x[k] + B u[k]`),
//! `y = C x + D u`, from matrices or from a transfer function, of any relative degree.
//!
//! * [`StateSpace`]: the checked matrices, Markov parameters, relative degree, poles;
//!   [`StateSpace::from_tf`] realises `num / den`; [`delay`] puts a delay in series (Padé
//!   in continuous time, exact in discrete time).
//! * [`LinearNormalForm`]: the normal form `u = (y^(r) - C A^r x) / g`,
//!   `eta' = Q eta + R xi (+ b y)`, shared by both time axes; the eigenvalues of `Q` are the
//!   zeros.
//! * [`LinearPlant`]: continuous time, a [`NormalForm`](crate::system::NormalForm): the generic
//!   inversion gives its exact stable inverse, the window is the transition itself (1 % margins; the tails
//!   along the linear manifolds are exact), and the closed loops of
//!   [`simulate`](crate::simulate) apply.
//! * [`DiscretePlant`]: discrete time, inverted by recursion ([`DiscretePlant::invert`]): the
//!   stable zero modes forward from the initial rest, the unstable ones backward from the final
//!   rest, so that `y[k] = y_d(k dt)` for every `k`; with the practitioners' baselines
//!   ([`Baseline`]: ZPETC, ZMETC, NPZ-ignore, the causal inverse) and the plant's response to
//!   any input sequence; [`LinearPlant::discretize`] samples a continuous plant (zero-order
//!   hold, [`Hold`]).

mod continuous;
pub mod delay;
mod discrete;
mod discretize;
pub(crate) mod exact;
pub mod mimo;
pub(crate) mod modal;
mod normal_form;
pub mod poly;
mod ptc;
mod state_space;

pub use continuous::{rest_state, LinearPlant};
pub use discrete::{
    Baseline, BaselineResult, DiscreteInverse, DiscreteOptions, DiscretePlant, DiscretePoint,
    DiscreteSamples, Response,
};
pub use discretize::Hold;
pub use normal_form::LinearNormalForm;
pub use ptc::{Ptc, PTC_MAX_CONDITION};
pub use state_space::{StateSpace, MARKOV_TOL, MAX_STATES};

use crate::linalg::split::Eigenvalue;
use crate::linalg::SplitError;

/// The number of `poles` at rest: at `z = 1` within `1e-6` (`discrete`), or at `s = 0` within
/// `1e-6` of the fastest pole's magnitude (a double root comes out at about `1e-8` of it, the
/// accuracy of a multiple eigenvalue). Integrators and rigid-body modes: the static gain is
/// infinite.
pub fn count_rest_poles(poles: &[Eigenvalue], discrete: bool) -> usize {
    if discrete {
        poles
            .iter()
            .filter(|p| (p.re - 1.0).hypot(p.im) <= 1e-6)
            .count()
    } else {
        let fastest = poles.iter().map(|p| p.re.hypot(p.im)).fold(0.0, f64::max);
        poles
            .iter()
            .filter(|p| p.re.hypot(p.im) <= 1e-6 * fastest)
            .count()
    }
}

/// The message of [`LinearError::NonFinite`]: `num[1] = NaN` for a coefficient, the matrix
/// entry otherwise.
fn non_finite(name: &str, row: usize, col: usize, value: f64) -> String {
    match name {
        "num" | "den" => format!("{name}[{col}] = {value} is not finite"),
        "D" => format!("D = {value} is not finite"),
        _ => format!("{name} has a non-finite entry ({row}, {col}) = {value}"),
    }
}

/// `re` or `re +- im j`, to ten decimals (a zero in a message).
fn complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        format!("{re:.10}")
    } else {
        format!(
            "{re:.10} {} {:.10}j",
            if im < 0.0 { '-' } else { '+' },
            im.abs()
        )
    }
}

/// Errors of building or using a linear plant: each names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// A non-finite matrix or coefficient entry.
    #[error("{}", non_finite(name, *row, *col, *value))]
    NonFinite {
        /// `A`, `B`, `C`, `D`, `num` or `den`.
        name: &'static str,
        /// Row.
        row: usize,
        /// Column (the coefficient's index for `num`/`den`).
        col: usize,
        /// The value.
        value: f64,
    },
    /// A matrix of the wrong size.
    #[error("{name} is {rows} x {cols}, expected {expected}")]
    Dimension {
        /// `A`, `B` or `C`.
        name: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// What it should be.
        expected: String,
    },
    /// No states (`A` empty, or a transfer function that is a static gain).
    #[error("the plant has no states (a static gain u = y / D has nothing to invert)")]
    NoStates,
    /// More states than [`MAX_STATES`].
    #[error("the plant has {n} states; at most {max} are supported")]
    TooLarge {
        /// The states given.
        n: usize,
        /// The limit.
        max: usize,
    },
    /// `den` is zero.
    #[error("den is the zero polynomial ({len} zero coefficients)")]
    ZeroDenominator {
        /// Coefficients given.
        len: usize,
    },
    /// The input never reaches the output.
    #[error("the transfer function is zero: D = 0 and every Markov parameter C A^(k-1) B vanishes, so the input never reaches the output")]
    ZeroTransferFunction,
    /// `deg num > deg den`.
    #[error("improper transfer function: num has degree {num} > den degree {den}")]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// An invalid sample time.
    #[error("dt = {} must be finite and positive", crate::display::Short(*value))]
    InvalidDt {
        /// The value.
        value: f64,
    },
    /// Sampling overflowed: `e^(A dt)` is beyond the floating-point range.
    #[error("dt = {}: the sampled plant e^(A dt) overflows (an unstable pole times dt is beyond the floating-point range); use a smaller dt", crate::display::Short(*dt))]
    DiscretizationOverflow {
        /// The sample time.
        dt: f64,
    },
    /// A delay that cannot be used.
    #[error("delay = {}: {reason}", crate::display::Short(*value))]
    InvalidDelay {
        /// The delay (s).
        value: f64,
        /// What is wrong.
        reason: String,
    },
    /// The first nonzero Markov parameter is so small that the inverse overflows.
    #[error("the first nonzero Markov parameter C A^(r-1) B = {gain:e} is at the edge of the floating-point range: the inverse's gain 1/{gain:e} (or its normal form) overflows; rescale the input or the output")]
    GainOutOfRange {
        /// The parameter.
        gain: f64,
    },
    /// A Padé order without a delay to approximate.
    #[error("pade_order = {order} needs a delay (the order of its Padé approximation)")]
    PadeOrderWithoutDelay {
        /// The order given.
        order: usize,
    },
    /// The normal-form coordinates cannot be used.
    #[error("the normal-form coordinates are singular (condition number {condition:e} with the model balanced and the rows equilibrated): the first nonzero Markov parameter C A^(r-1) B is at round-off against its factors, as with a near pole-zero cancellation; remove it with a minimal realisation (python-control's minreal) or check the model")]
    SingularCoordinates {
        /// Their 2-norm condition number.
        condition: f64,
    },
    /// A zero at rest (`s = 0` or `z = 1`): no equilibrium at a constant output.
    #[error("a zero at {}: the output cannot rest at a nonzero constant", if *discrete { "z = 1" } else { "s = 0" })]
    ZeroAtRest {
        /// Discrete time.
        discrete: bool,
    },
    /// A pole at rest (`s = 0` or `z = 1`): no static gain.
    #[error("a pole at {}: the static gain is infinite", if *discrete { "z = 1" } else { "s = 0" })]
    PoleAtRest {
        /// Discrete time.
        discrete: bool,
    },
    /// The eigenvalues could not be computed.
    #[error("eigenvalues: {0}")]
    Eigen(SplitError),
    /// The zero dynamics cannot be split (a zero on or near the unit circle / imaginary axis).
    #[error("the zeros cannot be split: {0}")]
    Split(SplitError),
    /// A discrete inversion option is invalid.
    #[error("{name} = {} is invalid: {reason}", crate::display::Short(*value))]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// The reference is unusable (not finite at a sample, say).
    #[error("reference: {0}")]
    Reference(String),
    /// A zero so close to the unit circle that its tail needs more samples than the cap: the
    /// inverse is refused rather than cut (a cut tail misses when fed through the plant).
    #[error("the zero at z = {} (|z| - 1 = {:.3e}) needs {samples:.3e} samples {} for its tail to decay to tail_tol = {tail_tol:e}; at most max_tail_samples = {max} are computed: raise the cap (max_tail_samples in Python and Rust; in TOML [solver] max_padding, in seconds, at most 5e6 samples) or tail_tol",
        complex(*re, *im), re.hypot(*im) - 1.0,
        if *before { "of pre-actuation before the move" } else { "of settling after the move" })]
    TailTooLong {
        /// The zero's real part.
        re: f64,
        /// Its imaginary part.
        im: f64,
        /// The samples its tail needs.
        samples: f64,
        /// `max_tail_samples`.
        max: u64,
        /// `tail_tol`.
        tail_tol: f64,
        /// Before the move (an unstable zero), or after it (a stable one).
        before: bool,
    },
    /// A plant with more inputs than outputs, or fewer: stable inversion needs a square one.
    #[error("the plant has {inputs} inputs (columns of B) and {outputs} outputs (rows of C): stable inversion needs as many inputs as outputs (a square plant)")]
    NotSquare {
        /// The number of inputs.
        inputs: usize,
        /// The number of outputs.
        outputs: usize,
    },
    /// An output that no input reaches.
    #[error("output {output} is reached by no input: its row of D and every Markov parameter c_{output} A^(k-1) B vanish")]
    OutputNotReached {
        /// The output's index.
        output: usize,
    },
    /// A decoupling matrix that cannot be inverted: the plant has no vector relative degree.
    #[error("the decoupling matrix (the coefficients of u in (y_1^(r_1), .., y_m^(r_m)), relative degrees {degrees:?}) is singular (condition number {condition:.3e} with its rows and columns equilibrated): the plant has no vector relative degree (the inputs reach the outputs' derivatives only in combination; a dynamic extension or other outputs are needed)")]
    SingularDecoupling {
        /// Its condition number.
        condition: f64,
        /// The relative degrees.
        degrees: Vec<usize>,
    },
    /// A number of references other than the number of outputs.
    #[error("{given} references for {expected} outputs: give one reference per output, in the order of the outputs")]
    ReferenceCount {
        /// References given.
        given: usize,
        /// Outputs.
        expected: usize,
    },
    /// Invalid inversion options (or sample grid).
    #[error("{0}")]
    Options(Box<crate::inversion::InversionError>),
    /// Multirate perfect tracking control ([`Ptc`]) needs the continuous model: this
    /// discrete plant was given as such (`dt`), not sampled from one (`discretize`).
    #[error("multirate perfect tracking control (ptc) needs the continuous plant the samples come from: this plant is discrete only (dt = {dt}); give the continuous model with discretize = {dt} (Python: LinearSystem.discretize) for a ptc baseline")]
    NotSampled {
        /// The sample time.
        dt: f64,
    },
    /// The multirate input matrix `B_bar = [A_s^(n-1) b_s, .., A_s b_s, b_s]` of [`Ptc`] is
    /// singular or too ill-conditioned to invert: `(A, b)` is not controllable (at the hold
    /// period `T_u`).
    #[error("multirate perfect tracking control (ptc) cannot serve this plant: B_bar = [A_s^(n-1) b_s, .., b_s] at T_u = {t_u} has condition number {} (more than {limit:.0e}): the pair (A, b) is not controllable (or nearly so) and no input of {n} samples places the state", crate::display::Short(*condition))]
    Uncontrollable {
        /// The condition number of `B_bar` (infinite when singular).
        condition: f64,
        /// The largest accepted.
        limit: f64,
        /// The hold period `T_u`.
        t_u: f64,
        /// The plant's order (samples per frame).
        n: usize,
    },
    /// The continuous stable inverse that gives [`Ptc`] its desired state failed.
    #[error("the continuous stable inverse (ptc's desired state x_d) failed: {0}")]
    PtcInverse(Box<crate::inversion::InversionError>),
    /// Too many samples.
    #[error("{samples} samples requested; at most {max}")]
    TooManySamples {
        /// Requested.
        samples: u64,
        /// The limit.
        max: u64,
    },
}
