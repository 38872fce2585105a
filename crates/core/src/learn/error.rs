//! The learning layer's one error type.

use crate::config::ConfigError;
use crate::inversion::InversionError;
use crate::plants::linear::LinearError;
use crate::reference::ReferenceError;
use crate::simulate::SimulationError;
use crate::system::SystemError;

/// Errors of inversion-based learning: every bad option names its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// An invalid learning option.
    #[error("invalid learning option {name} = {}: {reason}", crate::display::Short(*value))]
    InvalidOption {
        /// The option (`trials`, `tol`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The constraint.
        reason: &'static str,
    },
    /// An option given by name that is none of its choices.
    #[error("invalid learning option {name} = '{value}': expected one of {choices}")]
    InvalidChoice {
        /// The option (`linearisation`).
        name: &'static str,
        /// The text given.
        value: String,
        /// The choices, comma separated.
        choices: &'static str,
    },
    /// The configuration cannot learn (a controller without a stable inverse to learn on).
    #[error("cannot learn with this configuration: {reason}")]
    Unsupported {
        /// Why.
        reason: String,
    },
    /// The configuration itself is invalid.
    #[error(transparent)]
    Config(Box<ConfigError>),
    /// The nominal inverse (trial 0's feedforward) could not be computed.
    #[error("nominal model: {0}")]
    Nominal(Box<SimulationError>),
    /// The first trial (the nominal inverse and the feedback) diverged: nothing to learn from.
    #[error("trial 0 (the nominal inverse) diverged beyond the divergence bound {bound}: there is nothing to learn from")]
    NominalDiverged {
        /// The divergence bound of the run.
        bound: f64,
    },
    /// The model's linearisation at rest (the learning filter) cannot be evaluated.
    #[error("the model's linearisation at rest y = {at}: {source}")]
    Linearisation {
        /// The rest output.
        at: f64,
        /// Why.
        source: Box<SystemError>,
    },
    /// The linearisation at rest is not a plant the learning filter can invert.
    #[error("the model's linearisation at rest y = {at} cannot be inverted: {source}")]
    Filter {
        /// The rest output.
        at: f64,
        /// Why (no relative degree, say).
        source: Box<LinearError>,
    },
    /// A trial's closed-loop run failed (not a divergence: that ends the learning with
    /// [`StopReason::Diverged`](super::StopReason::Diverged)).
    #[error("trial {trial}: {source}")]
    Trial {
        /// The trial (0: the nominal inverse).
        trial: usize,
        /// The run's error.
        source: Box<SimulationError>,
    },
    /// The correction after a trial could not be computed (its error as a reference, or the
    /// inverse of the linearisation along it).
    #[error("update after trial {trial}: {reason}")]
    Update {
        /// The trial whose error was being learned.
        trial: usize,
        /// The reference or inversion error.
        reason: String,
    },
    /// Stopped by the observer (an interrupt) during a trial.
    #[error("learning cancelled during trial {trial}")]
    Cancelled {
        /// The trial.
        trial: usize,
    },
}

impl From<ConfigError> for LearnError {
    fn from(e: ConfigError) -> Self {
        LearnError::Config(Box::new(e))
    }
}

impl LearnError {
    pub(crate) fn update_reference(trial: usize, e: &ReferenceError) -> Self {
        LearnError::Update {
            trial,
            reason: e.to_string(),
        }
    }

    pub(crate) fn update_inversion(trial: usize, e: &InversionError) -> Self {
        LearnError::Update {
            trial,
            reason: e.to_string(),
        }
    }
}

impl crate::diagnostic::Diagnose for LearnError {
    /// Bad options are [`Category::Option`](crate::diagnostic::Category::Option) naming the
    /// option and its value; the nominal inverse's and a trial's errors keep their own
    /// diagnosis as the cause, with the `trial`.
    fn diagnose(&self) -> crate::diagnostic::Diagnosis {
        use crate::diagnostic::{Category, Diagnosis, Field};
        match self {
            LearnError::Config(c) => c.diagnose(),
            LearnError::InvalidOption { name, value, .. } => {
                Diagnosis::new(Category::Option, self).named(name, Field::Float(*value))
            }
            LearnError::InvalidChoice { name, value, .. } => {
                Diagnosis::new(Category::Option, self).named(name, Field::Str(value.clone()))
            }
            LearnError::Nominal(s) => {
                let inner = s.diagnose();
                let mut d = Diagnosis::new(inner.category, self);
                d.cause = Some(Box::new(inner));
                d
            }
            LearnError::Trial { trial, source } => {
                let inner = source.diagnose();
                let mut d = Diagnosis::new(inner.category, self).with("trial", Field::Int(*trial));
                d.cause = Some(Box::new(inner));
                d
            }
            LearnError::Linearisation { source, .. } => {
                let inner = source.diagnose();
                let mut d = Diagnosis::new(inner.category, self);
                d.cause = Some(Box::new(inner));
                d
            }
            LearnError::Filter { .. } => Diagnosis::new(Category::Parameter, self),
            LearnError::Update { trial, .. } => {
                Diagnosis::new(Category::Numerical, self).with("trial", Field::Int(*trial))
            }
            LearnError::NominalDiverged { .. } => Diagnosis::new(Category::Divergence, self),
            LearnError::Unsupported { .. } | LearnError::Cancelled { .. } => {
                Diagnosis::new(Category::Option, self)
            }
        }
    }
}
