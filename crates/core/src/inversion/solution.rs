//! The stable inverse: dense desired state, nominal input and diagnostics.

use nalgebra::{Const, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{Integrator, InversionError, Method};
use crate::integrate::DenseSolution;
use crate::model::OutputDerivatives;
use crate::system::NormalForm;
use crate::trajectory::Trajectory;

/// Why the iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The change fell below the threshold.
    Converged,
    /// The change stopped contracting within `1e3 x tol` of the threshold, at the sweeps' own
    /// integration error (the noise floor): converged as far as the tolerances allow.
    NoiseFloor,
    /// The iteration cap was reached (only returned with `accept_unconverged`).
    IterationCap,
}

impl Termination {
    /// The snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::NoiseFloor => "noise_floor",
            Termination::IterationCap => "iteration_cap",
        }
    }
}

/// One half of the split solution (`z1` or `z2`): the dense output of a sweep, zero outside its
/// span (step 1 of the paper: `z1^0 = 0`).
#[derive(Debug, Clone, Default)]
pub struct Half<const NW: usize> {
    pub(crate) dense: HalfDense<NW>,
}

/// The dense output of a sweep, by integrator.
#[derive(Debug, Clone, Default)]
pub(crate) enum HalfDense<const NW: usize> {
    /// No sweep: zero everywhere.
    #[default]
    Zero,
    /// A DOPRI5 sweep (4th-order extension).
    Rk45(DenseSolution<Const<NW>, 5>),
    /// A DOP853 sweep (7th-order extension).
    Dop853(DenseSolution<Const<NW>, 8>),
}

impl<const NW: usize> Half<NW> {
    /// Zero everywhere.
    pub fn zero() -> Self {
        Self {
            dense: HalfDense::Zero,
        }
    }

    /// Number of integration steps stored (0 for [`Half::zero`]).
    pub fn len(&self) -> usize {
        match &self.dense {
            HalfDense::Zero => 0,
            HalfDense::Rk45(d) => d.len(),
            HalfDense::Dop853(d) => d.len(),
        }
    }

    /// `true` for [`Half::zero`].
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The sweep's state at `t` (all components), or zero outside its span.
    #[inline(always)]
    pub fn at(&self, t: f64, hint: &mut usize) -> SVector<f64, NW> {
        match &self.dense {
            HalfDense::Rk45(d) => d.get_hint(t, hint),
            HalfDense::Dop853(d) => d.get_hint(t, hint),
            HalfDense::Zero => None,
        }
        .unwrap_or_else(SVector::<f64, NW>::zeros)
    }
}

/// Cursors for fast, nearly monotone evaluation of a [`StableInverse`].
#[derive(Debug, Clone, Copy, Default)]
pub struct EvalHint {
    stable: usize,
    unstable: usize,
}

/// The desired state and nominal input at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredPoint<const NW: usize, const NX: usize> {
    /// Time.
    pub t: f64,
    /// `(y_d, y_d', y_d'')`.
    pub yd: OutputDerivatives,
    /// Internal state `w_d = (eta_d, eta_d')`.
    pub w: SVector<f64, NW>,
    /// Full desired state `(psi_d, psi_d')`, equation (21).
    pub x: SVector<f64, NX>,
    /// Nominal input `u_d`, equation (22).
    pub u: f64,
}

/// Samples of a stable inverse on a uniform grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples<const NW: usize, const NX: usize> {
    /// Times.
    pub t: Vec<f64>,
    /// Desired output.
    pub yd: Vec<f64>,
    /// Internal states.
    pub w: Vec<SVector<f64, NW>>,
    /// Full desired states.
    pub x: Vec<SVector<f64, NX>>,
    /// Nominal inputs.
    pub u: Vec<f64>,
}

