//! Results of an integration.

use nalgebra::SVector;

use super::DenseSolution;

/// Work counters of one integration.
///
/// For a DOPRI5 run with automatic initial step,
/// `rhs_evals == 2 + 6 * (accepted + rejected)` (one evaluation of `f(t0, y0)`, one in
/// the initial-step heuristic, six per step attempt thanks to FSAL); with `h_init` given
/// or with fixed steps it is `1 + 6 * (accepted + rejected)`. DOP853 makes 11 per attempt, 1 per
/// accepted step (the next step's first stage) and 3 more per accepted step when its dense record
/// is built. `jacobian_evals` and `lu_decompositions`
/// are 0 for both.
///
/// For RODAS4 see the [`rodas4`](super::rodas4) module docs: `rhs_evals` counts the
/// driver's own evaluations only (not those inside the Jacobian closure, e.g. in
/// [`fd_jacobian`](super::fd_jacobian)); `jacobian_evals` the calls of the Jacobian closure,
/// `lu_decompositions` the factorisations of the iteration matrix.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of evaluations of the right-hand side.
    pub rhs_evals: usize,
    /// Number of accepted steps.
    pub accepted: usize,
    /// Number of rejected step attempts.
    pub rejected: usize,
    /// Number of Jacobian evaluations (implicit methods; 0 for DOPRI5).
    pub jacobian_evals: usize,
    /// Number of LU decompositions (implicit methods; 0 for DOPRI5).
    pub lu_decompositions: usize,
}

impl std::ops::AddAssign for Stats {
    /// Field-wise sum (to total the work of several integrations).
    fn add_assign(&mut self, rhs: Self) {
        self.rhs_evals += rhs.rhs_evals;
        self.accepted += rhs.accepted;
        self.rejected += rhs.rejected;
        self.jacobian_evals += rhs.jacobian_evals;
        self.lu_decompositions += rhs.lu_decompositions;
    }
}

/// Result of [`dopri5`](super::dopri5) / [`dop853`](super::dop853) and their variants (`K` is
/// the number of coefficients of the method's dense record: 5 for DOPRI5, 8 for DOP853), and of
/// [`rodas4`](super::rodas4) / [`rodas4_piecewise`](super::rodas4_piecewise).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<const N: usize, const K: usize = 5> {
    /// Where the integration ended: exactly `t1`, or the time of the step after which the
    /// stop predicate said [`Control::Stop`].
    pub t_end: f64,
    /// State at `t_end`.
    pub y_end: SVector<f64, N>,
    /// Work counters.
    pub stats: Stats,
    /// Dense output over `[t0, t_end]`; `Some` iff [`Options::dense`](super::Options::dense)
    /// (explicit methods only; always `None` for RODAS4).
    pub dense: Option<DenseSolution<N, K>>,
    /// `true` iff the stop predicate returned [`Control::Stop`] (this ends the run at
    /// that step, even if it is the final one landing on `t1`).
    pub stopped: bool,
}

/// What the stop predicate of [`dopri5_until`](super::dopri5_until) says after each
/// accepted step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// End the integration at the current (accepted) step.
    Stop,
}

/// Result of one raw Dormand-Prince step ([`dopri5_step`](super::dopri5_step)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawStep<const N: usize> {
    /// 5th-order solution at `t + h`.
    pub y_new: SVector<f64, N>,
    /// `f(t + h, y_new)`: the next step's `k1` (FSAL).
    pub k_new: SVector<f64, N>,
    /// Embedded error estimate `y5 - y4` (unscaled).
    pub err: SVector<f64, N>,
}
