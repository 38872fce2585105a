//! Core errors as Python exceptions: each core error's [`Diagnosis`] (its category, message,
//! fields and cause, read by the core's `diagnostic` module) becomes an instance of the class
//! of its category, with the fields as attributes and the cause chained as `__cause__`.
//!
//! The classes are ordinary Python classes, declared in `stinv/errors.py` (which allows the
//! multiple inheritance `ParameterError(StinvError, ValueError)`, their docstrings and their
//! attribute defaults in one readable place); they are looked up once per interpreter.

use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyComplex, PyModule, PyType};

use stinv::config::ConfigError;
use stinv::diagnostic::{Diagnose, Diagnosis, Field};
use stinv::inversion::InversionError;
use stinv::linalg::SplitError;
use stinv::names::UnknownName;
use stinv::plants::cartpole::CartPoleError;
use stinv::plants::expression::ExpressionError;
use stinv::plants::linear::LinearError;
use stinv::plants::robot::ModelError;
use stinv::plants::MechanicalError;
use stinv::reference::ReferenceError;
use stinv::simulate::SimulationError;
use stinv::system::SystemError;
use stinv::zero_dynamics::ZeroDynamicsError;

/// Which class an error becomes: the core's category.
pub use stinv::diagnostic::Category as Kind;

/// The module that declares the classes.
static ERRORS: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// The name of the Python class of `kind` (in `stinv.errors`).
pub fn class_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Parameter => "ParameterError",
        Kind::Trajectory => "TrajectoryError",
        Kind::Option => "OptionError",
        Kind::Config => "ConfigError",
        Kind::Hyperbolicity => "HyperbolicityError",
        Kind::Divergence => "DivergenceError",
        Kind::IterationCap => "IterationCapError",
        Kind::Numerical => "IntegrationError",
    }
}

/// The Python class of `kind` (from `stinv.errors`).
fn class(py: Python<'_>, kind: Kind) -> PyResult<Bound<'_, PyType>> {
    let module = ERRORS.get_or_try_init(py, || {
        PyModule::import(py, "stinv.errors").map(Bound::unbind)
    })?;
    Ok(module
        .bind(py)
        .getattr(class_name(kind))?
        .cast_into::<PyType>()?)
}

/// An attribute value of an exception instance.
#[derive(Debug)]
pub enum Attr {
    Float(f64),
    Int(usize),
    Str(String),
    Complex(f64, f64),
    /// The Python object the user passed.
    Object(Py<PyAny>),
}

/// A core error, flattened to what Python needs: the class, the message and the attributes.
#[derive(Debug)]
pub enum Error {
    Stinv {
        kind: Kind,
        message: String,
        attributes: Vec<(&'static str, Attr)>,
        cause: Option<Box<Error>>,
    },
    /// Already a Python exception (a failed conversion, a callback's exception).
    Python(PyErr),
}

/// Results of the binding layer.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error of `kind` with `message` and no attributes.
    pub fn new(kind: Kind, message: impl Into<String>) -> Self {
        Error::Stinv {
            kind,
            message: message.into(),
            attributes: Vec::new(),
            cause: None,
        }
    }

    /// Add an attribute.
    pub fn with(mut self, name: &'static str, value: Attr) -> Self {
        if let Error::Stinv { attributes, .. } = &mut self {
            attributes.push((name, value));
        }
        self
    }

    /// An [`Kind::Option`] error naming the option and its value.
    pub fn option(name: &str, value: Attr, message: impl Into<String>) -> Self {
        Error::new(Kind::Option, message)
            .with("name", Attr::Str(name.to_string()))
            .with("value", value)
    }

    /// A `TypeError` (wrong Python type of an argument).
    pub fn type_error(message: impl Into<String>) -> Self {
        Error::Python(PyTypeError::new_err(message.into()))
    }

    fn into_pyerr(self, py: Python<'_>) -> PyErr {
        match self {
            Error::Python(e) => e,
            Error::Stinv {
                kind,
                message,
                attributes,
                cause,
            } => {
                let err = match instantiate(py, kind, &message, &attributes) {
                    Ok(err) => err,
                    // Creating the exception failed (cannot happen short of memory
                    // exhaustion): report that failure rather than losing the error.
                    Err(e) => e,
                };
                if let Some(cause) = cause {
                    err.set_cause(py, Some(cause.into_pyerr(py)));
                }
                err
            }
        }
    }
}

fn instantiate(
    py: Python<'_>,
    kind: Kind,
    message: &str,
    attributes: &[(&str, Attr)],
) -> PyResult<PyErr> {
    let class = match class(py, kind) {
        Ok(class) => class,
        // `stinv.errors` cannot be imported (a broken installation): keep the message, as a
        // RuntimeError caused by the import's failure.
        Err(import) => {
            let err = PyRuntimeError::new_err(message.to_string());
            err.set_cause(py, Some(import));
            return Ok(err);
        }
    };
    let instance = class.call1((message,))?;
    for (name, value) in attributes {
        match value {
            Attr::Float(v) => instance.setattr(*name, *v)?,
            Attr::Int(v) => instance.setattr(*name, *v)?,
            Attr::Str(v) => instance.setattr(*name, v.as_str())?,
            Attr::Complex(re, im) => {
                instance.setattr(*name, PyComplex::from_doubles(py, *re, *im))?
            }
            Attr::Object(v) => instance.setattr(*name, v.bind(py))?,
        }
    }
    Ok(PyErr::from_value(instance))
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        Python::attach(|py| e.into_pyerr(py))
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Python(e)
    }
}

