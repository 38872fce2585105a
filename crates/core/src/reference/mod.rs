//! Desired outputs `y_d(t)` with analytic derivatives of any order: what the inversion and the
//! closed loops track.
//!
//! A [`Reference`] gives the jet `(y_d, .., y_d^(k))` at any time, says how smooth it is
//! (`C^k`) and where a derivative jumps (the integrators restart there), and rests before and
//! after a transition. Implementations:
//!
//! * [`PaperTrajectory`], section 4 of the paper: `y_d = start + h (s - sin(2 pi s) / (2 pi))`,
//!   `s = (t - t0) / (tf - t0)`, which is `C^2`;
//! * [`RestToRest`]: the rest-to-rest polynomial of degree `2k + 1` with `k` vanishing
//!   derivatives at both ends, `C^k` (`k = 3` is the septic
//!   `35 s^4 - 84 s^5 + 70 s^6 - 20 s^7`);
//! * [`SampledReference`]: samples `(t_i, y_i)`, through the interpolating spline of odd degree
//!   (quintic by default), at rest at both ends;
//! * [`SampleSequence`]: raw samples `y[k]` at a discrete plant's `dt`, without a spline;
//! * [`FnReference`]: a closure of the user's;
//! * [`Trajectory`]: any of the built-in ones by name, as configuration files and the Python
//!   package describe them.
//!
//! A system of relative degree `r` needs `y_d^(r)` (for the input) and a `C^(r-1)` reference
//! (for a continuous state): [`check_reference`] says so, naming the shortfall.

mod closure;
mod paper;
mod polynomial;
mod sequence;
pub mod smoothing;
mod spline;
mod trajectory;

pub use closure::FnReference;
pub use paper::PaperTrajectory;
pub use polynomial::RestToRest;
pub use sequence::{parse_sequence_csv, SampleSequence, MAX_SEQUENCE};
pub use spline::{spline_fits, SampledReference, DEFAULT_DEGREE};
pub use trajectory::{Trajectory, TrajectorySpec, KINDS};

use crate::system::{Jet, MAX_ORDER};

/// Errors of building or using a reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// A non-finite value.
    #[error("trajectory {name} = {value} is not finite")]
    NonFinite {
        /// Field name.
        name: &'static str,
        /// Value.
        value: f64,
    },
    /// `tf <= t0`.
    #[error("trajectory needs tf > t0, got t0 = {t0}, tf = {tf}")]
    EmptyTransition {
        /// Start of the transition.
        t0: f64,
        /// End of the transition.
        tf: f64,
    },
    /// Unknown kind name.
    #[error("unknown trajectory kind '{name}' (expected one of {})", KINDS.join(", "))]
    UnknownKind {
        /// The name given.
        name: String,
    },
    /// A field that the kind does not take.
    #[error("trajectory kind '{kind}' does not take '{field}'")]
    UnusedField {
        /// The kind.
        kind: String,
        /// The field given.
        field: &'static str,
    },
    /// A field that the kind needs.
    #[error("trajectory kind '{kind}' needs '{field}'")]
    MissingField {
        /// The kind.
        kind: String,
        /// The field missing.
        field: &'static str,
    },
    /// An out-of-range smoothness or degree.
    #[error("trajectory {name} = {} is out of range: {reason}", crate::display::Short(*value))]
    OutOfRange {
        /// The field.
        name: &'static str,
        /// The value.
        value: f64,
        /// The constraint.
        reason: &'static str,
    },
    /// A sequence of samples (`kind = "sequence"`) given to a continuous plant.
    #[error("a sequence of samples (kind = \"sequence\", dt = {dt}) is for a discrete plant; a continuous plant needs a reference with derivatives (kind = \"samples\" fits a spline through samples)")]
    SequenceForContinuous {
        /// The sequence's sample time.
        dt: f64,
    },
    /// A sequence whose sample time is not the discrete plant's.
    #[error("the sequence's dt = {sequence} is not the plant's dt = {plant}")]
    SequenceDt {
        /// The sequence's sample time.
        sequence: f64,
        /// The plant's.
        plant: f64,
    },
    /// The reference is not smooth enough for the system's relative degree.
    #[error("the reference is C^{smoothness} with derivatives up to order {max_order}, but a system of relative degree {relative_degree} needs a C^{} reference with derivatives up to order {relative_degree} (choose a smoother reference, e.g. kind = \"polynomial\" with smoothness = {relative_degree})", relative_degree.saturating_sub(1))]
    NotSmoothEnough {
        /// The relative degree of the system.
        relative_degree: usize,
        /// `k` of `C^k`.
        smoothness: usize,
        /// The highest derivative available.
        max_order: usize,
    },
    /// The user's function returned a non-finite value.
    #[error("the reference's derivative of order {order} at t = {t} is {value}")]
    NonFiniteValue {
        /// The time.
        t: f64,
        /// The derivative's order.
        order: usize,
        /// The value.
        value: f64,
    },
    /// Samples that are not strictly increasing in time.
    #[error("sample times must increase strictly: t[{index}] = {t} after t[{}] = {previous}", index - 1)]
    Unsorted {
        /// The index of the offending time.
        index: usize,
        /// Its value.
        t: f64,
        /// The previous time.
        previous: f64,
    },
    /// A `file` of samples that was not read in: only a configuration loaded from a file
    /// reads one (`Config::from_file`).
    #[error("file = \"{file}\" is read when the configuration is loaded from a file; from a string, give the samples as values")]
    UnreadFile {
        /// The file named.
        file: String,
    },
    /// A line of a CSV file of samples that cannot be read ([`parse_sequence_csv`]).
    #[error("samples CSV, line {line}: {message}")]
    SamplesCsv {
        /// The line (from 1).
        line: usize,
        /// What is wrong, with the text.
        message: String,
    },
    /// A non-finite sample.
    #[error("sample {index} is not finite: {name} = {value}")]
    NonFiniteSample {
        /// The index.
        index: usize,
        /// `"t"` or `"y"`.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// Too few samples for the spline.
    #[error(
        "{got} samples are too few for a spline of degree {degree} (it needs at least {needed})"
    )]
    TooFewSamples {
        /// The number given.
        got: usize,
        /// The number needed.
        needed: usize,
        /// The spline degree.
        degree: usize,
    },
    /// Sample arrays of different lengths.
    #[error("sample times and values differ in length: {t} times, {y} values")]
    LengthMismatch {
        /// Number of times.
        t: usize,
        /// Number of values.
        y: usize,
    },
    /// The spline's linear system could not be solved (degenerate sample spacing).
    #[error("the spline through the samples cannot be built: {reason}")]
    Spline {
        /// What failed.
        reason: String,
    },
    /// The fit or the smoothing of a sampled reference was stopped by the check of
    /// [`with_interrupt`] (Ctrl-C in Python).
    #[error("interrupted while fitting the sampled reference")]
    Interrupted,
}

