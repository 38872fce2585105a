//! The explicit Runge-Kutta driver shared by DOPRI5 and DOP853: validation, Hairer's initial
//! step (`HINIT`), the adaptive loop (with the step-size controller of
//! [`controller`](super::controller)), fixed steps, dense records, breakpoints.
//!
//! A method plugs in through [`Scheme`]: its stages, its error norm, its dense record and its
//! controller constants. Everything else (and every error path) is common, so both methods
//! behave identically apart from their formulas.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

use super::controller::{PiConstants, PiLaw, StepController, Verdict};
use super::error::first_non_finite;
use super::{Control, DenseSolution, DenseStep, IntegrateError, Options, Solution, Stats};

/// Bounds of the initial dense-output reservation of an adaptive run.
const DENSE_RESERVE_MIN: usize = 16;
const DENSE_RESERVE_MAX: usize = 512;

/// `base + h * sum_j c[j] * k[j]`, component-wise.
#[inline(always)]
pub(crate) fn comb<D: Dim, const M: usize>(
    base: &OVector<f64, D>,
    h: f64,
    c: [f64; M],
    k: [&OVector<f64, D>; M],
) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    let mut out = base.clone();
    for i in 0..out.len() {
        let mut s = c[0] * k[0][i];
        for j in 1..M {
            s += c[j] * k[j][i];
        }
        out[i] += h * s;
    }
    out
}

/// `h * sum_j c[j] * k[j]`.
#[inline(always)]
pub(crate) fn scaled<D: Dim, const M: usize>(
    h: f64,
    c: [f64; M],
    k: [&OVector<f64, D>; M],
) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D>,
{
    let mut out = OVector::<f64, D>::zeros_generic(k[0].shape_generic().0, U1);
    for i in 0..out.len() {
        let mut s = c[0] * k[0][i];
        for j in 1..M {
            s += c[j] * k[j][i];
        }
        out[i] = h * s;
    }
    out
}

/// `Err(NonFinite)` for the first non-finite component of `v` (every integrator's check of
/// right-hand-side values and new states).
#[inline(always)]
pub(crate) fn check_finite<D: Dim>(t: f64, v: &OVector<f64, D>) -> Result<(), IntegrateError>
where
    DefaultAllocator: Allocator<D>,
{
    match first_non_finite(v.as_slice()) {
        None => Ok(()),
        Some((index, value)) => Err(IntegrateError::NonFinite { t, index, value }),
    }
}

/// Validate a run from `(t0, y0)` to `t1` (options, span, initial state) and return its
/// direction, `+1.0` or `-1.0`: the checks every integrator makes before its first evaluation.
pub(crate) fn validate_run<D: Dim>(
    t0: f64,
    y0: &OVector<f64, D>,
    t1: f64,
    opts: &Options,
) -> Result<f64, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
{
    opts.validate()?;
    let span = (t1 - t0).abs();
    if !(t0.is_finite() && t1.is_finite() && span.is_finite()) || t0 == t1 {
        return Err(IntegrateError::InvalidSpan { t0, t1 });
    }
    if let Some((index, value)) = first_non_finite(y0.as_slice()) {
        return Err(IntegrateError::InvalidInitialState { index, value });
    }
    Ok(if t1 > t0 { 1.0 } else { -1.0 })
}

/// `(1/count) Σi (err_i / (atol + rtol max(|y_i|, |y_new_i|)))²`: the square of the RMS error
/// norm of DOPRI5 and RODAS4 (the square root is folded into the controller's logarithm, off
/// the step's critical path). Summed in four interleaved partial sums, so that the loop
/// vectorises (a single running sum would serialise on the FP-add latency).
#[inline(always)]
pub(crate) fn mean_square<D: Dim>(
    err: &OVector<f64, D>,
    y: &OVector<f64, D>,
    y_new: &OVector<f64, D>,
    atol: f64,
    rtol: f64,
    count: f64,
) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    let n = y.len();
    if n == 0 {
        return 0.0;
    }
    let mut acc = [0.0f64; 4];
    for i in 0..n {
        let sk = atol + rtol * y[i].abs().max(y_new[i].abs());
        let q = err[i] / sk;
        acc[i % 4] += q * q;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) / count
}

