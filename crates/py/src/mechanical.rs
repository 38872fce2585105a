//! Mechanical plants given as expressions (`stinv.MechanicalSystem`): the specification comes
//! as a dict of strings and numbers (the Python layer prints sympy expressions), is compiled
//! by the core's expression layer once, and every evaluation runs in Rust.

use std::sync::Arc;

use numpy::PyArray2;
use pyo3::prelude::*;

use stinv::plants::expression::MechanicalSpec;
use stinv::system::DynSystem;

use crate::convert;
use crate::error::{Error, Result};

/// A compiled mechanical plant (see `stinv.MechanicalSystem`): compiled once, when it is made,
/// and shared by every inversion, zero-dynamics analysis and closed loop of it. What every plant
/// has (names, relative degree, the right-hand side) is its `system`'s; this class has what
/// only a plant given as expressions has.
#[pyclass(module = "stinv._core", name = "MechanicalSystem", frozen)]
pub struct PyMechanicalSystem {
    pub(crate) spec: MechanicalSpec,
    pub(crate) system: Arc<dyn DynSystem>,
    output_row: Vec<f64>,
    internal_rows: nalgebra::DMatrix<f64>,
}

/// Compile a specification: a dict with `q`, `dq`, `mass`, `forces`, `input`, `output`,
/// `parameters` and optionally `internal` (as `[system] kind = "mechanical"` in TOML).
#[pyfunction]
pub fn mechanical_system(py: Python<'_>, spec: &Bound<'_, PyAny>) -> Result<PyMechanicalSystem> {
    let value = convert::to_json("system", spec)?;
    let spec: MechanicalSpec = serde_json::from_value(value).map_err(|e| {
        Error::new(
            crate::error::Kind::Parameter,
            format!("invalid mechanical system: {e}"),
        )
    })?;
    let compiled = py.detach(|| spec.compile())?;
    Ok(PyMechanicalSystem {
        spec: compiled.spec,
        system: compiled.system,
        output_row: compiled.output_row,
        internal_rows: compiled.internal_rows,
    })
}

/// How many times a mechanical plant was compiled in this process (for the tests that check a
/// plant is compiled once).
#[pyfunction]
pub fn compilations() -> usize {
    stinv::plants::expression::compilations()
}

#[pymethods]
impl PyMechanicalSystem {
    /// The number of coordinates.
    #[getter]
    fn dof(&self) -> usize {
        self.spec.q.len()
    }
    /// The output row `c` of `y = c . q`.
    #[getter]
    fn output_row(&self) -> Vec<f64> {
        self.output_row.clone()
    }
    /// The rows `N` of the internal coordinates `eta = N q`, `(n - 1) x n`.
    #[getter]
    fn internal_rows<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix(py, &self.internal_rows)
    }
    /// The specification as compiled (rates' names filled in), a dict.
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        convert::to_py(py, &self.spec)
    }
    /// The compiled plant as a `System` (the same plant, not a copy: nothing is compiled
    /// again).
    #[getter]
    fn system(&self) -> crate::system::PySystem {
        crate::system::PySystem::new(Arc::clone(&self.system))
    }
    fn __repr__(&self) -> String {
        format!(
            "<stinv._core.MechanicalSystem q={:?} output={}>",
            self.spec.q, self.spec.output
        )
    }
}
