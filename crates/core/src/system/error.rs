//! The error of a system implementation, as the layers above carry it.

use std::error::Error;
use std::fmt;
use std::sync::Arc;

use crate::diagnostic::{Diagnose, Diagnosis};

/// An error reported by a plant or normal-form implementation, kept whole by the layers above:
/// its message and sources, and its type (recover it with [`SystemError::downcast_ref`]).
///
/// Every implementation has its own error type ([`crate::plants::robot::ModelError`],
/// [`crate::plants::MechanicalError`], ...); the inversion and the simulation box it here so
/// that their own error enums do not depend on the system's type.
///
/// The error keeps its [`Diagnose`] implementation, the one its type has where it is boxed, so
/// that a front end categorises any implementation's error, a user's own
/// `MechanicalError<MyError>` as well as the core's.
#[derive(Clone)]
pub struct SystemError(Arc<dyn Boxed>);

/// What a boxed error keeps: the error and its diagnosis.
trait Boxed: Error + Diagnose + Send + Sync + 'static {
    fn as_error(&self) -> &(dyn Error + Send + Sync + 'static);
}

impl<E: Error + Diagnose + Send + Sync + 'static> Boxed for E {
    fn as_error(&self) -> &(dyn Error + Send + Sync + 'static) {
        self
    }
}

impl SystemError {
    /// Box an implementation's error.
    pub fn new<E: Error + Diagnose + Send + Sync + 'static>(error: E) -> Self {
        Self(Arc::new(error))
    }

    /// The implementation's error, if it is an `E`.
    pub fn downcast_ref<E: Error + 'static>(&self) -> Option<&E> {
        self.0.as_error().downcast_ref::<E>()
    }

    /// The implementation's error.
    pub fn inner(&self) -> &(dyn Error + Send + Sync + 'static) {
        self.0.as_error()
    }
}

impl Diagnose for SystemError {
    /// The boxed error's own diagnosis, by the implementation its type had where it was boxed.
    fn diagnose(&self) -> Diagnosis {
        self.0.diagnose()
    }
}

impl fmt::Debug for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl Error for SystemError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        self.0.source()
    }
}

/// A state vector of the wrong length passed to a plant chosen at run time
/// ([`DynSystem::rhs`](crate::system::DynSystem::rhs)).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("x has {got} entries, the plant has {states} states")]
pub struct StateLengthError {
    /// The length given.
    pub got: usize,
    /// The plant's state dimension.
    pub states: usize,
}

impl PartialEq for SystemError {
    /// Equal when both hold the same error (or errors with the same message and type name).
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}

/// Why [`NormalForm::zero_dynamics_split`](super::NormalForm::zero_dynamics_split) failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZeroDynamicsSplitError<E> {
    /// The linearisation could not be evaluated (the system's own error).
    #[error(transparent)]
    System(E),
    /// The linearised zero dynamics are not hyperbolic, or their eigendecomposition failed.
    #[error(transparent)]
    Split(crate::linalg::SplitError),
}
