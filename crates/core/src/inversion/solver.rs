//! The Picard iteration of both methods and the replay check.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use super::solution::{named_grid, Half, HalfDense};
use super::{
    EvalHint, Integrator, InversionError, InversionOptions, IterationInfo, Method, Observer,
    StableInverse, Termination,
};
use nalgebra::Const;

use crate::integrate::{dop853, dopri5, Control, DenseStep, IntegrateError, Options, Stats};
use crate::linalg::Split;
use crate::system::NormalForm;
use crate::trajectory::Trajectory;

/// Why a sweep ended early.
enum SweepFailure {
    Integrate(IntegrateError),
    Blowup { t: f64 },
}

/// The sweep's stop predicate: `|y|_inf > bound` at a step's end ends it as a blow-up.
fn within<const N: usize, const K: usize>(
    bound: f64,
) -> impl FnMut(&DenseStep<Const<N>, K>) -> Control {
    move |step: &DenseStep<Const<N>, K>| {
        if step.eval(step.t_new()).amax() > bound {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// Integrate `f` from `from` to `to` with `integrator` (resolved: `Rk45` or `Dop853`), stopping at
/// the breakpoints strictly inside, and return the concatenated dense output. `|y|_inf > bound`
/// ends the sweep as a blow-up.
#[allow(clippy::too_many_arguments)]
fn sweep<const N: usize, F>(
    integrator: Integrator,
    f: F,
    from: f64,
    y0: SVector<f64, N>,
    to: f64,
    breaks: &[f64],
    opts: &Options,
    bound: f64,
) -> Result<(HalfDense<N>, Stats), SweepFailure>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let opts = Options {
        dense: true,
        ..*opts
    };
    let missing = || SweepFailure::Integrate(IntegrateError::InvalidSpan { t0: from, t1: to });
    let (dense, stopped, t_end, stats) = match integrator {
        Integrator::Dop853 => {
            let sol = dop853(f, from, y0, to, breaks, &opts, within(bound))
                .map_err(SweepFailure::Integrate)?;
            let d = sol.dense.ok_or_else(missing)?;
            (HalfDense::Dop853(d), sol.stopped, sol.t_end, sol.stats)
        }
        Integrator::Rk45 | Integrator::Auto => {
            let sol = dopri5(f, from, y0, to, breaks, &opts, within(bound))
                .map_err(SweepFailure::Integrate)?;
            let d = sol.dense.ok_or_else(missing)?;
            (HalfDense::Rk45(d), sol.stopped, sol.t_end, sol.stats)
        }
    };
    if stopped {
        return Err(SweepFailure::Blowup { t: t_end });
    }
    Ok((dense, stats))
}

/// `m v` for a small fixed-size matrix, column by column (vectorises; nalgebra's generic
/// product is not inlined here).
#[inline(always)]
fn mat_vec<const N: usize>(m: &SMatrix<f64, N, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
    let mut out = SVector::<f64, N>::zeros();
    for j in 0..N {
        let vj = v[j];
        for i in 0..N {
            out[i] += m[(i, j)] * vj;
        }
    }
    out
}

/// A linear combination of sweep results, read like one half: the source of a sweep (one term
/// for plain Picard, several for Anderson mixing).
pub(crate) struct Mixture<'a, const NW: usize> {
    terms: Vec<(f64, &'a Half<NW>, usize)>,
}

impl<'a, const NW: usize> Mixture<'a, NW> {
    fn single(half: &'a Half<NW>) -> Self {
        Self {
            terms: vec![(1.0, half, 0)],
        }
    }

    #[inline]
    fn at(&mut self, t: f64) -> SVector<f64, NW> {
        match self.terms.as_mut_slice() {
            [(c, half, hint)] if *c == 1.0 => half.at(t, hint),
            terms => {
                let mut acc = SVector::<f64, NW>::zeros();
                for (c, half, hint) in terms.iter_mut() {
                    acc += half.at(t, hint) * *c;
                }
                acc
            }
        }
    }
}

/// The right-hand side of one half in split coordinates: `z' = T^{-1} p(w* + T z, y_d(t))`,
/// with the other half read from `source` and its derivative masked to zero.
struct HalfRhs<'a, S, const NW: usize> {
    system: &'a S,
    traj: Trajectory,
    w0: SVector<f64, NW>,
    t: SMatrix<f64, NW, NW>,
    /// `T^{-1}` with the other half's rows zeroed.
    t_inv_own: SMatrix<f64, NW, NW>,
    n_stable: usize,
    evolve_stable: bool,
    source: Mixture<'a, NW>,
}

impl<S, const NW: usize> HalfRhs<'_, S, NW> {
    #[inline]
    fn eval<const NX: usize>(&mut self, time: f64, z: &SVector<f64, NW>) -> SVector<f64, NW>
    where
        S: NormalForm<NW, NX>,
    {
        // The other half from the source, this half from the state.
        let own = if self.evolve_stable {
            0..self.n_stable
        } else {
            self.n_stable..NW
        };
        let mut zf = self.source.at(time);
        for i in own {
            zf[i] = z[i];
        }
        let w = self.w0 + mat_vec(&self.t, &zf);
        match self.system.internal(&w, &self.traj.eval(time)) {
            // `t_inv_own` holds only the evolving half's rows of T^{-1}: the other half's
            // derivative is zero (`0 * dw`, so a non-finite `dw` from the model fails the sweep
            // even where no row evolves).
            Ok((dw, _)) => mat_vec(&self.t_inv_own, &dw),
            Err(_) => SVector::<f64, NW>::from_element(f64::NAN),
        }
    }
}

