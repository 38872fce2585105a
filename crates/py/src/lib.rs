//! `stinv._core`: the Python extension module of stinv.
//!
//! Conversions and delegation only: every function parses its arguments into the core's types,
//! calls the `stinv` library and converts the result (numpy arrays for vectors and matrices).
//! The user-facing API is the `stinv` Python package (`python/stinv`), which wraps this module;
//! `python/stinv/_core.pyi` documents every name defined here.
//!
//! Every core error becomes one of the exception classes of the `error` module; nothing here panics on
//! user input. Long computations release the GIL.

mod convert;
mod error;
mod linear;
mod mechanical;
mod preview;
mod sweep;
mod trajectory;

use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use numpy::{Complex64, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use std::ops::ControlFlow;

use std::sync::Arc;
use stinv::config::ControllerKind;
use stinv::inversion::{self, Cancellable, InversionOptions, IterationInfo};
use stinv::plants::robot::PARAMETER_NAMES;

use stinv::config::Role;
use stinv::inversion::InversionReport;
use stinv::scenario::{system_from_config, DynInverse, DynSystem, Row, Scenario};
use stinv::zero_dynamics::ZeroDynamics;
use stinv::Config;

use crate::error::{Error, Result};

/// The Table 1 values as a dict `{paper name: value}`.
#[pyfunction]
fn default_parameters(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    convert::parameters_dict(py, &stinv::plants::robot::Parameters::default())
}

/// Table 1 with the overrides, validated (and the variant name checked); returns all thirteen.
#[pyfunction]
#[pyo3(signature = (overrides=None, variant="printed"))]
fn check_parameters<'py>(
    py: Python<'py>,
    overrides: Option<&Bound<'py, PyDict>>,
    variant: &str,
) -> Result<Bound<'py, PyDict>> {
    let robot = convert::robot(overrides, variant)?;
    Ok(convert::parameters_dict(py, robot.params())?)
}

/// The linearised zero dynamics at the constant output `at`, as a dict of arrays and numbers.
#[pyfunction]
#[pyo3(signature = (parameters=None, variant="printed", at=0.0, tol=stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL))]
fn zero_dynamics<'py>(
    py: Python<'py>,
    parameters: Option<&Bound<'py, PyDict>>,
    variant: &str,
    at: f64,
    tol: f64,
) -> Result<Bound<'py, PyDict>> {
    let robot = convert::robot(parameters, variant)?;
    let plant = robot.plant();
    let zd = ZeroDynamics::new(&plant, at, tol)?;
    let d = PyDict::new(py);
    let eig: Vec<Complex64> = zd
        .split
        .eigenvalues
        .iter()
        .map(|e| Complex64::new(e.re, e.im))
        .collect();
    d.set_item("at", zd.at)?;
    d.set_item("variant", robot.variant().name())?;
    d.set_item("relative_degree", zd.relative_degree)?;
    d.set_item("decoupling", zd.decoupling)?;
    d.set_item(
        "decoupling_spread",
        robot
            .relative_degree()
            .map(|r| r.spread)
            .unwrap_or(f64::NAN),
    )?;
    d.set_item("eigenvalues", PyArray1::from_vec(py, eig))?;
    d.set_item("n_stable", zd.split.n_stable)?;
    d.set_item("A", convert::matrix(py, &zd.a))?;
    d.set_item("T", convert::matrix(py, &zd.split.t))?;
    d.set_item("T_inv", convert::matrix(py, &zd.split.t_inv))?;
    d.set_item("condition_number", zd.split.condition)?;
    d.set_item("block_residual", zd.block_residual)?;
    Ok(d)
}

/// The number of samples of the grid `a, a + dt, .., b`, checked as the results check it
/// (`OptionError` naming `dt` for a bad or too fine one): called before a solve, so that a `dt`
/// too fine for the transition is refused before seconds of solving.
#[pyfunction]
fn check_grid(a: f64, b: f64, dt: f64) -> Result<usize> {
    Ok(inversion::check_grid(a, b, dt)?)
}

