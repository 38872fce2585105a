//! The Picard iteration of both methods, with Anderson mixing for the exact one.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator};

use super::grid::named_grid;
use super::observer::report;
use super::problem::{add_note, diverged, stiff_note, GridSampler, Mixture, Part, PicardProblem};
use super::replay::replay;
use super::solution::{Half, HalfDense};
use super::{
    InversionError, InversionOptions, IterationInfo, Method, Observer, StableInverse, Termination,
};
use crate::integrate::Stats;
use crate::reference::Reference;
use crate::system::NormalForm;

/// Solve the stable inversion problem for `system` and the desired output `reference`.
///
/// See the [module documentation](super) for the two methods. Progress is reported to
/// `observer` after each iteration (pass [`NoObserver`](super::NoObserver) for none).
///
/// # Errors
/// [`InversionError`]: invalid options, window or reference (not smooth enough for the
/// system's relative degree); non-hyperbolic zero dynamics ([`InversionError::Split`]);
/// divergence ([`InversionError::Diverged`], with the iteration and the last change); the
/// iteration cap ([`InversionError::IterationCap`]) unless `accept_unconverged`; a failed replay.
pub fn invert<S, R>(
    system: &S,
    reference: &R,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let mut problem = PicardProblem::new(system, reference, opts)?;
    match problem.method {
        // `Auto` chose collocation; where its mesh would be too large (a sampled reference with
        // more breakpoints than MAX_PIECES) or, for a nonlinear plant, its linearised iteration
        // does not contract, the sweeps solve it, and the note says why (and whether they ran
        // at their stability limit).
        Method::Spectral if opts.method == Method::Auto => {
            match invert_spectral(&problem, opts, observer) {
                Err(InversionError::TooManyPieces { pieces, max, .. }) => {
                    fall_back(
                        &mut problem,
                        &format!("the spectral mesh would need {pieces:.0} pieces (at most {max})"),
                    );
                    invert_sweeps(&problem, opts, observer)
                }
                Err(InversionError::Diverged { .. }) if !system.exact_tails() => {
                    fall_back(&mut problem, "the spectral method did not converge");
                    invert_sweeps(&problem, opts, observer)
                }
                result => result,
            }
        }
        Method::Spectral => invert_spectral(&problem, opts, observer),
        Method::Auto | Method::Exact | Method::Paper => invert_sweeps(&problem, opts, observer),
    }
}

/// Switch `problem` from the collocation `auto` chose to the exact sweeps, noting `why` (and
/// that the sweeps are stiff there, if they are).
fn fall_back<S: NormalForm, R: Reference>(problem: &mut PicardProblem<'_, S, R>, why: &str)
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    problem.method = Method::Exact;
    let (t0, tf) = problem.reference.transition();
    let mut note = format!("method auto: {why}; solved by the exact sweeps");
    if problem.fastest * (tf - t0) > super::options::STIFF {
        note.push_str("; ");
        note.push_str(&stiff_note(
            problem.fastest,
            tf - t0,
            "check u_d against a run at a tighter rtol",
        ));
    }
    add_note(&mut problem.note, note);
}