fn diverged(
    iteration: usize,
    change: f64,
    what: &'static str,
    failure: SweepFailure,
) -> InversionError {
    match failure {
        SweepFailure::Integrate(error) => InversionError::Sweep {
            iteration,
            sweep: what,
            error,
        },
        SweepFailure::Blowup { t } => InversionError::Diverged {
            iteration,
            change,
            reason: format!(
                "{what} sweep left the divergence bound (|z| > divergence_bound x max(1, |height|)) at t = {t}"
            ),
        },
    }
}

/// Which half of the split coordinates a sweep integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// `z1`, forward in time.
    Stable,
    /// `z2`, backward in time.
    Unstable,
}

impl Part {
    fn sweep_name(self) -> &'static str {
        match self {
            Part::Stable => "forward",
            Part::Unstable => "backward",
        }
    }
}

/// The boundary value problem (19)-(20) in split coordinates, ready for sweeps: the paper's
/// steps 2 and 3 as methods, so that they can be run (and benchmarked) one at a time.
pub struct PicardProblem<'a, S, const NW: usize> {
    system: &'a S,
    traj: Trajectory,
    method: Method,
    integrator: Integrator,
    split0: Split<NW>,
    w0: SVector<f64, NW>,
    end_map: Option<(DMatrix<f64>, DVector<f64>)>,
    breaks: [f64; 2],
    window: [f64; 2],
    bound: f64,
    tol: f64,
    small: f64,
    base: Options,
}

impl<'a, S, const NW: usize> PicardProblem<'a, S, NW> {
    /// Validate the inputs and split the zero dynamics at the start output (and, for the exact
    /// method, at the final output).
    ///
    /// # Errors
    /// As [`invert`], before any sweep.
    pub fn new<const NX: usize>(
        system: &'a S,
        traj: &Trajectory,
        opts: &InversionOptions,
    ) -> Result<Self, InversionError>
    where
        S: NormalForm<NW, NX>,
    {
        opts.validate()?;
        traj.validate()?;
        let [ta, tb] = opts.window_for(traj);
        if !(ta <= traj.t0 && tb >= traj.tf && ta < tb) {
            return Err(InversionError::InvalidWindow {
                t_start: ta,
                t_end: tb,
                t0: traj.t0,
                tf: traj.tf,
            });
        }
        let c0 = traj.y_start();
        let c1 = traj.y_end();
        // Absolute tolerances hold for moves of 1 rad or more and shrink with smaller moves,
        // whose solutions are proportionally smaller; the divergence bound grows with larger ones.
        let move_size = (c1 - c0).abs();
        let small = move_size.clamp(1e-200, 1.0);
        let split = |c: f64| -> Result<Split<NW>, InversionError> {
            let a = system.linearisation(c)?;
            Split::new(&a, opts.hyperbolicity_tol)
                .map_err(|error| InversionError::Split { at: c, error })
        };
        let split0 = split(c0)?;
        let ns = split0.n_stable;
        let w0 = system.equilibrium(c0);
        let defective = |at: f64| InversionError::Split {
            at,
            error: crate::linalg::SplitError::Defective {
                condition: f64::INFINITY,
            },
        };
        // End condition of the exact method: L_u(c1) (w(tb) - w*(c1)) = 0 with
        // w = w0 + T1 z1 + T2 z2  =>  z2(tb) = K z1(tb) + k0.
        let end_map = match opts.method {
            Method::Paper => None,
            Method::Exact => {
                let split1 = split(c1)?;
                if split1.n_stable != ns {
                    return Err(InversionError::SplitMismatch {
                        start: ns,
                        end: split1.n_stable,
                    });
                }
                let lu = split1.unstable_rows();
                let t1 = DMatrix::from_fn(NW, ns, |i, j| split0.t[(i, j)]);
                let t2 = DMatrix::from_fn(NW, NW - ns, |i, j| split0.t[(i, ns + j)]);
                let w1 = system.equilibrium(c1);
                let dw = DVector::from_fn(NW, |i, _| w0[i] - w1[i]);
                let m_inv = (&lu * &t2).try_inverse().ok_or_else(|| defective(c1))?;
                Some((-&m_inv * (&lu * &t1), -&m_inv * (&lu * dw)))
            }
        };
        Ok(Self {
            system,
            traj: *traj,
            method: opts.method,
            integrator: opts.integrator.resolve(opts.method),
            split0,
            w0,
            end_map,
            breaks: traj.breakpoints(),
            window: [ta, tb],
            bound: opts.divergence_bound * move_size.max(1.0),
            tol: opts.tol * small,
            small,
            base: Options {
                rtol: opts.rtol,
                atol: opts.atol * small,
                max_steps: opts.max_steps,
                dense: true,
                ..Options::default()
            },
        })
    }