impl From<Diagnosis> for Error {
    fn from(d: Diagnosis) -> Self {
        Error::Stinv {
            kind: d.category,
            message: d.message,
            attributes: d
                .fields
                .into_iter()
                .map(|(name, value)| {
                    let value = match value {
                        Field::Float(v) => Attr::Float(v),
                        Field::Int(v) => Attr::Int(v),
                        Field::Str(v) => Attr::Str(v),
                        Field::Complex { re, im } => Attr::Complex(re, im),
                    };
                    (name, value)
                })
                .collect(),
            cause: d.cause.map(|c| Box::new(Error::from(*c))),
        }
    }
}

/// `From` for the core's error types: each through its diagnosis.
macro_rules! diagnosed {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for Error {
            fn from(e: $t) -> Self {
                e.diagnose().into()
            }
        })*
    };
}

diagnosed!(
    ModelError,
    CartPoleError,
    ReferenceError,
    UnknownName,
    SplitError,
    LinearError,
    ExpressionError,
    MechanicalError<std::convert::Infallible>,
    SystemError,
    ZeroDynamicsError,
    InversionError,
    SimulationError,
    ConfigError,
    stinv::sweep::SweepError,
    stinv::learn::LearnError,
    stinv::plants::mimo_mechanical::MimoMechanicalError,
);

impl From<stinv::scenario::MimoError> for Error {
    fn from(e: stinv::scenario::MimoError) -> Self {
        use stinv::scenario::MimoError as M;
        match e {
            M::Config(c) => c.into(),
            M::Linear(l) => l.into(),
            M::Inversion(i) => i.into(),
            M::System(s) => s.into(),
            M::Eigen(s) => s.into(),
            M::Simulation(s) => s.into(),
            other => Diagnosis::new(Kind::Option, &other).into(),
        }
    }
}

impl From<stinv_report::ReproduceError> for Error {
    fn from(e: stinv_report::ReproduceError) -> Self {
        use stinv_report::ReproduceError as R;
        match e {
            R::ZeroDynamics(z) => z.into(),
            R::Inversion(i) => i.into(),
            R::Simulation(s) => s.into(),
            R::Config(c) => c.into(),
            other => Error::Python(pyo3::exceptions::PyOSError::new_err(other.to_string())),
        }
    }
}
