//! The boundary value problem (19)-(20) in split coordinates, ready for sweeps: the paper's
//! steps 2 and 3, the window and the boundary conditions.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector, U1};

use super::options::STIFF;
use super::solution::{Half, HalfDense, Tail};
use super::{Integrator, InversionError, InversionOptions, Method};
use crate::integrate::{dop853, dopri5, Control, DenseStep, IntegrateError, Options, Stats};
use crate::linalg::{Split, SplitError};
use crate::reference::{check_reference, integration_breakpoints, Reference};
use crate::system::{NormalForm, SystemError, MAX_ORDER};

/// The ratio `atol / rtol` of the default tolerances, the loosest the continuation allows.
const ATOL_PER_RTOL: f64 = 1e-2;

/// Why a sweep ended early.
pub(crate) enum SweepFailure {
    Integrate(IntegrateError),
    Blowup { t: f64 },
}

/// Grid samples taken during a sweep: the first `components` components of the state at each
/// time of `grid`, appended to `out`, from each step's own record.
pub(crate) struct GridSampler<'g> {
    pub(crate) grid: &'g [f64],
    pub(crate) components: usize,
    pub(crate) out: &'g mut Vec<f64>,
    next: usize,
}

impl<'g> GridSampler<'g> {
    /// Sample `grid` (increasing) into `out` (cleared).
    pub(crate) fn new(grid: &'g [f64], components: usize, out: &'g mut Vec<f64>) -> Self {
        out.clear();
        out.reserve(grid.len() * components);
        Self {
            grid,
            components,
            out,
            next: 0,
        }
    }

    /// The grid times before the step's end (a time at a step boundary belongs to the step that
    /// starts there, as in the dense output's lookup; the last one is read from the dense output
    /// after the sweep).
    #[inline]
    fn step<D: Dim, const K: usize>(&mut self, step: &DenseStep<D, K>)
    where
        DefaultAllocator: Allocator<D>,
    {
        let t_new = step.t_new();
        while self.next < self.grid.len() && self.grid[self.next] < t_new {
            let z = step.eval(self.grid[self.next]);
            self.out.extend_from_slice(&z.as_slice()[..self.components]);
            self.next += 1;
        }
    }

    /// The grid times not sampled yet, read from `half`.
    pub(crate) fn finish<D: Dim>(&mut self, half: &Half<D>)
    where
        DefaultAllocator: Allocator<D>,
    {
        let mut hint = half.len().saturating_sub(1);
        while self.next < self.grid.len() {
            let z = half.at(self.grid[self.next], &mut hint);
            self.out.extend_from_slice(&z.as_slice()[..self.components]);
            self.next += 1;
        }
    }
}