    /// Number of stable coordinates `z1`.
    pub fn n_stable(&self) -> usize {
        self.split0.n_stable
    }

    /// The integrator options at relative tolerance `rtol` (absolute scaled alike).
    pub fn options_at(&self, rtol: f64) -> Options {
        Options {
            rtol,
            atol: self.base.atol * rtol / self.base.rtol,
            ..self.base
        }
    }

    /// `(backward from, backward to, forward from, forward to)`.
    fn spans(&self) -> (f64, f64, f64, f64) {
        let [ta, tb] = self.window;
        match self.method {
            Method::Paper => (self.traj.tf, ta, self.traj.t0, tb),
            Method::Exact => (tb, ta, ta, tb),
        }
    }

    /// One sweep: [`Part::Unstable`] is step 2 (the unstable part `z2` backward in time, with
    /// `source`, the previous `z1`, fixed), [`Part::Stable`] step 3 (the stable part `z1`
    /// forward in time from `z1 = 0`, with `source`, the new `z2`, fixed).
    ///
    /// # Errors
    /// [`InversionError::Sweep`] or [`InversionError::Diverged`] (iteration 0) if the sweep
    /// fails or leaves the divergence bound.
    pub fn sweep<const NX: usize>(
        &self,
        part: Part,
        source: &Half<NW>,
        opts: &Options,
    ) -> Result<(Half<NW>, Stats), InversionError>
    where
        S: NormalForm<NW, NX>,
    {
        self.half_sweep::<NX>(part, Mixture::single(source), opts)
            .map_err(|f| diverged(0, f64::INFINITY, part.sweep_name(), f))
    }

    /// The right-hand side of one half, reading the other from `source`.
    fn half_rhs<'s>(&'s self, evolve_stable: bool, source: Mixture<'s, NW>) -> HalfRhs<'s, S, NW> {
        HalfRhs {
            system: self.system,
            traj: self.traj,
            w0: self.w0,
            t: self.split0.t,
            t_inv_own: SMatrix::<f64, NW, NW>::from_fn(|i, j| {
                if (i < self.split0.n_stable) == evolve_stable {
                    self.split0.t_inv[(i, j)]
                } else {
                    0.0
                }
            }),
            n_stable: self.split0.n_stable,
            evolve_stable,
            source,
        }
    }

