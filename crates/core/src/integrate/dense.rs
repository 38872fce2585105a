//! Dense output: Hairer's continuous extensions of DOPRI5 (4th order) and DOP853 (7th order),
//! stored step by step.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

use super::IntegrateError;

/// Relative slack (of the span length) accepted at the ends of a dense solution.
const SLACK_REL: f64 = 1e-12;

/// One accepted step's dense-output record: Hairer's continuous extension in the nested form
/// shared by DOPRI5 (`CONTD5`, 4th order, `K = 5`) and DOP853 (`CONTD8`, 7th order, `K = 8`):
///
/// ```text
/// y(t_old + θh) = r0 + θ (r1 + (1-θ) (r2 + θ (r3 + (1-θ) (r4 + θ (r5 + (1-θ) (r6 + θ r7))))))
/// ```
///
/// truncated after `r_{K-1}`, with `θ ∈ [0, 1]` and `h` signed (negative backward). Both
/// start `r0 = y_old`, `r1 = y_new - y_old`, `r2 = h f_old - r1`, `r3 = r1 - h f_new - r2`, so the
/// extension interpolates `y` and `f` at both ends of the step (C¹ across steps); the further
/// coefficients are the methods' own combinations of the stages.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseStep<D: Dim, const K: usize = 5>
where
    DefaultAllocator: Allocator<D>,
{
    /// Time at the start of the step.
    pub t_old: f64,
    /// Signed step size (`t_new - t_old` up to rounding).
    pub h: f64,
    /// Coefficients `r0..r_{K-1}` of the continuous extension (see the type's docs).
    pub r: [OVector<f64, D>; K],
}

impl<D: Dim, const K: usize> DenseStep<D, K>
where
    DefaultAllocator: Allocator<D>,
{
    /// Evaluate the continuous extension at `t` (not range checked; meaningful for
    /// `t` between `t_old` and `t_old + h`).
    ///
    /// The nested form is expanded into `y = sum_j b_j(θ) r_j` with the scalar weights
    /// `b_0 = 1`, `b_j = b_{j-1} m_{j-1}` (`m_j = θ` for even `j`, `1-θ` for odd `j`), all in
    /// `[0, 1]`, and the sum is taken in two independent halves: the same polynomial, but its
    /// vector operations no longer wait on one another (Horner's rule chains `K - 1` dependent
    /// multiply-adds over the whole state, and every evaluation of a sweep waits on this read).
    #[inline(always)]
    pub fn eval(&self, t: f64) -> OVector<f64, D> {
        const { assert!(K >= 1, "a dense record has at least one coefficient") };
        let theta = (t - self.t_old) / self.h;
        let th1 = 1.0 - theta;
        let mut b = [1.0; K];
        for j in 1..K {
            b[j] = b[j - 1] * if (j - 1) % 2 == 0 { theta } else { th1 };
        }
        // Even terms into `out`, odd ones into `odd`, each in increasing order.
        let mut out = self.r[0].clone();
        let mut odd = OVector::<f64, D>::zeros_generic(out.shape_generic().0, U1);
        let n = out.len();
        // Indexed: the iterator form (zip, enumerate, skip) measured 7 % slower on the whole
        // inversion.
        #[allow(clippy::needless_range_loop)]
        for j in 1..K {
            let (rj, bj) = (&self.r[j], b[j]);
            let acc = if j % 2 == 0 { &mut out } else { &mut odd };
            for i in 0..n {
                acc[i] += bj * rj[i];
            }
        }
        out + odd
    }

    /// `max |y_i|` at the end of the step, `t_old + h`: there the continuous extension is
    /// `r0 + r1` (every later weight has a factor `1 - θ`).
    #[inline(always)]
    pub fn end_amax(&self) -> f64 {
        const { assert!(K >= 2, "a step's record has y_old and y_new - y_old") };
        self.r[0]
            .iter()
            .zip(self.r[1].iter())
            .fold(0.0f64, |m, (a, b)| m.max((a + b).abs()))
    }

    /// The end time `t_old + h` of the step.
    #[inline(always)]
    pub fn t_new(&self) -> f64 {
        self.t_old + self.h
    }
}