/// The default inversion options with `method` and the overrides, validated, as a dict.
#[pyfunction]
#[pyo3(signature = (method="auto", options=None))]
fn inversion_options<'py>(
    py: Python<'py>,
    method: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyAny>> {
    let opts = convert::inversion_options(method, options)?;
    convert::to_py(py, &opts)
}

/// The options of a discrete plant's inverse from a configuration's solver options (a dict of
/// `[solver]` keys over the defaults) and the plant's `dt`, as the command line reads them
/// ([`stinv::scenario::discrete_options`]).
#[pyfunction]
#[pyo3(signature = (solver, dt))]
fn discrete_options<'py>(
    py: Python<'py>,
    solver: Option<&Bound<'py, PyDict>>,
    dt: f64,
) -> Result<Bound<'py, PyAny>> {
    let overrides = solver.map(|d| d.copy()).transpose()?;
    if let Some(d) = &overrides {
        // The method has nothing to do for a discrete plant (and may be any name here).
        if d.contains("method")? {
            d.del_item("method")?;
        }
    }
    let solver = convert::inversion_options("auto", overrides.as_ref())?;
    let opts = stinv::scenario::discrete_options(&solver, dt)?;
    convert::to_py(py, &opts)
}

/// The closed-loop integrator's name, checked (`OptionError` naming `integrator` otherwise).
#[pyfunction]
fn sim_integrator(name: &str) -> Result<&'static str> {
    Ok(name.parse::<stinv::simulate::SimIntegrator>()?.name())
}

/// A configuration as a dict, with its trajectory resolved (every field given).
fn config_dict<'py>(py: Python<'py>, cfg: &Config) -> Result<Bound<'py, PyAny>> {
    let d = convert::to_py(py, cfg)?;
    d.set_item("trajectory", convert::to_py(py, &cfg.trajectory()?)?)?;
    Ok(d)
}

/// A TOML configuration (text) as a dict (see [`config_dict`]).
#[pyfunction]
fn config_from_toml<'py>(py: Python<'py>, text: &str) -> Result<Bound<'py, PyAny>> {
    config_dict(py, &Config::from_toml_str(text)?)
}

/// A TOML configuration file as a dict (see [`config_dict`]).
#[pyfunction]
fn config_from_file<'py>(py: Python<'py>, path: std::path::PathBuf) -> Result<Bound<'py, PyAny>> {
    config_dict(py, &Config::from_file(&path)?)
}

/// The stable inverse computed by [`invert`]: a handle on the core's dense solution.
#[pyclass(module = "stinv._core", name = "StableInverse", frozen)]
struct PyStableInverse {
    inner: Arc<dyn DynInverse>,
    /// What is known at the end of the solve (`u_max` comes from `inner`, when first read).
    summary: InversionReport,
    options: InversionOptions,
}

