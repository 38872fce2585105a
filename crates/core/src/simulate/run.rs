//! The closed-loop run and its metrics.

use std::cell::{Cell, RefCell};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimAdd, DimSum, OVector, U1};
use serde::{Deserialize, Serialize};

use super::{Controller, SimulationError};
use crate::integrate::{
    dopri5, fd_jacobian_masked, rodas4, Control, DenseStep, Options, RodasStep, Stats, StepRecord,
};
use crate::inversion::{uniform_grid, NoObserver, Observer};
use crate::system::{output_gradient, Jet, NormalForm, SystemError};

crate::named_enum! {
    /// The integrator of the closed loop.
    ///
    /// The paper's gains make the robot's loop stiff (a pole near `-32600 1/s`): the explicit
    /// Dormand-Prince method is held to `|h λ| <~ 3.3` by stability (25 000 to 44 000 steps over
    /// the paper's run, far more accurate than its tolerance asks), the L-stable Rosenbrock
    /// method RODAS4 is not (its Jacobian is by finite differences, see [`simulate`]).
    ///
    /// Each has its own default tolerances ([`SimIntegrator::default_tolerances`]), used when
    /// [`SimOptions::rtol`] / [`SimOptions::atol`] are `None`. RODAS4's are looser than DOPRI5's:
    /// its error estimate is dominated by the stiff rotor velocity, for which RODAS4 shows the
    /// order reduction of Rosenbrock methods (see [`crate::integrate::rodas`]), so its steps
    /// multiply quickly with tighter tolerances. For law (25) on the paper's run, against the
    /// DOPRI5 run at its defaults: `rtol = 1e-5, atol = 1e-7` (RODAS4's default) takes about 400
    /// steps and reproduces the output `y` to 6e-8 rad (the tracking metrics to 6e-9);
    /// `1e-6, 1e-8` about 1700 steps, 8e-9 rad; at `1e-8, 1e-10` some 22 000 steps, slower than
    /// DOPRI5. The input `u` is a high-gain function of the state (`a_p = 30300`), so it is
    /// reproduced less closely: to 1.3 N m at `1e-5`, 0.3 N m at `1e-6` (of `u_max = 200`).
    #[derive(Default)]
    pub enum SimIntegrator: "closed-loop integrator" {
        /// Dormand-Prince 5(4) ([`dopri5`]), the paper's integrator: the default.
        #[default]
        Rk45 = "rk45",
        /// The Rosenbrock method RODAS4 ([`rodas4`]), for stiff loops.
        Rodas4 = "rodas4",
    }
}

impl SimIntegrator {
    /// `(rtol, atol)` when [`SimOptions`] leaves them unset: `(1e-8, 1e-10)` for `Rk45`,
    /// `(1e-5, 1e-7)` for `Rodas4`.
    pub fn default_tolerances(self) -> (f64, f64) {
        match self {
            SimIntegrator::Rk45 => (1e-8, 1e-10),
            SimIntegrator::Rodas4 => (1e-5, 1e-7),
        }
    }
}

/// Options of [`simulate`].
///
/// Defaults: the paper's `t_start = 0.5` s to `t_end = 3` s, starting at rest at the desired
/// output of `t_start` (`x0 = None`); `rtol`, `atol` unset: the integrator's defaults
/// ([`SimIntegrator::default_tolerances`]; for `rk45` `1e-8`, `1e-10`: the paper's gains make the
/// loop stiff, a pole near `-32600 1/s`, so tighter tolerances only add steps, the metrics agree
/// to seven digits with `1e-11`); output every `dt = 1e-3` s;
/// the run counts as diverged (and stops) when a plant or controller state exceeds
/// `divergence_bound = 1e3` in magnitude; at most `max_steps = 2_000_000` steps;
/// `integrator = rk45` (Dormand-Prince, as in the paper; `rodas4` is the fast choice for
/// stiff loops, see [`SimIntegrator`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Initial plant state (one value per state); `None` is rest at `y_d(t_start)`.
    pub x0: Option<Vec<f64>>,
    /// Relative tolerance; `None`: the integrator's default.
    pub rtol: Option<f64>,
    /// Absolute tolerance; `None`: the integrator's default.
    pub atol: Option<f64>,
    /// Output grid spacing (s).
    pub dt: f64,
    /// State magnitude that counts as divergence.
    pub divergence_bound: f64,
    /// Step limit.
    pub max_steps: usize,
    /// The integrator (`"rk45"` or `"rodas4"` in configuration files). Default `rk45`.
    pub integrator: SimIntegrator,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            t_start: 0.5,
            t_end: 3.0,
            x0: None,
            rtol: None,
            atol: None,
            dt: 1e-3,
            divergence_bound: 1e3,
            max_steps: 2_000_000,
            integrator: SimIntegrator::Rk45,
        }
    }
}