/// What an integrator hands the per-step callback: one accepted step from `t_old` with
/// signed step `h`, and its continuous extension. Implemented by [`DenseStep`] (DOPRI5, DOP853)
/// and [`RodasStep`](super::RodasStep) (RODAS4), so that code sampling a solution inside
/// the steps works with either integrator.
pub trait StepRecord<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Time at the start of the step.
    fn t_old(&self) -> f64;
    /// Signed step size.
    fn h(&self) -> f64;
    /// End of the step, `t_old + h` (up to the rounding of the last step onto `t1`).
    #[inline(always)]
    fn t_new(&self) -> f64 {
        self.t_old() + self.h()
    }
    /// The continuous extension at `t` (meaningful between `t_old` and `t_old + h`).
    fn eval(&self, t: f64) -> OVector<f64, D>;
}

impl<D: Dim, const K: usize> StepRecord<D> for DenseStep<D, K>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline(always)]
    fn t_old(&self) -> f64 {
        self.t_old
    }
    #[inline(always)]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline(always)]
    fn eval(&self, t: f64) -> OVector<f64, D> {
        DenseStep::eval(self, t)
    }
}

/// Dense solution over a span, steps stored in integration order (forward or backward).
///
/// Built by [`dopri5`](super::dopri5) (`K = 5`) or [`dop853`](super::dop853) (`K = 8`) and
/// their variants when [`Options::dense`](super::Options::dense) is set; it always holds at
/// least one step.
/// Step start times are also kept in a contiguous array so that the binary search
/// touches little memory.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseSolution<D: Dim, const K: usize = 5>
where
    DefaultAllocator: Allocator<D>,
{
    steps: Vec<DenseStep<D, K>>,
    /// `steps[i].t_old`, contiguous for the search.
    t_olds: Vec<f64>,
    t_start: f64,
    t_end: f64,
    dir: f64,
    /// The state dimension (for the NaN vector of an empty solution).
    dim: D,
}