/// Samples of the desired state as a dict of arrays: `stream` hands each row to the sink,
/// which appends it to the columns (about 190 bytes per point for the robot, all in the arrays
/// the caller keeps), with the GIL released while they fill.
fn rows_dict<'py>(
    py: Python<'py>,
    inv: &dyn DynInverse,
    capacity: usize,
    stream: impl Send
        + FnOnce(
            &mut dyn FnMut(&Row) -> std::result::Result<(), inversion::InversionError>,
        ) -> std::result::Result<(), inversion::InversionError>,
) -> Result<Bound<'py, PyDict>> {
    let (nx, nw) = (inv.state_names().len(), inv.internal_names().len());
    let mut cols = [(); 5].map(|_| Vec::<f64>::with_capacity(capacity));
    let mut x = Vec::<f64>::with_capacity(capacity * nx);
    let mut w = Vec::<f64>::with_capacity(capacity * nw);
    // Ctrl-C (any pending signal) is checked every 65,536 rows: sampling 1e7 points ignored
    // it for seconds.
    let mut pending: Option<PyErr> = None;
    let mut count = 0usize;
    let result = py.detach(|| {
        stream(&mut |r| {
            let values = [r.t, r.jet.y(), r.jet.d(1), r.jet.d(2), r.u];
            for (col, v) in cols.iter_mut().zip(values) {
                col.push(v);
            }
            x.extend_from_slice(&r.x);
            w.extend_from_slice(&r.w);
            count += 1;
            if count % 65_536 == 0 {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    pending = Some(e);
                    return Err(inversion::InversionError::Cancelled { iteration: 0 });
                }
            }
            Ok(())
        })
    });
    if let Some(e) = pending {
        return Err(e.into());
    }
    result?;
    let n = cols[0].len();
    let d = PyDict::new(py);
    let [t, y, dy, ddy, u] = cols;
    for (name, col) in [
        ("t", t),
        ("y_d", y),
        ("dy_d", dy),
        ("ddy_d", ddy),
        ("u_d", u),
    ] {
        d.set_item(name, col.into_pyarray(py))?;
    }
    // Row-major `(n, m)` from the rows appended in order (moved, not copied).
    let table = |v: Vec<f64>, m: usize| {
        Array2::from_shape_vec((n, m), v).map_err(|e| {
            Error::new(
                error::Kind::Numerical,
                format!("samples of inconsistent length: {e}"),
            )
        })
    };
    d.set_item("x", table(x, nx)?.into_pyarray(py))?;
    d.set_item("w", table(w, nw)?.into_pyarray(py))?;
    Ok(d)
}

#[pymethods]
impl PyStableInverse {
    /// The method that ran: `"exact"`, `"paper"` or `"spectral"` (`"auto"` resolved).
    #[getter]
    fn method(&self) -> &'static str {
        self.summary.method.name()
    }
    /// The sweeps' integrator, `"rk45"` or `"dop853"` (`"auto"` resolved); `"none"` for the
    /// spectral method, which has no sweeps.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.summary.integrator.map_or("none", |i| i.name())
    }
    /// Window start.
    #[getter]
    fn t_start(&self) -> f64 {
        self.summary.t_start
    }
    /// Window end.
    #[getter]
    fn t_end(&self) -> f64 {
        self.summary.t_end
    }
    /// Picard iterations done.
    #[getter]
    fn iterations(&self) -> usize {
        self.summary.iterations
    }
    /// `"converged"`, `"noise_floor"` or `"iteration_cap"`.
    #[getter]
    fn termination(&self) -> &'static str {
        self.summary.termination.name()
    }
    /// Whether the iteration converged.
    #[getter]
    fn converged(&self) -> bool {
        self.summary.converged
    }
    /// The change of the stable part after each iteration.
    #[getter]
    fn changes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vector(py, self.summary.changes.clone())
    }
    /// Right-hand-side evaluations of the sweeps.
    #[getter]
    fn rhs_evals(&self) -> usize {
        self.summary.rhs_evals
    }
    /// Accepted steps of the sweeps.
    #[getter]
    fn steps(&self) -> usize {
        self.summary.steps
    }
    /// Maximum `|y - y_d|` of the open-loop replay (None if not run).
    #[getter]
    fn replay_max_error(&self) -> Option<f64> {
        self.summary.replay_max_error
    }
    /// Right-hand-side evaluations of the replay.
    #[getter]
    fn replay_rhs_evals(&self) -> usize {
        self.summary.replay_rhs_evals
    }
    /// What the caller should know about the result (the note the CLI prints): where
    /// `max_padding` capped the automatic window, sweeps on zero dynamics too stiff for them,
    /// a fallback of `method="auto"`; else None.
    #[getter]
    fn note(&self) -> Option<String> {
        self.summary.note.clone()
    }
    /// Maximum `|u_d|` on the check grid.
    #[getter]
    fn u_max(&self) -> Result<f64> {
        Ok(self.inner.u_max()?)
    }
    /// The split's `T` (8 x 8).
    #[getter]
    #[pyo3(name = "T")]
    fn t_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, &self.inner.split().0)
    }
    /// Number of stable coordinates.
    #[getter]
    fn n_stable(&self) -> usize {
        self.summary.n_stable
    }
    /// The effective options (every field), as a dict.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        convert::to_py(py, &self.options)
    }

    /// Where the results are shown by default: the window, or for a linear plant the
    /// transition with its exact tails (until they decayed to `tail_tol`).
    #[getter]
    fn output_window(&self) -> (f64, f64) {
        let [a, b] = self.summary.output_window;
        (a, b)
    }
    /// The names of the plant states.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    /// The names of the internal states.
    #[getter]
    fn internal_names(&self) -> Vec<String> {
        self.inner.internal_names()
    }

    /// The number of samples every `dt` over the output window (checks `dt`: OptionError for a
    /// bad one or a grid beyond the size limit, without sampling).
    fn sample_count(&self, dt: f64) -> Result<usize> {
        Ok(self.inner.sample_grid(dt)?.len())
    }

    /// Sample on the uniform grid `a, a + dt, ..., b` of the output window (the window, or a
    /// linear plant's transition with its tails).
    fn sample<'py>(&self, py: Python<'py>, dt: f64) -> Result<Bound<'py, PyDict>> {
        // The grid first: a bad dt is an error before anything is allocated for the samples.
        let grid = self.inner.sample_grid(dt)?;
        let inner = &*self.inner;
        rows_dict(py, inner, grid.len(), |sink| {
            inner.for_each_sample(&grid, sink)
        })
    }

    /// The desired state at each time (any time: outside the window, the tails).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> Result<Bound<'py, PyDict>> {
        let times: Vec<f64> = t.as_array().to_vec();
        let inner = &*self.inner;
        rows_dict(py, inner, times.len(), |sink| {
            inner.for_each_row(times.iter().copied(), sink)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "<stinv._core.StableInverse method={} window=[{}, {}] iterations={} termination={}>",
            self.summary.method.name(),
            self.summary.t_start,
            self.summary.t_end,
            self.summary.iterations,
            self.summary.termination.name()
        )
    }
}