thread_local! {
    static INTERRUPT: std::cell::RefCell<Option<Box<dyn FnMut() -> bool>>> =
        const { std::cell::RefCell::new(None) };
}

/// Run `f` with `check` consulted by the long loops of sampled references on this thread (the
/// spline fit and the smoothing, every 65,536 samples): once it returns `true`, they stop with
/// [`ReferenceError::Interrupted`]. A front end passes its signal check (Python's Ctrl-C);
/// without one nothing is checked.
pub fn with_interrupt<T>(check: impl FnMut() -> bool + 'static, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Box<dyn FnMut() -> bool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            INTERRUPT.with(|slot| *slot.borrow_mut() = previous);
        }
    }
    let previous = INTERRUPT.with(|slot| slot.borrow_mut().replace(Box::new(check)));
    let _restore = Restore(previous);
    f()
}

/// Whether the check of [`with_interrupt`] asks to stop (`false` without one).
pub(crate) fn interrupted() -> bool {
    INTERRUPT.with(|slot| slot.borrow_mut().as_mut().is_some_and(|check| check()))
}

/// A desired output `y_d(t)`, defined for every `t`, at rest outside its transition.
pub trait Reference: std::fmt::Debug + Send + Sync {
    /// `(y_d, y_d', .., y_d^(order))` at `t` (`order` at most [`max_order`](Self::max_order)
    /// and [`MAX_ORDER`]; higher derivatives are returned as zero). At a breakpoint the value
    /// is either side's: the integrators evaluate one-sidedly there.
    fn jet(&self, t: f64, order: usize) -> Jet;

    /// The highest derivative the reference can give (piecewise continuous).
    fn max_order(&self) -> usize;

    /// `k` such that `y_d` is `C^k` on the whole real line (joins to the rest values included).
    fn smoothness(&self) -> usize;

    /// The sorted times where some derivative of order at most `order` jumps (the integrators
    /// restart there).
    fn breakpoints(&self, order: usize) -> Vec<f64>;

    /// The rest values `(y_d(-inf), y_d(+inf))`.
    fn rest(&self) -> (f64, f64);

    /// `[t_first, t_last]`: `y_d` is constant before `t_first` and after `t_last`.
    fn transition(&self) -> (f64, f64);

    /// `y_d(t)`.
    fn y(&self, t: f64) -> f64 {
        self.jet(t, 0).y()
    }

    /// The sample time of a raw sequence of samples ([`SampleSequence`]), which only a
    /// discrete plant of the same `dt` takes; `None` (the default) for a reference defined at
    /// every time.
    fn sample_time(&self) -> Option<f64> {
        None
    }

