//! Online inversion with a finite preview: a streaming, allocation-free inverse of a discrete
//! linear SISO plant for controllers that know the reference only a few samples ahead
//! (Zou & Devasia, *Preview-based stable-inversion for output tracking of linear systems*,
//! ASME JDSMC 1999).
//!
//! The exact stable inverse of a [`DiscretePlant`](crate::plants::linear::DiscretePlant) needs
//! the whole future of `y_d`: its unstable zero modes are a sum over every later sample,
//! `z_u[k] = -sum_{j >= 0} L_u^{-(j+1)} F_u w[k + j]` with `w[k] = (y[k], .., y[k + d])`.
//! With a preview of `N` samples the reference is known up to `y[k + N]` when `u[k]` is due;
//! holding it at that value beyond gives a truncated sum whose error decays like
//! `|z_u|^{-N}` (`|z_u|` the smallest modulus of the unstable zeros).
//!
//! * [`PreviewInverse`]: `push(y) -> Option<u>` (the input for the sample `N` steps earlier),
//!   `run(&y) -> u`, `reset()`. The anti-causal part is a fixed kernel of `N + 1` weights on
//!   the preview buffer, computed once by the contracting (backward) recursion `L_u^{-1}`; the
//!   stable part is the forward recursion from rest. After construction it never allocates,
//!   its memory is `O(N + n^2)` and its cost per sample is fixed (`N + 1 + n_s (n_s + d + 2)`
//!   multiply-adds).
//! * [`MimoPreviewInverse`]: the same for a square MIMO discrete plant
//!   ([`MimoPlant`](crate::plants::linear::mimo::MimoPlant), one delay `r_i` per output):
//!   `push(&y) -> Option<&u>` with `m` values each, `run` on a row-major `K x m` reference;
//!   `m x m` kernel blocks, memory `O(n N + m^2 N)`, never allocating after construction.
//!   [`mimo_preview_for_tolerance`]: its preview for a tolerance.
//! * [`preview_for_tolerance`]: the preview whose truncation factor `|z_u|^{-(N - d)}` is
//!   below a tolerance.
//! * [`continuous_preview`]: offline, for a continuous linear plant, the input `u_T(t)` from
//!   `y_d` on `(-inf, t + T]` only (held beyond) beside the exact stable inverse's, so that the
//!   cost of a preview of `T` seconds can be seen (it decays like `e^{-sigma T}`).
//! * [`receding_horizon`]: offline, for any plant in normal form (nonlinear included), the
//!   exact inverse of `y_d` known up to `t + T`, block by block, its unstable part closed at
//!   the horizon, the stable part carried from block to block, beside the exact stable
//!   inverse's.

mod continuous;
mod horizon;
mod mimo;
mod receding;
mod stream;

pub use continuous::{continuous_preview, ContinuousPreview, MAX_STEPS, MAX_TIMES};
pub use horizon::{mimo_preview_for_tolerance, preview_for_tolerance};
pub use mimo::MimoPreviewInverse;
pub use receding::{receding_horizon, receding_horizon_with, Past, RecedingHorizon, MAX_BLOCKS};
pub use stream::{PreviewInverse, MAX_PREVIEW};

use crate::inversion::InversionError;
use crate::plants::linear::LinearError;
use crate::reference::ReferenceError;

