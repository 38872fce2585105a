//! Options of the inversion.

use serde::{Deserialize, Serialize};

use super::error::InversionError;
use crate::reference::Reference;

crate::named_enum! {
    /// Which solution of the boundary value problem.
    #[derive(Default)]
    pub enum Method: "inversion method" {
        /// The exact stable inverse, by the solver that suits the plant: the exponential
        /// convolution ([`Method::Modal`]) for linear zero dynamics (a continuous linear plant,
        /// [`NormalForm::linear_zero_dynamics`](crate::system::NormalForm::linear_zero_dynamics)),
        /// otherwise [`Method::resolve`]: the spectral method for zero dynamics too stiff for
        /// explicit sweeps (or a plant with exact tails), the exact method's sweeps otherwise.
        #[default]
        Auto = "auto",
        /// The exact stable inverse by sweeps (see the module docs).
        Exact = "exact",
        /// The paper's steps 1-6 as printed.
        Paper = "paper",
        /// The exact stable inverse by piecewise Chebyshev collocation, iterated with the
        /// linearised zero dynamics as the preconditioner (see
        /// [`crate::inversion`]'s module docs): for plants whose nonlinearity is a small
        /// perturbation of the linearisation it needs a fraction of the exact method's work.
        Spectral = "spectral",
        /// Linear zero dynamics only (a continuous linear plant): the bounded solution as the
        /// causal and anti-causal exponential convolutions of the reference in the split's
        /// modal coordinates, Gauss-Legendre quadrature between the reference's breakpoints;
        /// no iteration, no integrator tolerance. Its dense output is a piecewise Chebyshev
        /// interpolant of degree 8 on pieces with `h |lambda|max <= 1/2` (interpolation error
        /// below `1e-11` of the solution's size, exact on polynomials of degree 8).
        Modal = "modal",
    }
}

crate::named_enum! {
    /// The integrator of the sweeps.
    #[derive(Default)]
    pub enum Integrator: "sweep integrator" {
        /// The method's own: Dormand-Prince 5(4) ("RK45", as the paper prescribes) for the
        /// paper's method, DOP853 for the exact one.
        #[default]
        Auto = "auto",
        /// Dormand-Prince 5(4), [`crate::integrate::dopri5`].
        Rk45 = "rk45",
        /// Dormand-Prince 8(5,3), [`crate::integrate::dop853`]: at the default tolerances it
        /// needs fewer evaluations per sweep for the same accuracy.
        Dop853 = "dop853",
    }
}

impl Integrator {
    /// The integrator `Auto` stands for with `method` (`Rk45` or `Dop853`; the others are
    /// returned unchanged).
    pub fn resolve(self, method: Method) -> Self {
        match (self, method) {
            (Integrator::Auto, Method::Paper) => Integrator::Rk45,
            (Integrator::Auto, Method::Auto | Method::Exact | Method::Spectral | Method::Modal) => {
                Integrator::Dop853
            }
            (other, _) => other,
        }
    }
}

/// The stiffness `max |lambda| (tf - t0)` of the zero dynamics (the largest eigenvalue of their
/// linearisation at either rest, times the transition's length) above which explicit sweeps are
/// stability-limited: DOP853's steps then sit at the edge of its stability region, where its
/// error estimate no longer controls the error. Measured on `(s -/+ a) / ((s+1)(s+2)(s+3))`
/// over a 1 s move: the sweeps' `u_d` is off by 6e-8 of its peak at `a = 300`, 6e-6 at 1000,
/// 1.6 % at 3000 and 41 % at 1e4, while the spectral method stays within 5e-9.
pub const STIFF: f64 = 300.0;

impl Method {
    /// The solver `Auto` stands for: [`Method::Spectral`] for a linear plant (`linear`, exact
    /// tails) or zero dynamics of stiffness ([`STIFF`]) above 300, [`Method::Exact`]
    /// otherwise; the other methods are returned unchanged.
    pub fn resolve(self, linear: bool, stiffness: f64) -> Self {
        match self {
            Method::Auto if linear || stiffness > STIFF => Method::Spectral,
            Method::Auto => Method::Exact,
            other => other,
        }
    }
}