/// The RMS error norm's mean over `n` components, or over [`Options::norm_components`] when
/// set (the components outside it carry no error).
#[inline(always)]
pub(crate) fn norm_count(n: usize, opts_count: Option<usize>) -> f64 {
    opts_count.unwrap_or(n).clamp(1, n.max(1)) as f64
}

/// An explicit embedded Runge-Kutta pair with FSAL and a `K`-coefficient continuous extension,
/// on states of dimension `D`. Implemented by [`Dopri5`](super::dopri5::Dopri5) and
/// [`Dop853`](super::dop853::Dop853); everything else is the shared driver.
pub(crate) trait Scheme<D: Dim, const K: usize>
where
    DefaultAllocator: Allocator<D>,
{
    /// What a step keeps of its stages for the error estimate and the dense record.
    type Stages;
    /// Evaluations of `f` per step attempt (FSAL: the first stage is the previous last).
    const STAGE_EVALS: usize;
    /// Evaluations of `f` once a step is accepted ([`Scheme::fsal`]).
    const ACCEPT_EVALS: usize;
    /// Extra evaluations of `f` to build an accepted step's dense record.
    const DENSE_EVALS: usize;
    /// Order used by the initial-step heuristic (`h^ORDER max(|f0|, |f'|) = 0.01`).
    const HINIT_ORDER: i32;
    /// The constants of the step-size controller ([`PiLaw`]).
    const CONTROL: PiConstants;

    /// The stages of a step from `(t, y)`, `k1 = f(t, y)`, signed step `h`; `t_new` is the time
    /// of the `c = 1` stages. `check` sees every rhs value and the new state.
    #[allow(clippy::too_many_arguments)]
    fn stages<F, E, C>(
        f: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        h: f64,
        t_new: f64,
        check: &mut C,
    ) -> Result<Self::Stages, E>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        C: FnMut(f64, &OVector<f64, D>) -> Result<(), E>;

    /// `ln` of the scaled error norm of the step (`-inf` for a zero error), the mean taken over
    /// `count` components.
    fn ln_error(
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Self::Stages,
        atol: f64,
        rtol: f64,
        count: f64,
    ) -> f64;

    /// The new state.
    fn y_new(s: &Self::Stages) -> &OVector<f64, D>;

    /// `f(t_new, y_new)`, the next step's `k1` (after [`Scheme::fsal`]).
    fn k_new(s: &Self::Stages) -> &OVector<f64, D>;

    /// Complete an accepted step: evaluate `f(t_new, y_new)` if the stages did not (DOP853
    /// needs it only for the next step and the dense record, so a rejected step skips it).
    fn fsal<F>(f: &mut F, t_new: f64, s: &mut Self::Stages) -> Result<(), IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>;

    /// The accepted step's dense record (may evaluate `f` [`Self::DENSE_EVALS`] times).
    fn dense<F>(
        f: &mut F,
        t: f64,
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Self::Stages,
    ) -> Result<DenseStep<D, K>, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>;
}

