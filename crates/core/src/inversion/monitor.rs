//! The termination of a Picard iteration, shared by the sweeps and the spectral method: the
//! history of changes, the verdict after each iteration (converged, at the noise floor,
//! diverging) and the iteration cap.
//!
//! After each iteration the solver hands the change `||x_{k+1} - x_k||_inf` and its
//! [`Thresholds`] to [`Monitor::step`], which records it, reports it to the observer and
//! decides:
//!
//! * converged: the change at or below `tol`, at full accuracy;
//! * the noise floor: the change above `tol` but no longer contracting (at least half the
//!   previous one) and at most `floor`, twice in a row, at full accuracy;
//! * diverged: the change beyond the divergence bound (or not finite), or growing twice in a
//!   row while above both `tol` and `noise`;
//! * otherwise on, up to the iteration cap ([`Monitor::finish`]).

use super::error::InversionError;
use super::observer::{report, IterationInfo, Observer};

crate::named_enum! {
    /// Why the iteration ended.
    pub enum Termination: "termination" {
        /// The change fell below the threshold.
        Converged = "converged",
        /// The change stopped contracting within `1e3 x tol` of the threshold, at the sweeps'
        /// own integration error (the noise floor): converged as far as the tolerances allow.
        NoiseFloor = "noise_floor",
        /// The iteration cap was reached (only returned with `accept_unconverged`).
        IterationCap = "iteration_cap",
        /// No iteration: linear zero dynamics solved by exponential convolution
        /// ([`Method::Modal`](super::options::Method::Modal)).
        Linear = "linear: exponential convolution",
    }
}

/// Which iteration a [`Monitor`] watches (the wording of its divergence reasons).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Iteration {
    /// The sweeps of the exact and the paper's method.
    Sweeps,
    /// The spectral method's linearised collocation iteration.
    Collocation,
}

impl Iteration {
    /// What follows the divergence bound's reason.
    fn beyond_bound(self) -> &'static str {
        match self {
            Iteration::Sweeps => "",
            Iteration::Collocation => {
                ": the nonlinearity is too strong for the spectral method's linearised iteration (the exact method integrates it)"
            }
        }
    }

    /// Why a growing change means divergence.
    fn no_contraction(self) -> &'static str {
        match self {
            Iteration::Sweeps => "the Picard iteration does not contract",
            Iteration::Collocation => {
                "the spectral method's linearised iteration does not contract (the exact method integrates the nonlinearity)"
            }
        }
    }
}

/// The thresholds of one iteration's verdict.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Thresholds {
    /// Converged at or below this change.
    pub(crate) tol: f64,
    /// Whether the iteration ran at the requested accuracy (the sweeps' early iterations under
    /// tolerance continuation do not): only then can it converge or stall.
    pub(crate) full_accuracy: bool,
    /// A change that stops contracting is the noise floor only at or below this.
    pub(crate) floor: f64,
    /// A growing change is a divergence only above this (and `tol`).
    pub(crate) noise: f64,
}

/// The history and the counters of an iteration's termination test.
#[derive(Debug, Clone)]
pub(crate) struct Monitor {
    iteration: Iteration,
    /// The divergence bound on the change.
    bound: f64,
    changes: Vec<f64>,
    /// The last change (`inf` before the first and after a [`Monitor::restart`]).
    last: f64,
    /// The last threshold, for the iteration cap's error.
    tol: f64,
    stagnant: usize,
    growing: usize,
}

impl Monitor {
    /// A monitor of `iteration` with the divergence bound `bound`; `tol` is the threshold the
    /// iteration cap's error names if no iteration ran.
    pub(crate) fn new(iteration: Iteration, bound: f64, tol: f64) -> Self {
        Self {
            iteration,
            bound,
            changes: Vec::new(),
            last: f64::INFINITY,
            tol,
            stagnant: 0,
            growing: 0,
        }
    }

    /// The last change (`inf` before the first).
    pub(crate) fn last_change(&self) -> f64 {
        self.last
    }

    /// Forget the trend (not the history): the iteration resumes from a new start (a refined
    /// mesh), so the next change is not compared with the last.
    pub(crate) fn restart(&mut self) {
        self.last = f64::INFINITY;
        self.stagnant = 0;
        self.growing = 0;
    }

