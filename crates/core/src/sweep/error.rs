//! The sweep layer's one error type.

use crate::config::ConfigError;
use crate::simulate::SimulationError;

/// Errors of a sweep: every bad input names the value, and is found before any run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A `--param` / parameter specification that does not parse.
    #[error("invalid parameter specification '{spec}': {reason}")]
    Parse {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No parameter is varied.
    #[error("a sweep needs at least one parameter to vary")]
    NoParameters,
    /// The same parameter twice.
    #[error("parameter '{name}' is given twice")]
    Duplicate {
        /// The parameter.
        name: String,
    },
    /// An empty list of values.
    #[error("parameter '{name}' has an empty list of values")]
    EmptyValues {
        /// The parameter.
        name: String,
    },
    /// A value that is not finite.
    #[error("parameter '{name}' has the value {value}, which is not finite")]
    NonFinite {
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
    },
    /// A distribution with invalid arguments.
    #[error("parameter '{name}': invalid distribution {distribution}: {reason}")]
    InvalidDistribution {
        /// The parameter.
        name: String,
        /// The distribution as written (`normal(0.1, -1)`).
        distribution: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A Monte Carlo run of zero samples.
    #[error("samples = {samples}: a Monte Carlo run needs at least one sample")]
    NoSamples {
        /// The count given.
        samples: usize,
    },
    /// Samples given for a grid, or value lists mixed with distributions.
    #[error("parameter '{name}': {reason}")]
    Mixed {
        /// The parameter.
        name: String,
        /// What is mixed.
        reason: &'static str,
    },
    /// More variants than [`MAX_VARIANTS`](super::MAX_VARIANTS).
    #[error("{count} variants requested; at most {max} per sweep (split the study)")]
    TooMany {
        /// The count asked for (saturated at `u128::MAX` for an overflowing grid).
        count: u128,
        /// The limit.
        max: usize,
    },
    /// A variant row of the wrong length.
    #[error("variant {index} has {got} values for {expected} parameters")]
    RowLength {
        /// The variant's index.
        index: usize,
        /// Values given.
        got: usize,
        /// Parameters.
        expected: usize,
    },
    /// The configuration cannot be swept (a linear or discrete plant: no parameter overrides).
    #[error("cannot sweep this configuration: {reason}")]
    Unsupported {
        /// Why.
        reason: String,
    },
    /// The configuration itself is invalid.
    #[error(transparent)]
    Config(Box<ConfigError>),
    /// A variant's parameters do not make a valid plant (an unknown name, a negative mass).
    #[error("variant {index} ({parameters}): {source}")]
    Variant {
        /// The variant's index.
        index: usize,
        /// Its parameters, `name = value, ..`.
        parameters: String,
        /// Why the plant is invalid.
        source: Box<ConfigError>,
    },
    /// The nominal inverse could not be computed.
    #[error("nominal model: {0}")]
    Nominal(Box<SimulationError>),
    /// A variant's closed-loop run failed (not a divergence: that is a row's `diverged`).
    #[error("variant {index} ({parameters}): {source}")]
    Run {
        /// The variant's index.
        index: usize,
        /// Its parameters, `name = value, ..`.
        parameters: String,
        /// The run's error.
        source: Box<SimulationError>,
    },
    /// Stopped by the observer (or an interrupt) after `done` of `total` variants.
    #[error("sweep cancelled after {done} of {total} variants")]
    Cancelled {
        /// Variants finished.
        done: usize,
        /// Variants in the sweep.
        total: usize,
    },
}

impl From<ConfigError> for SweepError {
    fn from(e: ConfigError) -> Self {
        SweepError::Config(Box::new(e))
    }
}