    /// Append `y_d(t_first + k dt)`, `k = 0..count`, to `out` (the samples of a discrete
    /// plant; implementations may batch them).
    fn sample_uniform(&self, t_first: f64, dt: f64, count: usize, out: &mut Vec<f64>) {
        out.extend((0..count).map(|k| self.y(t_first + k as f64 * dt)));
    }

    /// `Some(d)` when `y_d` is a polynomial of degree at most `d` between consecutive
    /// [`breakpoints`](Self::breakpoints)`(d)` of its transition, with [`jet`](Self::jet)
    /// exact up to order `d` (a linear plant's inverse is then solved in closed form); `None`
    /// (the default) otherwise.
    fn polynomial_degree(&self) -> Option<usize> {
        None
    }
}

impl<R: Reference + ?Sized> Reference for &R {
    fn jet(&self, t: f64, order: usize) -> Jet {
        (**self).jet(t, order)
    }
    fn max_order(&self) -> usize {
        (**self).max_order()
    }
    fn smoothness(&self) -> usize {
        (**self).smoothness()
    }
    fn y(&self, t: f64) -> f64 {
        (**self).y(t)
    }
    fn sample_uniform(&self, t_first: f64, dt: f64, count: usize, out: &mut Vec<f64>) {
        (**self).sample_uniform(t_first, dt, count, out)
    }
    fn breakpoints(&self, order: usize) -> Vec<f64> {
        (**self).breakpoints(order)
    }
    fn rest(&self) -> (f64, f64) {
        (**self).rest()
    }
    fn transition(&self) -> (f64, f64) {
        (**self).transition()
    }
    fn polynomial_degree(&self) -> Option<usize> {
        (**self).polynomial_degree()
    }
}

/// Error unless `reference` suits a system of relative degree `r`: derivatives up to order
/// `r` (for the input), `C^(r-1)` (for a continuous state), and `r <= MAX_ORDER`.
///
/// # Errors
/// [`ReferenceError::NotSmoothEnough`].
pub fn check_reference<R: Reference + ?Sized>(
    reference: &R,
    r: usize,
) -> Result<(), ReferenceError> {
    if let Some(dt) = reference.sample_time() {
        return Err(ReferenceError::SequenceForContinuous { dt });
    }
    let smoothness = reference.smoothness();
    let max_order = reference.max_order().min(MAX_ORDER);
    if max_order < r || smoothness + 1 < r {
        return Err(ReferenceError::NotSmoothEnough {
            relative_degree: r,
            smoothness,
            max_order,
        });
    }
    Ok(())
}

/// The times where the integrators restart for a system of relative degree `r`: the jumps of
/// derivatives up to order `r + 2`. The right-hand sides of the sweeps, replays and closed
/// loops contain `y_d .. y_d^(r)`; a jump two orders higher still costs an 8th-order method
/// many rejected steps, a restart a few evaluations.
pub fn integration_breakpoints<R: Reference + ?Sized>(reference: &R, r: usize) -> Vec<f64> {
    reference.breakpoints(r + 2)
}

/// Check that `value` is finite, naming it.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ReferenceError::NonFinite { name, value })
    }
}

/// Check a transition `[t0, tf]` with finite `start` and `height`.
pub(crate) fn check_transition(
    t0: f64,
    tf: f64,
    start: f64,
    height: f64,
) -> Result<(), ReferenceError> {
    finite("t0", t0)?;
    finite("tf", tf)?;
    finite("start", start)?;
    finite("height", height)?;
    if tf <= t0 {
        return Err(ReferenceError::EmptyTransition { t0, tf });
    }
    // The end value must be representable too (start = height = 1e308 overflows).
    finite("start + height", start + height)?;
    let rate = height / (tf - t0);
    finite("height / (tf - t0)", rate)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothness_check_names_what_is_missing() {
        let p = PaperTrajectory::new(1.0, 2.0, 0.0, 1.0).unwrap();
        assert!(check_reference(&p, 2).is_ok());
        assert!(check_reference(&p, 3).is_ok()); // C^2 with y''' piecewise: state continuous
        let e = check_reference(&p, 4).unwrap_err();
        assert!(matches!(
            e,
            ReferenceError::NotSmoothEnough {
                relative_degree: 4,
                smoothness: 2,
                ..
            }
        ));
        assert!(e.to_string().contains("C^3"), "{e}");
    }

    #[test]
    fn transitions_are_checked() {
        assert!(matches!(
            check_transition(0.0, 1.0, 1e308, 1e308),
            Err(ReferenceError::NonFinite {
                name: "start + height",
                ..
            })
        ));
        assert!(matches!(
            check_transition(0.0, 1e-310, 0.0, 1e300),
            Err(ReferenceError::NonFinite { .. })
        ));
    }
}