impl<D: Dim, const K: usize> DenseSolution<D, K>
where
    DefaultAllocator: Allocator<D>,
{
    /// Empty solution of states of dimension `dim`, starting at `t_start`, running in
    /// direction `dir` (+1/-1).
    pub(crate) fn with_capacity(t_start: f64, dir: f64, capacity: usize, dim: D) -> Self {
        Self {
            steps: Vec::with_capacity(capacity),
            t_olds: Vec::with_capacity(capacity),
            t_start,
            t_end: t_start,
            dir,
            dim,
        }
    }

    /// Reserve room for `additional` more steps.
    pub(crate) fn reserve(&mut self, additional: usize) {
        self.steps.reserve(additional);
        self.t_olds.reserve(additional);
    }

    /// Append one accepted step ending at `t_new`.
    #[inline]
    pub(crate) fn push(&mut self, step: DenseStep<D, K>, t_new: f64) {
        self.t_olds.push(step.t_old);
        self.steps.push(step);
        self.t_end = t_new;
    }

    /// Time where the integration started.
    #[inline]
    pub fn t_start(&self) -> f64 {
        self.t_start
    }

    /// Time where the integration ended (`t1`, or where it was stopped).
    #[inline]
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// Number of stored steps.
    #[inline]
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// `true` if no step is stored (never the case for a solution returned by the
    /// integrators).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The stored steps, in integration order.
    #[inline]
    pub fn steps(&self) -> &[DenseStep<D, K>] {
        &self.steps
    }

    /// `+1.0` for a forward solution (`t_end > t_start`), `-1.0` for a backward one.
    #[inline]
    pub fn direction(&self) -> f64 {
        self.dir
    }

    /// Slack accepted beyond the ends: `1e-12` of the span plus a few ulps of the end
    /// times.
    #[inline]
    fn slack(&self) -> f64 {
        SLACK_REL * (self.t_end - self.t_start).abs()
            + 4.0 * f64::EPSILON * self.t_start.abs().max(self.t_end.abs())
    }

    /// `(min, max)` of the span.
    #[inline(always)]
    fn bounds(&self) -> (f64, f64) {
        if self.dir > 0.0 {
            (self.t_start, self.t_end)
        } else {
            (self.t_end, self.t_start)
        }
    }

    /// `true` iff `t` lies in the closed span (either direction), widened by a slack of
    /// `1e-12` of the span length (plus a few ulps of the end times); exactly the times
    /// at which [`eval`](Self::eval) succeeds. `false` for NaN.
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        let (lo, hi) = self.bounds();
        let s = self.slack();
        t >= lo - s && t <= hi + s
    }

    /// Clamp `t` to the span; NaN stays NaN.
    #[inline(always)]
    fn clamp(&self, t: f64) -> f64 {
        let (lo, hi) = self.bounds();
        if t < lo {
            lo
        } else if t > hi {
            hi
        } else {
            t
        }
    }

    /// Index of the step containing `t` (last step whose start is not after `t` in the
    /// integration direction), by binary search.
    #[inline]
    fn locate(&self, t: f64) -> usize {
        let dir = self.dir;
        self.t_olds
            .partition_point(|&x| dir * (t - x) >= 0.0)
            .saturating_sub(1)
    }

    /// `true` if step `i` (which must exist) contains `t`, consistently with `locate`.
    #[inline(always)]
    fn in_step(&self, i: usize, t: f64) -> bool {
        let dir = self.dir;
        dir * (t - self.t_olds[i]) >= 0.0
            && self
                .t_olds
                .get(i + 1)
                .is_none_or(|&next| dir * (t - next) < 0.0)
    }

    /// Evaluate at `t` (binary search over the steps).
    ///
    /// Errors with [`IntegrateError::OutOfRange`] unless [`contains`](Self::contains)`(t)`;
    /// a `t` within the end slack is clamped to the span.
    pub fn eval(&self, t: f64) -> Result<OVector<f64, D>, IntegrateError> {
        if self.steps.is_empty() || !self.contains(t) {
            return Err(IntegrateError::OutOfRange {
                t,
                t_start: self.t_start,
                t_end: self.t_end,
            });
        }
        let t = self.clamp(t);
        let i = self.locate(t);
        Ok(self.steps[i].eval(t))
    }

    /// Evaluate at `t` with a cursor: `hint` is the index of the step used last time
    /// and is updated. The hinted step and its two neighbours are tried first, so
    /// monotone or nearly monotone queries (in either time direction) cost O(1); other
    /// queries fall back to a binary search. Any `hint` value is accepted.
    ///
    /// `t` is clamped to the span (no error) — for hot loops whose caller already
    /// guaranteed the range. A NaN `t` gives a NaN vector.
    #[inline]
    pub fn eval_hint(&self, t: f64, hint: &mut usize) -> OVector<f64, D> {
        if self.steps.is_empty() {
            return OVector::<f64, D>::from_element_generic(self.dim, U1, f64::NAN);
        }
        let t = self.clamp(t);
        self.steps[self.cursor(t, hint)].eval(t)
    }

    /// Index of the step containing `t` (inside the span; at least one step stored), from
    /// the cursor `hint`, which is updated: the hinted step and its two neighbours first,
    /// else a binary search.
    #[inline(always)]
    fn cursor(&self, t: f64, hint: &mut usize) -> usize {
        let n = self.steps.len();
        let mut i = (*hint).min(n - 1);
        if !self.in_step(i, t) {
            if i + 1 < n && self.in_step(i + 1, t) {
                i += 1;
            } else if i > 0 && self.in_step(i - 1, t) {
                i -= 1;
            } else {
                i = self.locate(t);
            }
        }
        *hint = i;
        i
    }

    /// [`eval_hint`](Self::eval_hint) inside the span, `None` outside it: one range check
    /// (the one of [`contains`](Self::contains)) and a cursor lookup, for hot loops that
    /// treat times outside the span themselves.
    #[inline(always)]
    pub fn get_hint(&self, t: f64, hint: &mut usize) -> Option<OVector<f64, D>> {
        if self.steps.is_empty() {
            return None;
        }
        let (lo, hi) = self.bounds();
        let t = if t >= lo && t <= hi {
            t
        } else if self.contains(t) {
            self.clamp(t)
        } else {
            return None;
        };
        Some(self.steps[self.cursor(t, hint)].eval(t))
    }

    /// Append a contiguous continuation integrated in the same direction: `other` must
    /// start where `self` ends (up to the end slack). Otherwise
    /// [`IntegrateError::InvalidSpan`] with `t0 = self.t_end()` and
    /// `t1 = other.t_start()`, and `self` is unchanged.
    pub fn extend(&mut self, other: DenseSolution<D, K>) -> Result<(), IntegrateError> {
        let gap = (other.t_start - self.t_end).abs();
        let tol = self.slack().max(other.slack());
        let contiguous = gap <= tol; // false for NaN
        if other.dir != self.dir || !contiguous {
            return Err(IntegrateError::InvalidSpan {
                t0: self.t_end,
                t1: other.t_start,
            });
        }
        self.steps.extend_from_slice(&other.steps);
        self.t_olds.extend_from_slice(&other.t_olds);
        if !other.steps.is_empty() {
            self.t_end = other.t_end;
        }
        Ok(())
    }

    /// Values at the requested times (any order; each must satisfy
    /// [`contains`](Self::contains), else [`IntegrateError::OutOfRange`]). Uses a cursor,
    /// so sorted `ts` (either direction) cost O(1) per value.
    pub fn sample(&self, ts: &[f64]) -> Result<Vec<OVector<f64, D>>, IntegrateError> {
        let mut out = Vec::with_capacity(ts.len());
        let mut hint = 0;
        for &t in ts {
            if self.steps.is_empty() || !self.contains(t) {
                return Err(IntegrateError::OutOfRange {
                    t,
                    t_start: self.t_start,
                    t_end: self.t_end,
                });
            }
            out.push(self.eval_hint(t, &mut hint));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Const, SVector};

    /// Hairer's nested (Horner) form, written out as printed in `CONTD5` / `CONTD8`.
    fn nested<const N: usize, const K: usize>(
        s: &DenseStep<Const<N>, K>,
        t: f64,
    ) -> SVector<f64, N> {
        let theta = (t - s.t_old) / s.h;
        let mut out = s.r[K - 1];
        for j in (0..K - 1).rev() {
            let m = if j % 2 == 0 { theta } else { 1.0 - theta };
            out = s.r[j] + out * m;
        }
        out
    }

    fn record<const K: usize>(seed: f64) -> DenseStep<Const<3>, K> {
        DenseStep {
            t_old: 0.3,
            h: -0.07,
            r: std::array::from_fn(|j| {
                SVector::<f64, 3>::from_fn(|i, _| {
                    ((seed + (7 * j + i) as f64) * 1.7).sin() * 10f64.powi(-(j as i32))
                })
            }),
        }
    }

    #[test]
    fn expanded_sum_is_the_nested_form() {
        for seed in 0..5 {
            let (s5, s8) = (record::<5>(seed as f64), record::<8>(seed as f64));
            for k in 0..=20 {
                let t = 0.3 - 0.07 * k as f64 / 20.0;
                assert!(
                    (s5.eval(t) - nested(&s5, t)).amax() < 1e-15,
                    "K = 5, t = {t}"
                );
                assert!(
                    (s8.eval(t) - nested(&s8, t)).amax() < 1e-15,
                    "K = 8, t = {t}"
                );
            }
            // The end's size is the nested form's at θ = 1.
            assert!((s8.end_amax() - nested(&s8, 0.3 - 0.07).amax()).abs() < 1e-15);
            assert!((s5.end_amax() - nested(&s5, 0.3 - 0.07).amax()).abs() < 1e-15);
            // Both ends interpolate: y_old at θ = 0, y_old + r1 at θ = 1.
            assert_eq!(s8.eval(0.3), s8.r[0]);
            assert!((s8.eval(0.3 - 0.07) - (s8.r[0] + s8.r[1])).amax() < 1e-15);
        }
    }

    #[test]
    fn get_hint_is_eval_inside_and_none_outside() {
        let mut d = DenseSolution::<Const<3>, 8>::with_capacity(0.3, -1.0, 2, Const);
        d.push(record::<8>(0.0), 0.23);
        d.push(
            DenseStep {
                t_old: 0.23,
                ..record::<8>(1.0)
            },
            0.16,
        );
        let mut hint = 7; // any hint is accepted
        for &t in &[0.3, 0.25, 0.23, 0.2, 0.16, 0.29, 0.17] {
            assert_eq!(
                d.get_hint(t, &mut hint),
                Some(d.eval(t).unwrap()),
                "t = {t}"
            );
        }
        // Within the end slack: clamped to the end; beyond it, or NaN: none.
        assert_eq!(
            d.get_hint(0.16 - 1e-15, &mut hint),
            Some(d.eval(0.16).unwrap())
        );
        assert_eq!(
            d.get_hint(0.3 + 1e-15, &mut hint),
            Some(d.eval(0.3).unwrap())
        );
        for t in [0.31, 0.15, f64::NAN] {
            assert_eq!(d.get_hint(t, &mut hint), None, "t = {t}");
        }
        let empty = DenseSolution::<Const<3>, 8>::with_capacity(0.0, 1.0, 0, Const);
        assert_eq!(empty.get_hint(0.0, &mut hint), None);
    }
}