/// The smallest relative tolerance accepted: 10 machine epsilons (about `2.2e-15`); below,
/// the sweeps' rounding error exceeds what they are asked for and the iteration cannot finish.
pub const MIN_RTOL: f64 = 10.0 * f64::EPSILON;

/// The largest relative tolerance accepted, `1e-2`: a sweep's local error is then already a
/// percent of its state per step, and above it the embedded pairs' error estimates no longer
/// control the error (`rtol = 0.99` gave errors in `dq` of the size of `dq`).
pub const MAX_RTOL: f64 = 1e-2;

/// The smallest absolute tolerance accepted, `1e-30`: below, the tolerance asks a component that
/// has decayed to rounding noise to be resolved to far below its own rounding, and the step
/// size underflows (`atol = 1e-300`) instead of an answer.
pub const MIN_ATOL: f64 = 1e-30;

/// The largest absolute tolerance accepted, `1e-2` (for a move of 1 rad or more; the tolerance
/// scales down with smaller moves): above, the sweeps' error is as large as the motion itself
/// and the iteration diverges (`atol = 1e6`) instead of converging.
pub const MAX_ATOL: f64 = 1e-2;

/// Options of [`crate::inversion::invert`].
///
/// Defaults: method `exact`; the window sized from the zero dynamics (`window` and `padding`
/// unset): the transition `[t0, tf]` padded before by `ln(1 / tail_tol) / sigma_u` and after
/// by `ln(1 / tail_tol) / sigma_s`, where `sigma_u` is the slowest unstable rate at the start
/// output and `sigma_s` the slowest stable rate at the final output, so that the tails
/// outside the window have decayed to `tail_tol = 1e-6` of their size at the transition; each
/// padding at most `max_padding = 100` s (the result's `note` says where the cap cut).
/// `padding = Some(p)` pads by `p` on both sides instead (the paper's own window `[0, 3]` is
/// `padding = 1`), `window = Some([a, b])` sets it outright; `rtol = 1e-10`,
/// `atol = 1e-12` for the sweeps; iteration threshold `tol = 1e-8` on `||z1 - z1^0||_inf` (`atol` and
/// `tol` are absolute for moves of 1 rad or more and scale down with `|height|` below that; the
/// replay error of the paper case is the same 8e-11 at 1e-8 as at 1e-10: it is set by the sweeps'
/// tolerances, not by the last iterations);
/// at most `max_iterations = 60`; `check_dt = 1e-3` s for the change norm; the iteration counts
/// as diverged when the change grows twice in a row, or when the change or a sweep's `|z|` exceeds
/// `divergence_bound = 1e4` (times `max(1, |height|)`; the paper's move reaches `|z| = 18`, the same
/// move in 20 ms `8.7e3`); hyperbolicity tolerance
/// `1e-8`; the replay runs at `replay_rtol = 1e-12`, `replay_atol = 1e-14`; `max_steps = 200000`
/// per sweep; an unconverged result is an error unless `accept_unconverged`; tolerance
/// continuation on; Anderson mixing of depth `anderson = 2` for the exact method; the sweeps'
/// integrator `auto` (RK45 for the paper's method, DOP853 for the exact one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InversionOptions {
    /// Which method.
    pub method: Method,
    /// Explicit window `[t_start, t_end]`; `None`: from `padding`, or sized automatically.
    #[serde(deserialize_with = "exact_pair")]
    pub window: Option<[f64; 2]>,
    /// Padding of the transition on both sides when `window` is `None` (s); `None` sizes
    /// both paddings from the zero dynamics (see the type's docs).
    pub padding: Option<f64>,
    /// The automatic window's target: the tails at its ends, relative to their size at the
    /// transition.
    pub tail_tol: f64,
    /// The largest automatic padding on either side (s).
    pub max_padding: f64,
    /// Relative tolerance of the sweeps.
    pub rtol: f64,
    /// Absolute tolerance of the sweeps.
    pub atol: f64,
    /// Iteration threshold on `||z1 - z1^0||_inf`.
    pub tol: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Grid spacing for the change norm (s).
    pub check_dt: f64,
    /// A change above this (times `max(1, |height|)`) counts as divergence; also the bound on
    /// `|z|_inf` during sweeps.
    pub divergence_bound: f64,
    /// Relative hyperbolicity tolerance of the split.
    pub hyperbolicity_tol: f64,
    /// Run the replay check.
    pub replay: bool,
    /// Relative tolerance of the replay.
    pub replay_rtol: f64,
    /// Absolute tolerance of the replay.
    pub replay_atol: f64,
    /// Step limit of one sweep.
    pub max_steps: usize,
    /// Return a result (with its termination reason) instead of an error when the cap is hit.
    pub accept_unconverged: bool,
    /// Tolerance continuation: run early iterations at `rtol_k = clamp(1e-3 change / |z1|,
    /// rtol, 1e-6)` and only the final ones at `rtol`.
    pub continuation: bool,
    /// Depth of Anderson mixing of the exact method's Picard iteration (0: plain Picard). The
    /// paper's method always runs as printed, unmixed.
    pub anderson: usize,
    /// The sweeps' integrator.
    pub integrator: Integrator,
}

