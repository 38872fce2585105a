//! `stinv._core`: the Python extension module of stinv.
//!
//! Conversions and delegation only: every function parses its arguments into the core's types,
//! calls the `stinv` library and converts the result (numpy arrays for vectors and matrices).
//! The user-facing API is the `stinv` Python package (`python/stinv`), which wraps this module;
//! `python/stinv/_core.pyi` documents every name defined here.
//!
//! One module per domain: `system` (the one class of every continuous plant, built once and
//! reused), `inverse` (its stable inverse), `simulate` (closed loops), `config` (options and
//! configurations), `robot` (Table 1), `linear`, `mimo` and `mechanical` (the plants users build, and
//! the discrete inverse), `trajectory`, `preview`, `sweep`; `convert` and `error` serve them
//! all. The module itself is declared once, below.
//!
//! Every core error becomes one of the exception classes of the `error` module; nothing here panics on
//! user input. Long computations release the GIL.

mod config;
mod convert;
mod error;
mod inverse;
mod learn;
mod linear;
mod mechanical;
mod mimo;
mod mimo_mechanical;
mod preview;
mod robot;
mod simulate;
mod sweep;
mod system;
mod trajectory;

use pyo3::prelude::*;

/// The extension module `stinv._core`: its classes and functions, and the constants of the
/// core (names of methods, integrators, controllers, variants, kinds; the exit statuses).
#[pymodule]
mod _core {
    #[pymodule_export]
    use crate::system::PySystem;

    #[pymodule_export]
    use crate::inverse::PyStableInverse;

    #[pymodule_export]
    use crate::linear::{
        invert_discrete, linear_from_tf, linear_system, PyDiscreteInverse, PyLinearSystem,
    };

    #[pymodule_export]
    use crate::mimo::{mimo_system, PyMimoInverse, PyMimoSystem};

    #[pymodule_export]
    use crate::mimo_mechanical::{mimo_mechanical_system, PyMimoMechanicalSystem, PyVectorInverse};

    #[pymodule_export]
    use crate::mechanical::{compilations, mechanical_system, PyMechanicalSystem};

    #[pymodule_export]
    use crate::trajectory::{compile_trajectory, spline_fits, PyTrajectory};

    #[pymodule_export]
    use crate::preview::{
        continuous_preview, receding_horizon, PyMimoPreviewInverse, PyPreviewInverse,
    };

    #[pymodule_export]
    use crate::robot::{check_parameters, default_parameters};

    #[pymodule_export]
    use crate::config::{
        check_grid, config_from_file, config_from_toml, discrete_options, inversion_options,
        sim_integrator,
    };

    #[pymodule_export]
    use crate::simulate::{reproduce, simulate};

    #[pymodule_export]
    use crate::sweep::{sweep_run, sweep_variants};

    #[pymodule_export]
    use crate::learn::learn_run;

    use pyo3::prelude::*;
    use pyo3::types::{PyDict, PyTuple};

    /// The constants: names from their one list in the core, and the exit status of each
    /// exception class.
    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        use stinv::system::{NormalForm, Plant};
        let py = m.py();
        // The exception classes are declared in stinv/errors.py (see error.rs); the exit status
        // of each, as the command line's.
        let exit_status = PyDict::new(py);
        for kind in crate::error::Kind::ALL {
            exit_status.set_item(crate::error::class_name(kind), kind.exit_status())?;
        }
        m.add("EXIT_STATUS", exit_status)?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add(
            "PARAMETER_NAMES",
            PyTuple::new(py, stinv::plants::robot::PARAMETER_NAMES)?,
        )?;
        m.add(
            "METHODS",
            PyTuple::new(py, stinv::inversion::Method::NAMES)?,
        )?;
        m.add(
            "INTEGRATORS",
            PyTuple::new(py, stinv::inversion::Integrator::NAMES)?,
        )?;
        m.add(
            "SIM_INTEGRATORS",
            PyTuple::new(py, stinv::simulate::SimIntegrator::NAMES)?,
        )?;
        m.add(
            "CONTROLLERS",
            PyTuple::new(py, stinv::config::ControllerKind::NAMES)?,
        )?;
        m.add(
            "VARIANTS",
            PyTuple::new(py, stinv::plants::robot::Variant::NAMES)?,
        )?;
        m.add(
            "SYSTEM_KINDS",
            PyTuple::new(py, stinv::config::SystemKind::NAMES)?,
        )?;
        m.add(
            "TRAJECTORY_KINDS",
            PyTuple::new(py, stinv::reference::KINDS)?,
        )?;
        m.add(
            "DEFAULT_HYPERBOLICITY_TOL",
            stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL,
        )?;
        let robot = stinv::plants::robot::RobotPlant::default();
        m.add(
            "ROBOT_STATE_NAMES",
            PyTuple::new(py, Plant::state_names(&robot))?,
        )?;
        m.add(
            "ROBOT_INTERNAL_NAMES",
            PyTuple::new(py, NormalForm::internal_names(&robot))?,
        )?;
        Ok(())
    }
}
