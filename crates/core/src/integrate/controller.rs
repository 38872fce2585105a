//! The adaptive step-size controller shared by the explicit Runge-Kutta driver (DOPRI5,
//! DOP853) and RODAS4: the initial step, each attempt's size (landing exactly on the end),
//! the accept/reject decision and the next step, with the step never growing right after a
//! rejection and capped by `h_max`.
//!
//! What differs between the methods is the law that turns an attempt's error into a step
//! factor ([`StepLaw`]): Hairer's PI controller with Lund stabilisation for the explicit pairs
//! ([`PiLaw`], on the logarithm of the error norm), the predictive controller of Gustafsson
//! for RODAS4 ([`GustafssonLaw`], on the norm itself).

use super::driver::{next_attempt, proposed_step};
use super::{IntegrateError, Options};

/// `ln(1e-4)`: lower bound (and initial value) of `ln(facold)` of [`PiLaw`].
pub(crate) const LN_FACOLD_MIN: f64 = -9.210340371976182;

/// How an attempt's error measure becomes a decision and a step factor.
pub(crate) trait StepLaw {
    /// Whether an attempt with error measure `err` is accepted.
    fn accepts(&self, err: f64) -> bool;
    /// The next step magnitude after an accepted attempt of magnitude `h` (before the caps).
    fn accepted(&mut self, h: f64, err: f64) -> f64;
    /// The next step magnitude after a rejected attempt of magnitude `h`.
    fn rejected(&mut self, h: f64, err: f64) -> f64;
}

/// The constants of a [`PiLaw`] (Hairer's `dopri5.f` / `dop853.f` names).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PiConstants {
    /// Safety factor.
    pub(crate) safe: f64,
    /// `1 / fac1`: largest shrink factor.
    pub(crate) facc1: f64,
    /// `1 / fac2`: `1 / largest growth factor`.
    pub(crate) facc2: f64,
    /// Lund stabilisation exponent.
    pub(crate) beta: f64,
    /// `1 / (q + 1) - 0.75 beta` (DOPRI5) or `1 / (q + 1) - 0.2 beta` (DOP853).
    pub(crate) expo1: f64,
}

impl PiConstants {
    /// The constants in Hairer's order: `safe`, `facc1`, `facc2`, `beta`, `expo1`.
    pub(crate) const fn new(safe: f64, facc1: f64, facc2: f64, beta: f64, expo1: f64) -> Self {
        Self {
            safe,
            facc1,
            facc2,
            beta,
            expo1,
        }
    }
}

/// The PI controller of the explicit pairs, on `ln ||err||` (`-inf` for a zero error): accepted
/// iff `ln ||err|| <= 0`; `fac = clamp(||err||^expo1 / facold^beta / safe, facc2, facc1)`,
/// `h_new = h / fac`, `facold = max(||err||, 1e-4)`; rejected: `h_new = h / min(facc1,
/// ||err||^expo1 / safe)` (a non-finite norm shrinks by `facc1`). The powers come from one `ln`
/// and one `exp` instead of two `powf`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PiLaw {
    c: PiConstants,
    /// `ln(facold)`, initially `ln(1e-4)`.
    ln_facold: f64,
}

impl PiLaw {
    /// A fresh controller with the constants `c`.
    #[inline(always)]
    pub(crate) fn new(c: PiConstants) -> Self {
        Self {
            c,
            ln_facold: LN_FACOLD_MIN,
        }
    }
}

impl StepLaw for PiLaw {
    #[inline(always)]
    fn accepts(&self, ln_err: f64) -> bool {
        ln_err <= 0.0
    }

    #[inline(always)]
    fn accepted(&mut self, h: f64, ln_err: f64) -> f64 {
        let c = &self.c;
        let fac =
            ((c.expo1 * ln_err - c.beta * self.ln_facold).exp() / c.safe).clamp(c.facc2, c.facc1);
        self.ln_facold = ln_err.max(LN_FACOLD_MIN);
        h / fac
    }