/// The sweep's step callback: samples the grid (if asked), and ends the sweep as a blow-up when
/// `|y|_inf > bound` at a step's end.
fn within<'a, 'g: 'a, D: Dim, const K: usize>(
    bound: f64,
    mut sampler: Option<&'a mut GridSampler<'g>>,
) -> impl FnMut(&DenseStep<D, K>) -> Control + use<'a, 'g, D, K>
where
    DefaultAllocator: Allocator<D>,
{
    move |step: &DenseStep<D, K>| {
        if let Some(s) = sampler.as_deref_mut() {
            s.step(step);
        }
        if step.end_amax() > bound {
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
fn sweep<D: Dim, F>(
    integrator: Integrator,
    f: F,
    from: f64,
    y0: OVector<f64, D>,
    to: f64,
    breaks: &[f64],
    opts: &Options,
    bound: f64,
    mut sampler: Option<&mut GridSampler<'_>>,
) -> Result<(HalfDense<D>, Stats), SweepFailure>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let opts = Options {
        dense: true,
        ..*opts
    };
    let missing = || SweepFailure::Integrate(IntegrateError::InvalidSpan { t0: from, t1: to });
    let (dense, stopped, t_end, stats) = match integrator {
        Integrator::Dop853 => {
            let sol = dop853(
                f,
                from,
                y0,
                to,
                breaks,
                &opts,
                within(bound, sampler.as_deref_mut()),
            )
            .map_err(SweepFailure::Integrate)?;
            let d = sol.dense.ok_or_else(missing)?;
            (HalfDense::Dop853(d), sol.stopped, sol.t_end, sol.stats)
        }
        Integrator::Rk45 | Integrator::Auto => {
            let sol = dopri5(f, from, y0, to, breaks, &opts, within(bound, sampler))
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

/// `m v` for a small matrix, column by column (vectorises; nalgebra's generic product is not
/// inlined here).
#[inline(always)]
fn mat_vec<D: Dim>(m: &OMatrix<f64, D, D>, v: &OVector<f64, D>) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    let n = v.len();
    let mut out = OVector::<f64, D>::zeros_generic(v.shape_generic().0, U1);
    for j in 0..n {
        let vj = v[j];
        for i in 0..n {
            out[i] += m[(i, j)] * vj;
        }
    }
    out
}

/// A linear combination of sweep results, read like one half: the source of a sweep (one term
/// for plain Picard, several for Anderson mixing).
pub(crate) struct Mixture<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    pub(crate) terms: Vec<(f64, &'a Half<D>, usize)>,
    pub(crate) dim: D,
}

impl<'a, D: Dim> Mixture<'a, D>
where
    DefaultAllocator: Allocator<D>,
{
    pub(crate) fn single(half: &'a Half<D>) -> Self {
        Self {
            terms: vec![(1.0, half, 0)],
            dim: half.outside.shape_generic().0,
        }
    }

    #[inline]
    fn at(&mut self, t: f64) -> OVector<f64, D> {
        match self.terms.as_mut_slice() {
            [(c, half, hint)] if *c == 1.0 => half.at(t, hint),
            terms => {
                let mut acc = OVector::<f64, D>::zeros_generic(self.dim, U1);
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
struct HalfRhs<'a, S: NormalForm, R: ?Sized, D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    system: &'a S,
    reference: &'a R,
    order: usize,
    w0: OVector<f64, D>,
    t: OMatrix<f64, D, D>,
    /// `T^{-1}` with the other half's rows zeroed.
    t_inv_own: OMatrix<f64, D, D>,
    n_stable: usize,
    evolve_stable: bool,
    source: Mixture<'a, D>,
}

impl<S, R> HalfRhs<'_, S, R, S::Internal>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    #[inline]
    fn eval(&mut self, time: f64, z: &OVector<f64, S::Internal>) -> OVector<f64, S::Internal> {
        // The other half from the source, this half from the state.
        let n = z.len();
        let own = if self.evolve_stable {
            0..self.n_stable
        } else {
            self.n_stable..n
        };
        let mut zf = self.source.at(time);
        for i in own {
            zf[i] = z[i];
        }
        let w = &self.w0 + mat_vec(&self.t, &zf);
        match self
            .system
            .internal(&w, &self.reference.jet(time, self.order))
        {
            // `t_inv_own` holds only the evolving half's rows of T^{-1}: the other half's
            // derivative is zero (`0 * dw`, so a non-finite `dw` from the model fails the sweep
            // even where no row evolves).
            Ok((dw, _)) => mat_vec(&self.t_inv_own, &dw),
            Err(_) => {
                OVector::<f64, S::Internal>::from_element_generic(z.shape_generic().0, U1, f64::NAN)
            }
        }
    }
}

pub(crate) fn diverged(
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
    pub(crate) fn sweep_name(self) -> &'static str {
        match self {
            Part::Stable => "forward",
            Part::Unstable => "backward",
        }
    }
}

/// The boundary value problem (19)-(20) in split coordinates, ready for sweeps: the paper's
/// steps 2 and 3 as methods, so that they can be run (and benchmarked) one at a time.
pub struct PicardProblem<'a, S: NormalForm, R: ?Sized>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    pub(crate) system: &'a S,
    pub(crate) reference: &'a R,
    /// The method solved with: `opts.method`, with [`Method::Auto`] resolved
    /// ([`Method::resolve`]).
    pub(crate) method: Method,
    /// `max |lambda|` over the zero dynamics' eigenvalues at both rests.
    pub(crate) fastest: f64,
    pub(crate) integrator: Integrator,
    pub(crate) order: usize,
    pub(crate) split0: Split<S::Internal>,
    pub(crate) split1: Split<S::Internal>,
    pub(crate) w0: OVector<f64, S::Internal>,
    pub(crate) w1: OVector<f64, S::Internal>,
    /// Exact method: `z2(tb) = K z1(tb) + k0`.
    end_map: Option<(DMatrix<f64>, DVector<f64>)>,
    /// The split coordinates of the final equilibrium, `T0^{-1} (w1* - w0*)`.
    pub(crate) z_end: OVector<f64, S::Internal>,
    pub(crate) breaks: Vec<f64>,
    pub(crate) window: [f64; 2],
    pub(crate) note: Option<String>,
    /// Where results are shown by default: the window, or for exact tails the transition
    /// padded until the tails have decayed to `tail_tol`.
    pub(crate) output_window: [f64; 2],
    pub(crate) bound: f64,
    pub(crate) tol: f64,
    pub(crate) small: f64,
    base: Options,
}

/// The smallest nonzero move the tolerances are scaled to.
const MIN_MOVE: f64 = 1e-280;

/// The split of the zero dynamics at the constant output `c`.
fn split_at<S: NormalForm>(
    system: &S,
    c: f64,
    tol: f64,
) -> Result<Split<S::Internal>, InversionError>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let a = system.linearisation(c).map_err(SystemError::new)?;
    Split::new(&a, tol).map_err(|error| InversionError::Split { at: c, error })
}

impl<'a, S, R> PicardProblem<'a, S, R>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// Validate the inputs, split the zero dynamics at the start and the final output, and
    /// size the window.
    ///
    /// # Errors
    /// As [`invert`](super::invert), before any sweep.
    pub fn new(
        system: &'a S,
        reference: &'a R,
        opts: &InversionOptions,
    ) -> Result<Self, InversionError> {
        opts.validate()?;
        let order = system.relative_degree();
        if order > MAX_ORDER {
            return Err(InversionError::RelativeDegree {
                order,
                max: MAX_ORDER,
            });
        }
        check_reference(reference, order)?;
        let (t0, tf) = reference.transition();
        let (c0, c1) = reference.rest();
        // Absolute tolerances hold for moves of 1 or more and shrink with smaller moves,
        // whose solutions are proportionally smaller; the divergence bound grows with larger ones.
        let move_size = (c1 - c0).abs();
        // Below 1e-280 the absolute tolerances would reach the subnormal range.
        if move_size > 0.0 && move_size < MIN_MOVE {
            return Err(crate::reference::ReferenceError::OutOfRange {
                name: "height",
                value: c1 - c0,
                reason: "net moves (y_end - y_start) below 1e-280 are not resolved in f64 (scale the output)",
            }
            .into());
        }
        // A reference that comes back to where it started (no net move) is scaled as a move of
        // 1: its excursion, not its net move, sets the size of the solution.
        let small = if move_size == 0.0 {
            1.0
        } else {
            move_size.clamp(MIN_MOVE, 1.0)
        };
        let split0 = split_at(system, c0, opts.hyperbolicity_tol)?;
        let split1 = split_at(system, c1, opts.hyperbolicity_tol)?;
        let ns = split0.n_stable;
        if split1.n_stable != ns {
            return Err(InversionError::SplitMismatch {
                start: ns,
                end: split1.n_stable,
            });
        }
        let w0 = system.equilibrium(c0).map_err(SystemError::new)?;
        let w1 = system.equilibrium(c1).map_err(SystemError::new)?;
        let (window, note, output_window) = match opts.fixed_window(reference) {
            Some(w) => (w, None, w),
            None => {
                let (w, note) = auto_window(&split0, &split1, t0, tf, opts);
                if system.exact_tails() {
                    // Linear: the tails are exact, the transition is the whole problem; the
                    // padded window is where the output shows the tails. A margin of 1 % keeps
                    // the derivative jumps at t0 and tf off the window's ends (one-sided
                    // evaluation inside the sweeps and the replay).
                    let margin = 0.01 * (tf - t0);
                    ([t0 - margin, tf + margin], note, w)
                } else {
                    (w, note, w)
                }
            }
        };
        if opts.fixed_window(reference).is_none() && !system.exact_tails() {
            slow_zero_dynamics(&split0, c0, true, opts)?;
            slow_zero_dynamics(&split1, c1, false, opts)?;
        }
        let [ta, tb] = window;
        if !(ta <= t0 && tb >= tf && ta < tb) {
            return Err(InversionError::InvalidWindow {
                t_start: ta,
                t_end: tb,
                t0,
                tf,
            });
        }
        let nw = w0.len();
        let defective = |at: f64| InversionError::Split {
            at,
            error: SplitError::Defective {
                condition: f64::INFINITY,
            },
        };
        let dw = DVector::from_fn(nw, |i, _| w0[i] - w1[i]);
        let z_end_full = &split0.t_inv * (&w1 - &w0);
        // End condition of the exact method: L_u(c1) (w(tb) - w*(c1)) = 0 with
        // w = w0 + T1 z1 + T2 z2  =>  z2(tb) = K z1(tb) + k0.
        // The stiffness max |lambda| (tf - t0) decides what `Method::Auto` stands for.
        let fastest = split0
            .eigenvalues
            .iter()
            .chain(&split1.eigenvalues)
            .map(|e| e.re.hypot(e.im))
            .fold(0.0f64, f64::max);
        let stiffness = fastest * (tf - t0);
        let method = opts.method.resolve(system.exact_tails(), stiffness);
        let mut note = note;
        if matches!(method, Method::Exact | Method::Paper) && stiffness > STIFF {
            add_note(&mut note, stiff_note(fastest, tf - t0, SPECTRAL_HINT));
        }
        let end_map = match method {
            Method::Paper => None,
            Method::Auto | Method::Exact | Method::Spectral => {
                let lu = split1.unstable_rows();
                let t1 = DMatrix::from_fn(nw, ns, |i, j| split0.t[(i, j)]);
                let t2 = DMatrix::from_fn(nw, nw - ns, |i, j| split0.t[(i, ns + j)]);
                let m_inv = (&lu * &t2).try_inverse().ok_or_else(|| defective(c1))?;
                Some((-&m_inv * (&lu * &t1), -&m_inv * (&lu * dw)))
            }
        };
        // The paper's method: z2 = (unstable coordinates of the final equilibrium) from tf on.
        let z_end =
            OVector::<f64, S::Internal>::from_fn_generic(w0.shape_generic().0, U1, |i, _| {
                if i < ns {
                    0.0
                } else {
                    z_end_full[i]
                }
            });
        Ok(Self {
            system,
            reference,
            method,
            fastest,
            integrator: opts.integrator.resolve(method),
            order,
            split0,
            split1,
            w0,
            w1,
            end_map,
            z_end,
            breaks: integration_breakpoints(reference, order),
            window,
            note,
            output_window,
            // A linear plant's zero dynamics are linear: its sweeps and its collocation solve
            // cannot diverge, and the size of its internal state (in the user's units, not
            // the output's) says nothing about a failure.
            bound: if system.exact_tails() {
                f64::INFINITY
            } else {
                opts.divergence_bound * move_size.max(1.0)
            },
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

    /// The exact method's end condition `z2(t_end) = K z1(t_end) + k0` as `(K, k0)` (`None`
    /// for the paper's method).
    pub(crate) fn end_map(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.end_map.clone()
    }

    /// Number of stable coordinates `z1`.
    pub fn n_stable(&self) -> usize {
        self.split0.n_stable
    }

    /// The window `[t_start, t_end]` of the sweeps.
    pub fn window(&self) -> [f64; 2] {
        self.window
    }

    /// Where results are shown by default: the window, except for a plant with exact tails
    /// (linear), whose window is the transition (with 1 % margins) and whose output range extends it until the
    /// tails have decayed to `tail_tol`.
    pub fn output_window(&self) -> [f64; 2] {
        self.output_window
    }

    /// The integrator options at relative tolerance `rtol`: the absolute tolerance scaled
    /// alike, but never looser than `ATOL_PER_RTOL * rtol` (scaled to the move) where the
    /// requested pair has a larger ratio (a tight `rtol` with the default `atol` would otherwise
    /// loosen `atol` to 1e-4 at the continuation's start, and to 1e12 for `rtol = 1e-30`).
    pub fn options_at(&self, rtol: f64) -> Options {
        let loosened = self.base.atol * rtol / self.base.rtol;
        let cap = (ATOL_PER_RTOL * rtol * self.small).max(self.base.atol);
        Options {
            rtol,
            atol: loosened.min(cap),
            ..self.base
        }
    }

    /// `(backward from, backward to, forward from, forward to)`.
    pub(crate) fn spans(&self) -> (f64, f64, f64, f64) {
        let [ta, tb] = self.window;
        let (t0, tf) = self.reference.transition();
        match self.method {
            Method::Paper => (tf, ta, t0, tb),
            Method::Auto | Method::Exact | Method::Spectral => (tb, ta, ta, tb),
        }
    }

    /// A zero half of the right dimension.
    pub fn zero_half(&self) -> Half<S::Internal> {
        Half::zero(self.w0.shape_generic().0)
    }

    /// One sweep: [`Part::Unstable`] is step 2 (the unstable part `z2` backward in time, with
    /// `source`, the previous `z1`, fixed), [`Part::Stable`] step 3 (the stable part `z1`
    /// forward in time from `z1 = 0`, with `source`, the new `z2`, fixed).
    ///
    /// # Errors
    /// [`InversionError::Sweep`] or [`InversionError::Diverged`] (iteration 0) if the sweep
    /// fails or leaves the divergence bound.
    pub fn sweep(
        &self,
        part: Part,
        source: &Half<S::Internal>,
        opts: &Options,
    ) -> Result<(Half<S::Internal>, Stats), InversionError> {
        self.half_sweep(part, Mixture::single(source), opts, None)
            .map_err(|f| diverged(0, f64::INFINITY, part.sweep_name(), f))
    }

    /// The right-hand side of one half, reading the other from `source`.
    fn half_rhs<'s>(
        &'s self,
        evolve_stable: bool,
        source: Mixture<'s, S::Internal>,
    ) -> HalfRhs<'s, S, R, S::Internal> {
        let dim = self.w0.shape_generic().0;
        HalfRhs {
            system: self.system,
            reference: self.reference,
            order: self.order,
            w0: self.w0.clone(),
            t: self.split0.t.clone(),
            t_inv_own: OMatrix::<f64, S::Internal, S::Internal>::from_fn_generic(
                dim,
                dim,
                |i, j| {
                    if (i < self.split0.n_stable) == evolve_stable {
                        self.split0.t_inv[(i, j)]
                    } else {
                        0.0
                    }
                },
            ),
            n_stable: self.split0.n_stable,
            evolve_stable,
            source,
        }
    }

    /// One sweep from `source`; with `sampler`, the grid samples of the new half too.
    pub(crate) fn half_sweep<'s>(
        &'s self,
        part: Part,
        mut source: Mixture<'s, S::Internal>,
        opts: &Options,
        mut sampler: Option<&mut GridSampler<'_>>,
    ) -> Result<(Half<S::Internal>, Stats), SweepFailure> {
        let ns = self.split0.n_stable;
        let nw = self.w0.len();
        let (bwd_from, bwd_to, fwd_from, fwd_to) = self.spans();
        let mut z_init = OVector::<f64, S::Internal>::zeros_generic(self.w0.shape_generic().0, U1);
        let mut outside = z_init.clone();
        let (from, to) = match part {
            Part::Stable => (fwd_from, fwd_to),
            Part::Unstable => {
                match &self.end_map {
                    Some((k, k0)) => {
                        let z1 = source.at(bwd_from);
                        let z2 = k * DVector::from_fn(ns, |i, _| z1[i]) + k0;
                        for i in 0..nw - ns {
                            z_init[ns + i] = z2[i];
                        }
                    }
                    None => {
                        // The paper's z2(tf) = 0, with respect to the final equilibrium.
                        z_init.clone_from(&self.z_end);
                        outside.clone_from(&self.z_end);
                    }
                }
                (bwd_from, bwd_to)
            }
        };
        let mut rhs = self.half_rhs(part == Part::Stable, source);
        // The other half is frozen at zero (its derivative vanishes): the error norm averages
        // over the evolving half only, so that the sweep honours the requested tolerance.
        let own = match part {
            Part::Stable => ns,
            Part::Unstable => nw - ns,
        };
        let opts = Options {
            norm_components: Some(own),
            ..*opts
        };
        let (dense, stats) = sweep(
            self.integrator,
            |t, z| rhs.eval(t, z),
            from,
            z_init,
            to,
            &self.breaks,
            &opts,
            self.bound,
            sampler.as_deref_mut(),
        )?;
        let half = Half { dense, outside };
        if let Some(s) = sampler {
            s.finish(&half);
        }
        Ok((half, stats))
    }

    /// The tails outside the window, from the solution's values at its edges.
    pub(crate) fn tails(
        &self,
        w_start: &OVector<f64, S::Internal>,
        w_end: &OVector<f64, S::Internal>,
    ) -> (Tail, Tail) {
        let [ta, tb] = self.window;
        let to_d = |v: &OVector<f64, S::Internal>| DVector::from_fn(v.len(), |i, _| v[i]);
        // Before: the unstable coordinates at the start output.
        let z0 = &self.split0.t_inv * (w_start - &self.w0);
        let ns0 = self.split0.n_stable;
        let before = Tail {
            w_eq: to_d(&self.w0),
            basis: self.split0.unstable_columns(),
            block: self.split0.unstable_block(),
            sizes: block_sizes(&self.split0.eigenvalues[ns0..]),
            z: DVector::from_fn(self.split0.n_unstable(), |i, _| z0[ns0 + i]),
            edge: ta,
        };
        // After: the stable coordinates at the final output.
        let z1 = &self.split1.t_inv * (w_end - &self.w1);
        let after = Tail {
            w_eq: to_d(&self.w1),
            basis: self.split1.stable_columns(),
            block: self.split1.stable_block(),
            sizes: block_sizes(&self.split1.eigenvalues[..self.split1.n_stable]),
            z: DVector::from_fn(self.split1.n_stable, |i, _| z1[i]),
            edge: tb,
        };
        (before, after)
    }
}

/// The sizes of the real modal blocks of a group of the split's eigenvalues (a complex pair,
/// listed `+im` then `-im`, is one block of 2).
fn block_sizes(eigenvalues: &[crate::linalg::split::Eigenvalue]) -> Vec<usize> {
    let mut sizes = Vec::with_capacity(eigenvalues.len());
    let mut i = 0;
    while i < eigenvalues.len() {
        let pair = eigenvalues[i].im != 0.0 && i + 1 < eigenvalues.len();
        sizes.push(if pair { 2 } else { 1 });
        i += if pair { 2 } else { 1 };
    }
    sizes
}

/// [`InversionError::SlowZeroDynamics`] if the slowest unstable eigenvalue of `split` (`before`
/// the move) or its slowest stable one (after it) decays by less than half over `max_padding`.
fn slow_zero_dynamics<D: Dim>(
    split: &Split<D>,
    at: f64,
    before: bool,
    opts: &InversionOptions,
) -> Result<(), InversionError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let slowest = split
        .eigenvalues
        .iter()
        .filter(|e| if before { e.re > 0.0 } else { e.re < 0.0 })
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()));
    match slowest {
        Some(e) if e.re.abs() * opts.max_padding < std::f64::consts::LN_2 => {
            Err(InversionError::SlowZeroDynamics {
                at,
                re: e.re,
                im: e.im,
                max_padding: opts.max_padding,
                needed: (1.0 / opts.tail_tol).ln() / e.re.abs(),
            })
        }
        _ => Ok(()),
    }
}