/// Run the pieces of an integration from `(t0, y0)` to `t1` with restarts at `breaks` (every
/// time strictly between `t0` and `t1`, in either direction): `piece(inside, from, y, to,
/// dense)` integrates one piece, with `inside` the one-sided evaluation times at its ends, and
/// appends to `dense`. Stats are summed; a stopped piece ends the whole run. Shared by the
/// explicit methods and RODAS4 (which keeps no dense output).
pub(crate) fn run_pieces<D: Dim, const K: usize, P>(
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    breaks: &[f64],
    mut piece: P,
) -> Result<Solution<D, K>, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
    P: FnMut(
        OneSided,
        f64,
        OVector<f64, D>,
        f64,
        Option<DenseSolution<D, K>>,
    ) -> Result<Solution<D, K>, IntegrateError>,
{
    let dir = if t1 >= t0 { 1.0 } else { -1.0 };
    let mut t = t0;
    let mut y = y0;
    let mut stats = Stats::default();
    let mut dense: Option<DenseSolution<D, K>> = None;
    for stop in piece_ends(t0, t1, breaks, dir) {
        let inside = OneSided::new(t, stop, breaks, dir);
        let sol = piece(inside, t, y, stop, dense.take())?;
        stats += sol.stats;
        dense = sol.dense;
        if sol.stopped {
            return Ok(Solution {
                t_end: sol.t_end,
                y_end: sol.y_end,
                stats,
                dense,
                stopped: true,
            });
        }
        t = stop;
        y = sol.y_end;
    }
    Ok(Solution {
        t_end: t,
        y_end: y,
        stats,
        dense,
        stopped: false,
    })
}

/// An explicit method across breakpoints: restart at every time of `breaks` strictly between
/// `t0` and `t1`, in either direction; dense outputs concatenated, stats summed, `on_step` sees
/// every accepted step and may stop the whole run. The right-hand side is evaluated one-sidedly
/// at breaks (see [`OneSided`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn piecewise<M, D: Dim, const K: usize, F, S>(
    mut f: F,
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    breaks: &[f64],
    opts: &Options,
    mut on_step: S,
) -> Result<Solution<D, K>, IntegrateError>
where
    M: Scheme<D, K>,
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    S: FnMut(&DenseStep<D, K>) -> Control,
{
    // Validate once, up front, also when there are breaks.
    validate_run(t0, &y0, t1, opts)?;
    run_pieces(t0, y0, t1, breaks, |inside, from, y, to, dense| {
        // Each piece appends its steps to the dense output of the previous ones (no copies).
        integrate_piece::<M, D, K, _, _>(
            |tt: f64, yy: &OVector<f64, D>| f(inside.at(tt), yy),
            from,
            y,
            to,
            opts,
            &mut on_step,
            dense,
        )
    })
}

/// One piece: evaluate `f(t0, y0)` and run adaptively or with fixed steps, appending the dense
/// output (if kept) to `dense` when given: a continuation that must end where `dense` ends, in
/// the same direction (the caller's guarantee).
fn integrate_piece<M, D: Dim, const K: usize, F, S>(
    mut f: F,
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    opts: &Options,
    stop: &mut S,
    dense: Option<DenseSolution<D, K>>,
) -> Result<Solution<D, K>, IntegrateError>
where
    M: Scheme<D, K>,
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    S: FnMut(&DenseStep<D, K>) -> Control,
{
    let dir = validate_run(t0, &y0, t1, opts)?;
    let span = (t1 - t0).abs();
    let k1 = f(t0, &y0);
    check_finite(t0, &k1)?;
    let run = Run::<D, K> {
        t: t0,
        y: y0,
        k1,
        t1,
        dir,
        stats: Stats {
            rhs_evals: 1,
            ..Stats::default()
        },
        dense: dense.filter(|_| opts.dense),
    };
    match opts.fixed_step {
        Some(h) => run.fixed::<M, F, S>(&mut f, stop, h, span, opts),
        None => run.adaptive::<M, F, S>(&mut f, stop, span, opts),
    }
}

/// State of a run in progress.
struct Run<D: Dim, const K: usize>
where
    DefaultAllocator: Allocator<D>,
{
    t: f64,
    y: OVector<f64, D>,
    k1: OVector<f64, D>,
    t1: f64,
    dir: f64,
    stats: Stats,
    dense: Option<DenseSolution<D, K>>,
}