/// Compute the stable inverse. `trajectory` is `(kind, t0, tf, start, height)`; `options` the
/// solver options by name; `progress(iteration, change, rhs_evals)` is called after each
/// iteration with the GIL held. The computation itself runs with the GIL released.
#[pyfunction]
#[pyo3(signature = (parameters, variant, trajectory, method="auto", options=None, progress=None))]
fn invert(
    py: Python<'_>,
    parameters: Option<&Bound<'_, PyDict>>,
    variant: &str,
    trajectory: &Bound<'_, PyAny>,
    method: &str,
    options: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> Result<PyStableInverse> {
    let robot: Arc<dyn DynSystem> = Arc::new(convert::robot(parameters, variant)?.plant());
    invert_system(py, &*robot, trajectory, method, options, progress)
}

/// Compute the stable inverse of a continuous linear plant (as [`invert`]).
#[pyfunction]
#[pyo3(signature = (system, trajectory, method="auto", options=None, progress=None))]
fn invert_linear(
    py: Python<'_>,
    system: &linear::PyLinearSystem,
    trajectory: &Bound<'_, PyAny>,
    method: &str,
    options: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> Result<PyStableInverse> {
    let Some(any) = system.system() else {
        return Err(Error::new(
            error::Kind::Option,
            "invert_linear needs a continuous plant (dt = None); discrete plants use invert_discrete",
        ));
    };
    invert_system(py, &*any, trajectory, method, options, progress)
}

/// Compute the stable inverse of a mechanical plant given as expressions (as [`invert`]).
#[pyfunction]
#[pyo3(signature = (system, trajectory, method="auto", options=None, progress=None))]
fn invert_mechanical(
    py: Python<'_>,
    system: &mechanical::PyMechanicalSystem,
    trajectory: &Bound<'_, PyAny>,
    method: &str,
    options: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> Result<PyStableInverse> {
    invert_system(py, &*system.system, trajectory, method, options, progress)
}

/// The system of a `[system]` table (a dict shaped like the TOML section: any kind), checked.
fn system_from_table(system: &Bound<'_, PyAny>) -> Result<Arc<dyn DynSystem>> {
    let value = convert::to_json("system", system)?;
    let spec: stinv::config::SystemSpec =
        serde_json::from_value(value).map_err(|e| stinv::config::ConfigError::Parse {
            path: None,
            message: format!("[system] {e}"),
        })?;
    let cfg = Config {
        system: spec,
        ..Config::default()
    };
    cfg.validate_settings()?;
    if cfg.is_discrete() {
        return Err(Error::new(
            error::Kind::Option,
            "a discrete plant is inverted by stinv.LinearSystem(..., dt=...) (invert_discrete)",
        ));
    }
    Ok(system_from_config(&cfg, Role::Model)?)
}

/// Compute the stable inverse of the system of a `[system]` table (as [`invert`]).
#[pyfunction]
#[pyo3(signature = (system, trajectory, method="auto", options=None, progress=None))]
fn invert_table(
    py: Python<'_>,
    system: &Bound<'_, PyAny>,
    trajectory: &Bound<'_, PyAny>,
    method: &str,
    options: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> Result<PyStableInverse> {
    let any = system_from_table(system)?;
    invert_system(py, &*any, trajectory, method, options, progress)
}

/// The linearised zero dynamics of a mechanical plant given as expressions at the constant
/// output `at`, as a dict (eigenvalues, split, names).
#[pyfunction]
#[pyo3(signature = (system, at=0.0, tol=stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL))]
fn mechanical_zero_dynamics<'py>(
    py: Python<'py>,
    system: &mechanical::PyMechanicalSystem,
    at: f64,
    tol: f64,
) -> Result<Bound<'py, PyAny>> {
    let summary = system.system.zero_dynamics(at, tol)?;
    convert::to_py(py, &summary)
}

/// The linearised zero dynamics of the system of a `[system]` table (any continuous kind), as
/// [`mechanical_zero_dynamics`].
#[pyfunction]
#[pyo3(signature = (system, at=0.0, tol=stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL))]
fn table_zero_dynamics<'py>(
    py: Python<'py>,
    system: &Bound<'py, PyAny>,
    at: f64,
    tol: f64,
) -> Result<Bound<'py, PyAny>> {
    let summary = system_from_table(system)?.zero_dynamics(at, tol)?;
    convert::to_py(py, &summary)
}

