//! The receding-horizon preview inverse of any plant in normal form (nonlinear included),
//! offline: block by block, the exact inverse of `y_d` known up to `t + T` only, its unstable
//! part closed at the horizon.

use nalgebra::allocator::Allocator;
use nalgebra::{DVector, DefaultAllocator};

use super::PreviewError;
use crate::inversion::{
    invert, invert_from, EvalHint, InversionError, InversionOptions, Method, NoObserver, Start,
};
use crate::reference::Reference;
use crate::system::{Jet, NormalForm, SystemError};

/// The most blocks of one receding-horizon run (each is an exact inversion).
pub const MAX_BLOCKS: usize = 100_000;

/// The receding-horizon input beside the exact stable inverse's.
#[derive(Debug, Clone, PartialEq)]
pub struct RecedingHorizon {
    /// The preview `T` (s).
    pub preview: f64,
    /// The block length (s): the inputs of `[t_b, t_b + block)` come from one inversion.
    pub block: f64,
    /// The sample times (the blocks' starts and `samples_per_block - 1` times in each).
    pub t: Vec<f64>,
    /// `y_d(t)`.
    pub y_d: Vec<f64>,
    /// `u_T(t)`: from the inversion of the block holding `t`.
    pub u: Vec<f64>,
    /// `u_d(t)` of the exact stable inverse (the whole future of `y_d`).
    pub u_exact: Vec<f64>,
    /// The exact inversions run (blocks whose horizon reaches the move; before it the input is
    /// the rest input, with no inversion).
    pub inversions: usize,
}

impl RecedingHorizon {
    /// `max |u_T - u_d|` over the samples.
    pub fn max_error(&self) -> f64 {
        self.u
            .iter()
            .zip(&self.u_exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    /// `max |u_T - u_d| / max |u_d|`.
    pub fn relative_error(&self) -> f64 {
        let peak = self.u_exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
        self.max_error() / peak
    }
}

/// What a block knows of the reference: `y_d` on `(-inf, horizon]`, at rest at
/// `y_d(horizon)` beyond. Its inversion runs on a window that ends at `horizon`, where the
/// exact method closes the unstable part (the unstable coordinates of `w - w*(y_d(horizon))`
/// zero); the held part beyond is only the tails'. On that window it is as smooth as `y_d`,
/// which is the smoothness it reports (the jump of the derivatives at `horizon` is a
/// breakpoint, at the window's end).
#[derive(Debug)]
struct Known<'a, R: ?Sized> {
    inner: &'a R,
    horizon: f64,
}

impl<R: ?Sized> Clone for Known<'_, R> {
    fn clone(&self) -> Self {
        Self {
            inner: self.inner,
            horizon: self.horizon,
        }
    }
}

impl<R: Reference + ?Sized> Reference for Known<'_, R> {
    fn jet(&self, t: f64, order: usize) -> Jet {
        if t <= self.horizon {
            self.inner.jet(t, order)
        } else {
            Jet::constant(self.inner.y(self.horizon), order)
        }
    }
    fn max_order(&self) -> usize {
        self.inner.max_order()
    }
    fn smoothness(&self) -> usize {
        self.inner.smoothness()
    }
    fn breakpoints(&self, order: usize) -> Vec<f64> {
        let mut b: Vec<f64> = self
            .inner
            .breakpoints(order)
            .into_iter()
            .filter(|t| *t < self.horizon)
            .collect();
        b.push(self.horizon);
        b
    }
    fn rest(&self) -> (f64, f64) {
        (self.inner.rest().0, self.inner.y(self.horizon))
    }
    fn transition(&self) -> (f64, f64) {
        let (t0, tf) = self.inner.transition();
        (t0, tf.min(self.horizon))
    }
}

/// The input of a plant in normal form computed with a finite preview of `preview` seconds,
/// block by block (a receding horizon), beside the exact stable inverse's.
///
/// The exact inverse of `reference` is computed first; its output window `[t_a, t_b]` (its
/// window, or for a linear plant the transition padded until the exact tails decayed) sets the
/// blocks, `[t_a + k block, t_a + (k + 1) block)` up to `t_b`. For the block starting at `t_k`
/// the reference is known on `(-inf, t_k + T]`: the exact solver
/// ([`invert`], `options`' method) solves the boundary value problem on the window
/// `[t_k, t_k + T]`, the stable part starting from the one the previous block computed at
/// `t_k` (carried, as an online controller would: [`Past::Carried`]; the first block that
/// sees the move starts from rest at the exact inverse's window start `t_w`; see
/// [`receding_horizon_with`] to recompute it from the past instead) and the unstable part
/// closed at the horizon `t_k + T` (its coordinates relative to the rest at `y_d(t_k + T)`,
/// in the linearisation there, are zero: the reference held beyond). The inputs at
/// `samples_per_block` equally spaced times of the block are taken from that solution. A block
/// whose horizon ends before the move starts knows only the rest: its input is the rest input.
/// Once the horizon passes the end of the move the blocks equal the exact inverse up to the
/// closing (the linearised stable manifold at the end, a second-order difference).
///
/// The error decays like `e^{-sigma T}`, `sigma` the smallest real part of the unstable
/// zeros (of the linearisation along the move).
///
/// # Errors
/// [`PreviewError::InvalidDuration`] for a preview that is not finite and positive,
/// [`PreviewError::InvalidBlock`] for a block that is not in `(0, preview]` (a block's inputs
/// must all lie before its horizon), [`PreviewError::TooManyTimes`] for more than
/// [`MAX_BLOCKS`] blocks, more than [`MAX_TIMES`](super::MAX_TIMES) samples or
/// `samples_per_block` 0; [`PreviewError::Inversion`] for an error of
/// the exact solver (on the full reference or on a block).
pub fn receding_horizon<S, R>(
    system: &S,
    reference: &R,
    preview: f64,
    block: f64,
    samples_per_block: usize,
    options: &InversionOptions,
) -> Result<RecedingHorizon, PreviewError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    receding_horizon_with(
        system,
        reference,
        preview,
        block,
        samples_per_block,
        options,
        Past::Carried,
    )
}