    /// Record iteration `iteration`'s `change` (NaN counts as `inf`), report it to `observer`
    /// with the evaluations so far, and decide: `Some` termination when the iteration is done,
    /// `None` to go on.
    ///
    /// # Errors
    /// [`InversionError::Cancelled`] when the observer stops the iteration;
    /// [`InversionError::Diverged`] beyond the bound or for a change that grew twice in a row.
    pub(crate) fn step(
        &mut self,
        iteration: usize,
        change: f64,
        th: Thresholds,
        rhs_evals: usize,
        observer: &mut dyn Observer,
    ) -> Result<Option<Termination>, InversionError> {
        let change = if change.is_nan() {
            f64::INFINITY
        } else {
            change
        };
        let previous = self.last;
        self.changes.push(change);
        self.last = change;
        self.tol = th.tol;
        if th.full_accuracy && change > th.tol && change >= 0.5 * previous && change <= th.floor {
            self.stagnant += 1;
        } else {
            self.stagnant = 0;
        }
        if iteration > 1 && change > previous && change > th.tol && change > th.noise {
            self.growing += 1;
        } else {
            self.growing = 0;
        }
        report(
            observer,
            IterationInfo {
                iteration,
                change,
                rhs_evals,
            },
        )?;
        if !change.is_finite() || change > self.bound {
            return Err(InversionError::Diverged {
                iteration,
                change,
                reason: format!(
                    "change {change:e} exceeds the divergence bound {:e} (divergence_bound x max(1, |height|)){}",
                    self.bound,
                    self.iteration.beyond_bound()
                ),
            });
        }
        if self.growing >= 2 {
            return Err(InversionError::Diverged {
                iteration,
                change,
                reason: format!(
                    "the change grew for two iterations in a row ({:e} -> {previous:e} -> {change:e}): {}",
                    self.changes[self.changes.len() - 3],
                    self.iteration.no_contraction()
                ),
            });
        }
        Ok(if th.full_accuracy && change <= th.tol {
            Some(Termination::Converged)
        } else if self.stagnant >= 2 {
            Some(Termination::NoiseFloor)
        } else {
            None
        })
    }

    /// The changes and the termination once the loop has ended, `done` the verdict that ended
    /// it (`None`: the iteration cap).
    ///
    /// # Errors
    /// [`InversionError::IterationCap`] at the cap unless `accept_unconverged`.
    pub(crate) fn finish(
        self,
        done: Option<Termination>,
        accept_unconverged: bool,
    ) -> Result<(Vec<f64>, Termination), InversionError> {
        match done {
            Some(termination) => Ok((self.changes, termination)),
            None if accept_unconverged => Ok((self.changes, Termination::IterationCap)),
            None => Err(InversionError::IterationCap {
                iterations: self.changes.len(),
                change: self.last,
                tol: self.tol,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inversion::NoObserver;

    fn th(tol: f64) -> Thresholds {
        Thresholds {
            tol,
            full_accuracy: true,
            floor: 1e3 * tol,
            noise: 0.0,
        }
    }

    #[test]
    fn converges_stalls_and_diverges() {
        let mut m = Monitor::new(Iteration::Sweeps, 1e3, 1e-9);
        assert_eq!(m.step(1, 1.0, th(1e-9), 0, &mut NoObserver), Ok(None));
        assert_eq!(
            m.step(2, 1e-10, th(1e-9), 0, &mut NoObserver),
            Ok(Some(Termination::Converged))
        );
        assert_eq!(
            m.finish(Some(Termination::Converged), false)
                .map(|r| r.0.len()),
            Ok(2)
        );

        let mut m = Monitor::new(Iteration::Sweeps, 1e3, 1e-9);
        for (k, c) in [1e-3, 1e-7, 0.9e-7].into_iter().enumerate() {
            assert_eq!(m.step(k + 1, c, th(1e-9), 0, &mut NoObserver), Ok(None));
        }
        assert_eq!(
            m.step(4, 0.8e-7, th(1e-9), 0, &mut NoObserver),
            Ok(Some(Termination::NoiseFloor))
        );

        let mut m = Monitor::new(Iteration::Collocation, 1e3, 1e-9);
        for (k, c) in [1e-3, 1e-2].into_iter().enumerate() {
            assert_eq!(m.step(k + 1, c, th(1e-9), 0, &mut NoObserver), Ok(None));
        }
        let grew = m.step(3, 1e-1, th(1e-9), 0, &mut NoObserver);
        assert!(
            matches!(&grew, Err(InversionError::Diverged { iteration: 3, reason, .. }) if reason.contains("spectral")),
            "{grew:?}"
        );
        let mut m = Monitor::new(Iteration::Sweeps, 1e3, 1e-9);
        let nan = m.step(1, f64::NAN, th(1e-9), 0, &mut NoObserver);
        assert!(
            matches!(nan, Err(InversionError::Diverged { change, .. }) if change == f64::INFINITY)
        );
    }

    #[test]
    fn the_cap_names_the_last_change_and_threshold() {
        let mut m = Monitor::new(Iteration::Sweeps, 1e3, 1e-9);
        assert_eq!(m.step(1, 1e-3, th(1e-8), 0, &mut NoObserver), Ok(None));
        assert_eq!(
            m.clone().finish(None, false),
            Err(InversionError::IterationCap {
                iterations: 1,
                change: 1e-3,
                tol: 1e-8
            })
        );
        assert_eq!(
            m.finish(None, true).map(|r| r.1),
            Ok(Termination::IterationCap)
        );
    }
}
