//! The closed-loop run and its metrics.

use std::cell::{Cell, RefCell};

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::{Controller, SimulationError, NC};
use nalgebra::Const;

use crate::integrate::{
    dopri5, fd_jacobian_masked, rodas4, Control, DenseStep, Options, RodasStep, Stats, StepRecord,
};
use crate::inversion::uniform_grid;
use crate::model::{from_normal, Robot, NX};
use crate::system::NormalForm;

/// Closed-loop state dimension (plant + controller).
const NS: usize = NX + NC;

/// The integrator of the closed loop.
///
/// The paper's gains make the loop stiff (a pole near `-32600 1/s`): the explicit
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SimIntegrator {
    /// Dormand-Prince 5(4) ([`dopri5`]), the paper's integrator: the default.
    #[default]
    #[serde(rename = "rk45")]
    Rk45,
    /// The Rosenbrock method RODAS4 ([`rodas4`]), for the stiff loop.
    #[serde(rename = "rodas4")]
    Rodas4,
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

    /// The name used in configuration files: `rk45` or `rodas4`.
    pub fn name(self) -> &'static str {
        match self {
            SimIntegrator::Rk45 => "rk45",
            SimIntegrator::Rodas4 => "rodas4",
        }
    }
}

impl std::str::FromStr for SimIntegrator {
    type Err = SimulationError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rk45" => Ok(SimIntegrator::Rk45),
            "rodas4" => Ok(SimIntegrator::Rodas4),
            other => Err(SimulationError::UnknownIntegrator {
                name: other.to_string(),
            }),
        }
    }
}

impl std::fmt::Display for SimIntegrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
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
/// this stiff loop, see [`SimIntegrator`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Initial plant state `(psi, psi')`; `None` is rest at `y_d(t_start)`.
    pub x0: Option<[f64; NX]>,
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
        if let Some(x0) = self.x0 {
            for (i, v) in x0.iter().enumerate() {
                if !v.is_finite() {
                    return Err(SimulationError::InvalidOption {
                        name: "x0",
                        value: *v,
                        reason: if i < 5 {
                            "position must be finite"
                        } else {
                            "velocity must be finite"
                        },
                    });
                }
            }
        }
        Ok(())
    }
}

/// Tracking metrics of a run (over the output grid, up to divergence).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// `max |y - y_d|` (rad).
    pub max_abs_error: f64,
    /// RMS of `y - y_d` (rad).
    pub rms_error: f64,
    /// `|y - y_d|` at the last time (rad).
    pub final_abs_error: f64,
    /// `max |u|` (N m).
    pub u_max: f64,
    /// Largest internal deflection `max |eta|_inf`, `eta = (x_p, y_p, theta_l - theta_r, theta_p)`.
    pub max_internal: f64,
    /// Largest link-rotor deflection `max |theta_l - theta_r|` (rad).
    pub max_link_deflection: f64,
    /// Whether the run diverged.
    pub diverged: bool,
    /// When it diverged.
    pub diverged_at: Option<f64>,
}

/// The result of a closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Controller name.
    pub controller: String,
    /// Output times.
    pub t: Vec<f64>,
    /// Output `y = theta_l - theta_p`.
    pub y: Vec<f64>,
    /// Desired output.
    pub yd: Vec<f64>,
    /// Input.
    pub u: Vec<f64>,
    /// Plant states.
    pub x: Vec<SVector<f64, NX>>,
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

#[inline]
fn split_state(s: &SVector<f64, NS>) -> (SVector<f64, NX>, SVector<f64, NC>) {
    (
        s.fixed_rows::<NX>(0).into_owned(),
        s.fixed_rows::<NC>(NX).into_owned(),
    )
}

/// The output grid, sampled inside each accepted step from its continuous extension (so the
/// long, stiff run keeps no dense output), and the divergence check.
struct Sampler<'a> {
    full_grid: &'a [f64],
    next: usize,
    grid: Vec<f64>,
    states: Vec<SVector<f64, NS>>,
    bound: f64,
}

