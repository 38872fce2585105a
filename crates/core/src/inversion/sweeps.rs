//! The sweeps of the exact and the paper's method ([`Method::Exact`], [`Method::Paper`]): the
//! Picard iteration of the paper's steps 2-4, each step a backward sweep of the unstable part
//! and a forward sweep of the stable part ([`half_sweep`](super::half_sweep)), with Anderson
//! mixing of the stable part on the check grid (the exact method) and tolerance continuation.

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;

use super::anderson::{anderson_stride, Mixer, Mixture};
use super::assemble::Outcome;
use super::error::InversionError;
use super::grid::named_grid;
use super::half_sweep::GridSampler;
use super::monitor::{Iteration, Monitor, Thresholds};
use super::observer::Observer;
use super::options::{InversionOptions, Method};
use super::problem::{Part, PicardProblem};
use super::solution::Half;
use crate::integrate::Stats;
use crate::reference::Reference;
use crate::system::NormalForm;

/// The Anderson-mixed Picard iteration of the sweeps on `problem`.
///
/// # Errors
/// A failed sweep ([`InversionError::Sweep`], [`InversionError::Diverged`] for a blow-up), the
/// [`Monitor`]'s divergence, cancellation and iteration cap.
pub(crate) fn solve<S, R>(
    problem: &PicardProblem<'_, S, R>,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome<S::Internal>, InversionError>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let system = problem.system;
    let ns = problem.n_stable();
    let (_, _, fwd_from, fwd_to) = problem.spans();
    let grid = named_grid(fwd_from, fwd_to, opts.check_dt, "check_dt")?;
    // Anderson mixing (depth `opts.anderson`) of the stable part on the check grid: the next
    // input is a combination of the last outputs `g_j = G(x_j)` that minimises the linearised
    // residual; depth 0 is the paper's plain Picard iteration `x_{k+1} = g_k`.
    let depth = match problem.method {
        Method::Paper => 0,
        Method::Auto | Method::Exact | Method::Spectral | Method::Modal => opts.anderson,
    };
    // The outputs g_j with their samples on the grid (stable components), newest last.
    let mut mixer: Mixer<(Half<S::Internal>, Vec<f64>)> = Mixer::new(depth);
    let mut coeffs: Vec<f64> = Vec::new(); // x_k = sum_j coeffs[j] g_j (empty: x_k = 0)
    let mut x_samples = vec![0.0; grid.len() * ns];
    // Grid samples of dropped outputs, reused for new ones.
    let mut spare: Vec<Vec<f64>> = Vec::new();
    let stride = anderson_stride(grid.len());
    let mut total = Stats::default();
    let mut done = None;
    let mut z_scale = 1.0f64;
    let tol = problem.tol;
    let mut monitor = Monitor::new(Iteration::Sweeps, problem.bound, tol);
    let dim = problem.w0.shape_generic().0;
    let mut unstable = problem.zero_half();
    // The change before the last one; the last iteration's absolute tolerance; the last
    // iteration that ran at a loosened tolerance.
    let mut change_before = f64::INFINITY;
    let mut last_atol = 0.0f64;
    let mut last_loosened: Option<usize> = None;
    // Set once the continuation stalled: every later iteration runs at full accuracy.
    let mut stalled = false;
    for iteration in 1..=opts.max_iterations {
        let last_change = monitor.last_change();
        let last_loose = last_loosened == Some(iteration - 1);
        // A loosened iteration whose change did not fall at all, or fell to the noise of its
        // own absolute tolerance, has reached what that tolerance resolves (its absolute part
        // dominates a solution far smaller than 1, say a block of a receding horizon near
        // rest): loosening further by the change would never come to full accuracy. A slow
        // contraction (a change that falls, even by less than half) keeps the continuation.
        if last_loose && (last_change >= change_before || last_change <= 10.0 * last_atol) {
            stalled = true;
        }
        // Tolerance continuation: early iterations, whose change is large, need no more accuracy
        // than a thousandth of that change; the last ones run at the requested tolerance, and
        // so does every iteration after a change below the threshold (which, at a tolerance far
        // below the change, would otherwise never come to full accuracy) or after a stall.
        // A linear plant (exact tails) is solved by its first iteration: no continuation.
        let rtol_k = if opts.continuation && !system.exact_tails() && last_change > tol && !stalled
        {
            (1e-3 * last_change / z_scale).clamp(opts.rtol, opts.rtol.max(1e-6))
        } else {
            opts.rtol
        };
        let int_opts = problem.options_at(rtol_k);
        let full_accuracy = rtol_k <= opts.rtol;
        // Step 2: the unstable part, backward in time, from the (mixed) stable part.
        let source = Mixture {
            terms: coeffs
                .iter()
                .zip(mixer.outputs())
                .map(|(&c, (h, _))| (c, h, 0))
                .collect(),
            dim,
        };
        let (u, stats_b) = problem
            .half_sweep(Part::Unstable, source, &int_opts, None)
            .map_err(|f| f.into_error(iteration, last_change, "backward"))?;
        total += stats_b;
        unstable = u;
        // Step 3: the stable part, forward in time, from z1 = 0 (or the stable part given at
        // the window's start); its samples g_k on the check grid are taken inside the sweep,
        // from each step's record.
        let mut g = spare.pop().unwrap_or_default();
        let mut sampler = GridSampler::new(&grid, ns, &mut g);
        let (new_stable, stats_f) = problem
            .half_sweep(
                Part::Stable,
                Mixture::single(&unstable),
                &int_opts,
                Some(&mut sampler),
            )
            .map_err(|f| f.into_error(iteration, last_change, "forward"))?;
        total += stats_f;

        // Step 4: the change ||g_k - x_k||_inf of z1 on the grid. The samples of g_k are kept
        // for the next x; the residual g_k - x_k only at the Anderson points.
        let mut change = 0.0f64;
        let mut scale = 0.0f64;
        for (&zi, &xi) in g.iter().zip(&x_samples) {
            change = change.max((zi - xi).abs());
            scale = scale.max(zi.abs());
        }
        let mut f = Vec::with_capacity(grid.len().div_ceil(stride) * ns);
        for (z, x) in g
            .chunks_exact(ns.max(1))
            .zip(x_samples.chunks_exact(ns.max(1)))
            .step_by(stride)
        {
            f.extend(z.iter().zip(x).map(|(zi, xi)| zi - xi));
        }
        // Restart the mixing when the residual grew (the linear model failed).
        if change > last_change {
            mixer.clear(|(_, samples)| spare.push(samples));
        }
        coeffs = mixer.push((new_stable, g), f, |(_, samples)| spare.push(samples));
        // x_{k+1} = sum_j alpha_j g_j on the grid.
        for (j, (c, (_, gs))) in coeffs.iter().zip(mixer.outputs()).enumerate() {
            if j == 0 {
                x_samples.iter_mut().zip(gs).for_each(|(x, gv)| *x = c * gv);
            } else {
                x_samples
                    .iter_mut()
                    .zip(gs)
                    .for_each(|(x, gv)| *x += c * gv);
            }
        }
        z_scale = scale.max(1e-300);
        // Stagnation: at full accuracy the change stops contracting near the sweeps' own error.
        // Divergence: the change grows from one iteration to the next, twice in a row, while
        // far above the sweeps' integration error (1e-4 of |z1|, and 100 times the absolute
        // tolerance). The change compares this iteration's output with the mixture of the
        // last `depth + 1` outputs: where any of them ran at a loosened tolerance, its global
        // error (which on oscillatory zero dynamics far exceeds the local tolerance) is no
        // measure of contraction, and only the divergence bound applies. The continuation
        // ends at the first loosened iteration that stalls, so the test resumes `depth + 1`
        // iterations later.
        let polluted = !full_accuracy || last_loosened.is_some_and(|j| iteration - j <= depth + 1);
        let noise = if polluted {
            f64::INFINITY
        } else {
            (1e-4 * z_scale).max(1e2 * int_opts.atol)
        };
        let thresholds = Thresholds {
            tol,
            full_accuracy,
            floor: 1e3 * tol,
            noise,
        };
        change_before = last_change;
        last_atol = int_opts.atol;
        if !full_accuracy {
            last_loosened = Some(iteration);
        }
        done = monitor.step(iteration, change, thresholds, total.rhs_evals, observer)?;
        if done.is_some() {
            break;
        }
    }
    let (changes, termination) = monitor.finish(done, opts.accept_unconverged)?;
    let stable = mixer
        .pop()
        .map_or_else(|| problem.zero_half(), |(half, _)| half);
    Ok(Outcome {
        stable,
        unstable,
        changes,
        termination,
        stats: total,
    })
}
