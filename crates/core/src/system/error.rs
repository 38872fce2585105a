//! The error of a system implementation, as the layers above carry it.

use std::error::Error;
use std::fmt;
use std::sync::Arc;

/// An error reported by a plant or normal-form implementation, kept whole by the layers above:
/// its message and sources, and its type (recover it with [`SystemError::downcast_ref`]).
///
/// Every implementation has its own error type ([`crate::plants::robot::ModelError`],
/// [`crate::plants::MechanicalError`], ...); the inversion and the simulation box it here so
/// that their own error enums do not depend on the system's type.
#[derive(Clone)]
pub struct SystemError(Arc<dyn Error + Send + Sync + 'static>);

impl SystemError {
    /// Box an implementation's error.
    pub fn new<E: Error + Send + Sync + 'static>(error: E) -> Self {
        Self(Arc::new(error))
    }

    /// The implementation's error, if it is an `E`.
    pub fn downcast_ref<E: Error + 'static>(&self) -> Option<&E> {
        self.0.downcast_ref::<E>()
    }

    /// The implementation's error.
    pub fn inner(&self) -> &(dyn Error + Send + Sync + 'static) {
        self.0.as_ref()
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