    fn half_sweep<'s, const NX: usize>(
        &'s self,
        part: Part,
        mut source: Mixture<'s, NW>,
        opts: &Options,
    ) -> Result<(Half<NW>, Stats), SweepFailure>
    where
        S: NormalForm<NW, NX>,
    {
        let ns = self.split0.n_stable;
        let (bwd_from, bwd_to, fwd_from, fwd_to) = self.spans();
        let mut z_init = SVector::<f64, NW>::zeros();
        let (from, to) = match part {
            Part::Stable => (fwd_from, fwd_to),
            Part::Unstable => {
                if let Some((k, k0)) = &self.end_map {
                    let z1 = source.at(bwd_from);
                    let z2 = k * DVector::from_fn(ns, |i, _| z1[i]) + k0;
                    for i in 0..NW - ns {
                        z_init[ns + i] = z2[i];
                    }
                }
                (bwd_from, bwd_to)
            }
        };
        let mut rhs = self.half_rhs(part == Part::Stable, source);
        let (dense, stats) = sweep(
            self.integrator,
            |t, z| rhs.eval::<NX>(t, z),
            from,
            z_init,
            to,
            &self.breaks,
            opts,
            self.bound,
        )?;
        Ok((Half { dense }, stats))
    }
}

/// Solve the stable inversion problem for `system` and the desired output `traj`.
///
/// See the [module documentation](super) for the two methods. Progress is reported to
/// `observer` after each iteration.
///
/// # Errors
/// [`InversionError`]: invalid options, window or trajectory; non-hyperbolic zero dynamics
/// ([`InversionError::Split`]); divergence ([`InversionError::Diverged`], with the iteration and
/// the last change); the iteration cap ([`InversionError::IterationCap`]) unless
/// `accept_unconverged`; a failed replay.
pub fn invert<S, const NW: usize, const NX: usize>(
    system: &S,
    traj: &Trajectory,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, NW, NX>, InversionError>
where
    S: NormalForm<NW, NX> + Clone,
{
    let problem = PicardProblem::new::<NX>(system, traj, opts)?;
    let ns = problem.n_stable();
    let [ta, tb] = problem.window;
    let (_, _, fwd_from, fwd_to) = problem.spans();
    let grid = named_grid(fwd_from, fwd_to, opts.check_dt, "check_dt")?;
    // Anderson mixing (depth `opts.anderson`) of the stable part on the check grid: the next
    // input is a combination of the last outputs `g_j = G(x_j)` that minimises the linearised
    // residual; depth 0 is the paper's plain Picard iteration `x_{k+1} = g_k`.
    let depth = match opts.method {
        Method::Paper => 0,
        Method::Exact => opts.anderson,
    };
    let mut outputs: Vec<Half<NW>> = Vec::new(); // g_j, newest last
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
    let mut unstable = Half::<NW>::zero();
    for iteration in 1..=opts.max_iterations {
        // Tolerance continuation: early iterations, whose change is large, need no more accuracy
        // than a thousandth of that change; the last ones run at the requested tolerance.
        let rtol_k = if opts.continuation {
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
        };
        let (u, stats_b) = problem
            .half_sweep::<NX>(Part::Unstable, source, &int_opts)
            .map_err(|f| diverged(iteration, last_change, "backward", f))?;
        total += stats_b;
        unstable = u;
        // Step 3: the stable part, forward in time, from z1 = 0.
        let (new_stable, stats_f) = problem
            .half_sweep::<NX>(Part::Stable, Mixture::single(&unstable), &int_opts)
            .map_err(|f| diverged(iteration, last_change, "forward", f))?;
        total += stats_f;

        // Step 4: the change ||g_k - x_k||_inf of z1 on the grid. The samples of g_k are kept
        // for the next x; the residual g_k - x_k only at the Anderson points.
        let mut change = 0.0f64;
        let mut scale = 0.0f64;
        let mut hint = 0;
        let mut g = spare.pop().unwrap_or_default();
        g.clear();
        g.reserve(grid.len() * ns);
        let mut f = Vec::with_capacity(grid.len().div_ceil(stride) * ns);
        for (k, (&t, x)) in grid
            .iter()
            .zip(x_samples.chunks_exact(ns.max(1)))
            .enumerate()
        {
            let z = new_stable.at(t, &mut hint);
            let picked = k % stride == 0;
            let z = &z.as_slice()[..ns];
            g.extend_from_slice(z);
            for (&zi, &xi) in z.iter().zip(x) {
                let d = zi - xi;
                change = change.max(d.abs());
                scale = scale.max(zi.abs());
                if picked {
                    f.push(d);
                }
            }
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
        if observer
            .observe(&IterationInfo {
                iteration,
                change,
                rhs_evals: total.rhs_evals,
            })
            .is_break()
        {
            return Err(InversionError::Cancelled { iteration });
        }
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

    let stable = outputs.pop().unwrap_or_default();
    let mut inv = StableInverse {
        integrator: problem.integrator,
        method: opts.method,
        trajectory: *traj,
        t_start: ta,
        t_end: tb,
        iterations: changes.len(),
        termination,
        changes,
        rhs_evals: total.rhs_evals,
        steps: total.accepted,
        replay_max_error: None,
        replay_rhs_evals: 0,
        check_dt: opts.check_dt,
        u_max: std::sync::OnceLock::new(),
        t_matrix: problem.split0.t,
        n_stable: ns,
        system: system.clone(),
        w0: problem.w0,
        stable,
        unstable,
    };
    if opts.replay {
        let (err, evals) = replay(
            &inv,
            opts.replay_rtol,
            opts.replay_atol * problem.small,
            opts.check_dt,
        )?;
        inv.replay_max_error = Some(err);
        inv.replay_rhs_evals = evals;
    }
    Ok(inv)
}

/// Integrate the plant open loop from the desired state at the window start with `u_d(t)`, and
/// return the maximum `|y - y_d|` (at every accepted step and on a grid of spacing `check_dt`)
/// and the number of right-hand-side evaluations. The plant is integrated with DOP853 (at the
/// replay's tight tolerances it needs a fraction of DOPRI5's evaluations), whatever integrator
/// the sweeps used.
///
/// # Errors
/// [`InversionError::Replay`] if the integration fails.
pub fn replay<S, const NW: usize, const NX: usize>(
    inv: &StableInverse<S, NW, NX>,
    rtol: f64,
    atol: f64,
    check_dt: f64,
) -> Result<(f64, usize), InversionError>
where
    S: NormalForm<NW, NX>,
{
    let x0 = inv.eval(inv.t_start)?.x;
    let system = inv.system();
    let traj = inv.trajectory;
    let opts = Options {
        rtol,
        atol,
        max_steps: 1_000_000,
        dense: false,
        ..Options::default()
    };
    let mut hint = EvalHint::default();
    let f = |t: f64, x: &SVector<f64, NX>| -> SVector<f64, NX> {
        let w = inv.w_hint(t, &mut hint);
        let yd = traj.eval(t);
        match system
            .internal(&w, &yd)
            .and_then(|(_, u)| system.plant_rhs(x, u))
        {
            Ok(dx) => dx,
            Err(_) => SVector::<f64, NX>::from_element(f64::NAN),
        }
    };
    // |y - y_d| at every step end and at the check-grid times inside each step, read from the
    // step's own dense record (no stored solution, no second pass).
    let grid = named_grid(inv.t_start, inv.t_end, check_dt, "check_dt")?;
    let mut next = 0;
    let mut err = 0.0f64;
    let sol = dop853(
        f,
        inv.t_start,
        x0,
        inv.t_end,
        &traj.breakpoints(),
        &opts,
        |step: &DenseStep<Const<NX>, 8>| {
            let t_new = step.t_new();
            while next < grid.len() && grid[next] <= t_new {
                let x = step.eval(grid[next]);
                err = err.max((system.output(&x) - traj.eval(grid[next]).y).abs());
                next += 1;
            }
            let x = step.eval(t_new);
            err = err.max((system.output(&x) - traj.eval(t_new).y).abs());
            Control::Continue
        },
    )
    .map_err(InversionError::Replay)?;
    Ok((err, sol.stats.rhs_evals))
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
fn anderson_coefficients(picked: &[Vec<f64>]) -> Vec<f64> {
    let m = picked.len();
    if m <= 1 {
        return vec![1.0; m];
    }
    let last = &picked[m - 1];
    // Differences d_i = f_{i+1} - f_i; minimise ||f_k - D gamma||.
    let n = m - 1;
    let d: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            picked[i + 1]
                .iter()
                .zip(&picked[i])
                .map(|(a, b)| a - b)
                .collect()
        })
        .collect();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = d[i].iter().zip(&d[j]).map(|(x, y)| x * y).sum();
        }
        b[i] = d[i].iter().zip(last).map(|(x, y)| x * y).sum();
    }
    let reg = 1e-12
        * (0..n)
            .map(|i| a[(i, i)])
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
    for i in 0..n {
        a[(i, i)] += reg;
    }
    let Some(gamma) = a.lu().solve(&b) else {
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
