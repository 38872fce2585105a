//! Mechanical plants with several inputs and outputs from Python (`stinv.MechanicalSystem`
//! with an input matrix and a list of outputs): the specification as a dict, compiled once by
//! the core ([`stinv::plants::mimo_mechanical`]), and its stable inverse
//! ([`stinv::inversion::vector`]). Conversion and delegation only.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::inversion::vector::{invert_vector, VectorInverse};
use stinv::plants::mimo_mechanical::{MimoMechanicalPlant, MimoMechanicalSpec};
use stinv::reference::Trajectory;
use stinv::system::{vector_linearisation, VectorNormalForm};

use crate::convert;
use crate::error::{Error, Kind, Result};
use crate::mimo::{check_range, samples_dict};

/// A compiled mechanical plant with several inputs and outputs.
#[pyclass(module = "stinv._core", name = "MimoMechanicalSystem", frozen)]
pub struct PyMimoMechanicalSystem {
    inner: MimoMechanicalPlant,
}

/// Compile a specification: a dict with `q`, `dq`, `mass`, `forces`, `input` (rows of `m`
/// entries), `output` (`m` entries), `parameters` and optionally `internal`, `inputs`.
#[pyfunction]
pub fn mimo_mechanical_system(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
) -> Result<PyMimoMechanicalSystem> {
    let value = convert::to_json("system", spec)?;
    let spec: MimoMechanicalSpec = serde_json::from_value(value).map_err(|e| {
        Error::new(
            Kind::Parameter,
            format!("invalid mechanical system with several inputs: {e}"),
        )
    })?;
    let inner = py.detach(|| spec.plant())?;
    Ok(PyMimoMechanicalSystem { inner })
}

#[pymethods]
impl PyMimoMechanicalSystem {
    /// The specification as compiled (rates' names filled in), a dict.
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        convert::to_py(py, self.inner.spec())
    }

    /// The vector relative degree.
    #[getter]
    fn relative_degrees(&self) -> Vec<usize> {
        self.inner.relative_degrees()
    }

    /// The names of the states, inputs, outputs and internal states.
    #[getter]
    fn names(&self) -> (Vec<String>, Vec<String>, Vec<String>, Vec<String>) {
        (
            self.inner.state_names(),
            self.inner.input_names(),
            self.inner.output_names(),
            self.inner.internal_names(),
        )
    }

    /// The output matrix `C` of `y = C q`.
    #[getter]
    fn output_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.output_matrix())
    }

    /// The rows `N` of the internal coordinates `eta = N q`.
    #[getter]
    fn internal_rows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, self.inner.complement())
    }

    /// `x' = f(x, u)`.
    fn rhs<'py>(
        &self,
        py: Python<'py>,
        x: Vec<f64>,
        u: Vec<f64>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let (n, m) = (self.inner.state_dim(), self.inner.outputs());
        if x.len() != n || u.len() != m {
            return Err(Error::new(
                Kind::Option,
                format!(
                    "rhs takes a state of {n} and an input of {m} entries, got {} and {}",
                    x.len(),
                    u.len()
                ),
            ));
        }
        let dx = self.inner.rhs(
            &nalgebra::DVector::from_vec(x),
            &nalgebra::DVector::from_vec(u),
        )?;
        Ok(convert::vector(py, dx.iter().copied().collect()))
    }

    /// The zero dynamics at the constant outputs `c`: the equilibrium `w*` and the Jacobian.
    #[allow(clippy::type_complexity)]
    fn zero_dynamics<'py>(
        &self,
        py: Python<'py>,
        c: Vec<f64>,
    ) -> Result<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
        if c.len() != self.inner.outputs() {
            return Err(Error::new(
                Kind::Option,
                format!(
                    "the outputs at rest need {} values, got {}",
                    self.inner.outputs(),
                    c.len()
                ),
            ));
        }
        let (w, a) = vector_linearisation(&self.inner, &c)?;
        Ok((
            convert::vector(py, w.iter().copied().collect()),
            convert::matrix(py, &a),
        ))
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
            stinv::scenario::MimoModel::Mechanical(self.inner.clone()),
            Some(self.inner.input_names()),
            trajectories,
            solver,
            controller,
            simulation,
        )
    }

    /// The exact stable inverse for one trajectory per output, with the inversion options of
    /// `options`.
    #[pyo3(signature = (trajectories, options=None))]
    fn invert(
        &self,
        py: Python<'_>,
        trajectories: Vec<Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> Result<PyVectorInverse> {
        let refs = trajectories
            .iter()
            .map(convert::trajectory_arg)
            .collect::<Result<Vec<Trajectory>>>()?;
        let opts = convert::inversion_options("auto", options)?;
        let plant = &self.inner;
        let inner = py.detach(|| invert_vector(plant, refs, &opts))?;
        Ok(PyVectorInverse { inner })
    }
}

/// The stable inverse of a [`PyMimoMechanicalSystem`].
#[pyclass(module = "stinv._core", name = "VectorInverse", frozen)]
pub struct PyVectorInverse {
    inner: VectorInverse<MimoMechanicalPlant, Trajectory>,
}

#[pymethods]
impl PyVectorInverse {
    /// The window of the collocation `(a, b)`.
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

    /// Newton iterations, collocation pieces and the last residual.
    #[getter]
    fn solver(&self) -> (usize, usize, f64) {
        (
            self.inner.iterations(),
            self.inner.pieces(),
            self.inner.residual(),
        )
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

    /// The inverse at the times `t`.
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