impl<D: Dim, const K: usize> Run<D, K>
where
    DefaultAllocator: Allocator<D>,
{
    fn finish(self, stopped: bool) -> Solution<D, K> {
        Solution {
            t_end: self.t,
            y_end: self.y,
            stats: self.stats,
            dense: self.dense,
            stopped,
        }
    }

    /// Record an accepted step of signed size `h` ending at `t_new`, advance, and ask
    /// the step callback.
    #[inline(always)]
    fn accept<M, F, S>(
        &mut self,
        f: &mut F,
        h: f64,
        t_new: f64,
        mut s: M::Stages,
        stop: &mut S,
    ) -> Result<Control, IntegrateError>
    where
        M: Scheme<D, K>,
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        S: FnMut(&DenseStep<D, K>) -> Control,
    {
        self.stats.accepted += 1;
        self.stats.rhs_evals += M::ACCEPT_EVALS;
        M::fsal(f, t_new, &mut s)?;
        self.stats.rhs_evals += M::DENSE_EVALS;
        let record = M::dense(f, self.t, h, &self.y, &self.k1, &s)?;
        self.t = t_new;
        self.y = M::y_new(&s).clone();
        self.k1 = M::k_new(&s).clone();
        let control = stop(&record);
        if let Some(d) = self.dense.as_mut() {
            d.push(record, t_new);
        }
        Ok(control)
    }

    fn adaptive<M, F, S>(
        mut self,
        f: &mut F,
        stop: &mut S,
        span: f64,
        opts: &Options,
    ) -> Result<Solution<D, K>, IntegrateError>
    where
        M: Scheme<D, K>,
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        S: FnMut(&DenseStep<D, K>) -> Control,
    {
        let (rtol, atol) = (opts.rtol, opts.atol);
        let count = norm_count(self.y.len(), opts.norm_components);
        // `h` is a magnitude throughout; `dir * h` is the signed step.
        let mut control = StepController::start(PiLaw::new(M::CONTROL), opts, span, |h_max| {
            self.stats.rhs_evals += 1;
            hinit(
                f,
                self.t,
                &self.y,
                &self.k1,
                self.t1,
                self.dir,
                h_max,
                atol,
                rtol,
                M::HINIT_ORDER,
            )
        })?;
        if opts.dense {
            let h = control.h();
            let est = if h > 0.0 {
                (span / h).ceil() as usize
            } else {
                0
            };
            let cap = est
                .clamp(DENSE_RESERVE_MIN, DENSE_RESERVE_MAX)
                .min(opts.max_steps);
            if self.dense.is_none() {
                self.dense = Some(DenseSolution::with_capacity(
                    self.t,
                    self.dir,
                    cap,
                    self.y.shape_generic().0,
                ));
            }
        }
        let mut check = check_finite::<D>;
        loop {
            let (h, t_new, last) = control.attempt(
                self.stats.accepted + self.stats.rejected,
                opts.max_steps,
                self.t,
                self.t1,
                self.dir,
            )?;
            let hs = self.dir * h;
            let s = M::stages(f, self.t, &self.y, &self.k1, hs, t_new, &mut check)?;
            self.stats.rhs_evals += M::STAGE_EVALS;
            // The PI law works on ln(err): ln(0) = -inf; a NaN/inf norm is rejected.
            let ln_err = M::ln_error(hs, &self.y, &self.k1, &s, atol, rtol, count);
            match control.judge(ln_err, self.t, self.dir)? {
                Verdict::Accept { next } => {
                    if self.accept::<M, F, S>(f, hs, t_new, s, stop)? == Control::Stop {
                        return Ok(self.finish(true));
                    }
                    if last {
                        return Ok(self.finish(false));
                    }
                    control.advance(next, self.t, self.dir)?;
                }
                Verdict::Reject => self.stats.rejected += 1,
            }
        }
    }

    fn fixed<M, F, S>(
        mut self,
        f: &mut F,
        stop: &mut S,
        h: f64,
        span: f64,
        opts: &Options,
    ) -> Result<Solution<D, K>, IntegrateError>
    where
        M: Scheme<D, K>,
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        S: FnMut(&DenseStep<D, K>) -> Control,
    {
        let n = fixed_step_count(span, h);
        let t0 = self.t;
        if opts.dense {
            let cap = n.min(opts.max_steps);
            match self.dense.as_mut() {
                Some(d) => d.reserve(cap),
                None => {
                    self.dense = Some(DenseSolution::with_capacity(
                        t0,
                        self.dir,
                        cap,
                        self.y.shape_generic().0,
                    ))
                }
            }
        }
        let mut check = check_finite::<D>;
        for i in 1..=n {
            let (t_new, hs) = fixed_attempt(
                self.stats.accepted,
                opts.max_steps,
                (t0, self.t, self.t1),
                self.dir,
                (i, n, h),
            )?;
            let s = M::stages(f, self.t, &self.y, &self.k1, hs, t_new, &mut check)?;
            self.stats.rhs_evals += M::STAGE_EVALS;
            if self.accept::<M, F, S>(f, hs, t_new, s, stop)? == Control::Stop {
                return Ok(self.finish(true));
            }
        }
        Ok(self.finish(false))
    }
}