/// Errors of the preview inverse: each names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PreviewError {
    /// The plant's zeros cannot be split or its rest states computed.
    #[error("plant: {0}")]
    Plant(#[from] LinearError),
    /// A preview shorter than the delay: `u[k]` needs `y[k + d]`.
    #[error("preview = {preview} samples is shorter than the plant's delay d = {delay}: u[k] needs y[k + d]")]
    TooShort {
        /// The preview given.
        preview: usize,
        /// The delay `d`.
        delay: usize,
    },
    /// A preview longer than [`MAX_PREVIEW`].
    #[error("preview = {preview} samples; at most {max} are supported")]
    TooLong {
        /// The preview given (or needed).
        preview: u64,
        /// The limit.
        max: usize,
    },
    /// A non-finite reference sample.
    #[error("reference sample {index} = {value} is not finite")]
    NonFinite {
        /// Its index in the stream (0 for the first pushed since the last reset).
        index: u64,
        /// The value.
        value: f64,
    },
    /// A continuous plant given to the streaming inverse, which needs a discrete one.
    #[error("the streaming preview inverse needs a discrete plant; this one ({states} states, {outputs} outputs) is continuous: discretise it first")]
    ContinuousPlant {
        /// Its states.
        states: usize,
        /// Its outputs (and inputs).
        outputs: usize,
    },
    /// A reference sample with another number of values than the plant's outputs.
    #[error("reference sample {index} has {len} values; the plant has {expected} outputs")]
    SampleLength {
        /// Its index in the stream (0 for the first pushed since the last reset).
        index: u64,
        /// The values given.
        len: usize,
        /// The outputs.
        expected: usize,
    },
    /// A non-finite value in a sample of a plant with several outputs.
    #[error("reference sample {index}, output {output} = {value} is not finite")]
    NonFiniteOutput {
        /// The sample's index in the stream (0 for the first pushed since the last reset).
        index: u64,
        /// The output.
        output: usize,
        /// The value.
        value: f64,
    },
    /// A row-major reference whose length is not a multiple of the number of outputs.
    #[error("a reference of {len} values is not a whole number of samples of {outputs} outputs")]
    RunLength {
        /// The values given.
        len: usize,
        /// The outputs.
        outputs: usize,
    },
    /// A tolerance outside `(0, 1)`.
    #[error("tolerance = {value} must be in (0, 1)")]
    InvalidTolerance {
        /// The value.
        value: f64,
    },
    /// A receding-horizon block that is not in `(0, preview]`.
    #[error("block = {block} s must be positive and at most the preview {preview} s (each block's inputs lie before its horizon)")]
    InvalidBlock {
        /// The block length.
        block: f64,
        /// The preview.
        preview: f64,
    },
    /// The exact solver failed on the whole reference or on a block of the receding horizon.
    #[error("inversion: {0}")]
    Inversion(#[from] InversionError),
    /// A reference that does not suit the plant (not smooth enough for its relative degree).
    #[error("reference: {0}")]
    Reference(#[from] ReferenceError),
    /// A preview time that is negative or not finite.
    #[error("preview = {value} s must be finite and non-negative")]
    InvalidDuration {
        /// The value.
        value: f64,
    },
    /// A sample time that is not finite.
    #[error("time {index} = {value} is not finite")]
    InvalidTime {
        /// Its index.
        index: u64,
        /// The value.
        value: f64,
    },
    /// More sample times than [`MAX_TIMES`].
    #[error("{count} sample times; at most {max} are supported")]
    TooManyTimes {
        /// The number given.
        count: u64,
        /// The limit.
        max: usize,
    },
    /// A transition that needs more integration steps than [`MAX_STEPS`] (zeros far from the
    /// origin over a long transition).
    #[error("the transition needs {steps} integration steps; at most {max} are supported")]
    TooStiff {
        /// The steps needed.
        steps: u64,
        /// The limit.
        max: usize,
    },
}

impl crate::diagnostic::Diagnose for PreviewError {
    fn diagnose(&self) -> crate::diagnostic::Diagnosis {
        use crate::diagnostic::{Category, Diagnosis, Field};
        let d = |c| Diagnosis::new(c, self);
        match self {
            PreviewError::Plant(e) => e.diagnose(),
            PreviewError::TooShort { preview, .. } => {
                d(Category::Parameter).named("preview", Field::Int(*preview))
            }
            PreviewError::TooLong { preview, .. } => d(Category::Parameter).named(
                "preview",
                Field::Int(usize::try_from(*preview).unwrap_or(usize::MAX)),
            ),
            PreviewError::NonFinite { index, value } => d(Category::Trajectory)
                .with(
                    "index",
                    Field::Int(usize::try_from(*index).unwrap_or(usize::MAX)),
                )
                .with("value", Field::Float(*value)),
            PreviewError::ContinuousPlant { .. } => {
                d(Category::Parameter).with("name", Field::Str("system".to_string()))
            }
            PreviewError::SampleLength { index, len, .. } => d(Category::Trajectory)
                .with(
                    "index",
                    Field::Int(usize::try_from(*index).unwrap_or(usize::MAX)),
                )
                .named("y", Field::Int(*len)),
            PreviewError::NonFiniteOutput {
                index,
                output,
                value,
            } => d(Category::Trajectory)
                .with(
                    "index",
                    Field::Int(usize::try_from(*index).unwrap_or(usize::MAX)),
                )
                .with("output", Field::Int(*output))
                .with("value", Field::Float(*value)),
            PreviewError::RunLength { len, .. } => {
                d(Category::Trajectory).named("y", Field::Int(*len))
            }
            PreviewError::InvalidTolerance { value } => {
                d(Category::Parameter).named("tol", Field::Float(*value))
            }
            PreviewError::Reference(e) => e.diagnose(),
            PreviewError::Inversion(e) => e.diagnose(),
            PreviewError::InvalidBlock { block, .. } => {
                d(Category::Parameter).named("block", Field::Float(*block))
            }
            PreviewError::InvalidDuration { value } => {
                d(Category::Parameter).named("preview", Field::Float(*value))
            }
            PreviewError::InvalidTime { index, value } => d(Category::Trajectory)
                .with(
                    "index",
                    Field::Int(usize::try_from(*index).unwrap_or(usize::MAX)),
                )
                .with("value", Field::Float(*value)),
            PreviewError::TooManyTimes { count, .. } => d(Category::Parameter).named(
                "t",
                Field::Int(usize::try_from(*count).unwrap_or(usize::MAX)),
            ),
            PreviewError::TooStiff { steps, .. } => d(Category::Numerical).with(
                "steps",
                Field::Int(usize::try_from(*steps).unwrap_or(usize::MAX)),
            ),
        }
    }
}
