//! Results of an integration.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use super::DenseSolution;

/// Work counters of one integration.
///
/// For a DOPRI5 run with automatic initial step,
/// `rhs_evals == 2 + 6 * (accepted + rejected)` (one evaluation of `f(t0, y0)`, one in
/// the initial-step heuristic, six per step attempt thanks to FSAL); with `h_init` given
/// or with fixed steps it is `1 + 6 * (accepted + rejected)`. DOP853 makes 11 per attempt, 1 per
/// accepted step (the next step's first stage) and 3 more per accepted step for its dense record
/// (built for every accepted step: the step callback receives it, whether or not the dense output
/// is kept). `jacobian_evals` and `lu_decompositions`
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

/// Result of [`dopri5`](super::dopri5) and [`dop853`](super::dop853) (`K` is the number of
/// coefficients of the method's dense record: 5 for DOPRI5, 8 for DOP853), and of
/// [`rodas4`](super::rodas4).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<D: Dim, const K: usize = 5>
where
    DefaultAllocator: Allocator<D>,
{
    /// Where the integration ended: exactly `t1`, or the time of the step after which the
    /// stop predicate said [`Control::Stop`].
    pub t_end: f64,
    /// State at `t_end`.
    pub y_end: OVector<f64, D>,
    /// Work counters.
    pub stats: Stats,
    /// Dense output over `[t0, t_end]`; `Some` iff [`Options::dense`](super::Options::dense)
    /// (explicit methods only; always `None` for RODAS4).
    pub dense: Option<DenseSolution<D, K>>,
    /// `true` iff the stop predicate returned [`Control::Stop`] (this ends the run at
    /// that step, even if it is the final one landing on `t1`).
    pub stopped: bool,
}

/// What a step callback says after each accepted step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// End the integration at the current (accepted) step.
    Stop,
}

/// Result of one raw step ([`dopri5_step`](super::dopri5_step),
/// [`dop853_step`](super::dop853_step)).
#[derive(Debug, Clone, PartialEq)]
pub struct RawStep<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// The solution at `t + h` (5th order for DOPRI5, 8th for DOP853).
    pub y_new: OVector<f64, D>,
    /// `f(t + h, y_new)`: the next step's `k1` (FSAL).
    pub k_new: OVector<f64, D>,
    /// Embedded error estimate (unscaled): `y5 - y4` for DOPRI5, the 5th-order difference
    /// `h Σ e5_i k_i` for DOP853.
    pub err: OVector<f64, D>,
}

/// The step callback that looks at no step and never stops the integration: pass it where an
/// integrator asks for `on_step` and nothing is to be done per step.
#[inline(always)]
pub fn keep_going<R>(_record: &R) -> Control {
    Control::Continue
}
