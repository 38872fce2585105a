//! The paper's robot: Table 1 and its overrides, checked by the core.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert;
use crate::error::Result;

/// The Table 1 values as a dict `{paper name: value}`.
#[pyfunction]
pub fn default_parameters(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    convert::parameters_dict(py, &stinv::plants::robot::Parameters::default())
}

/// Table 1 with the overrides, validated (and the variant name checked); returns all thirteen.
#[pyfunction]
#[pyo3(signature = (overrides=None, variant="printed"))]
pub fn check_parameters<'py>(
    py: Python<'py>,
    overrides: Option<&Bound<'py, PyDict>>,
    variant: &str,
) -> Result<Bound<'py, PyDict>> {
    let robot = convert::robot(overrides, variant)?;
    Ok(convert::parameters_dict(py, robot.params())?)
}
