//! A desired output from a closure of the user's.

use super::{check_transition, Reference, ReferenceError};
use crate::system::{Jet, MAX_ORDER};

/// A reference from a closure `f(t, out)` that writes `y_d(t), y_d'(t), .., y_d^(k)(t)` into
/// `out[0..=k]` (`k = out.len() - 1`, at most the declared `max_order`).
///
/// The closure describes the whole real line; the caller declares the transition
/// `[t_first, t_last]` outside of which it is at rest (the rest values are read from the
/// closure there), how smooth it is, and how many derivatives it gives. Derivative jumps
/// are assumed at `t_first` and `t_last` only.
///
/// ```
/// use stinv::reference::{FnReference, Reference};
/// // A cubic rest-to-rest move from 0 to 1 over [0, 1] (C^1; y'' jumps at the ends).
/// let r = FnReference::new(
///     |t: f64, out: &mut [f64]| {
///         let s = t.clamp(0.0, 1.0);
///         let inside = if (0.0..=1.0).contains(&t) { 1.0 } else { 0.0 };
///         let d = [3.0 * s * s - 2.0 * s * s * s, inside * (6.0 * s - 6.0 * s * s), inside * (6.0 - 12.0 * s), inside * -12.0];
///         for (o, v) in out.iter_mut().zip(d) { *o = v; }
///     },
///     0.0, 1.0, 1, 3,
/// )?;
/// assert_eq!(r.rest(), (0.0, 1.0));
/// assert_eq!(r.jet(0.5, 2).as_slice(), &[0.5, 1.5, 0.0]);
/// # Ok::<(), stinv::reference::ReferenceError>(())
/// ```
#[derive(Clone)]
pub struct FnReference<F> {
    f: F,
    t_first: f64,
    t_last: f64,
    rest: (f64, f64),
    smoothness: usize,
    max_order: usize,
}

impl<F: Fn(f64, &mut [f64]) + Send + Sync> FnReference<F> {
    /// A reference from `f`, at rest outside `[t_first, t_last]`, `C^smoothness`, with
    /// derivatives up to `max_order`.
    ///
    /// # Errors
    /// [`ReferenceError::NonFinite`] / [`ReferenceError::EmptyTransition`] for the times,
    /// [`ReferenceError::NonFiniteValue`] if `f` is not finite at the ends,
    /// [`ReferenceError::OutOfRange`] for `smoothness > max_order` or `max_order > 15`.
    pub fn new(
        f: F,
        t_first: f64,
        t_last: f64,
        smoothness: usize,
        max_order: usize,
    ) -> Result<Self, ReferenceError> {
        check_transition(t_first, t_last, 0.0, 0.0)?;
        if max_order > MAX_ORDER {
            return Err(ReferenceError::OutOfRange {
                name: "max_order",
                value: max_order as f64,
                reason: "must be at most 15",
            });
        }
        if smoothness > max_order {
            return Err(ReferenceError::OutOfRange {
                name: "smoothness",
                value: smoothness as f64,
                reason: "cannot exceed max_order",
            });
        }
        let mut a = [0.0];
        let mut b = [0.0];
        f(t_first, &mut a);
        f(t_last, &mut b);
        for (t, v) in [(t_first, a[0]), (t_last, b[0])] {
            if !v.is_finite() {
                return Err(ReferenceError::NonFiniteValue {
                    t,
                    order: 0,
                    value: v,
                });
            }
        }
        Ok(Self {
            f,
            t_first,
            t_last,
            rest: (a[0], b[0]),
            smoothness,
            max_order,
        })
    }
}

impl<F> std::fmt::Debug for FnReference<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FnReference")
            .field("transition", &(self.t_first, self.t_last))
            .field("rest", &self.rest)
            .field("smoothness", &self.smoothness)
            .field("max_order", &self.max_order)
            .finish_non_exhaustive()
    }
}

impl<F: Fn(f64, &mut [f64]) + Send + Sync> Reference for FnReference<F> {
    fn jet(&self, t: f64, order: usize) -> Jet {
        let order = order.min(self.max_order);
        if t <= self.t_first {
            return Jet::constant(self.rest.0, order);
        }
        if t >= self.t_last {
            return Jet::constant(self.rest.1, order);
        }
        Jet::from_fn(order, |v| (self.f)(t, v))
    }

    fn max_order(&self) -> usize {
        self.max_order
    }

    fn smoothness(&self) -> usize {
        self.smoothness
    }

    fn breakpoints(&self, order: usize) -> Vec<f64> {
        if order > self.smoothness {
            vec![self.t_first, self.t_last]
        } else {
            Vec::new()
        }
    }

    fn rest(&self) -> (f64, f64) {
        self.rest
    }

    fn transition(&self) -> (f64, f64) {
        (self.t_first, self.t_last)
    }
}