    #[inline(always)]
    fn rejected(&mut self, h: f64, ln_err: f64) -> f64 {
        // Shrink by at most 1/fac1. NaN/inf err -> maximum shrink.
        let fac11 = (self.c.expo1 * ln_err).exp();
        h / self.c.facc1.min(fac11 / self.c.safe)
    }
}

/// `rodas.f`'s controller, on `||err||`: accepted iff `||err|| <= 1`;
/// `fac = clamp(||err||^(1/4) / safe, fac2, fac1)` (`fac1` for a non-finite norm),
/// `h_new = h / fac`; from the second accepted step on, the predictive controller of
/// Gustafsson: `h_new = h / max(fac, fac_gus)` with
/// `fac_gus = clamp((h_acc / h) (||err||^2 / err_acc)^(1/4) / safe, fac2, fac1)`, then
/// `h_acc = h`, `err_acc = max(||err||, err_acc_min)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GustafssonLaw {
    safe: f64,
    fac1: f64,
    fac2: f64,
    err_acc_min: f64,
    accepted: usize,
    h_acc: f64,
    err_acc: f64,
}

impl GustafssonLaw {
    /// A fresh controller: safety factor `safe`, shrink at most by `fac1`, grow at most by
    /// `1 / fac2`, the previous accepted error floored at `err_acc_min`.
    #[inline(always)]
    pub(crate) fn new(safe: f64, fac1: f64, fac2: f64, err_acc_min: f64) -> Self {
        Self {
            safe,
            fac1,
            fac2,
            err_acc_min,
            accepted: 0,
            h_acc: 0.0,
            err_acc: 1.0,
        }
    }

    /// The basic factor (clamp(NaN) is NaN: a non-finite norm shrinks by `fac1`).
    #[inline(always)]
    fn fac(&self, err: f64) -> f64 {
        if err.is_finite() {
            (err.powf(0.25) / self.safe).clamp(self.fac2, self.fac1)
        } else {
            self.fac1
        }
    }
}

impl StepLaw for GustafssonLaw {
    #[inline(always)]
    fn accepts(&self, err: f64) -> bool {
        err <= 1.0
    }

    #[inline(always)]
    fn accepted(&mut self, h: f64, err: f64) -> f64 {
        let fac = self.fac(err);
        let mut h_new = h / fac;
        self.accepted += 1;
        if self.accepted > 1 {
            let fac_gus = ((self.h_acc / h) * (err * err / self.err_acc).powf(0.25) / self.safe)
                .clamp(self.fac2, self.fac1);
            h_new = h / fac.max(fac_gus);
        }
        self.h_acc = h;
        self.err_acc = err.max(self.err_acc_min);
        h_new
    }

    #[inline(always)]
    fn rejected(&mut self, h: f64, err: f64) -> f64 {
        h / self.fac(err)
    }
}

/// The decision on a step attempt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Verdict {
    /// Accepted; the next step's magnitude, capped, to be checked by
    /// [`StepController::advance`] once the step is recorded.
    Accept {
        /// The proposed next magnitude.
        next: f64,
    },
    /// Rejected; the controller holds the smaller magnitude to retry with.
    Reject,
}

/// The step size of an adaptive run: a magnitude (the signed step is `dir * h`), its bounds,
/// and whether the last attempt was rejected.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepController<L> {
    law: L,
    h: f64,
    h_min: f64,
    h_max: f64,
    rejected: bool,
}

impl<L: StepLaw> StepController<L> {
    /// The controller of a run over `span`: the first step `opts.h_init`, or `hinit(h_max)`
    /// (Hairer's `HINIT`, which may evaluate the right-hand side), clamped to
    /// `[h_min, h_max]` with `h_max = min(opts.h_max, span)`.
    ///
    /// # Errors
    /// `hinit`'s.
    #[inline(always)]
    pub(crate) fn start<H>(
        law: L,
        opts: &Options,
        span: f64,
        hinit: H,
    ) -> Result<Self, IntegrateError>
    where
        H: FnOnce(f64) -> Result<f64, IntegrateError>,
    {
        let h_max = opts.h_max.unwrap_or(span).min(span);
        let h = match opts.h_init {
            Some(h) => h,
            None => hinit(h_max)?,
        };
        Ok(Self {
            law,
            h: h.max(opts.h_min).min(h_max),
            h_min: opts.h_min,
            h_max,
            rejected: false,
        })
    }