impl Sampler<'_> {
    fn step<R: StepRecord<Const<NS>>>(&mut self, step: &R) -> Control {
        let t_new = step.t_new();
        while self.next < self.full_grid.len() && self.full_grid[self.next] <= t_new {
            let tg = self.full_grid[self.next];
            self.grid.push(tg);
            self.states.push(step.eval(tg));
            self.next += 1;
        }
        if step.eval(t_new).amax() > self.bound {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// Simulate `plant` under `controller` with `breakpoints` (times where the reference is not
/// smooth; the integration stops there).
///
/// With [`SimIntegrator::Rodas4`] the Jacobian of the closed-loop right-hand side is computed
/// by forward differences ([`fd_jacobian_masked`](crate::integrate::fd_jacobian_masked)) at
/// every accepted step: `NX + NC + 1` evaluations, or `NX + 1` when the controller is
/// [static](Controller::is_static) (its state block of the Jacobian is then zero).
///
/// # Errors
/// [`SimulationError`]: invalid options, a failed integration (e.g. a non-finite input). A
/// diverging run is not an error: it stops and reports `diverged`.
pub fn simulate(
    plant: &Robot,
    controller: &mut dyn Controller,
    breakpoints: &[f64],
    opts: &SimOptions,
) -> Result<SimResult, SimulationError> {
    opts.validate()?;
    let x0 = match opts.x0 {
        Some(v) => SVector::<f64, NX>::from(v),
        None => {
            let y0 = controller.reference(opts.t_start);
            from_normal(y0, 0.0, &plant.equilibrium(y0))
        }
    };
    let c0 = controller.initial_state(opts.t_start);
    let mut s0 = SVector::<f64, NS>::zeros();
    s0.fixed_rows_mut::<NX>(0).copy_from(&x0);
    s0.fixed_rows_mut::<NC>(NX).copy_from(&c0);
    let (rtol, atol) = opts.tolerances();
    let int_opts = Options {
        rtol,
        atol,
        max_steps: opts.max_steps,
        dense: false,
        ..Options::default()
    };
    let full_grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).map_err(|_| {
        SimulationError::InvalidOption {
            name: "dt",
            value: opts.dt,
            reason: "gives an invalid output grid",
        }
    })?;
    let mut sampler = Sampler {
        full_grid: &full_grid,
        next: 1,
        grid: Vec::with_capacity(full_grid.len()),
        states: Vec::with_capacity(full_grid.len()),
        bound: opts.divergence_bound,
    };
    sampler.grid.push(opts.t_start);
    sampler.states.push(s0);
    let is_static = controller.is_static();
    let f = |tt: f64, st: &SVector<f64, NS>| -> SVector<f64, NS> {
        let (x, c) = split_state(st);
        let (u, dc) = controller.evaluate(tt, &x, &c);
        let dx = match plant.plant_rhs(&x, u) {
            Ok(dx) => dx,
            Err(_) => SVector::<f64, NX>::from_element(f64::NAN),
        };
        let mut out = SVector::<f64, NS>::zeros();
        out.fixed_rows_mut::<NX>(0).copy_from(&dx);
        out.fixed_rows_mut::<NC>(NX).copy_from(&dc);
        out
    };
    let sol = match opts.integrator {
        SimIntegrator::Rk45 => dopri5(
            f,
            opts.t_start,
            s0,
            opts.t_end,
            breakpoints,
            &int_opts,
            |step: &DenseStep<Const<NS>>| sampler.step(step),
        )?,
        SimIntegrator::Rodas4 => {
            // One right-hand side shared by the integrator and the finite differences.
            let rhs = RefCell::new(f);
            let eval = |tt: f64, st: &SVector<f64, NS>| (rhs.borrow_mut())(tt, st);
            let active: [bool; NS] = std::array::from_fn(|i| i < NX || !is_static);
            let per_jacobian = 1 + active.iter().filter(|&&a| a).count();
            let fd_evals = Cell::new(0usize);
            let jac = |tt: f64, st: &SVector<f64, NS>, fy: &SVector<f64, NS>| {
                fd_evals.set(fd_evals.get() + per_jacobian);
                fd_jacobian_masked(eval, tt, st, fy, Some(&active), 1.0)
            };
            let mut sol = rodas4(
                eval,
                jac,
                opts.t_start,
                s0,
                opts.t_end,
                breakpoints,
                &int_opts,
                |step: &RodasStep<Const<NS>>| sampler.step(step),
            )?;
            sol.stats.rhs_evals += fd_evals.get();
            sol
        }
    };
    let Sampler {
        mut grid,
        mut states,
        ..
    } = sampler;
    let stats = sol.stats;
    let diverged_at = sol.stopped.then_some(sol.t_end);
    // Close the record at the divergence time.
    if sol.stopped && grid.last().is_some_and(|&g| g < sol.t_end) {
        grid.push(sol.t_end);
        states.push(sol.y_end);
    }
    let n = grid.len();
    let mut out = SimResult {
        controller: controller.name().to_string(),
        t: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        yd: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        x: Vec::with_capacity(n),
        metrics: Metrics {
            max_abs_error: 0.0,
            rms_error: 0.0,
            final_abs_error: 0.0,
            u_max: 0.0,
            max_internal: 0.0,
            max_link_deflection: 0.0,
            diverged: diverged_at.is_some(),
            diverged_at,
        },
        stats,
        integrator: opts.integrator,
        tolerances: (rtol, atol),
    };
    let mut sq = 0.0;
    for (&tt, st) in grid.iter().zip(&states) {
        let (x, c) = split_state(st);
        let (u, _) = controller.evaluate(tt, &x, &c);
        let y = Robot::output(&x);
        let yd = controller.reference(tt);
        let e = (y - yd).abs();
        let m = &mut out.metrics;
        m.max_abs_error = m.max_abs_error.max(e);
        m.final_abs_error = e;
        m.u_max = m.u_max.max(u.abs());
        let lr = (x[2] - x[3]).abs();
        m.max_link_deflection = m.max_link_deflection.max(lr);
        m.max_internal = m
            .max_internal
            .max(x[0].abs().max(x[1].abs()).max(lr).max(x[4].abs()));
        sq += e * e;
        out.t.push(tt);
        out.y.push(y);
        out.yd.push(yd);
        out.u.push(u);
        out.x.push(x);
    }
    out.metrics.rms_error = (sq / n as f64).sqrt();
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
            ..ro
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
            ..rk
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
        for i in [SimIntegrator::Rk45, SimIntegrator::Rodas4] {
            assert_eq!(i.name().parse::<SimIntegrator>().unwrap(), i);
            assert_eq!(i.to_string(), i.name());
            let json = serde_json::to_string(&i).unwrap();
            assert_eq!(json, format!("\"{}\"", i.name()));
            assert_eq!(serde_json::from_str::<SimIntegrator>(&json).unwrap(), i);
        }
        assert!(matches!(
            "euler".parse::<SimIntegrator>(),
            Err(SimulationError::UnknownIntegrator { name }) if name == "euler"
        ));
    }
}