/// The body of [`invert`], [`invert_linear`] and [`invert_mechanical`].
fn invert_system(
    py: Python<'_>,
    system: &dyn DynSystem,
    trajectory: &Bound<'_, PyAny>,
    method: &str,
    options: Option<&Bound<'_, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> Result<PyStableInverse> {
    let traj = convert::trajectory_arg(trajectory)?;
    let opts = convert::inversion_options(method, options)?;
    if let Some(cb) = &progress {
        if !cb.bind(py).is_callable() {
            return Err(Error::type_error("progress must be callable or None"));
        }
    }
    // The observer runs on this thread inside `detach`; it re-attaches to call back. The first
    // exception (from the callback, or a pending signal such as Ctrl-C) stops the iteration
    // and is raised.
    let mut pending: Option<PyErr> = None;
    let result = py.detach(|| {
        let mut observer = Cancellable(|info: &IterationInfo| {
            Python::attach(|py| {
                if let Some(cb) = &progress {
                    if let Err(e) = cb.call1(py, (info.iteration, info.change, info.rhs_evals)) {
                        pending = Some(e);
                        return;
                    }
                }
                if let Err(e) = py.check_signals() {
                    pending = Some(e);
                }
            });
            if pending.is_some() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        system.invert(&traj, &opts, &mut observer)
    });
    if let Some(e) = pending {
        return Err(e.into());
    }
    let inner = result?;
    Ok(PyStableInverse {
        summary: inner.summary(),
        inner,
        options: opts,
    })
}

/// An observer that honours Ctrl-C (any pending Python signal): checked after every iteration
/// of an inversion and, at most every 20 ms, between the steps of a closed-loop run. The first
/// exception stops the run and is raised.
#[derive(Default)]
struct Interrupts {
    pending: Option<PyErr>,
    last: Option<std::time::Instant>,
}

impl Interrupts {
    fn check(&mut self) -> ControlFlow<()> {
        self.last = Some(std::time::Instant::now());
        Python::attach(|py| {
            if let Err(e) = py.check_signals() {
                self.pending = Some(e);
            }
        });
        if self.pending.is_some() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

impl inversion::Observer for Interrupts {
    fn observe(&mut self, _info: &IterationInfo) -> ControlFlow<()> {
        self.check()
    }

    fn tick(&mut self, _t: f64) -> ControlFlow<()> {
        match self.last {
            Some(last) if last.elapsed() < std::time::Duration::from_millis(20) => {
                ControlFlow::Continue(())
            }
            _ => self.check(),
        }
    }
}

/// A configuration from a dict shaped like the TOML file (`variant`, `parameters`,
/// `trajectory`, `solver`, `controller`, `plant`, `simulation`), validated.
fn config_from_dict(config: Option<&Bound<'_, PyDict>>) -> Result<Config> {
    let Some(config) = config else {
        return Ok(Config::default());
    };
    let value = convert::to_json("config", config.as_any())?;
    let cfg: Config =
        serde_json::from_value(value).map_err(|e| stinv::config::ConfigError::Parse {
            path: None,
            message: e.to_string(),
        })?;
    cfg.validate()?;
    Ok(cfg)
}

/// Simulate the closed loop of the configuration (a dict shaped like the TOML file) with
/// `controller` (`stable-inversion`, `pd`, `io-linearization`, `causal-inversion`); returns a
/// dict of arrays (`t, y, y_d, u, x`) and metrics. Runs with the GIL released.
#[pyfunction]
#[pyo3(signature = (config=None, controller="stable-inversion"))]
fn simulate<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyDict>>,
    controller: &str,
) -> Result<Bound<'py, PyDict>> {
    let cfg = config_from_dict(config)?;
    let kind: ControllerKind = controller.parse()?;
    let scenario = Scenario::from_config(&cfg)?;
    run_scenario(py, &scenario, kind)
}

/// A section of the configuration (`controller`, `simulation`) from a dict shaped like its
/// TOML table; `None` is the defaults.
fn section<T: serde::de::DeserializeOwned + Default>(
    name: &str,
    value: Option<&Bound<'_, PyAny>>,
) -> Result<T> {
    let Some(value) = value else {
        return Ok(T::default());
    };
    let json = convert::to_json(name, value)?;
    Ok(
        serde_json::from_value(json).map_err(|e| stinv::config::ConfigError::Parse {
            path: None,
            message: format!("[{name}] {e}"),
        })?,
    )
}

/// The system object of a `stinv._core` class (`MechanicalSystem`, or a continuous
/// `LinearSystem`): the plant it holds, compiled when it was made.
fn held_system(name: &str, obj: &Bound<'_, PyAny>) -> Result<Arc<dyn DynSystem>> {
    if let Ok(m) = obj.cast::<mechanical::PyMechanicalSystem>() {
        return Ok(Arc::clone(&m.get().system));
    }
    if let Ok(l) = obj.cast::<linear::PyLinearSystem>() {
        return l.get().system().ok_or_else(|| {
            Error::option(
                name,
                error::Attr::Str("discrete".into()),
                format!("{name}: the closed loop runs continuous plants; a discrete plant's inverse is fed through the plant by compare()"),
            )
        });
    }
    Err(Error::type_error(format!(
        "{name} must be a stinv._core MechanicalSystem or LinearSystem"
    )))
}

/// Simulate the closed loop of `model` (a `MechanicalSystem` or continuous `LinearSystem`,
/// compiled once when it was made) on `plant` (another of the same type; `None`: the model
/// itself), tracking `trajectory` with `controller`. `solver`, `controller_table` and
/// `simulation` are dicts shaped like the TOML tables. Returns the dict of [`simulate`]. Runs
/// with the GIL released.
#[pyfunction]
#[pyo3(signature = (model, trajectory, plant=None, solver=None, controller_table=None, simulation=None, controller="stable-inversion"))]
#[allow(clippy::too_many_arguments)]
fn simulate_system<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    trajectory: &Bound<'py, PyAny>,
    plant: Option<&Bound<'py, PyAny>>,
    solver: Option<&Bound<'py, PyAny>>,
    controller_table: Option<&Bound<'py, PyAny>>,
    simulation: Option<&Bound<'py, PyAny>>,
    controller: &str,
) -> Result<Bound<'py, PyDict>> {
    let kind: ControllerKind = controller.parse()?;
    let model = held_system("model", model)?;
    let plant = match plant {
        Some(p) if !p.is_none() => held_system("plant", p)?,
        _ => Arc::clone(&model),
    };
    let solver: InversionOptions = section("solver", solver)?;
    solver.validate()?;
    let controller: stinv::config::ControllerConfig = section("controller", controller_table)?;
    controller.validate()?;
    let simulation: stinv::config::SimulationSpec = section("simulation", simulation)?;
    simulation.validate()?;
    let scenario = Scenario {
        model,
        plant,
        trajectory: convert::trajectory_arg(trajectory)?,
        solver,
        controller,
        simulation,
    };
    run_scenario(py, &scenario, kind)
}