/// The sweeps of the exact and the paper's method (Anderson-mixed Picard iteration).
fn invert_sweeps<S, R>(
    problem: &PicardProblem<'_, S, R>,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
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
        Method::Auto | Method::Exact | Method::Spectral => opts.anderson,
    };
    let mut outputs: Vec<Half<S::Internal>> = Vec::new(); // g_j, newest last
    let mut out_samples: Vec<Vec<f64>> = Vec::new(); // g_j on the grid (stable components)
    let mut residuals: Vec<Vec<f64>> = Vec::new(); // f_j = g_j - x_j at the Anderson points
    let mut coeffs: Vec<f64> = Vec::new(); // x_k = sum_j coeffs[j] g_j (empty: x_k = 0)
    let mut x_samples = vec![0.0; grid.len() * ns];
    // Grid samples of dropped outputs, reused for new ones.
    let mut spare: Vec<Vec<f64>> = Vec::new();
    let stride = anderson_stride(grid.len());
    let mut changes = Vec::new();
    let mut total = Stats::default();
    let mut termination = Termination::IterationCap;
    let mut last_change = f64::INFINITY;
    let mut z_scale = 1.0f64;
    let mut stagnant = 0usize;
    let mut growing = 0usize;
    let tol = problem.tol;
    let bound = problem.bound;
    let dim = problem.w0.shape_generic().0;
    let mut unstable = problem.zero_half();
    for iteration in 1..=opts.max_iterations {
        // Tolerance continuation: early iterations, whose change is large, need no more accuracy
        // than a thousandth of that change; the last ones run at the requested tolerance, and
        // so does every iteration after a change below the threshold (which, at a tolerance far
        // below the change, would otherwise never come to full accuracy).
        // A linear plant (exact tails) is solved by its first iteration: no continuation.
        let rtol_k = if opts.continuation && !system.exact_tails() && last_change > tol {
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
                .zip(outputs.iter())
                .map(|(&c, h)| (c, h, 0))
                .collect(),
            dim,
        };
        let (u, stats_b) = problem
            .half_sweep(Part::Unstable, source, &int_opts, None)
            .map_err(|f| diverged(iteration, last_change, "backward", f))?;
        total += stats_b;
        unstable = u;
        // Step 3: the stable part, forward in time, from z1 = 0; its samples g_k on the check
        // grid are taken inside the sweep, from each step's record.
        let mut g = spare.pop().unwrap_or_default();
        let mut sampler = GridSampler::new(&grid, ns, &mut g);
        let (new_stable, stats_f) = problem
            .half_sweep(
                Part::Stable,
                Mixture::single(&unstable),
                &int_opts,
                Some(&mut sampler),
            )
            .map_err(|f| diverged(iteration, last_change, "forward", f))?;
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
            outputs.clear();
            spare.append(&mut out_samples);
            residuals.clear();
        }
        outputs.push(new_stable);
        out_samples.push(g);
        residuals.push(f);
        while outputs.len() > depth + 1 {
            outputs.remove(0);
            spare.push(out_samples.remove(0));
            residuals.remove(0);
        }
        coeffs = anderson_coefficients(&residuals);
        // x_{k+1} = sum_j alpha_j g_j on the grid.
        for (j, (c, gs)) in coeffs.iter().zip(&out_samples).enumerate() {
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
        if change.is_nan() {
            change = f64::INFINITY;
        }
        // Stagnation: at full accuracy the change stops contracting near the sweeps' own error.
        let previous = last_change;
        changes.push(change);
        last_change = change;
        if full_accuracy && change > tol && change >= 0.5 * previous && change <= 1e3 * tol {
            stagnant += 1;
        } else {
            stagnant = 0;
        }
        // Divergence: the change grows from one iteration to the next, twice in a row, while
        // far above the sweeps' integration error (at most 1e-6 of |z1| even with continuation).
        if iteration > 1 && change > previous && change > tol && change > 1e-4 * z_scale {
            growing += 1;
        } else {
            growing = 0;
        }
        report(
            observer,
            IterationInfo {
                iteration,
                change,
                rhs_evals: total.rhs_evals,
            },
        )?;
        if !change.is_finite() || change > bound {
            return Err(InversionError::Diverged {
                iteration,
                change,
                reason: format!(
                    "change {change:e} exceeds the divergence bound {bound:e} (divergence_bound x max(1, |height|))"
                ),
            });
        }
        if growing >= 2 {
            return Err(InversionError::Diverged {
                iteration,
                change,
                reason: format!(
                    "the change grew for two iterations in a row ({:e} -> {:e} -> {change:e}): the Picard iteration does not contract",
                    changes[changes.len() - 3],
                    previous
                ),
            });
        }
        if full_accuracy && change <= tol {
            termination = Termination::Converged;
            break;
        }
        if stagnant >= 2 {
            termination = Termination::NoiseFloor;
            break;
        }
    }
    if termination == Termination::IterationCap && !opts.accept_unconverged {
        return Err(InversionError::IterationCap {
            iterations: changes.len(),
            change: last_change,
            tol,
        });
    }

    let stable = outputs.pop().unwrap_or_else(|| problem.zero_half());
    assemble(
        problem,
        opts,
        Outcome {
            stable,
            unstable,
            changes,
            termination,
            stats: total,
        },
    )
}

