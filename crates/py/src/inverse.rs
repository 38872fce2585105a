//! The stable inverse of a continuous plant of any kind (`stinv._core.StableInverse`): the
//! solve with its progress callback, the report, and the samples streamed into numpy arrays.

use std::ops::ControlFlow;
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::inversion::{self, Cancellable, InversionOptions, InversionReport, IterationInfo};
use stinv::scenario::{DynInverse, DynSystem, Row};

use crate::convert;
use crate::error::{self, Error, Result};

/// The stable inverse of a continuous plant (any kind), computed by `System.stable_inverse`: a
/// handle on the core's dense solution.
#[pyclass(module = "stinv._core", name = "StableInverse", frozen)]
pub struct PyStableInverse {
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
    /// The split's `T` (`n_w x n_w`, 8 x 8 for the robot).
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

    /// The number of samples at `t = k dt` covering `range` (default: the output window);
    /// checks `dt` (OptionError for a bad one or a grid beyond the size limit) without
    /// sampling.
    #[pyo3(signature = (dt, range=None))]
    fn sample_count(&self, dt: f64, range: Option<(f64, f64)>) -> Result<usize> {
        Ok(self
            .inner
            .sample_grid_over(dt, range.map(|(a, b)| [a, b]))?
            .len())
    }

    /// Sample on the round grid `t = k dt` covering `range` (default: the output window, the
    /// window or a linear plant's transition with its tails).
    #[pyo3(signature = (dt, range=None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        range: Option<(f64, f64)>,
    ) -> Result<Bound<'py, PyDict>> {
        // The grid first: a bad dt is an error before anything is allocated for the samples.
        let grid = self
            .inner
            .sample_grid_over(dt, range.map(|(a, b)| [a, b]))?;
        let inner = &*self.inner;
        rows_dict(py, inner, grid.len(), |sink| {
            inner.for_each_sample(&grid, sink)
        })
    }

    /// `u_d` alone at each time (any time: outside the window, the tails), with the GIL
    /// released: the inputs' affine map for a linear plant solved in closed form.
    fn inputs<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let times: Vec<f64> = t.as_array().to_vec();
        let inner = self.inner.clone();
        let u = py.detach(move || inner.inputs_at(&times))?;
        Ok(u.into_pyarray(py))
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

/// The stable inverse of `system` along `trajectory` (a compiled `Trajectory`, a dict shaped
/// like the TOML `[trajectory]` table, or `(kind, t0, tf, start, height)`), with the solver
/// options `options` over the defaults of `method`. `progress(iteration, change, rhs_evals)` is
/// called after each iteration with the GIL held; the computation runs with the GIL released,
/// and the first exception (the callback's, or a pending signal such as Ctrl-C) stops it and is
/// raised.
pub fn solve(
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