/// How a block of the receding horizon knows the stable part at its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Past {
    /// Carried from the previous block, as an online controller holds it: the block solves on
    /// `[t_k, t_k + T]` only, from the previous block's stable part at `t_k`, so a block costs
    /// the same wherever it lies. The default.
    #[default]
    Carried,
    /// Recomputed from the known past: the block solves on `[t_w, t_k + T]` from rest at the
    /// window's start `t_w`, so its stable part at `t_k` is the one the whole known past drives
    /// with the unstable part closed at this block's horizon (a block costs more the later it
    /// lies).
    Recomputed,
}

/// [`receding_horizon`] with the stable part at each block's start carried or recomputed
/// ([`Past`]).
///
/// A carried stable part needs a solver that starts from a given stable part: the exact
/// sweeps or the spectral collocation (`auto`, `exact`, `spectral`). With the paper's method
/// (whose stable sweep starts at `t0`) and for linear zero dynamics solved by exponential
/// convolution (`modal`, where the stable part at `t_k` is the causal convolution of the past
/// and does not depend on the horizon: carried and recomputed are the same numbers), each
/// block is recomputed.
///
/// # Errors
/// As [`receding_horizon`].
pub fn receding_horizon_with<S, R>(
    system: &S,
    reference: &R,
    preview: f64,
    block: f64,
    samples_per_block: usize,
    options: &InversionOptions,
    past: Past,
) -> Result<RecedingHorizon, PreviewError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    if !(preview.is_finite() && preview > 0.0) {
        return Err(PreviewError::InvalidDuration { value: preview });
    }
    if !(block.is_finite() && block > 0.0 && block <= preview) {
        return Err(PreviewError::InvalidBlock { block, preview });
    }
    if samples_per_block == 0 {
        return Err(PreviewError::TooManyTimes {
            count: 0,
            max: MAX_BLOCKS,
        });
    }
    let exact = invert(system, reference, options, &mut NoObserver)?;
    // The blocks cover the output window (for a linear plant, whose tails are exact, the
    // transition padded until they decayed); each block solves on `[window start, horizon]`.
    let ta = exact.window()[0];
    let [first, last] = exact.output_window;
    let count = ((last - first) / block).ceil();
    if count.is_nan() || count > MAX_BLOCKS as f64 {
        return Err(PreviewError::TooManyTimes {
            count: count as u64,
            max: MAX_BLOCKS,
        });
    }
    let count = count as usize;
    if count.saturating_mul(samples_per_block) > super::MAX_TIMES {
        return Err(PreviewError::TooManyTimes {
            count: count.saturating_mul(samples_per_block) as u64,
            max: super::MAX_TIMES,
        });
    }
    let (t0, _) = reference.transition();
    let c0 = reference.rest().0;
    let r = system.relative_degree();
    let w_rest = system
        .equilibrium(c0)
        .map_err(|e| InversionError::from(SystemError::new(e)))?;
    let (_, u_rest) = system
        .internal(&w_rest, &Jet::constant(c0, r))
        .map_err(|e| InversionError::from(SystemError::new(e)))?;
    let n = count * samples_per_block;
    let mut out = RecedingHorizon {
        preview,
        block,
        t: Vec::with_capacity(n),
        y_d: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        u_exact: Vec::with_capacity(n),
        inversions: 0,
    };
    let step = block / samples_per_block as f64;
    let carry = past == Past::Carried && !matches!(exact.method, Method::Modal | Method::Paper);
    // The stable part at the next block's start, once a block has been inverted.
    let mut carried: Option<Start> = None;
    for k in 0..count {
        let start = first + k as f64 * block;
        let horizon = start + preview;
        let times: Vec<f64> = (0..samples_per_block)
            .map(|i| start + i as f64 * step)
            .collect();
        for p in exact.points_at(&times)? {
            out.u_exact.push(p.u);
        }
        if horizon <= t0 {
            out.u.extend(std::iter::repeat_n(u_rest, times.len()));
        } else {
            let known = Known {
                inner: reference,
                horizon,
            };
            let given = carried.take();
            let opts = InversionOptions {
                window: Some([given.as_ref().map_or(ta, |g| g.time), horizon]),
                padding: None,
                ..*options
            };
            let sol = invert_from(system, &known, &opts, given, &mut NoObserver)?;
            out.inversions += 1;
            for p in sol.points_at(&times)? {
                out.u.push(p.u);
            }
            if carry && k + 1 < count {
                let next = first + (k + 1) as f64 * block;
                let z = sol.z_hint(next, &mut EvalHint::default());
                carried = Some(Start {
                    time: next,
                    z1: DVector::from_fn(sol.n_stable, |i, _| z[i]),
                });
            }
        }
        out.y_d.extend(times.iter().map(|&t| reference.y(t)));
        out.t.extend(times);
    }
    Ok(out)
}