/// The ends of the pieces of a run from `t0` to `t1` (direction `dir`) with restarts at `breaks`:
/// the breaks strictly inside, in integration order and without repeats, then `t1`.
pub(crate) fn piece_ends(t0: f64, t1: f64, breaks: &[f64], dir: f64) -> Vec<f64> {
    let mut stops: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|b| (b - t0) * dir > 0.0 && (t1 - b) * dir > 0.0)
        .collect();
    stops.sort_by(|a, b| (a * dir).total_cmp(&(b * dir)));
    stops.dedup(); // a repeated breakpoint is one restart, not an empty piece
    stops.push(t1);
    stops
}

/// One-sided evaluation on a piece `[a, b]` (integration direction `dir`): an end that is a
/// break is moved one ulp into the piece, so that a right-hand side that jumps there (say a
/// trajectory's jerk at `t0`) is evaluated on the piece's own side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OneSided {
    a: f64,
    b: f64,
    a_eval: f64,
    b_eval: f64,
}

impl OneSided {
    /// The evaluation times of the ends of `[a, b]`.
    pub(crate) fn new(a: f64, b: f64, breaks: &[f64], dir: f64) -> Self {
        let is_break = |x: f64| breaks.contains(&x);
        Self {
            a,
            b,
            a_eval: if is_break(a) { next_toward(a, dir) } else { a },
            b_eval: if is_break(b) { next_toward(b, -dir) } else { b },
        }
    }

    /// The time at which to evaluate for the integration time `t`.
    #[inline(always)]
    pub(crate) fn at(&self, t: f64) -> f64 {
        if t == self.a {
            self.a_eval
        } else if t == self.b {
            self.b_eval
        } else {
            t
        }
    }
}

/// The neighbour of `x` one ulp away in direction `dir` (`+1`: towards `+inf`).
pub(crate) fn next_toward(x: f64, dir: f64) -> f64 {
    if x == 0.0 {
        let tiny = f64::from_bits(1);
        return if dir > 0.0 { tiny } else { -tiny };
    }
    let bits = x.to_bits();
    // Away from zero increments the magnitude bits, towards zero decrements them.
    let away = (x > 0.0) == (dir > 0.0);
    f64::from_bits(if away { bits + 1 } else { bits - 1 })
}

/// The next adaptive step attempt of magnitude `h` from `t` towards `t1` (direction `dir`), after
/// `attempts` attempts: [`IntegrateError::TooManySteps`] once `max_steps` attempts are spent,
/// [`IntegrateError::StepSizeTooSmall`] when `h` no longer advances `t` (or is NaN); otherwise
/// `(h, t_new, last)`, where the last step lands exactly on `t1` (stretched by up to 1 % rather
/// than leave a sliver).
pub(crate) fn next_attempt(
    attempts: usize,
    max_steps: usize,
    t: f64,
    t1: f64,
    dir: f64,
    h: f64,
) -> Result<(f64, f64, bool), IntegrateError> {
    if attempts >= max_steps {
        return Err(IntegrateError::TooManySteps { t, max_steps });
    }
    let advances = 0.1 * h > t.abs() * f64::EPSILON; // false for NaN
    if !advances {
        return Err(IntegrateError::StepSizeTooSmall { t, h: dir * h });
    }
    let remaining = (t1 - t) * dir;
    if 1.01 * h >= remaining {
        Ok((remaining, t1, true))
    } else {
        Ok((h, t + dir * h, false))
    }
}