impl Default for InversionOptions {
    fn default() -> Self {
        Self {
            method: Method::Auto,
            window: None,
            padding: None,
            tail_tol: 1e-6,
            max_padding: 100.0,
            rtol: 1e-10,
            atol: 1e-12,
            tol: 1e-8,
            max_iterations: 60,
            check_dt: 1e-3,
            divergence_bound: 1e4,
            hyperbolicity_tol: crate::linalg::split::DEFAULT_HYPERBOLICITY_TOL,
            replay: true,
            replay_rtol: 1e-12,
            replay_atol: 1e-14,
            max_steps: 200_000,
            accept_unconverged: false,
            continuation: true,
            anderson: 2,
            integrator: Integrator::Auto,
        }
    }
}

impl InversionOptions {
    /// The defaults with another method.
    pub fn with_method(method: Method) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }

    /// The defaults with the paper's window: the transition padded by 1 s on both sides
    /// (`[0, 3]` for the paper's trajectory), as the paper computes it.
    pub fn paper_window(method: Method) -> Self {
        Self {
            method,
            padding: Some(1.0),
            ..Self::default()
        }
    }

    /// The window for `reference` when it does not depend on the zero dynamics (`window` or
    /// `padding` given); `None` for the automatic window.
    pub fn fixed_window<R: Reference + ?Sized>(&self, reference: &R) -> Option<[f64; 2]> {
        let (t0, tf) = reference.transition();
        self.window
            .or_else(|| self.padding.map(|p| [t0 - p, tf + p]))
    }

    /// Check every option.
    ///
    /// # Errors
    /// [`InversionError::InvalidOption`] naming the option and its value.
    pub fn validate(&self) -> Result<(), InversionError> {
        let positive = [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("tol", self.tol),
            ("check_dt", self.check_dt),
            ("divergence_bound", self.divergence_bound),
            ("replay_rtol", self.replay_rtol),
            ("replay_atol", self.replay_atol),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(InversionError::InvalidOption {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        let replay_rtol = if self.replay {
            self.replay_rtol
        } else {
            MIN_RTOL
        };
        for (name, value) in [("rtol", self.rtol), ("replay_rtol", replay_rtol)] {
            if value < MIN_RTOL {
                return Err(InversionError::InvalidOption {
                    name,
                    value,
                    reason: "is below what double precision can deliver (at least 10 machine epsilons, 2.2e-15)",
                });
            }
            if value > MAX_RTOL {
                return Err(InversionError::InvalidOption {
                    name,
                    value,
                    reason: "must be at most 1e-2 (above, the sweeps' error estimates no longer control their error)",
                });
            }
        }
        let replay_atol = if self.replay {
            self.replay_atol
        } else {
            self.atol
        };
        for (name, value) in [("atol", self.atol), ("replay_atol", replay_atol)] {
            if value < MIN_ATOL {
                return Err(InversionError::InvalidOption {
                    name,
                    value,
                    reason: "must be at least 1e-30 (below, the step size underflows on components that are rounding noise)",
                });
            }
            if value > MAX_ATOL {
                return Err(InversionError::InvalidOption {
                    name,
                    value,
                    reason:
                        "must be at most 1e-2 (above, the sweeps' error is as large as the motion)",
                });
            }
        }
        if let (Some(_), Some(p)) = (self.window, self.padding) {
            return Err(InversionError::InvalidOption {
                name: "padding",
                value: p,
                reason: "cannot be combined with window (window sets both ends outright; give one of them)",
            });
        }
        if let Some(p) = self.padding {
            if !(p.is_finite() && p >= 0.0) {
                return Err(InversionError::InvalidOption {
                    name: "padding",
                    value: p,
                    reason: "must be finite and >= 0",
                });
            }
        }
        if !(self.tail_tol.is_finite() && self.tail_tol > 0.0 && self.tail_tol < 1.0) {
            return Err(InversionError::InvalidOption {
                name: "tail_tol",
                value: self.tail_tol,
                reason: "must be in (0, 1)",
            });
        }
        if !(self.max_padding.is_finite() && self.max_padding > 0.0) {
            return Err(InversionError::InvalidOption {
                name: "max_padding",
                value: self.max_padding,
                reason: "must be finite and > 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(InversionError::InvalidOption {
                name: "max_iterations",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if self.max_steps == 0 {
            return Err(InversionError::InvalidOption {
                name: "max_steps",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if let Some([a, b]) = self.window {
            for (name, value) in [("window start", a), ("window end", b)] {
                if !value.is_finite() {
                    return Err(InversionError::InvalidOption {
                        name: if name == "window start" {
                            "window[0]"
                        } else {
                            "window[1]"
                        },
                        value,
                        reason: "must be finite",
                    });
                }
            }
        }
        Ok(())
    }
}

/// `Option<[f64; 2]>` from a list of exactly two numbers (serde's arrays ignore extra
/// elements in some formats, so that `window = [0.5, 2.5, 99]` would pass).
fn exact_pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    match Option::<Vec<f64>>::deserialize(d)? {
        None => Ok(None),
        Some(v) if v.len() == 2 => Ok(Some([v[0], v[1]])),
        Some(v) => Err(serde::de::Error::custom(format!(
            "window takes exactly 2 values [start, end], got {}",
            v.len()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_spectral_for_linear_or_stiff_plants_and_exact_otherwise() {
        assert_eq!(Method::Auto.resolve(true, 1.0), Method::Spectral);
        assert_eq!(Method::Auto.resolve(false, 2.0 * STIFF), Method::Spectral);
        assert_eq!(Method::Auto.resolve(false, 0.5 * STIFF), Method::Exact);
        for m in [Method::Exact, Method::Paper, Method::Spectral] {
            assert_eq!(m.resolve(true, 1e9), m);
        }
        assert_eq!(InversionOptions::default().method, Method::Auto);
    }

    #[test]
    fn integrator_names_resolve_and_round_trip() {
        for i in [Integrator::Auto, Integrator::Rk45, Integrator::Dop853] {
            assert_eq!(i.name().parse::<Integrator>().unwrap(), i);
            assert_eq!(i.to_string(), i.name());
            let json = serde_json::to_string(&i).unwrap();
            assert_eq!(serde_json::from_str::<Integrator>(&json).unwrap(), i);
        }
        assert_eq!(Integrator::Auto.resolve(Method::Paper), Integrator::Rk45);
        assert_eq!(Integrator::Auto.resolve(Method::Exact), Integrator::Dop853);
        assert_eq!(Integrator::Rk45.resolve(Method::Exact), Integrator::Rk45);
        assert_eq!(
            Integrator::Dop853.resolve(Method::Paper),
            Integrator::Dop853
        );
        assert_eq!(InversionOptions::default().integrator, Integrator::Auto);
    }
}