/// Run a scenario with `kind` (GIL released, Ctrl-C honoured) and return the run as a dict.
fn run_scenario<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    kind: ControllerKind,
) -> Result<Bound<'py, PyDict>> {
    let mut interrupts = Interrupts::default();
    let result = py.detach(|| scenario.run_with(kind, &mut interrupts));
    if let Some(e) = interrupts.pending {
        return Err(e.into());
    }
    let result = result?;
    let sim = result.sim;
    let d = PyDict::new(py);
    let nx = sim.state_names.len();
    d.set_item("controller", kind.name())?;
    d.set_item("t", convert::vector(py, sim.t))?;
    d.set_item("y", convert::vector(py, sim.y))?;
    d.set_item("y_d", convert::vector(py, sim.yd))?;
    d.set_item("u", convert::vector(py, sim.u))?;
    d.set_item("x", convert::rows(py, &sim.x, nx))?;
    d.set_item("state_names", sim.state_names.clone())?;
    d.set_item("system", scenario.model.kind())?;
    d.set_item("metrics", convert::to_py(py, &sim.metrics)?)?;
    d.set_item("rhs_evals", sim.stats.rhs_evals)?;
    d.set_item("steps", sim.stats.accepted)?;
    d.set_item("integrator", sim.integrator.name())?;
    d.set_item("rtol", sim.tolerances.0)?;
    d.set_item("atol", sim.tolerances.1)?;
    if let Some(inv) = result.inverse {
        let summary = inv.summary();
        d.set_item("replay_max_error", summary.replay_max_error)?;
        d.set_item("iterations", summary.iterations)?;
    }
    Ok(d)
}

