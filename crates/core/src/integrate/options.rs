//! Integration options.

use super::IntegrateError;

/// Options of [`dopri5`](super::dopri5), [`dop853`](super::dop853) and their variants, and of
/// [`rodas4`](super::rodas4) (which keeps no dense output and ignores `dense`; its automatic
/// initial step is HINIT for order 4).
///
/// Defaults (see [`Options::default`]):
///
/// | field        | default   | meaning |
/// |--------------|-----------|---------|
/// | `rtol`       | `1e-8`    | relative tolerance (> 0) |
/// | `atol`       | `1e-10`   | absolute tolerance (> 0) |
/// | `max_steps`  | `100_000` | limit on step attempts, accepted + rejected (> 0) |
/// | `h_init`     | `None`    | initial step magnitude; `None` = automatic (Hairer's HINIT, one extra rhs evaluation) |
/// | `h_max`      | `None`    | largest step magnitude; `None` = the span length `abs(t1 - t0)` |
/// | `h_min`      | `1e-12`   | smallest step magnitude the error controller may ask for (absolute, >= 0) |
/// | `fixed_step` | `None`    | `Some(h)`: no error control, steps of magnitude `h`, the last one shortened to land on `t1` |
/// | `dense`      | `true`    | keep the dense output ([`DenseSolution`](super::DenseSolution)) |
/// | `norm_components` | `None` | number of components the RMS error norm averages over; `None` = all |
///
/// Step sizes are magnitudes: the sign is taken from `t1 - t0`.
/// With `fixed_step`, `rtol`, `atol`, `h_init`, `h_max` and `h_min` are not used (they are
/// still validated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance. Default `1e-8`.
    pub rtol: f64,
    /// Absolute tolerance. Default `1e-10`.
    pub atol: f64,
    /// Maximum number of step attempts (accepted plus rejected). Default `100_000`.
    pub max_steps: usize,
    /// Initial step magnitude; `None` (default) chooses it automatically like Hairer's HINIT.
    pub h_init: Option<f64>,
    /// Maximum step magnitude; `None` (default) means `|t1 - t0|`.
    pub h_max: Option<f64>,
    /// Minimum step magnitude the error controller may propose (absolute). Default `1e-12`.
    /// A proposal below it ends the integration with
    /// [`IntegrateError::StepSizeTooSmall`]. The final step, shortened to land on `t1`,
    /// is exempt; an initial step below it (given or automatic) is raised to it.
    pub h_min: f64,
    /// `Some(h)`: fixed steps of magnitude `h` without error control (the last step is
    /// shortened to land exactly on `t1`). Default `None` (adaptive).
    pub fixed_step: Option<f64>,
    /// Keep the dense output. Default `true`.
    pub dense: bool,
    /// The number of components the RMS error norm averages over (`None`, the default: all
    /// `N`). For a state some of whose components are frozen (zero derivative, hence zero
    /// error), `Some(active)` makes the norm the RMS over the active ones, so that the
    /// tolerance means what it says for them. Values above `N` count as `N`, 0 as 1.
    pub norm_components: Option<usize>,
}

impl Default for Options {
    /// `rtol = 1e-8`, `atol = 1e-10`, `max_steps = 100_000`, `h_init = None`,
    /// `h_max = None`, `h_min = 1e-12`, `fixed_step = None`, `dense = true`,
    /// `norm_components = None`.
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            max_steps: 100_000,
            h_init: None,
            h_max: None,
            h_min: 1e-12,
            fixed_step: None,
            dense: true,
            norm_components: None,
        }
    }
}

impl Options {
    /// Defaults with the given tolerances (not validated here; see [`Options::validate`]).
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }

    /// Defaults with fixed steps of magnitude `h` (not validated here).
    pub fn with_fixed_step(h: f64) -> Self {
        Self {
            fixed_step: Some(h),
            ..Self::default()
        }
    }

    /// Check every field; the first offending one is reported as
    /// [`IntegrateError::InvalidTolerance`] with its name and value.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        let bad =
            |name: &'static str, value: f64| Err(IntegrateError::InvalidTolerance { name, value });
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.rtol) {
            return bad("rtol", self.rtol);
        }
        if !positive(self.atol) {
            return bad("atol", self.atol);
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0);
        }
        if let Some(h) = self.h_init {
            if !positive(h) {
                return bad("h_init", h);
            }
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad("h_min", self.h_min);
        }
        if let Some(h) = self.h_max {
            if !positive(h) || h < self.h_min {
                return bad("h_max", h);
            }
        }
        if let Some(h) = self.fixed_step {
            if !positive(h) {
                return bad("fixed_step", h);
            }
        }
        Ok(())
    }
}