/// What an iteration hands to [`assemble`].
struct Outcome<D: nalgebra::Dim>
where
    DefaultAllocator: Allocator<D>,
{
    stable: Half<D>,
    unstable: Half<D>,
    changes: Vec<f64>,
    termination: Termination,
    stats: Stats,
}

/// The spectral method on `problem` (see [`super::spectral`]), assembled like the sweeps'.
fn invert_spectral<S, R>(
    problem: &PicardProblem<'_, S, R>,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let solution = super::spectral::solve(problem, opts, observer)?;
    let half = Half {
        dense: HalfDense::Chebyshev(solution.dense),
        outside: problem.zero_half().outside,
    };
    assemble(
        problem,
        opts,
        Outcome {
            stable: half.clone(),
            unstable: half,
            changes: solution.changes,
            termination: solution.termination,
            stats: Stats {
                rhs_evals: solution.rhs_evals,
                accepted: solution.nodes,
                ..Stats::default()
            },
        },
    )
}

/// The stable inverse from the converged halves: the tails from the values at the window's
/// edges, the diagnostics, and the replay if asked.
fn assemble<S, R>(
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
    if opts.replay {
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

/// Grid times used by the Anderson least-squares problem.
const ANDERSON_POINTS: usize = 500;

/// Stride of the Anderson points on a check grid of `times` points: at most
/// [`ANDERSON_POINTS`] of them, evenly strided.
fn anderson_stride(times: usize) -> usize {
    times.div_ceil(ANDERSON_POINTS).max(1)
}

/// Anderson coefficients `alpha` (summing to one) over the stored outputs, from their residuals
/// `f_j` (oldest first, at the Anderson points): `x_{k+1} = sum_j alpha_j g_j` with `alpha`
/// minimising `|| sum_j alpha_j f_j ||_2`. One residual gives plain Picard (`alpha = [1]`).
///
/// The least-squares problem has `m - 1` unknowns and smooth residuals, so it is formed on at most
/// [`ANDERSON_POINTS`] grid times (see [`anderson_stride`]) rather than on the whole check grid.
pub(crate) fn anderson_coefficients(picked: &[Vec<f64>]) -> Vec<f64> {
    let m = picked.len();
    if m <= 1 {
        return vec![1.0; m];
    }
    // Scale-free: the residuals of a tiny move (1e-150) would under-flow in the normal
    // equations' products, so everything is divided by the largest residual first.
    // The scale is a power of two, so that the division is exact: the coefficients of a move
    // of ordinary size are bit-identical to the unscaled ones.
    let largest = picked
        .iter()
        .flat_map(|f| f.iter())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let scale = 2f64.powi(largest.log2().floor().clamp(-1000.0, 1000.0) as i32);
    if !(largest.is_finite() && largest > 0.0 && scale > 0.0) {
        let mut alpha = vec![0.0; m];
        alpha[m - 1] = 1.0;
        return alpha;
    }
    let last: Vec<f64> = picked[m - 1].iter().map(|v| v / scale).collect();
    // Differences d_i = f_{i+1} - f_i; minimise ||f_k - D gamma||.
    let n = m - 1;
    let d: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            picked[i + 1]
                .iter()
                .zip(&picked[i])
                .map(|(a, b)| (a - b) / scale)
                .collect()
        })
        .collect();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = d[i].iter().zip(&d[j]).map(|(x, y)| x * y).sum();
        }
        b[i] = d[i].iter().zip(&last).map(|(x, y)| x * y).sum();
    }
    let reg = 1e-12
        * (0..n)
            .map(|i| a[(i, i)])
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
    for i in 0..n {
        a[(i, i)] += reg;
    }
    let Some(gamma) = a.lu().solve(&b).filter(|g| g.iter().all(|v| v.is_finite())) else {
        let mut alpha = vec![0.0; m];
        alpha[m - 1] = 1.0;
        return alpha;
    };
    // x = g_k - sum_i gamma_i (g_{i+1} - g_i).
    let mut alpha = vec![0.0; m];
    alpha[m - 1] = 1.0;
    for i in 0..n {
        alpha[i + 1] -= gamma[i];
        alpha[i] += gamma[i];
    }
    alpha
}
