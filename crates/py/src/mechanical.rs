//! Mechanical plants given as expressions (`stinv.MechanicalSystem`): the specification comes
//! as a dict of strings and numbers (the Python layer prints sympy expressions), is compiled
//! by the core's expression layer once, and every evaluation runs in Rust.

use nalgebra::Dim;
use numpy::PyArray2;
use pyo3::prelude::*;

use stinv::plants::expression::MechanicalSpec;
use stinv::scenario::{AnyMechanical, AnySystem};
use stinv::system::{NormalForm, Plant};

use crate::convert;
use crate::error::{Error, Result};

/// A compiled mechanical plant (see `stinv.MechanicalSystem`).
#[pyclass(module = "stinv._core", name = "MechanicalSystem", frozen)]
pub struct PyMechanicalSystem {
    pub(crate) spec: MechanicalSpec,
    pub(crate) plant: AnyMechanical,
}

impl PyMechanicalSystem {
    /// The plant as a system of the scenario layer.
    pub fn any_system(&self) -> AnySystem {
        AnySystem::Mechanical(self.plant.clone())
    }
}

/// Compile a specification: a dict with `q`, `dq`, `mass`, `forces`, `input`, `output`,
/// `parameters` and optionally `internal` (as `[system] kind = "mechanical"` in TOML).
#[pyfunction]
pub fn mechanical_system(spec: &Bound<'_, PyAny>) -> Result<PyMechanicalSystem> {
    let value = convert::to_json("system", spec)?;
    let spec: MechanicalSpec = serde_json::from_value(value).map_err(|e| {
        Error::new(
            crate::error::Kind::Parameter,
            format!("invalid mechanical system: {e}"),
        )
    })?;
    let plant = AnyMechanical::new(&spec)?;
    // The specification as compiled: the rates' default names filled in.
    let spec = stinv::with_mechanical!(AnyMechanical, &plant, p => p.model().spec().clone());
    Ok(PyMechanicalSystem { spec, plant })
}

#[pymethods]
impl PyMechanicalSystem {
    /// The number of coordinates.
    #[getter]
    fn dof(&self) -> usize {
        self.spec.q.len()
    }
    /// The plant states: the coordinates, then the rates.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => p.state_names())
    }
    /// The internal states `(eta, eta')`.
    #[getter]
    fn internal_names(&self) -> Vec<String> {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => p.internal_names())
    }
    /// The output row `c` of `y = c . q`.
    #[getter]
    fn output_row(&self) -> Vec<f64> {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => p.c().iter().copied().collect())
    }
    /// The rows `N` of the internal coordinates `eta = N q`, `(n - 1) x n`.
    #[getter]
    fn internal_rows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => {
            let n = p.complement_rows();
            convert::matrix(py, &nalgebra::DMatrix::from_fn(n.nrows(), n.ncols(), |i, j| n[(i, j)]))
        })
    }
    /// The specification as compiled (rates' names filled in), a dict.
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        convert::to_py(py, &self.spec)
    }
    /// The relative degree (2).
    #[getter]
    fn relative_degree(&self) -> usize {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => p.relative_degree())
    }
    /// The plant's right-hand side `x' = f(x, u)` at one state (for checks; the inversion
    /// never calls back into Python).
    fn rhs(&self, x: Vec<f64>, u: f64) -> Result<Vec<f64>> {
        stinv::with_mechanical!(AnyMechanical, &self.plant, p => {
            let dim = p.state_dim();
            if x.len() != dim.value() {
                return Err(Error::option(
                    "x",
                    crate::error::Attr::Int(x.len()),
                    format!("x has {} entries, the plant has {} states", x.len(), dim.value()),
                ));
            }
            let xv = nalgebra::OVector::<f64, _>::from_fn_generic(dim, nalgebra::U1, |i, _| x[i]);
            let dx = p.rhs(&xv, u)?;
            Ok(dx.iter().copied().collect())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "<stinv._core.MechanicalSystem q={:?} output={}>",
            self.spec.q, self.spec.output
        )
    }
}