    /// The current magnitude.
    #[inline(always)]
    pub(crate) fn h(&self) -> f64 {
        self.h
    }

    /// The next attempt from `t` towards `t1` after `attempts` attempts (see
    /// [`next_attempt`]): `(h, t_new, last)`, the magnitude shortened (or stretched by up to
    /// 1 %) so that the last step lands on `t1`.
    ///
    /// # Errors
    /// [`IntegrateError::TooManySteps`], [`IntegrateError::StepSizeTooSmall`].
    #[inline(always)]
    pub(crate) fn attempt(
        &mut self,
        attempts: usize,
        max_steps: usize,
        t: f64,
        t1: f64,
        dir: f64,
    ) -> Result<(f64, f64, bool), IntegrateError> {
        let (h, t_new, last) = next_attempt(attempts, max_steps, t, t1, dir, self.h)?;
        self.h = h;
        Ok((h, t_new, last))
    }

    /// Judge the current attempt by its error measure `err`. Accepted: the next magnitude,
    /// capped by `h_max` and, right after a rejection, by the current one. Rejected: the
    /// smaller magnitude to retry from `t` with.
    ///
    /// # Errors
    /// [`IntegrateError::StepSizeTooSmall`] when a rejection's magnitude falls below `h_min`.
    #[inline(always)]
    pub(crate) fn judge(&mut self, err: f64, t: f64, dir: f64) -> Result<Verdict, IntegrateError> {
        if self.law.accepts(err) {
            let mut next = self.law.accepted(self.h, err).min(self.h_max);
            if self.rejected {
                next = next.min(self.h);
            }
            self.rejected = false;
            Ok(Verdict::Accept { next })
        } else {
            let next = self.law.rejected(self.h, err);
            self.rejected = true;
            self.h = proposed_step(next, self.h_min, t, dir)?;
            Ok(Verdict::Reject)
        }
    }

    /// Take `next` (from [`Verdict::Accept`]) as the magnitude of the step from `t`.
    ///
    /// # Errors
    /// [`IntegrateError::StepSizeTooSmall`] when it is below `h_min` (or NaN).
    #[inline(always)]
    pub(crate) fn advance(&mut self, next: f64, t: f64, dir: f64) -> Result<(), IntegrateError> {
        self.h = proposed_step(next, self.h_min, t, dir)?;
        Ok(())
    }

    /// Halve the current magnitude after a failed attempt that has no error estimate (a
    /// singular iteration matrix), as a rejection.
    #[inline(always)]
    pub(crate) fn halve(&mut self) {
        self.h *= 0.5;
        self.rejected = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_constants() {
        assert_eq!(LN_FACOLD_MIN, 1e-4f64.ln());
    }

    #[test]
    fn no_growth_right_after_a_rejection() {
        let opts = Options {
            h_init: Some(0.1),
            ..Options::default()
        };
        let law = GustafssonLaw::new(0.9, 5.0, 1.0 / 6.0, 1e-2);
        let mut c = StepController::start(law, &opts, 1.0, |_| Ok(0.0)).expect("start");
        assert_eq!(c.h(), 0.1);
        assert_eq!(c.judge(4.0, 0.0, 1.0), Ok(Verdict::Reject));
        let shrunk = c.h();
        assert!(shrunk < 0.1);
        // A tiny error would grow the step by 6, but not right after the rejection.
        assert_eq!(
            c.judge(1e-12, 0.0, 1.0),
            Ok(Verdict::Accept { next: shrunk })
        );
        c.advance(shrunk, 0.05, 1.0).expect("advance");
        match c.judge(1e-12, 0.05, 1.0) {
            Ok(Verdict::Accept { next }) => assert!(next > shrunk),
            other => panic!("{other:?}"),
        }
    }
}