/// The automatic window: the transition padded by the decay times of the slowest unstable
/// mode at the start and the slowest stable mode at the end, capped.
fn auto_window<D: Dim>(
    split0: &Split<D>,
    split1: &Split<D>,
    t0: f64,
    tf: f64,
    opts: &InversionOptions,
) -> ([f64; 2], Option<String>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let decay = (1.0 / opts.tail_tol).ln();
    let mut notes = Vec::new();
    let mut pad = |rate: Option<f64>, side: &str, kind: &str| -> f64 {
        let Some(rate) = rate else { return 0.0 };
        let need = decay / rate;
        if need > opts.max_padding {
            notes.push(format!(
                "the {side} padding is capped at max_padding = {} s: the slowest {kind} zero-dynamics eigenvalue (|Re| = {rate:.4e}) needs {need:.4e} s for tails below tail_tol = {:e}; the tail there is about {:.1e} of its size at the transition (raise max_padding or give window = [a, b])",
                opts.max_padding,
                opts.tail_tol,
                (-rate * opts.max_padding).exp()
            ));
            opts.max_padding
        } else {
            need
        }
    };
    let before = pad(split0.slowest_unstable_rate(), "start", "unstable");
    let after = pad(split1.slowest_stable_rate(), "end", "stable");
    let note = (!notes.is_empty()).then(|| notes.join("; "));
    ([t0 - before, tf + after], note)
}

/// Append `text` to a result's note (`"; "` between notes).
pub(crate) fn add_note(note: &mut Option<String>, text: String) {
    match note {
        Some(n) => {
            n.push_str("; ");
            n.push_str(&text);
        }
        None => *note = Some(text),
    }
}

/// The note of sweeps on zero dynamics too stiff for them ([`STIFF`]): the fastest
/// eigenvalue's size `fastest` over a transition of `transition` s, with what to do: `hint`.
pub(crate) fn stiff_note(fastest: f64, transition: f64, hint: &str) -> String {
    format!(
        "the zero dynamics are stiff for explicit sweeps (max |lambda| = {fastest:.3e} over a {transition:.3e} s transition, stiffness {:.3e} > {STIFF}): their error estimate does not control u_d there, which may be off by percents; {hint}",
        fastest * transition
    )
}

/// [`stiff_note`]'s hint where the spectral method can be asked for.
pub(crate) const SPECTRAL_HINT: &str =
    "method = \"spectral\" (or \"auto\") solves it by collocation, which is not step-limited";
