//! A desired output compiled once: the handle a Python `Trajectory` keeps, so that evaluating
//! it or inverting along it does not convert (and, for samples, fit) it again.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stinv::reference::{Reference, Trajectory, TrajectorySpec};

use crate::convert;
use crate::error::{self, Error, Result};

/// A validated trajectory (a spline already fitted, for samples).
#[pyclass(module = "stinv._core", name = "CompiledTrajectory", frozen)]
pub struct PyTrajectory {
    pub(crate) inner: Trajectory,
}

#[pymethods]
impl PyTrajectory {
    /// `[y, y', y'', y''']` at each time (an `n x 4` array); a NaN time is a
    /// `TrajectoryError` naming it.
    fn jet<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        jets(py, &self.inner, t)
    }
}

/// `[y, y', y'', y''']` of `traj` at each time of `t`.
pub(crate) fn jets<'py>(
    py: Python<'py>,
    traj: &Trajectory,
    t: PyReadonlyArray1<'py, f64>,
) -> Result<Bound<'py, PyArray2<f64>>> {
    let t = t.as_array();
    if let Some(bad) = t.iter().find(|x| x.is_nan()) {
        return Err(Error::new(
            error::Kind::Trajectory,
            format!("time t = {bad} is not a number"),
        )
        .with("name", error::Attr::Str("t".to_string()))
        .with("value", error::Attr::Float(*bad)));
    }
    let times = t.to_vec();
    let out = py.detach(|| {
        let mut out = Array2::zeros((times.len(), 4));
        for (i, &x) in times.iter().enumerate() {
            let jet = traj.jet(x, 3);
            for j in 0..4 {
                out[(i, j)] = jet.d(j);
            }
        }
        out
    });
    Ok(out.into_pyarray(py))
}

/// Validate and compile a trajectory (a dict as the TOML `[trajectory]` table): the handle and
/// its resolved fields, with `rest`, `transition` and `continuity`; a sampled reference's
/// `times` and `values` (smoothed if asked) as arrays.
#[pyfunction]
pub fn compile_trajectory<'py>(
    py: Python<'py>,
    trajectory: &Bound<'py, PyAny>,
) -> Result<(PyTrajectory, Bound<'py, PyAny>)> {
    let traj = convert::trajectory_arg(trajectory)?;
    let d = match &traj {
        // The samples straight into arrays (no copy of the whole spline, no JSON values).
        Trajectory::Samples(r) => {
            let d = PyDict::new(py);
            d.set_item("kind", "samples")?;
            d.set_item("degree", r.degree())?;
            d.set_item("times", PyArray1::from_slice(py, r.times()))?;
            d.set_item("values", PyArray1::from_slice(py, r.values()))?;
            d.into_any()
        }
        other => convert::to_py(py, &TrajectorySpec::from(other.clone()))?,
    };
    let dict = d
        .cast::<PyDict>()
        .map_err(|e| Error::type_error(e.to_string()))?;
    let (a, b) = traj.rest();
    let (t0, tf) = traj.transition();
    dict.set_item("rest", (a, b))?;
    dict.set_item("transition", (t0, tf))?;
    dict.set_item("continuity", traj.smoothness())?;
    Ok((PyTrajectory { inner: traj }, d))
}

/// The number of spline fits of sampled references so far in this process (for tests that
/// check a trajectory is fitted once, not per call).
#[pyfunction]
pub fn spline_fits() -> usize {
    stinv::reference::spline_fits()
}