/// The result of [`crate::inversion::invert`]: a dense stable inverse over its window, with
/// diagnostics.
#[derive(Debug, Clone)]
pub struct StableInverse<S, const NW: usize, const NX: usize> {
    /// The integrator the sweeps used (`Rk45` or `Dop853`, never `Auto`).
    pub integrator: Integrator,
    /// The method used.
    pub method: Method,
    /// The desired output.
    pub trajectory: Trajectory,
    /// Window start.
    pub t_start: f64,
    /// Window end.
    pub t_end: f64,
    /// Picard iterations done.
    pub iterations: usize,
    /// Why the iteration ended.
    pub termination: Termination,
    /// `||z1 - z1^0||_inf` after each iteration.
    pub changes: Vec<f64>,
    /// Right-hand-side evaluations of all sweeps (not the replay).
    pub rhs_evals: usize,
    /// Accepted steps of all sweeps.
    pub steps: usize,
    /// Maximum `|y - y_d|` of the open-loop replay over the window (`None` if not run).
    pub replay_max_error: Option<f64>,
    /// Right-hand-side evaluations of the replay.
    pub replay_rhs_evals: usize,
    /// Grid spacing of [`StableInverse::u_max`] (the inversion's `check_dt`); read it with
    /// [`StableInverse::check_dt`].
    pub(crate) check_dt: f64,
    /// `max |u_d|` on the check grid, computed on first use.
    pub(crate) u_max: std::sync::OnceLock<f64>,
    /// The split's `T` (columns: stable basis, then unstable basis).
    pub t_matrix: SMatrix<f64, NW, NW>,
    /// Number of stable coordinates.
    pub n_stable: usize,
    pub(crate) system: S,
    pub(crate) w0: SVector<f64, NW>,
    pub(crate) stable: Half<NW>,
    pub(crate) unstable: Half<NW>,
}

impl<S: NormalForm<NW, NX>, const NW: usize, const NX: usize> StableInverse<S, NW, NX> {
    /// Whether the iteration converged.
    pub fn converged(&self) -> bool {
        matches!(
            self.termination,
            Termination::Converged | Termination::NoiseFloor
        )
    }

    /// The system the inverse was computed for.
    pub fn system(&self) -> &S {
        &self.system
    }

    /// The grid spacing of the change norm and of [`u_max`](Self::u_max) (the inversion's
    /// `check_dt`).
    pub fn check_dt(&self) -> f64 {
        self.check_dt
    }

    /// `max |u_d|` on the grid of spacing [`check_dt`](Self::check_dt) over the window. Computed
    /// on the first call (about 3000 evaluations of (22) for the paper's case) and cached, so
    /// that an inversion does not pay for a diagnostic its caller may not need.
    ///
    /// # Errors
    /// [`InversionError::System`] if the system cannot be evaluated on the grid.
    pub fn u_max(&self) -> Result<f64, InversionError>
    where
        S: NormalForm<NW, NX>,
    {
        if let Some(&u) = self.u_max.get() {
            return Ok(u);
        }
        let mut hint = EvalHint::default();
        let mut u_max = 0.0f64;
        for t in named_grid(self.t_start, self.t_end, self.check_dt, "check_dt")? {
            u_max = u_max.max(self.eval_hint(t, &mut hint)?.u.abs());
        }
        Ok(*self.u_max.get_or_init(|| u_max))
    }

    /// The split coordinates `z = (z1, z2)` at `t` (no range check).
    #[inline]
    pub fn z_hint(&self, t: f64, hint: &mut EvalHint) -> SVector<f64, NW> {
        let mut z = self.stable.at(t, &mut hint.stable);
        let b = self.unstable.at(t, &mut hint.unstable);
        for i in self.n_stable..NW {
            z[i] = b[i];
        }
        z
    }

    /// Desired internal state at `t` without a range check (clamped to the sweeps), for hot
    /// loops whose caller has checked the window.
    #[inline]
    pub fn w_hint(&self, t: f64, hint: &mut EvalHint) -> SVector<f64, NW> {
        self.w0 + self.t_matrix * self.z_hint(t, hint)
    }

    /// Desired state and nominal input at `t`, using cursors (no range check).
    ///
    /// # Errors
    /// [`InversionError::System`] if the system cannot be evaluated.
    #[inline]
    pub fn eval_hint(
        &self,
        t: f64,
        hint: &mut EvalHint,
    ) -> Result<DesiredPoint<NW, NX>, InversionError> {
        let yd = self.trajectory.eval(t);
        let w = self.w_hint(t, hint);
        let (_, u) = self.system.internal(&w, &yd)?;
        Ok(DesiredPoint {
            t,
            yd,
            w,
            x: self.system.full_state(&w, &yd),
            u,
        })
    }

