//! What an inversion reports: one serialisable record read by every front end (the command
//! line's summary and `--json`, the Python result, the reports of the paper's reproduction),
//! instead of each copying the fields of [`StableInverse`].

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;
use serde::Serialize;

use super::error::InversionError;
use super::monitor::Termination;
use super::options::{Integrator, Method};
use super::solution::StableInverse;
use crate::reference::Reference;
use crate::system::NormalForm;

/// The record of one stable inversion (what `stinv invert --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InversionReport {
    /// The method (`exact`, `paper`, `spectral` or `modal`).
    pub method: Method,
    /// The sweeps' integrator (`rk45` or `dop853`); `None` for the spectral and the modal
    /// method, which have no sweeps.
    pub integrator: Option<Integrator>,
    /// The plant's kind ([`Plant::kind`](crate::system::Plant::kind)).
    pub system: String,
    /// The robot's model variant (robot only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Iterations done.
    pub iterations: usize,
    /// Whether the iteration converged (`termination` is `converged` or `noise_floor`).
    pub converged: bool,
    /// Why the iteration ended.
    pub termination: Termination,
    /// The change of the stable part after each iteration.
    pub changes: Vec<f64>,
    /// The open-loop replay's largest `|y - y_d|` (`None` if not run).
    pub replay_max_error: Option<f64>,
    /// The replay's segments (more than one: restarted from the desired state, an unstable
    /// plant).
    pub replay_segments: usize,
    /// Right-hand-side evaluations of the replay.
    pub replay_rhs_evals: usize,
    /// `max |u_d|` on the check grid: always there in a [`StableInverse::report`], and in a
    /// [`StableInverse::summary`] only once a pass over the check grid has computed it.
    pub u_max: Option<f64>,
    /// Window start.
    pub t_start: f64,
    /// Window end.
    pub t_end: f64,
    /// The size of the unstable part at the window start relative to its largest size.
    pub tail_start: f64,
    /// The size of the stable part at the window end relative to its largest size.
    pub tail_end: f64,
    /// Where the results are shown by default (the window, or a linear plant's transition
    /// with its tails).
    pub output_window: [f64; 2],
    /// What the caller should know: a capped window, stiff sweeps, a fallback (see
    /// `StableInverse::note`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Right-hand-side evaluations of the sweeps (of the collocation, for the spectral method).
    pub rhs_evals: usize,
    /// Accepted steps of the sweeps.
    pub steps: usize,
    /// The number of stable internal coordinates.
    pub n_stable: usize,
}

impl<S: NormalForm, R: Reference> StableInverse<S, R>
where
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// The report of this inverse, with the plant's `kind` and `variant` (computes `u_max` if
    /// not yet known).
    ///
    /// # Errors
    /// As [`StableInverse::u_max`].
    pub fn report(
        &self,
        kind: &str,
        variant: Option<&str>,
    ) -> Result<InversionReport, InversionError> {
        let u_max = self.u_max()?;
        Ok(InversionReport {
            u_max: Some(u_max),
            ..self.summary(kind, variant)
        })
    }

    /// The report without computing `u_max` (there only if already known): what is known at
    /// the end of the solve.
    pub fn summary(&self, kind: &str, variant: Option<&str>) -> InversionReport {
        InversionReport {
            method: self.method,
            integrator: (!matches!(self.method, Method::Spectral | Method::Modal))
                .then_some(self.integrator),
            system: kind.to_string(),
            variant: variant.map(str::to_string),
            iterations: self.iterations,
            converged: self.converged(),
            termination: self.termination,
            changes: self.changes.clone(),
            replay_max_error: self.replay_max_error,
            replay_segments: self.replay_segments,
            replay_rhs_evals: self.replay_rhs_evals,
            u_max: self.u_max.get().copied(),
            t_start: self.t_start,
            t_end: self.t_end,
            tail_start: self.tail_start,
            tail_end: self.tail_end,
            output_window: self.output_window,
            note: self.note.clone(),
            rhs_evals: self.rhs_evals,
            steps: self.steps,
            n_stable: self.n_stable,
        }
    }
}