/// Reproduce the paper into `out_dir` (as `stinv reproduce`); returns the summary dict.
#[pyfunction]
#[pyo3(signature = (out_dir, config=None, no_figures=false))]
fn reproduce<'py>(
    py: Python<'py>,
    out_dir: std::path::PathBuf,
    config: Option<&Bound<'py, PyDict>>,
    no_figures: bool,
) -> Result<Bound<'py, PyAny>> {
    let config = config_from_dict(config)?;
    let summary = py.detach(|| {
        stinv_report::reproduce(
            &out_dir,
            &stinv_report::ReproduceOptions { config, no_figures },
        )
    })?;
    convert::to_py(py, &summary)
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // The exception classes are declared in stinv/errors.py (see error.rs); the exit status of
    // each, as the command line's.
    let exit_status = PyDict::new(py);
    for kind in error::Kind::ALL {
        exit_status.set_item(error::class_name(kind), kind.exit_status())?;
    }
    m.add("EXIT_STATUS", exit_status)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PARAMETER_NAMES", PyTuple::new(py, PARAMETER_NAMES)?)?;
    // The names of the named enums, from their one list in the core.
    m.add("METHODS", PyTuple::new(py, inversion::Method::NAMES)?)?;
    m.add(
        "INTEGRATORS",
        PyTuple::new(py, inversion::Integrator::NAMES)?,
    )?;
    m.add(
        "SIM_INTEGRATORS",
        PyTuple::new(py, stinv::simulate::SimIntegrator::NAMES)?,
    )?;
    m.add("CONTROLLERS", PyTuple::new(py, ControllerKind::NAMES)?)?;
    m.add(
        "VARIANTS",
        PyTuple::new(py, stinv::plants::robot::Variant::NAMES)?,
    )?;
    m.add(
        "SYSTEM_KINDS",
        PyTuple::new(py, stinv::config::SystemKind::NAMES)?,
    )?;
    m.add(
        "DEFAULT_HYPERBOLICITY_TOL",
        stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL,
    )?;
    m.add_class::<PyStableInverse>()?;
    m.add_class::<linear::PyLinearSystem>()?;
    m.add_class::<linear::PyDiscreteInverse>()?;
    m.add_class::<mechanical::PyMechanicalSystem>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(trajectory::compile_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::spline_fits, m)?)?;
    m.add_class::<preview::PyPreviewInverse>()?;
    m.add_function(wrap_pyfunction!(preview::continuous_preview, m)?)?;
    m.add_function(wrap_pyfunction!(mechanical::mechanical_system, m)?)?;
    m.add_function(wrap_pyfunction!(mechanical::compilations, m)?)?;
    m.add_function(wrap_pyfunction!(invert_mechanical, m)?)?;
    m.add_function(wrap_pyfunction!(invert_table, m)?)?;
    m.add_function(wrap_pyfunction!(table_zero_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(mechanical_zero_dynamics, m)?)?;
    m.add(
        "TRAJECTORY_KINDS",
        PyTuple::new(py, stinv::reference::KINDS)?,
    )?;
    {
        use stinv::system::{NormalForm, Plant};
        let robot = stinv::plants::robot::RobotPlant::default();
        m.add(
            "ROBOT_STATE_NAMES",
            PyTuple::new(py, Plant::state_names(&robot))?,
        )?;
        m.add(
            "ROBOT_INTERNAL_NAMES",
            PyTuple::new(py, NormalForm::internal_names(&robot))?,
        )?;
    }
    m.add_function(wrap_pyfunction!(linear::linear_system, m)?)?;
    m.add_function(wrap_pyfunction!(linear::linear_from_tf, m)?)?;
    m.add_function(wrap_pyfunction!(linear::invert_discrete, m)?)?;
    m.add_function(wrap_pyfunction!(invert_linear, m)?)?;
    m.add_function(wrap_pyfunction!(default_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(check_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(zero_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(inversion_options, m)?)?;
    m.add_function(wrap_pyfunction!(discrete_options, m)?)?;
    m.add_function(wrap_pyfunction!(check_grid, m)?)?;
    m.add_function(wrap_pyfunction!(sim_integrator, m)?)?;
    m.add_function(wrap_pyfunction!(config_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(config_from_file, m)?)?;
    m.add_function(wrap_pyfunction!(invert, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_system, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    sweep::register(m)?;
    Ok(())
}
