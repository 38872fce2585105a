//! Observers of the Picard iteration (the CLI's progress line and Python callbacks are
//! observers).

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

/// Receives progress of the iteration.
pub trait Observer {
    /// Called after every iteration.
    fn observe(&mut self, info: &IterationInfo);
}

impl<F: FnMut(&IterationInfo)> Observer for F {
    fn observe(&mut self, info: &IterationInfo) {
        self(info)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _info: &IterationInfo) {}
}
