//! The stable inverse from a solver's halves: the tails outside the window from their values
//! at its edges, the diagnostics, and the open-loop replay if asked.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim};

use super::error::InversionError;
use super::monitor::Termination;
use super::options::{InversionOptions, Method};
use super::problem::PicardProblem;
use super::replay::replay;
use super::solution::{Half, StableInverse};
use crate::integrate::Stats;
use crate::reference::Reference;
use crate::system::NormalForm;

/// What a solver hands to [`assemble`]: the converged halves and its diagnostics.
pub(crate) struct Outcome<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// The stable part `z1` (all components; only the stable ones are read).
    pub(crate) stable: Half<D>,
    /// The unstable part `z2` (only the unstable components are read).
    pub(crate) unstable: Half<D>,
    /// The change after each iteration.
    pub(crate) changes: Vec<f64>,
    /// Why the iteration ended.
    pub(crate) termination: Termination,
    /// The evaluations and steps (or nodes) of the solver.
    pub(crate) stats: Stats,
}

/// The stable inverse from the converged halves: the tails from the values at the window's
/// edges, the diagnostics, and the replay if asked.
///
/// # Errors
/// A failed replay.
pub(crate) fn assemble<S, R>(
    problem: &PicardProblem<'_, S, R>,
    opts: &InversionOptions,
    outcome: Outcome<S::Internal>,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let Outcome {
        stable,
        unstable,
        changes,
        termination,
        stats: total,
    } = outcome;
    let system = problem.system;
    let reference = problem.reference;
    let ns = problem.n_stable();
    let [ta, tb] = problem.window;
    let w_at = |t: f64| {
        let mut z = stable.at(t, &mut 0);
        let b = unstable.at(t, &mut 0);
        for i in ns..z.len() {
            z[i] = b[i];
        }
        &problem.w0 + &problem.split0.t * &z
    };
    let (w_start, w_end) = (w_at(ta), w_at(tb));
    let (before, after) = problem.tails(&w_start, &w_end);
    // How much of the solution the window cuts: the tails' sizes at the edges against the
    // halves' largest sizes (at their steps).
    let nw = problem.w0.len();
    let z_max = [stable.max_abs(0..ns), unstable.max_abs(ns..nw)];
    let relative = |edge: f64, peak: f64| if peak > 0.0 { edge / peak } else { 0.0 };
    let tail_start = relative(before.z.amax(), z_max[1]);
    let tail_end = relative(after.z.amax(), z_max[0].max(after.z.amax()));
    let mut inv = StableInverse {
        integrator: problem.integrator,
        method: problem.method,
        reference: reference.clone(),
        t_start: ta,
        t_end: tb,
        note: problem.note.clone(),
        output_window: problem.output_window,
        tail_start,
        tail_end,
        iterations: changes.len(),
        termination,
        changes,
        rhs_evals: total.rhs_evals,
        steps: total.accepted,
        replay_max_error: None,
        replay_rhs_evals: 0,
        replay_segments: 0,
        check_dt: opts.check_dt,
        u_max: std::sync::OnceLock::new(),
        t_matrix: problem.split0.t.clone(),
        n_stable: ns,
        system: system.clone(),
        order: problem.order,
        w0: problem.w0.clone(),
        stable,
        unstable,
        before,
        after,
    };
    // The exponential convolution is exact to quadrature round-off: an explicit replay of the
    // linear plant would only measure the replay's own integration (and fail on a stiff or
    // violently unstable plant where the inverse is fine).
    if opts.replay && problem.method != Method::Modal {
        let r = replay(
            &inv,
            opts.replay_rtol,
            opts.replay_atol * problem.small,
            opts.check_dt,
        )?;
        inv.replay_max_error = Some(r.max_error);
        inv.replay_rhs_evals = r.rhs_evals;
        inv.replay_segments = r.segments;
    }
    Ok(inv)
}
