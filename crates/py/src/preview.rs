//! The streaming preview inverse from Python: `PreviewInverse`. Conversion and delegation only;
//! the numerics are the core's [`stinv::preview`].

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use stinv::diagnostic::Diagnose;
use stinv::preview::{
    mimo_preview_for_tolerance, preview_for_tolerance, MimoPreviewInverse, PreviewError,
    PreviewInverse,
};

use crate::convert;
use crate::error::{Attr, Error, Kind, Result};
use crate::linear::{Linear, PyLinearSystem};
use crate::mimo::PyMimoSystem;

fn err(e: PreviewError) -> Error {
    e.diagnose().into()
}

fn discrete(system: &PyLinearSystem) -> Result<&stinv::plants::linear::DiscretePlant> {
    match &system.inner {
        Linear::Discrete(p) => Ok(p),
        Linear::Continuous(_) => Err(Error::new(
            Kind::Parameter,
            "system: the preview inverse needs a discrete plant (dt given), not a continuous \
             one; discretise it first (e.g. python-control's c2d)",
        )
        .with("name", Attr::Str("system".to_string()))),
    }
}

/// The stable inverse of a discrete linear plant with a finite preview (see
/// `stinv.PreviewInverse`).
#[pyclass(module = "stinv._core", name = "PreviewInverse")]
pub struct PyPreviewInverse {
    inner: PreviewInverse,
}

#[pymethods]
impl PyPreviewInverse {
    #[new]
    #[pyo3(signature = (system, preview, hyperbolicity_tol=None))]
    fn new(
        system: &PyLinearSystem,
        preview: usize,
        hyperbolicity_tol: Option<f64>,
    ) -> Result<Self> {
        let tol = hyperbolicity_tol
            .unwrap_or(stinv::plants::linear::DiscreteOptions::default().hyperbolicity_tol);
        Ok(Self {
            inner: PreviewInverse::with_hyperbolicity_tol(discrete(system)?, preview, tol)
                .map_err(err)?,
        })
    }

    /// The preview, in samples.
    #[getter]
    fn preview(&self) -> usize {
        self.inner.preview()
    }

    /// The latency of `push`, in samples.
    #[getter]
    fn latency(&self) -> usize {
        self.inner.latency()
    }

    /// Samples pushed since the last reset.
    #[getter]
    fn pushed(&self) -> u64 {
        self.inner.pushed()
    }

    /// The kernel on `(y[k], .., y[k + N])`.
    #[getter]
    fn kernel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vector(py, self.inner.kernel().to_vec())
    }

    /// Feed `y[k]`; `u[k - N]` or `None` while the buffer fills.
    fn push(&mut self, y: f64) -> Result<Option<f64>> {
        self.inner.push(y).map_err(err)
    }

    /// The inputs for a whole reference (held before and after).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y: PyReadonlyArray1<'py, f64>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let ys = y.as_array().to_vec();
        let u = self.inner.run(&ys).map_err(err)?;
        Ok(convert::vector(py, u))
    }

    /// Forget the stream.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The preview (samples) whose truncation factor `|z_u|^-(N - d)` is below `tol`.
    #[staticmethod]
    fn preview_for_tolerance(system: &PyLinearSystem, tol: f64) -> Result<usize> {
        preview_for_tolerance(discrete(system)?, tol).map_err(err)
    }
}

/// The stable inverse of a square discrete MIMO plant with a finite preview (see
/// `stinv.PreviewInverse`).
#[pyclass(module = "stinv._core", name = "MimoPreviewInverse")]
pub struct PyMimoPreviewInverse {
    inner: MimoPreviewInverse,
}

#[pymethods]
impl PyMimoPreviewInverse {
    #[new]
    #[pyo3(signature = (system, preview, hyperbolicity_tol=None))]
    fn new(system: &PyMimoSystem, preview: usize, hyperbolicity_tol: Option<f64>) -> Result<Self> {
        let tol = hyperbolicity_tol
            .unwrap_or(stinv::plants::linear::DiscreteOptions::default().hyperbolicity_tol);
        Ok(Self {
            inner: MimoPreviewInverse::with_hyperbolicity_tol(&system.inner, preview, tol)
                .map_err(err)?,
        })
    }

    /// The preview, in samples.
    #[getter]
    fn preview(&self) -> usize {
        self.inner.preview()
    }

    /// The latency of `push`, in samples.
    #[getter]
    fn latency(&self) -> usize {
        self.inner.latency()
    }

    /// Samples pushed since the last reset.
    #[getter]
    fn pushed(&self) -> u64 {
        self.inner.pushed()
    }

    /// The delays, one per output.
    #[getter]
    fn delays(&self) -> Vec<usize> {
        self.inner.delays().to_vec()
    }

