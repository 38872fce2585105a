//! The sweep layer's one error type.

use crate::config::ConfigError;
use crate::plants::linear::LinearError;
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
    /// The configuration cannot be swept (a discrete linear plant).
    #[error("cannot sweep this configuration: {reason}")]
    Unsupported {
        /// Why.
        reason: String,
    },
    /// A parameter the plant does not have (whatever its values).
    #[error("'{name}' is not a parameter of the {system} plant (its parameters: {known})")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The plant's kind.
        system: String,
        /// The names it has, comma separated.
        known: String,
    },
    /// The configuration itself is invalid.
    #[error(transparent)]
    Config(Box<ConfigError>),
    /// A variant's parameters do not make a valid plant (a negative mass): the error of
    /// [`Sweep::check`](super::Sweep::check), and a failed row's message in a run.
    #[error("variant {index} ({parameters}): {source}")]
    Variant {
        /// The variant's index.
        index: usize,
        /// Its parameters, `name = value, ..`.
        parameters: String,
        /// Why the plant is invalid.
        source: Box<ConfigError>,
    },
    /// A linear variant that is not of the nominal plant's order (a transfer function whose
    /// leading denominator coefficient vanishes): a failed row, and the error of
    /// [`Sweep::check`](super::Sweep::check).
    #[error("variant {index} ({parameters}): {reason}")]
    Order {
        /// The variant's index.
        index: usize,
        /// Its parameters, `name = value, ..`.
        parameters: String,
        /// The coefficient and the orders.
        reason: String,
    },
    /// The nominal inverse could not be computed.
    #[error("nominal model: {0}")]
    Nominal(Box<SimulationError>),
    /// What every variant shares is invalid (a simulation option, gains or LQR weights of the
    /// wrong length for the plant, an LQR design that fails on the nominal model): every
    /// variant would fail alike, so the sweep stops before any run.
    #[error("every variant would fail (nothing was run): {0}")]
    Setup(Box<SimulationError>),
    /// A variant's closed-loop run failed (not a divergence: that is a row's `diverged`). A
    /// sweep does not stop for it: the text is the failed row's message.
    #[error("variant {index} ({parameters}): {source}")]
    Run {
        /// The variant's index.
        index: usize,
        /// Its parameters, `name = value, ..`.
        parameters: String,
        /// The run's error.
        source: Box<SimulationError>,
    },
    /// A discrete plant's inverse or run failed: the nominal inverse (`index` none: the sweep
    /// stops before any run) or a variant's run (a failed row's message).
    #[error("{}: {source}", match index { Some(i) => format!("variant {i} ({parameters})"), None => "nominal model".to_string() })]
    Discrete {
        /// The variant's index (`None`: the nominal model).
        index: Option<usize>,
        /// Its parameters, `name = value, ..` (empty for the nominal model).
        parameters: String,
        /// The discrete plant's error.
        source: Box<LinearError>,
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

impl crate::diagnostic::Diagnose for SweepError {
    /// Bad specifications are [`Category::Option`](crate::diagnostic::Category::Option) with
    /// the parameter as `name` (and the value as `value` when there is one); a variant's
    /// invalid plant, the nominal inverse's and a run's errors keep their own diagnosis as the
    /// cause, with the variant's `index`.
    fn diagnose(&self) -> crate::diagnostic::Diagnosis {
        use crate::diagnostic::{Category, Diagnosis, Field};
        let option = Diagnosis::new(Category::Option, self);
        match self {
            SweepError::Config(c) => c.diagnose(),
            SweepError::Nominal(s) | SweepError::Setup(s) => {
                let inner = s.diagnose();
                let mut d = Diagnosis::new(inner.category, self);
                d.cause = Some(Box::new(inner));
                d
            }
            SweepError::Variant { index, source, .. } => {
                let inner = source.diagnose();
                let mut d =
                    Diagnosis::new(Category::Parameter, self).with("index", Field::Int(*index));
                d.cause = Some(Box::new(inner));
                d
            }
            SweepError::Order { index, .. } => {
                Diagnosis::new(Category::Parameter, self).with("index", Field::Int(*index))
            }
            SweepError::Discrete { index, source, .. } => {
                let inner = source.diagnose();
                let mut d = Diagnosis::new(inner.category, self);
                if let Some(i) = index {
                    d = d.with("index", Field::Int(*i));
                }
                d.cause = Some(Box::new(inner));
                d
            }
            SweepError::Run { index, source, .. } => {
                let inner = source.diagnose();
                let mut d = Diagnosis::new(inner.category, self).with("index", Field::Int(*index));
                d.cause = Some(Box::new(inner));
                d
            }
            SweepError::NonFinite { name, value } => option.named(name, Field::Float(*value)),
            SweepError::Duplicate { name }
            | SweepError::EmptyValues { name }
            | SweepError::InvalidDistribution { name, .. }
            | SweepError::Mixed { name, .. } => option.with("name", Field::Str(name.clone())),
            SweepError::UnknownParameter { name, .. } => {
                Diagnosis::new(Category::Parameter, self).with("name", Field::Str(name.clone()))
            }
            SweepError::Parse { spec, .. } => option.with("value", Field::Str(spec.clone())),
            SweepError::NoSamples { samples } => option.named("samples", Field::Int(*samples)),
            SweepError::TooMany { .. }
            | SweepError::NoParameters
            | SweepError::RowLength { .. }
            | SweepError::Unsupported { .. }
            | SweepError::Cancelled { .. } => option,
        }
    }
}
