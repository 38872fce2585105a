//! Observers of the Picard iteration (the CLI's progress line and Python callbacks are
//! observers).

use super::error::InversionError;

/// What an observer sees after each iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// Iteration number, from 1.
    pub iteration: usize,
    /// `||z1 - z1^0||_inf` on the check grid.
    pub change: f64,
    /// Right-hand-side evaluations so far.
    pub rhs_evals: usize,
}

use std::ops::ControlFlow;

/// Receives progress of the iteration and may stop it.
pub trait Observer {
    /// Called after every iteration; `ControlFlow::Break(())` ends the iteration with
    /// [`crate::inversion::InversionError::Cancelled`].
    fn observe(&mut self, info: &IterationInfo) -> ControlFlow<()>;

    /// Called during long integrations, after each accepted step of a closed-loop run
    /// ([`simulate_observed`](crate::simulate::simulate_observed)) at its time `t`, so that a
    /// caller can stop it (an interrupt); `ControlFlow::Break(())` ends the run with
    /// [`SimulationError::Cancelled`](crate::simulate::SimulationError::Cancelled). By default
    /// it never stops.
    fn tick(&mut self, _t: f64) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Report an iteration to `observer`: [`InversionError::Cancelled`]
/// when it asks to stop (both solvers' loops end through this).
pub(crate) fn report(
    observer: &mut dyn Observer,
    info: IterationInfo,
) -> Result<(), InversionError> {
    if observer.observe(&info).is_break() {
        return Err(InversionError::Cancelled {
            iteration: info.iteration,
        });
    }
    Ok(())
}

/// Any closure `FnMut(&IterationInfo)` observes and never stops the iteration.
impl<F: FnMut(&IterationInfo)> Observer for F {
    fn observe(&mut self, info: &IterationInfo) -> ControlFlow<()> {
        self(info);
        ControlFlow::Continue(())
    }
}

/// An observer closure that may stop the iteration: `Cancellable(|info| ControlFlow::Break(()))`.
#[derive(Debug, Clone, Copy)]
pub struct Cancellable<F>(pub F);

impl<F: FnMut(&IterationInfo) -> ControlFlow<()>> Observer for Cancellable<F> {
    fn observe(&mut self, info: &IterationInfo) -> ControlFlow<()> {
        (self.0)(info)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _info: &IterationInfo) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}