impl SimOptions {
    /// The tolerances `(rtol, atol)` of the run: both given, or the integrator's defaults; with
    /// only `rtol` given, `atol` keeps the default's ratio to it (`atol = rtol / 100` for both
    /// integrators), so that tightening `rtol` alone tightens both.
    pub fn tolerances(&self) -> (f64, f64) {
        let (r, a) = self.integrator.default_tolerances();
        match (self.rtol, self.atol) {
            (Some(rtol), Some(atol)) => (rtol, atol),
            (Some(rtol), None) => (rtol, rtol * (a / r)),
            (None, Some(atol)) => (r, atol),
            (None, None) => (r, a),
        }
    }

    /// Check every option.
    ///
    /// # Errors
    /// [`SimulationError::InvalidOption`] naming the option and its value.
    pub fn validate(&self) -> Result<(), SimulationError> {
        for (name, value) in [("t_start", self.t_start), ("t_end", self.t_end)] {
            if !value.is_finite() {
                return Err(SimulationError::InvalidOption {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if self.t_end <= self.t_start {
            return Err(SimulationError::InvalidOption {
                name: "t_end",
                value: self.t_end,
                reason: "must exceed t_start",
            });
        }
        let (rtol, atol) = self.tolerances();
        for (name, value) in [
            ("rtol", rtol),
            ("atol", atol),
            ("dt", self.dt),
            ("divergence_bound", self.divergence_bound),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimulationError::InvalidOption {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        if self.max_steps == 0 {
            return Err(SimulationError::InvalidOption {
                name: "max_steps",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        if let Some(x0) = &self.x0 {
            for v in x0 {
                if !v.is_finite() {
                    return Err(SimulationError::InvalidOption {
                        name: "x0",
                        value: *v,
                        reason: "every state must be finite",
                    });
                }
            }
        }
        Ok(())
    }
}

/// Tracking metrics of a run, over the whole run (every accepted step and the output grid, up
/// to divergence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// `max |y - y_d|`, at every step end and on the output grid.
    pub max_abs_error: f64,
    /// RMS of `y - y_d` over time, `sqrt(int e^2 dt / T)` (three-point Gauss-Legendre on
    /// every step, from its continuous extension).
    pub rms_error: f64,
    /// `|y - y_d|` at the last time.
    pub final_abs_error: f64,
    /// `max |u|`, at every step end and on the output grid.
    pub u_max: f64,
    /// The largest internal deflection (the plant's
    /// [`internal_size`](crate::system::NormalForm::internal_size) of its internal state, on
    /// the output grid; `max |eta|_inf` for a mechanical plant).
    pub max_internal: f64,
    /// Whether the run diverged.
    pub diverged: bool,
    /// When it diverged.
    pub diverged_at: Option<f64>,
}

/// The result of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult<X: Dim>
where
    DefaultAllocator: Allocator<X>,
{
    /// Controller name.
    pub controller: String,
    /// Output times.
    pub t: Vec<f64>,
    /// Output `y`.
    pub y: Vec<f64>,
    /// Desired output.
    pub yd: Vec<f64>,
    /// Input.
    pub u: Vec<f64>,
    /// Plant states.
    pub x: Vec<OVector<f64, X>>,
    /// The plant's state names.
    pub state_names: Vec<String>,
    /// Metrics.
    pub metrics: Metrics,
    /// Integrator work. With [`SimIntegrator::Rodas4`], `rhs_evals` includes the
    /// evaluations made for the finite-difference Jacobians.
    pub stats: Stats,
    /// The integrator used.
    pub integrator: SimIntegrator,
    /// The tolerances used, `(rtol, atol)` ([`SimOptions::tolerances`]).
    pub tolerances: (f64, f64),
}

/// Gauss-Legendre nodes and weights on `[0, 1]` (three points, exact for degree 5).
pub(crate) const GL3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// Simulate `plant` under `controller` over `[t_start, t_end]` (restarting at the controller's
/// breakpoints).
///
/// The closed-loop state is `(x, c)`: the plant state and the controller's own state. The
/// metrics cover the whole run: the error and the input at every accepted step's end and on
/// the output grid, the RMS error integrated over every step.
///
/// With [`SimIntegrator::Rodas4`] the Jacobian of the closed-loop right-hand side is computed
/// by forward differences ([`fd_jacobian_masked`](crate::integrate::fd_jacobian_masked)) at
/// every accepted step: `NX + NC + 1` evaluations, or `NX + 1` when the controller is
/// [static](Controller::is_static) (its state block of the Jacobian is then zero).
///
/// # Errors
/// [`SimulationError`]: invalid options (an `x0` of the wrong length among them), a failed
/// integration (e.g. a non-finite input). A diverging run is not an error: it stops and
/// reports `diverged`.
pub fn simulate<P, C>(
    plant: &P,
    controller: &mut C,
    opts: &SimOptions,
) -> Result<SimResult<P::State>, SimulationError>
where
    P: NormalForm,
    C: Controller<P::State>,
    P::State: DimAdd<C::State>,
    DefaultAllocator: Allocator<P::State>
        + Allocator<P::Internal>
        + Allocator<C::State>
        + Allocator<DimSum<P::State, C::State>>
        + Allocator<DimSum<P::State, C::State>, DimSum<P::State, C::State>>,
{
    simulate_observed(plant, controller, opts, &mut NoObserver)
}

/// [`simulate`], with `observer`'s [`tick`](Observer::tick) called after every accepted step:
/// a `ControlFlow::Break(())` ends the run with [`SimulationError::Cancelled`] (how the Python
/// package honours Ctrl-C in long runs).
///
/// # Errors
/// As [`simulate`], and [`SimulationError::Cancelled`].
pub fn simulate_observed<P, C>(
    plant: &P,
    controller: &mut C,
    opts: &SimOptions,
    observer: &mut dyn Observer,
) -> Result<SimResult<P::State>, SimulationError>
where
    P: NormalForm,
    C: Controller<P::State>,
    P::State: DimAdd<C::State>,
    DefaultAllocator: Allocator<P::State>
        + Allocator<P::Internal>
        + Allocator<C::State>
        + Allocator<DimSum<P::State, C::State>>
        + Allocator<DimSum<P::State, C::State>, DimSum<P::State, C::State>>,
{
    simulate_recorded(plant, controller, opts, observer, true)
}

/// [`simulate_observed`], keeping the output grid's record (`t`, `y`, `yd`, `u`, `x`,
/// `state_names`) only with `record`: without it those are empty and only the metrics, the
/// statistics and the tolerances are returned, computed exactly as with it (the same steps and
/// the same grid): what a sweep, which keeps one row of metrics per run, needs.
///
/// # Errors
/// As [`simulate_observed`].
pub fn simulate_recorded<P, C>(
    plant: &P,
    controller: &mut C,
    opts: &SimOptions,
    observer: &mut dyn Observer,
    record: bool,
) -> Result<SimResult<P::State>, SimulationError>
where
    P: NormalForm,
    C: Controller<P::State>,
    P::State: DimAdd<C::State>,
    DefaultAllocator: Allocator<P::State>
        + Allocator<P::Internal>
        + Allocator<C::State>
        + Allocator<DimSum<P::State, C::State>>
        + Allocator<DimSum<P::State, C::State>, DimSum<P::State, C::State>>,
{
    opts.validate()?;
    let xdim = plant.state_dim();
    let nx = xdim.value();
    let cdim = controller.state_dim();
    let nc = cdim.value();
    let sdim = xdim.add(cdim);
    let x0: OVector<f64, P::State> = match &opts.x0 {
        Some(v) => {
            if v.len() != nx {
                return Err(SimulationError::StateLength {
                    got: v.len(),
                    states: nx,
                });
            }
            OVector::<f64, P::State>::from_fn_generic(xdim, U1, |i, _| v[i])
        }
        None => {
            let y0 = controller.reference(opts.t_start);
            let w0 = plant.equilibrium(y0).map_err(SystemError::new)?;
            plant.full_state(&w0, &Jet::constant(y0, plant.relative_degree()))
        }
    };
    let c0 = controller.initial_state(opts.t_start);
    let s0 = OVector::<f64, DimSum<P::State, C::State>>::from_fn_generic(sdim, U1, |i, _| {
        if i < nx {
            x0[i]
        } else {
            c0[i - nx]
        }
    });
    let (rtol, atol) = opts.tolerances();
    let int_opts = Options {
        rtol,
        atol,
        max_steps: opts.max_steps,
        dense: false,
        ..Options::default()
    };
    let full_grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).map_err(|e| match e {
        crate::inversion::InversionError::GridTooLarge { points, .. } => {
            SimulationError::GridTooLarge {
                dt: opts.dt,
                t_start: opts.t_start,
                t_end: opts.t_end,
                points,
            }
        }
        _ => SimulationError::InvalidOption {
            name: "dt",
            value: opts.dt,
            reason: "gives an invalid output grid",
        },
    })?;
    let breakpoints = controller.breakpoints();
    let is_static = controller.is_static();
    let name = controller.name();
    let controller = RefCell::new(controller);
    let split = |st: &OVector<f64, DimSum<P::State, C::State>>| {
        (
            OVector::<f64, P::State>::from_fn_generic(xdim, U1, |i, _| st[i]),
            OVector::<f64, C::State>::from_fn_generic(cdim, U1, |i, _| st[nx + i]),
        )
    };
    let f = |tt: f64, st: &OVector<f64, DimSum<P::State, C::State>>| {
        let (x, c) = split(st);
        let (u, dc) = controller.borrow_mut().evaluate(tt, &x, &c);
        let dx = plant
            .rhs(&x, u)
            .unwrap_or_else(|_| OVector::<f64, P::State>::from_element_generic(xdim, U1, f64::NAN));
        OVector::<f64, DimSum<P::State, C::State>>::from_fn_generic(sdim, U1, |i, _| {
            if i < nx {
                dx[i]
            } else {
                dc[i - nx]
            }
        })
    };
    // The output's feedthrough decides whether y needs u.
    let feedthrough = output_gradient(plant, &x0, 0.0).1 != 0.0;
    let input_at = |t: f64, st: &OVector<f64, DimSum<P::State, C::State>>| {
        let (x, c) = split(st);
        controller.borrow_mut().evaluate(t, &x, &c).0
    };
    let error_at = |t: f64, st: &OVector<f64, DimSum<P::State, C::State>>| -> f64 {
        let u = if feedthrough { input_at(t, st) } else { 0.0 };
        let (x, _) = split(st);
        let e = plant.output(&x, u) - controller.borrow().reference(t);
        if e.is_nan() {
            f64::INFINITY
        } else {
            e
        }
    };
    let mut grid = Vec::with_capacity(full_grid.len());
    let mut states = Vec::with_capacity(full_grid.len());
    grid.push(opts.t_start);
    states.push(s0.clone());
    let mut next = 1;
    let mut max_e = error_at(opts.t_start, &s0).abs();
    let mut u_max = input_at(opts.t_start, &s0).abs();
    let mut sq = 0.0;
    let mut cancelled: Option<f64> = None;
    let mut on_step = |step: &dyn StepRecord<DimSum<P::State, C::State>>| -> Control {
        let (t_old, h) = (step.t_old(), step.h());
        let t_new = step.t_new();
        while next < full_grid.len() && full_grid[next] <= t_new {
            let tg = full_grid[next];
            grid.push(tg);
            states.push(step.eval(tg));
            next += 1;
        }
        for (theta, weight) in GL3 {
            let t = t_old + theta * h;
            let e = error_at(t, &step.eval(t));
            sq += weight * h.abs() * e * e;
        }
        let end = step.eval(t_new);
        max_e = max_e.max(error_at(t_new, &end).abs());
        u_max = u_max.max(input_at(t_new, &end).abs());
        if observer.tick(t_new).is_break() {
            cancelled = Some(t_new);
            return Control::Stop;
        }
        if end.amax() > opts.divergence_bound {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let sol = match opts.integrator {
        SimIntegrator::Rk45 => dopri5(
            f,
            opts.t_start,
            s0,
            opts.t_end,
            &breakpoints,
            &int_opts,
            |step: &DenseStep<DimSum<P::State, C::State>>| on_step(step),
        )?,
        SimIntegrator::Rodas4 => {
            // One right-hand side shared by the integrator and the finite differences.
            let rhs = RefCell::new(f);
            let eval =
                |tt: f64, st: &OVector<f64, DimSum<P::State, C::State>>| (rhs.borrow_mut())(tt, st);
            let active: Vec<bool> = (0..nx + nc).map(|i| i < nx || !is_static).collect();
            let per_jacobian = 1 + active.iter().filter(|&&a| a).count();
            let fd_evals = Cell::new(0usize);
            let jac = |tt: f64,
                       st: &OVector<f64, DimSum<P::State, C::State>>,
                       fy: &OVector<f64, DimSum<P::State, C::State>>| {
                fd_evals.set(fd_evals.get() + per_jacobian);
                fd_jacobian_masked(eval, tt, st, fy, Some(&active), 1.0)
            };
            let mut sol = rodas4(
                eval,
                jac,
                opts.t_start,
                s0,
                opts.t_end,
                &breakpoints,
                &int_opts,
                |step: &RodasStep<DimSum<P::State, C::State>>| on_step(step),
            )?;
            sol.stats.rhs_evals += fd_evals.get();
            sol
        }
    };
    if let Some(t) = cancelled {
        return Err(SimulationError::Cancelled { t });
    }
    let stats = sol.stats;
    let diverged_at = sol.stopped.then_some(sol.t_end);
    // Close the record at the divergence time.
    if sol.stopped && grid.last().is_some_and(|&g| g < sol.t_end) {
        grid.push(sol.t_end);
        states.push(sol.y_end.clone());
    }
    let t_final = *grid.last().unwrap_or(&opts.t_start);
    let n = if record { grid.len() } else { 0 };
    let mut out = SimResult {
        controller: name,
        t: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        yd: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        x: Vec::with_capacity(n),
        state_names: if record {
            plant.state_names()
        } else {
            Vec::new()
        },
        metrics: Metrics {
            max_abs_error: max_e,
            rms_error: (sq / (t_final - opts.t_start).max(f64::MIN_POSITIVE)).sqrt(),
            final_abs_error: error_at(sol.t_end, &sol.y_end).abs(),
            u_max,
            max_internal: 0.0,
            diverged: diverged_at.is_some(),
            diverged_at,
        },
        stats,
        integrator: opts.integrator,
        tolerances: (rtol, atol),
    };
    for (&tt, st) in grid.iter().zip(&states) {
        let u = input_at(tt, st);
        let (x, _) = split(st);
        let y = plant.output(&x, u);
        let yd = controller.borrow().reference(tt);
        let m = &mut out.metrics;
        m.max_abs_error = m.max_abs_error.max((y - yd).abs());
        m.u_max = m.u_max.max(u.abs());
        m.max_internal = m
            .max_internal
            .max(plant.internal_size(&plant.internal_state(&x)));
        if !record {
            continue;
        }
        out.t.push(tt);
        out.y.push(y);
        out.yd.push(yd);
        out.u.push(u);
        out.x.push(x);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_default_per_integrator_and_follow_a_given_rtol() {
        let rk = SimOptions::default();
        assert_eq!(rk.tolerances(), (1e-8, 1e-10));
        let ro = SimOptions {
            integrator: SimIntegrator::Rodas4,
            ..SimOptions::default()
        };
        assert_eq!(ro.tolerances(), (1e-5, 1e-7));
        let only_rtol = SimOptions {
            rtol: Some(1e-6),
            ..ro.clone()
        };
        let (r, a) = only_rtol.tolerances();
        assert_eq!(r, 1e-6);
        assert!((a / 1e-8 - 1.0).abs() < 1e-12, "{a}");
        let only_atol = SimOptions {
            atol: Some(1e-9),
            ..ro
        };
        assert_eq!(only_atol.tolerances(), (1e-5, 1e-9));
        let both = SimOptions {
            rtol: Some(1e-3),
            atol: Some(1e-4),
            ..rk.clone()
        };
        assert_eq!(both.tolerances(), (1e-3, 1e-4));
        // A bad resolved tolerance is named by validate.
        let bad = SimOptions {
            rtol: Some(f64::NAN),
            ..rk
        };
        assert!(matches!(
            bad.validate(),
            Err(SimulationError::InvalidOption { name: "rtol", .. })
        ));
    }

    #[test]
    fn integrator_names_round_trip() {
        for &i in SimIntegrator::ALL {
            assert_eq!(i.name().parse::<SimIntegrator>().unwrap(), i);
            assert_eq!(i.to_string(), i.name());
            let json = serde_json::to_string(&i).unwrap();
            assert_eq!(json, format!("\"{}\"", i.name()));
            assert_eq!(serde_json::from_str::<SimIntegrator>(&json).unwrap(), i);
        }
        assert!(matches!(
            "euler".parse::<SimIntegrator>(),
            Err(crate::names::UnknownName { name, .. }) if name == "euler"
        ));
    }
}
