//! One sweep of the [`PicardProblem`]: the paper's step 2 (the unstable part `z2` backward in
//! time) or step 3 (the stable part `z1` forward in time), with the other half read from the
//! previous sweeps, integrated by DOPRI5 or DOP853 across the reference's breakpoints, with the
//! check grid sampled from each step's record.

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator, Dim, OMatrix, OVector, U1};

use super::anderson::Mixture;
use super::error::InversionError;
use super::options::Integrator;
use super::problem::{Part, PicardProblem};
use super::solution::{Half, HalfDense};
use crate::integrate::{dop853, dopri5, Control, DenseStep, IntegrateError, Options, Stats};
use crate::reference::Reference;
use crate::system::NormalForm;

/// Why a sweep ended early.
pub(crate) enum SweepFailure {
    /// The integrator failed.
    Integrate(IntegrateError),
    /// The state left the divergence bound at `t`.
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

impl SweepFailure {
    /// The error of iteration `iteration` (whose last change was `change`) when its `sweep`
    /// (`"backward"` or `"forward"`) failed.
    pub(crate) fn into_error(
        self,
        iteration: usize,
        change: f64,
        sweep: &'static str,
    ) -> InversionError {
        match self {
            SweepFailure::Integrate(error) => InversionError::Sweep {
                iteration,
                sweep,
                error,
            },
            SweepFailure::Blowup { t } => InversionError::Diverged {
                iteration,
                change,
                reason: format!(
                    "{sweep} sweep left the divergence bound (|z| > divergence_bound x max(1, |height|)) at t = {t}"
                ),
            },
        }
    }
}

impl<S, R> PicardProblem<'_, S, R>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// One sweep: [`Part::Unstable`] is step 2 (the unstable part `z2` backward in time, with
    /// `source`, the previous `z1`, fixed), [`Part::Stable`] step 3 (the stable part `z1`
    /// forward in time from `z1 = 0`, or the stable part given at the window's start, with
    /// `source`, the new `z2`, fixed).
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
            .map_err(|f| f.into_error(0, f64::INFINITY, part.sweep_name()))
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
            Part::Stable => {
                // z1 = 0 at the start (the rest before the move), or the stable part given.
                if let Some(z1) = &self.start {
                    for i in 0..ns {
                        z_init[i] = z1[i];
                    }
                }
                (fwd_from, fwd_to)
            }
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
}
