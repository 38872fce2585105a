//! The rows of the reproduction's tables: what `reproduce` computes and `tables` prints.

use serde::Serialize;
use stinv::simulate::Metrics;

/// One inversion method's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InversionRow {
    /// Method name.
    pub method: String,
    /// Iterations.
    pub iterations: usize,
    /// Termination reason.
    pub termination: String,
    /// Replay error (rad).
    pub replay_max_error: f64,
    /// `max |u_d|`.
    pub u_max: f64,
    /// Right-hand-side evaluations of the sweeps.
    pub rhs_evals: usize,
    /// Wall time (ms), including the replay.
    pub milliseconds: f64,
}

/// One controller's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerRow {
    /// Controller name.
    pub controller: String,
    /// Its metrics.
    pub metrics: Metrics,
}
