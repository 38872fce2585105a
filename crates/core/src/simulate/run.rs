//! The closed-loop run and its metrics.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::{Controller, SimulationError, NC};
use crate::integrate::{dopri5_piecewise, Control, DenseStep, Options, Stats};
use crate::inversion::uniform_grid;
use crate::model::{from_normal, Robot, NX};
use crate::system::NormalForm;

/// Closed-loop state dimension (plant + controller).
const NS: usize = NX + NC;

/// Options of [`simulate`].
///
/// Defaults: the paper's `t_start = 0.5` s to `t_end = 3` s, starting at rest at the desired
/// output of `t_start` (`x0 = None`); `rtol = 1e-8`, `atol = 1e-10` (the paper's gains make the loop
/// stiff, a pole near `-32600 1/s`: tighter tolerances only add steps, the metrics agree to seven
/// digits with `1e-11`); output every `dt = 1e-3` s;
/// the run counts as diverged (and stops) when a plant or controller state exceeds
/// `divergence_bound = 1e3` in magnitude; at most `max_steps = 2_000_000` steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Initial plant state `(psi, psi')`; `None` is rest at `y_d(t_start)`.
    pub x0: Option<[f64; NX]>,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Output grid spacing (s).
    pub dt: f64,
    /// State magnitude that counts as divergence.
    pub divergence_bound: f64,
    /// Step limit.
    pub max_steps: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            t_start: 0.5,
            t_end: 3.0,
            x0: None,
            rtol: 1e-8,
            atol: 1e-10,
            dt: 1e-3,
            divergence_bound: 1e3,
            max_steps: 2_000_000,
        }
    }
}

impl SimOptions {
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
        for (name, value) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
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
    /// Integrator work.
    pub stats: Stats,
}

#[inline]
fn split_state(s: &SVector<f64, NS>) -> (SVector<f64, NX>, SVector<f64, NC>) {
    (
        s.fixed_rows::<NX>(0).into_owned(),
        s.fixed_rows::<NC>(NX).into_owned(),
    )
}

/// Simulate `plant` under `controller` with `breakpoints` (times where the reference is not
/// smooth; the integration stops there).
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
    let int_opts = Options {
        rtol: opts.rtol,
        atol: opts.atol,
        max_steps: opts.max_steps,
        dense: false,
        ..Options::default()
    };
    let bound = opts.divergence_bound;
    // The output grid is sampled inside each accepted step from its dense record, so the
    // (long, stiff) run keeps no dense output.
    let full_grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).map_err(|_| {
        SimulationError::InvalidOption {
            name: "dt",
            value: opts.dt,
            reason: "gives an invalid output grid",
        }
    })?;
    let mut grid: Vec<f64> = Vec::with_capacity(full_grid.len());
    let mut states: Vec<SVector<f64, NS>> = Vec::with_capacity(full_grid.len());
    grid.push(opts.t_start);
    states.push(s0);
    let mut next = 1;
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
    let sol = dopri5_piecewise(
        f,
        opts.t_start,
        s0,
        opts.t_end,
        breakpoints,
        &int_opts,
        |step: &DenseStep<NS>| {
            let t_new = step.t_old + step.h;
            while next < full_grid.len() && full_grid[next] <= t_new {
                grid.push(full_grid[next]);
                states.push(step.eval(full_grid[next]));
                next += 1;
            }
            if step.eval(t_new).amax() > bound {
                Control::Stop
            } else {
                Control::Continue
            }
        },
    )?;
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