/// Step `i` of `n` fixed steps of magnitude `h` from `t0` (now at `t`, towards `t1`): the grid
/// time `t0 + i h` (no accumulated drift; the last one is exactly `t1`) and the signed step from
/// `t`, or [`IntegrateError::TooManySteps`] / [`IntegrateError::StepSizeTooSmall`].
pub(crate) fn fixed_attempt(
    accepted: usize,
    max_steps: usize,
    (t0, t, t1): (f64, f64, f64),
    dir: f64,
    (i, n, h): (usize, usize, f64),
) -> Result<(f64, f64), IntegrateError> {
    if accepted >= max_steps {
        return Err(IntegrateError::TooManySteps { t, max_steps });
    }
    let t_new = if i == n {
        t1
    } else {
        t0 + dir * (i as f64 * h)
    };
    let hs = t_new - t;
    let advances = 0.1 * hs.abs() > t.abs() * f64::EPSILON;
    if !advances {
        return Err(IntegrateError::StepSizeTooSmall { t, h: hs });
    }
    Ok((t_new, hs))
}

/// A proposed step magnitude, or [`IntegrateError::StepSizeTooSmall`] (at `t`, signed by `dir`)
/// if it is below `h_min` or NaN.
pub(crate) fn proposed_step(h: f64, h_min: f64, t: f64, dir: f64) -> Result<f64, IntegrateError> {
    if h >= h_min {
        Ok(h)
    } else {
        Err(IntegrateError::StepSizeTooSmall { t, h: dir * h })
    }
}

/// Number of fixed steps of magnitude `h` covering `span`: `span / h` rounded up, except
/// that a ratio within `1e-9` (relative) of an integer counts as that integer (no
/// sliver step from rounding). At least 1.
pub(crate) fn fixed_step_count(span: f64, h: f64) -> usize {
    let ratio = span / h;
    if ratio <= 1.0 {
        return 1;
    }
    let r = ratio.round();
    let n = if (ratio - r).abs() <= 1e-9 * r {
        r
    } else {
        ratio.ceil()
    };
    // Saturating float -> int conversion; max_steps bounds the loop anyway.
    n as usize
}

/// Hairer's HINIT: initial step magnitude from `f0 = f(t0, y0)` and one explicit Euler
/// trial evaluation, such that `h^order * max(||f0||, ||f'||) = 0.01`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn hinit<D: Dim, F>(
    f: &mut F,
    t0: f64,
    y0: &OVector<f64, D>,
    f0: &OVector<f64, D>,
    t1: f64,
    dir: f64,
    h_max: f64,
    atol: f64,
    rtol: f64,
    order: i32,
) -> Result<f64, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let n = y0.len();
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..n {
        let sk = atol + rtol * y0[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y0[i] / sk).powi(2);
    }
    let mut h: f64 = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    let t = if h >= (t1 - t0).abs() {
        t1
    } else {
        t0 + dir * h
    };
    let y1 = comb(y0, dir * h, [1.0], [f0]);
    let f1 = f(t, &y1);
    check_finite(t, &f1)?;
    let mut der2 = 0.0;
    for i in 0..n {
        let sk = atol + rtol * y0[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / f64::from(order))
    };
    Ok((100.0 * h).min(h1).min(h_max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_step_count_rounding() {
        assert_eq!(fixed_step_count(1.0, 0.1), 10);
        assert_eq!(fixed_step_count(1.0, 0.3), 4);
        assert_eq!(fixed_step_count(1.0, 2.0), 1);
        assert_eq!(fixed_step_count(2.5, 0.5), 5);
    }
}