    /// The kernel blocks, `(N + 1, m, m)` flattened row-major as `m` rows of `(N + 1) m`.
    #[getter]
    fn kernel<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let m = self.inner.m();
        let k = self.inner.kernel().to_vec();
        let cols = k.len() / m.max(1);
        convert::flat_rows(py, k, m, cols)
    }

    /// Feed `y[k]` (`m` values); `u[k - N]` (`m` values) or `None` while the buffer fills.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        y: PyReadonlyArray1<'py, f64>,
    ) -> Result<Option<Bound<'py, PyArray1<f64>>>> {
        let y = y.as_array();
        let pushed = match y.as_slice() {
            Some(s) => self.inner.push(s),
            None => self.inner.push(&y.to_vec()),
        }
        .map_err(err)?;
        Ok(pushed.map(|u| PyArray1::from_slice(py, u)))
    }

    /// The inputs `(K, m)` for a whole reference `(K, m)` (held before and after).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y: PyReadonlyArray2<'py, f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let arr = y.as_array();
        let (rows, cols) = arr.dim();
        if cols != self.inner.m() {
            return Err(err(PreviewError::SampleLength {
                index: 0,
                len: cols,
                expected: self.inner.m(),
            }));
        }
        let ys: Vec<f64> = arr.iter().copied().collect();
        let u = self.inner.run(&ys).map_err(err)?;
        convert::flat_rows(py, u, rows, cols)
    }

    /// Forget the stream.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The preview (samples) whose truncation factor `|z_u|^-(N - r_max)` is below `tol`.
    #[staticmethod]
    fn preview_for_tolerance(system: &PyMimoSystem, tol: f64) -> Result<usize> {
        mimo_preview_for_tolerance(&system.inner, tol).map_err(err)
    }
}

/// The offline preview inverse of a continuous linear plant at the times `t`
/// ([`stinv::preview::continuous_preview`]): a dict with `t`, `u_d` (from `y_d` on
/// `(-inf, t + preview]` only), `u_exact` (the exact stable inverse) and `max_error`.
#[pyfunction]
pub fn continuous_preview<'py>(
    py: Python<'py>,
    system: &PyLinearSystem,
    trajectory: &Bound<'py, PyAny>,
    preview: f64,
    t: PyReadonlyArray1<'py, f64>,
) -> Result<Bound<'py, pyo3::types::PyDict>> {
    let Linear::Continuous(plant) = &system.inner else {
        return Err(Error::new(
            Kind::Option,
            "preview: the offline preview of stable_inverse is for continuous plants; a discrete \
             plant streams through stinv.PreviewInverse",
        )
        .with("name", Attr::Str("preview".to_string())));
    };
    let traj = convert::trajectory_arg(trajectory)?;
    let times = t.as_array().to_vec();
    let r = py
        .detach(|| stinv::preview::continuous_preview(plant, &traj, preview, &times))
        .map_err(err)?;
    let d = pyo3::types::PyDict::new(py);
    let max_error = r.max_error();
    d.set_item("t", PyArray1::from_vec(py, r.t))?;
    d.set_item("u_d", PyArray1::from_vec(py, r.u))?;
    d.set_item("u_exact", PyArray1::from_vec(py, r.u_exact))?;
    d.set_item("max_error", max_error)?;
    Ok(d)
}

/// The receding-horizon preview inverse of any continuous plant
/// ([`stinv::preview::receding_horizon`]): a dict with `t`, `y_d`, `u_d` (each block's input
/// from `y_d` known up to the block's start plus `preview`), `u_exact`, `max_error` and
/// `inversions`; `past` is `"carried"` (the stable part from block to block) or
/// `"recomputed"` (from the known past). Runs with the GIL released.
#[pyfunction]
#[pyo3(signature = (system, trajectory, preview, block, samples_per_block, method, options=None, past="carried"))]
#[allow(clippy::too_many_arguments)]
pub fn receding_horizon<'py>(
    py: Python<'py>,
    system: &crate::system::PySystem,
    trajectory: &Bound<'py, PyAny>,
    preview: f64,
    block: f64,
    samples_per_block: usize,
    method: &str,
    options: Option<&Bound<'py, pyo3::types::PyDict>>,
    past: &str,
) -> Result<Bound<'py, pyo3::types::PyDict>> {
    let past = match past {
        "carried" => stinv::preview::Past::Carried,
        "recomputed" => stinv::preview::Past::Recomputed,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "past = {other:?}: expected \"carried\" or \"recomputed\""
            ))
            .into())
        }
    };
    let traj = convert::trajectory_arg(trajectory)?;
    let opts = convert::inversion_options(method, options)?;
    let inner = std::sync::Arc::clone(&system.inner);
    let r = py
        .detach(|| inner.receding_horizon(&traj, preview, block, samples_per_block, &opts, past))
        .map_err(err)?;
    let d = pyo3::types::PyDict::new(py);
    let max_error = r.max_error();
    d.set_item("t", PyArray1::from_vec(py, r.t))?;
    d.set_item("y_d", PyArray1::from_vec(py, r.y_d))?;
    d.set_item("u_d", PyArray1::from_vec(py, r.u))?;
    d.set_item("u_exact", PyArray1::from_vec(py, r.u_exact))?;
    d.set_item("max_error", max_error)?;
    d.set_item("inversions", r.inversions)?;
    Ok(d)
}
