//! Square linear plants with several inputs and outputs from Python: `MimoLinearSystem` and its
//! stable inverse. Conversion and delegation only; the numerics are the core's
//! [`stinv::plants::linear::mimo`].

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::plants::linear::mimo::{MimoInverse, MimoPlant, MimoSamples, MimoStateSpace};
use stinv::reference::Trajectory;

use crate::convert;
use crate::error::{Attr, Error, Kind, Result};

/// A square linear plant (see `stinv.MimoLinearSystem`).
#[pyclass(module = "stinv._core", name = "MimoLinearSystem", frozen)]
pub struct PyMimoSystem {
    pub(crate) inner: MimoPlant,
}

/// The plant from the rows of `A`, `B` (`n x m`), `C` (`m x n`) and `D` (`m x m`, or empty for
/// zero), continuous (`dt = None`) or discrete.
#[pyfunction]
#[pyo3(signature = (a, b, c, d, dt=None))]
pub fn mimo_system(
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    dt: Option<f64>,
) -> Result<PyMimoSystem> {
    let ss = MimoStateSpace::from_rows(&a, &b, &c, &d)?;
    let inner = match dt {
        Some(dt) => MimoPlant::discrete(ss, dt)?,
        None => MimoPlant::continuous(ss)?,
    };
    Ok(PyMimoSystem { inner })
}

#[pymethods]
impl PyMimoSystem {
    /// `A`.
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.state_space().a())
    }

    /// `B`.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.state_space().b())
    }

    /// `C`.
    #[getter]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.state_space().c())
    }

    /// `D`.
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.state_space().d())
    }

    /// The sample time (`None`: continuous).
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt()
    }

    /// The vector relative degree.
    #[getter]
    fn relative_degrees(&self) -> Vec<usize> {
        self.inner.relative_degrees().to_vec()
    }

    /// The decoupling matrix `D*`.
    #[getter]
    fn decoupling<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, &self.inner.normal_form().decoupling)
    }

    /// The transmission zeros.
    fn zeros<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<numpy::Complex64>>> {
        Ok(PyArray1::from_vec(py, complex(&self.inner.zeros()?)))
    }

    /// The poles.
    fn poles<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<numpy::Complex64>>> {
        Ok(PyArray1::from_vec(py, complex(&self.inner.poles()?)))
    }

    /// The static gain matrix.
    fn dc_gain<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        Ok(convert::matrix(py, &self.inner.dc_gain()?))
    }

    /// The closed loop `u = u_d + K (x_d - x)` tracking one trajectory per output (see
    /// `simulate::run_mimo`); `solver`, `controller` and `simulation` are dicts shaped like the
    /// TOML tables.
    #[pyo3(signature = (trajectories, solver=None, controller=None, simulation=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        trajectories: Vec<Bound<'py, PyAny>>,
        solver: Option<&Bound<'py, PyAny>>,
        controller: Option<&Bound<'py, PyAny>>,
        simulation: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyDict>> {
        crate::simulate::mimo_held(
            py,
            stinv::scenario::MimoModel::Linear(self.inner.clone()),
            None,
            trajectories,
            solver,
            controller,
            simulation,
        )
    }

    /// The exact stable inverse for one trajectory per output (compiled trajectories, dicts
    /// or tuples, as `trajectory_arg` reads them), with the inversion options of `method`
    /// and `options`.
    #[pyo3(signature = (trajectories, options=None))]
    fn invert(
        &self,
        py: Python<'_>,
        trajectories: Vec<Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> Result<PyMimoInverse> {
        let refs = trajectories
            .iter()
            .map(convert::trajectory_arg)
            .collect::<Result<Vec<Trajectory>>>()?;
        let opts = convert::inversion_options("auto", options)?;
        let plant = &self.inner;
        let inner = py.detach(|| plant.invert(refs, &opts))?;
        Ok(PyMimoInverse { inner })
    }
}

fn complex(v: &[stinv::linalg::split::Eigenvalue]) -> Vec<numpy::Complex64> {
    v.iter()
        .map(|e| numpy::Complex64::new(e.re, e.im))
        .collect()
}

/// The stable inverse of a [`PyMimoSystem`].
#[pyclass(module = "stinv._core", name = "MimoInverse", frozen)]
pub struct PyMimoInverse {
    inner: MimoInverse<Trajectory>,
}

pub(crate) fn samples_dict<'py>(py: Python<'py>, s: &MimoSamples) -> Result<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("t", convert::vector(py, s.t.clone()))?;
    out.set_item("u", convert::matrix(py, &s.u))?;
    out.set_item("y", convert::matrix(py, &s.y))?;
    out.set_item("x", convert::matrix(py, &s.x))?;
    out.set_item("eta", convert::matrix(py, &s.eta))?;
    Ok(out)
}

/// An `OptionError` unless `(a, b)` are two finite times with `a <= b`.
pub(crate) fn check_range(a: f64, b: f64) -> Result<()> {
    if a.is_finite() && b.is_finite() && a <= b {
        return Ok(());
    }
    Err(Error::new(
        Kind::Option,
        format!("t = ({a}, {b}) must be two finite times with a <= b"),
    )
    .with("name", Attr::Str("t".into()))
    .with("value", Attr::Float(if a.is_finite() { b } else { a })))
}

#[pymethods]
impl PyMimoInverse {
    /// The default window `(a, b)`.
    #[getter]
    fn window(&self) -> (f64, f64) {
        let [a, b] = self.inner.window();
        (a, b)
    }

    /// The union of the references' transitions.
    #[getter]
    fn transition(&self) -> (f64, f64) {
        self.inner.transition()
    }

    /// The samples on the round grid of `dt` over `range` (default: the window), as a dict of
    /// arrays `t`, `u`, `y`, `x`, `eta`.
    #[pyo3(signature = (dt, range=None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        range: Option<(f64, f64)>,
    ) -> Result<Bound<'py, PyDict>> {
        let [a, b] = range.map_or(self.inner.window(), |(a, b)| [a, b]);
        check_range(a, b)?;
        let inner = &self.inner;
        let s = py.detach(|| inner.sample_range(dt, [a, b]))?;
        samples_dict(py, &s)
    }

    /// The inverse at the times `t` (a discrete plant's at the nearest samples).
    fn sample_at<'py>(&self, py: Python<'py>, t: Vec<f64>) -> Result<Bound<'py, PyDict>> {
        let inner = &self.inner;
        let s = py.detach(|| inner.sample_at(&t))?;
        samples_dict(py, &s)
    }

    /// The largest `|u_i|` of each input over the window.
    fn u_max(&self, py: Python<'_>) -> Result<Vec<f64>> {
        let inner = &self.inner;
        Ok(py.detach(|| inner.u_max())?)
    }
}