    /// Desired state and nominal input at any `t` in the window.
    ///
    /// # Errors
    /// [`InversionError::OutOfWindow`] outside `[t_start, t_end]`.
    pub fn eval(&self, t: f64) -> Result<DesiredPoint<NW, NX>, InversionError> {
        self.check_window(t)?;
        self.eval_hint(t, &mut EvalHint::default())
    }

    /// Error unless `t` is in the window.
    ///
    /// # Errors
    /// [`InversionError::OutOfWindow`].
    pub fn check_window(&self, t: f64) -> Result<(), InversionError> {
        let slack = 1e-12 * (self.t_end - self.t_start).abs().max(1.0);
        if !(t >= self.t_start - slack && t <= self.t_end + slack) {
            return Err(InversionError::OutOfWindow {
                t,
                t_start: self.t_start,
                t_end: self.t_end,
            });
        }
        Ok(())
    }

    /// Sample on the uniform grid `t_start, t_start + dt, ..` up to and including `t_end`.
    ///
    /// # Errors
    /// [`InversionError::InvalidOption`] for a non-positive or non-finite `dt`, or one giving
    /// more than [`MAX_GRID_POINTS`](crate::inversion::MAX_GRID_POINTS) points.
    pub fn sample(&self, dt: f64) -> Result<Samples<NW, NX>, InversionError>
    where
        S: NormalForm<NW, NX>,
    {
        let points = self.points(dt)?;
        let n = points.len();
        let mut out = Samples {
            t: Vec::with_capacity(n),
            yd: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
        };
        for p in points {
            out.t.push(p.t);
            out.yd.push(p.yd.y);
            out.w.push(p.w);
            out.x.push(p.x);
            out.u.push(p.u);
        }
        Ok(out)
    }

    /// The desired points on the uniform grid `t_start, t_start + dt, ..` up to and including
    /// `t_end`. When `dt` is the inversion's `check_dt`, the grid is [`u_max`](Self::u_max)'s, and
    /// its value is kept from these points instead of being computed again.
    ///
    /// # Errors
    /// As [`sample`](Self::sample).
    pub fn points(&self, dt: f64) -> Result<Vec<DesiredPoint<NW, NX>>, InversionError>
    where
        S: NormalForm<NW, NX>,
    {
        let grid = uniform_grid(self.t_start, self.t_end, dt)?;
        let mut hint = EvalHint::default();
        let points = grid
            .into_iter()
            .map(|t| self.eval_hint(t, &mut hint))
            .collect::<Result<Vec<_>, _>>()?;
        if dt == self.check_dt {
            let u_max = points.iter().fold(0.0f64, |m, p| m.max(p.u.abs()));
            // Already set (by an earlier call) to the same value: nothing to do.
            let _ = self.u_max.set(u_max);
        }
        Ok(points)
    }
}

/// The most points a uniform grid may have (10^7: about 1 GB of desired states).
pub const MAX_GRID_POINTS: usize = 10_000_000;

/// `a, a + dt, ..., b` (the last point is `b` exactly; a last gap below `dt/1000` is merged).
///
/// # Errors
/// [`InversionError::InvalidOption`] for a bad `dt`.
pub fn uniform_grid(a: f64, b: f64, dt: f64) -> Result<Vec<f64>, InversionError> {
    named_grid(a, b, dt, "dt")
}

/// [`uniform_grid`] whose errors name the option `name` that set `dt`.
pub(crate) fn named_grid(
    a: f64,
    b: f64,
    dt: f64,
    name: &'static str,
) -> Result<Vec<f64>, InversionError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(InversionError::InvalidOption {
            name,
            value: dt,
            reason: "must be finite and > 0",
        });
    }
    let n = ((b - a) / dt).floor();
    if !(n.is_finite() && n < MAX_GRID_POINTS as f64) {
        return Err(InversionError::InvalidOption {
            name,
            value: dt,
            reason: "gives too many grid points (more than 1e7) over the window",
        });
    }
    let n = n as usize;
    let mut v: Vec<f64> = (0..=n).map(|i| a + i as f64 * dt).collect();
    if b - v[n] > 1e-3 * dt {
        v.push(b);
    } else {
        v[n] = b;
    }
    Ok(v)
}
