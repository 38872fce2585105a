//! Options of the inversion.

use serde::{Deserialize, Serialize};

use super::InversionError;
use crate::trajectory::Trajectory;

/// Which solution of the boundary value problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The exact stable inverse (see the module docs).
    #[default]
    Exact,
    /// The paper's steps 1-6 as printed.
    Paper,
}

impl Method {
    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Paper => "paper",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = InversionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "exact" => Ok(Method::Exact),
            "paper" => Ok(Method::Paper),
            other => Err(InversionError::UnknownMethod {
                name: other.to_string(),
            }),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The integrator of the sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// The method's own: Dormand-Prince 5(4) ("RK45", as the paper prescribes) for the paper's
    /// method, DOP853 for the exact one.
    #[default]
    Auto,
    /// Dormand-Prince 5(4), [`crate::integrate::dopri5`].
    Rk45,
    /// Dormand-Prince 8(5,3), [`crate::integrate::dop853`]: at the default tolerances it needs
    /// fewer evaluations per sweep for the same accuracy.
    Dop853,
}

impl Integrator {
    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Auto => "auto",
            Integrator::Rk45 => "rk45",
            Integrator::Dop853 => "dop853",
        }
    }

    /// The integrator `Auto` stands for with `method` (`Rk45` or `Dop853`; the others are
    /// returned unchanged).
    pub fn resolve(self, method: Method) -> Self {
        match (self, method) {
            (Integrator::Auto, Method::Paper) => Integrator::Rk45,
            (Integrator::Auto, Method::Exact) => Integrator::Dop853,
            (other, _) => other,
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = InversionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(Integrator::Auto),
            "rk45" => Ok(Integrator::Rk45),
            "dop853" => Ok(Integrator::Dop853),
            other => Err(InversionError::UnknownIntegrator {
                name: other.to_string(),
            }),
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Options of [`crate::inversion::invert`].
///
/// Defaults: method `exact`; window `[t0 - padding, tf + padding]` with `padding = 1` s
/// (`[0, 3]` for the paper's trajectory, the paper's own window); `rtol = 1e-10`,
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
    /// Explicit window `[t_start, t_end]`; `None` pads the transition by `padding`.
    pub window: Option<[f64; 2]>,
    /// Padding of the transition on both sides when `window` is `None` (s).
    pub padding: f64,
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
            method: Method::Exact,
            window: None,
            padding: 1.0,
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

    /// The window for a trajectory.
    pub fn window_for(&self, traj: &Trajectory) -> [f64; 2] {
        self.window
            .unwrap_or([traj.t0 - self.padding, traj.tf + self.padding])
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
        if !(self.padding.is_finite() && self.padding >= 0.0) {
            return Err(InversionError::InvalidOption {
                name: "padding",
                value: self.padding,
                reason: "must be finite and >= 0",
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

#[cfg(test)]
mod tests {
    use super::*;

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
