//! Every core error kind mapped to its own Python exception class.
//!
//! The classes live in `stinv._core` (and are re-exported by the `stinv` package):
//!
//! ```text
//! StinvError(Exception)
//! ├── ParameterError(StinvError, ValueError)     invalid / unknown Table 1 parameters
//! ├── TrajectoryError(StinvError, ValueError)    non-finite values, tf <= t0, unknown kind
//! ├── OptionError(StinvError, ValueError)        solver options, method / variant names, windows
//! ├── ConfigError(StinvError, ValueError)        unreadable or invalid TOML configuration
//! ├── HyperbolicityError(StinvError)             zero dynamics not hyperbolic, split failures
//! ├── ConvergenceError(StinvError, RuntimeError) the Picard iteration did not converge
//! │   ├── DivergenceError                        ... it diverged (attributes iteration, change, reason)
//! │   └── IterationCapError                      ... it hit the cap (iteration(s), change, tol)
//! └── IntegrationError(StinvError, RuntimeError) an integration or evaluation failed numerically
//! ```
//!
//! `create_exception!` takes a single base class, so the classes are created once per
//! interpreter with `type(name, bases, namespace)`, which allows the multiple inheritance
//! above, and kept in a [`PyOnceLock`]. Structured data of the Rust error (the parameter's
//! name and value, the iteration and change, ...) is set as attributes on the instance;
//! every class declares its attributes with a `None` default, so they always exist.
//! `BaseException.__reduce__` carries the instance `__dict__`, so the errors pickle.

use pyo3::exceptions::{PyException, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyComplex, PyDict, PyTuple, PyType};

use stinv::config::ConfigError;
use stinv::expr::ExprError;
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

/// The exception classes, created once.
pub struct Classes {
    stinv: Py<PyType>,
    parameter: Py<PyType>,
    trajectory: Py<PyType>,
    option: Py<PyType>,
    config: Py<PyType>,
    hyperbolicity: Py<PyType>,
    convergence: Py<PyType>,
    divergence: Py<PyType>,
    iteration_cap: Py<PyType>,
    integration: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// The module the classes say they belong to (where pickle finds them).
const MODULE: &str = "stinv";

fn new_class(
    py: Python<'_>,
    name: &str,
    bases: &[&Bound<'_, PyType>],
    doc: &str,
    attributes: &[&str],
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__module__", MODULE)?;
    namespace.set_item("__qualname__", name)?;
    namespace.set_item("__doc__", doc)?;
    for attribute in attributes {
        namespace.set_item(*attribute, py.None())?;
    }
    let bases = PyTuple::new(py, bases)?;
    let class = py.get_type::<PyType>().call1((name, bases, namespace))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

fn create(py: Python<'_>) -> PyResult<Classes> {
    let exception = py.get_type::<PyException>();
    let value_error = py.get_type::<PyValueError>();
    let runtime_error = py.get_type::<PyRuntimeError>();
    let stinv = new_class(
        py,
        "StinvError",
        &[&exception],
        "Base class of every error raised by stinv.",
        &[],
    )?;
    let base = stinv.bind(py).clone();
    let parameter = new_class(
        py,
        "ParameterError",
        &[&base, &value_error],
        "A parameter or a plant's description is invalid: a Table 1 parameter unknown or out of its \
         range, a linear plant's matrices, a mechanical plant's expressions.\n\n\
         Attributes: ``name`` (the parameter or the entry, e.g. ``mass[0][1]``, or None), \
         ``value``; for expressions ``expression``, ``position`` (0-based character) and \
         ``symbol`` (an unknown name), else None.",
        &["name", "value", "expression", "position", "symbol"],
    )?;
    let trajectory = new_class(
        py,
        "TrajectoryError",
        &[&base, &value_error],
        "An invalid desired output: a non-finite value, tf <= t0 or an unknown kind.\n\n\
         Attributes: ``name`` and ``value`` where they apply.",
        &["name", "value"],
    )?;
    let option = new_class(
        py,
        "OptionError",
        &[&base, &value_error],
        "An invalid option: a solver option out of range, an unknown option, method or model \
         variant name, a window that does not contain the transition, or a time outside the \
         solution window.\n\nAttributes: ``name`` (the option) and ``value`` where they apply.",
        &["name", "value"],
    )?;
    let config = new_class(
        py,
        "ConfigError",
        &[&base, &value_error],
        "A configuration file that cannot be read or is invalid (the cause, if more specific, \
         is chained as ``__cause__``).\n\nAttribute: ``path`` (None for text).",
        &["path"],
    )?;
    let hyperbolicity = new_class(
        py,
        "HyperbolicityError",
        &[&base],
        "The zero dynamics cannot be split into stable and unstable parts, e.g. an eigenvalue on \
         (or too near) the imaginary axis: the stable inverse does not exist.\n\n\
         Attributes: ``eigenvalue`` (complex, for a non-hyperbolic equilibrium) and ``at`` (the \
         constant output of the equilibrium) where known.",
        &["eigenvalue", "at"],
    )?;
    let convergence = new_class(
        py,
        "ConvergenceError",
        &[&base, &runtime_error],
        "The iteration for the stable inverse did not converge.\n\n\
         Attributes: ``iteration`` (the last iteration) and ``change`` (the last change of the \
         stable part, possibly inf).",
        &["iteration", "change"],
    )?;
    let conv = convergence.bind(py).clone();
    let divergence = new_class(
        py,
        "DivergenceError",
        &[&conv],
        "The iteration diverged: the desired output is too aggressive for it.\n\n\
         Attributes: ``iteration``, ``change`` and ``reason``.",
        &["reason"],
    )?;
    let iteration_cap = new_class(
        py,
        "IterationCapError",
        &[&conv],
        "The iteration cap was reached before the change fell below the threshold.\n\n\
         Attributes: ``iteration`` and ``iterations`` (both the iterations done), ``change`` \
         and ``tol``.",
        &["iterations", "tol"],
    )?;
    let integration = new_class(
        py,
        "IntegrationError",
        &[&base, &runtime_error],
        "A numerical integration or evaluation failed (non-finite values, step size underflow, \
         too many steps).",
        &[],
    )?;
    Ok(Classes {
        stinv,
        parameter,
        trajectory,
        option,
        config,
        hyperbolicity,
        convergence,
        divergence,
        iteration_cap,
        integration,
    })
}

fn classes(py: Python<'_>) -> PyResult<&'static Classes> {
    CLASSES.get_or_try_init(py, || create(py))
}

/// Add the classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    for (name, class) in [
        ("StinvError", &c.stinv),
        ("ParameterError", &c.parameter),
        ("TrajectoryError", &c.trajectory),
        ("OptionError", &c.option),
        ("ConfigError", &c.config),
        ("HyperbolicityError", &c.hyperbolicity),
        ("ConvergenceError", &c.convergence),
        ("DivergenceError", &c.divergence),
        ("IterationCapError", &c.iteration_cap),
        ("IntegrationError", &c.integration),
    ] {
        m.add(name, class.clone_ref(py))?;
    }
    Ok(())
}

/// Which class an error becomes.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    Parameter,
    Trajectory,
    Option,
    Config,
    Hyperbolicity,
    Divergence,
    IterationCap,
    Integration,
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
    let c = classes(py)?;
    let class = match kind {
        Kind::Parameter => &c.parameter,
        Kind::Trajectory => &c.trajectory,
        Kind::Option => &c.option,
        Kind::Config => &c.config,
        Kind::Hyperbolicity => &c.hyperbolicity,
        Kind::Divergence => &c.divergence,
        Kind::IterationCap => &c.iteration_cap,
        Kind::Integration => &c.integration,
    };
    let instance = class.bind(py).call1((message,))?;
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

impl From<ModelError> for Error {
    fn from(e: ModelError) -> Self {
        let message = e.to_string();
        match e {
            ModelError::InvalidParameter { name, value, .. } => {
                Error::new(Kind::Parameter, message)
                    .with("name", Attr::Str(name.to_string()))
                    .with("value", Attr::Float(value))
            }
            ModelError::NotPositiveDefinite { .. } => Error::new(Kind::Parameter, message),
            ModelError::UnknownParameter { name } => {
                Error::new(Kind::Parameter, message).with("name", Attr::Str(name))
            }
            ModelError::NoRelativeDegree { .. } => Error::new(Kind::Parameter, message),
            // Evaluations that failed: numerical.
            ModelError::NonFinite { .. } | ModelError::Singular { .. } => {
                Error::new(Kind::Integration, message)
            }
        }
    }
}

impl From<ReferenceError> for Error {
    fn from(e: ReferenceError) -> Self {
        let message = e.to_string();
        let err = Error::new(Kind::Trajectory, message);
        match e {
            ReferenceError::NonFinite { name, value } => err
                .with("name", Attr::Str(name.to_string()))
                .with("value", Attr::Float(value)),
            ReferenceError::EmptyTransition { tf, .. } => err
                .with("name", Attr::Str("tf".to_string()))
                .with("value", Attr::Float(tf)),
            ReferenceError::UnknownKind { name } => err
                .with("name", Attr::Str("kind".to_string()))
                .with("value", Attr::Str(name)),
            ReferenceError::OutOfRange { name, value, .. } => err
                .with("name", Attr::Str(name.to_string()))
                .with("value", Attr::Float(value)),
            ReferenceError::UnusedField { field, .. }
            | ReferenceError::MissingField { field, .. } => {
                err.with("name", Attr::Str(field.to_string()))
            }
            ReferenceError::NonFiniteSample { index, name, value } => err
                .with("name", Attr::Str(name.to_string()))
                .with("index", Attr::Int(index))
                .with("value", Attr::Float(value)),
            ReferenceError::Unsorted { index, t, .. } => err
                .with("name", Attr::Str("t".to_string()))
                .with("index", Attr::Int(index))
                .with("value", Attr::Float(t)),
            ReferenceError::NotSmoothEnough { .. }
            | ReferenceError::NonFiniteValue { .. }
            | ReferenceError::TooFewSamples { .. }
            | ReferenceError::LengthMismatch { .. }
            | ReferenceError::Spline { .. } => err,
        }
    }
}

impl From<UnknownName> for Error {
    fn from(e: UnknownName) -> Self {
        let name = match e.what {
            "inversion method" => "method",
            "sweep integrator" | "closed-loop integrator" => "integrator",
            "model variant" => "variant",
            "controller" => "controller",
            "system kind" => "kind",
            other => other,
        };
        Error::option(name, Attr::Str(e.name.clone()), e.to_string())
    }
}

impl From<CartPoleError> for Error {
    fn from(e: CartPoleError) -> Self {
        let message = e.to_string();
        match e {
            CartPoleError::InvalidParameter { name, value, .. } => {
                Error::new(Kind::Parameter, message)
                    .with("name", Attr::Str(name.to_string()))
                    .with("value", Attr::Float(value))
            }
            CartPoleError::UnknownParameter { name } => {
                Error::new(Kind::Parameter, message).with("name", Attr::Str(name))
            }
        }
    }
}

/// A split failure, with the constant output of the equilibrium if known.
pub fn split_error(e: &SplitError, at: Option<f64>, message: String) -> Error {
    let err = match e {
        SplitError::InvalidTolerance { value } => {
            return Error::option("hyperbolicity_tol", Attr::Float(*value), message)
        }
        SplitError::NotHyperbolic { re, im, .. } => {
            Error::new(Kind::Hyperbolicity, message).with("eigenvalue", Attr::Complex(*re, *im))
        }
        SplitError::NonFinite { .. } | SplitError::NoConvergence | SplitError::Defective { .. } => {
            Error::new(Kind::Hyperbolicity, message)
        }
    };
    match at {
        Some(at) => err.with("at", Attr::Float(at)),
        None => err,
    }
}

impl From<LinearError> for Error {
    fn from(e: LinearError) -> Self {
        let message = e.to_string();
        let named = |name: &str, value: Attr| {
            Error::new(Kind::Parameter, message.clone())
                .with("name", Attr::Str(name.to_string()))
                .with("value", value)
        };
        match e {
            LinearError::NonFinite { name, value, .. } => named(name, Attr::Float(value)),
            LinearError::Dimension { name, rows, .. } => named(name, Attr::Int(rows)),
            LinearError::Improper { num, .. } => named("num", Attr::Int(num)),
            LinearError::ZeroDenominator { .. } => {
                Error::new(Kind::Parameter, message).with("name", Attr::Str("den".into()))
            }
            LinearError::InvalidDt { value } => named("dt", Attr::Float(value)),
            LinearError::NoStates
            | LinearError::TooLarge { .. }
            | LinearError::ZeroTransferFunction
            | LinearError::SingularCoordinates { .. }
            | LinearError::ZeroAtRest { .. }
            | LinearError::PoleAtRest { .. } => Error::new(Kind::Parameter, message),
            LinearError::Split(s) => split_error(&s, None, message),
            LinearError::InvalidOption { name, value, .. } => {
                Error::option(name, Attr::Float(value), message)
            }
            LinearError::TooManySamples { samples, .. } => {
                Error::option("samples", Attr::Int(samples as usize), message)
            }
            LinearError::Reference(_) => Error::new(Kind::Trajectory, message),
            LinearError::Eigen(_) => Error::new(Kind::Integration, message),
        }
    }
}

impl From<ExpressionError> for Error {
    fn from(e: ExpressionError) -> Self {
        let message = e.to_string();
        let err = Error::new(Kind::Parameter, message);
        match e {
            ExpressionError::Expr { field, source } => {
                let err = err.with("name", Attr::Str(field));
                match source {
                    ExprError::Syntax { expr, position, .. } => err
                        .with("expression", Attr::Str(expr))
                        .with("position", Attr::Int(position)),
                    ExprError::NonFinite {
                        expr,
                        position,
                        value,
                    } => err
                        .with("expression", Attr::Str(expr))
                        .with("position", Attr::Int(position))
                        .with("value", Attr::Float(value)),
                    ExprError::UnknownSymbol {
                        expr,
                        name,
                        position,
                        ..
                    }
                    | ExprError::UnknownFunction {
                        expr,
                        name,
                        position,
                        ..
                    } => err
                        .with("expression", Attr::Str(expr))
                        .with("position", Attr::Int(position))
                        .with("symbol", Attr::Str(name)),
                }
            }
            ExpressionError::Parameter { name, value } => err
                .with("name", Attr::Str(name))
                .with("value", Attr::Float(value)),
            ExpressionError::OutputNotLinear { field, output, .. } => err
                .with("name", Attr::Str(field))
                .with("expression", Attr::Str(output)),
            ExpressionError::SingularMass { pivot, .. } => err
                .with("name", Attr::Str("mass".into()))
                .with("value", Attr::Float(pivot)),
            ExpressionError::Shape { .. } | ExpressionError::Plant(_) => err,
        }
    }
}

impl From<MechanicalError<std::convert::Infallible>> for Error {
    fn from(e: MechanicalError<std::convert::Infallible>) -> Self {
        match e {
            // The description of the plant: ParameterError.
            MechanicalError::InvalidOutput { .. }
            | MechanicalError::InvalidComplement { .. }
            | MechanicalError::NoRelativeDegree { .. }
            | MechanicalError::NoEquilibrium { .. } => Error::new(Kind::Parameter, e.to_string()),
            // Evaluations along a trajectory: numerical.
            MechanicalError::Singular { .. } | MechanicalError::NonFinite { .. } => {
                Error::new(Kind::Integration, e.to_string())
            }
            MechanicalError::Model(never) => match never {},
        }
    }
}

impl From<ZeroDynamicsError> for Error {
    fn from(e: ZeroDynamicsError) -> Self {
        let message = e.to_string();
        match e {
            ZeroDynamicsError::System(s) => s.into(),
            ZeroDynamicsError::Split(s) => split_error(&s, None, message),
            ZeroDynamicsError::NonFiniteOutput { value } => {
                Error::option("at", Attr::Float(value), message)
            }
        }
    }
}

impl From<SystemError> for Error {
    fn from(e: SystemError) -> Self {
        if let Some(MechanicalError::Model(m)) = e.downcast_ref::<MechanicalError<ModelError>>() {
            return m.clone().into();
        }
        if let Some(MechanicalError::Model(m)) = e.downcast_ref::<MechanicalError<CartPoleError>>()
        {
            return m.clone().into();
        }
        if let Some(l) = e.downcast_ref::<LinearError>() {
            return l.clone().into();
        }
        if let Some(m) = e.downcast_ref::<MechanicalError<std::convert::Infallible>>() {
            return m.clone().into();
        }
        Error::new(Kind::Integration, e.to_string())
    }
}

impl From<InversionError> for Error {
    fn from(e: InversionError) -> Self {
        let message = e.to_string();
        match e {
            InversionError::Reference(t) => t.into(),
            InversionError::System(s) => s.into(),
            InversionError::Split { at, error } => split_error(&error, Some(at), message),
            InversionError::InvalidWindow { t_start, t_end, .. } => {
                Error::new(Kind::Option, message)
                    .with("name", Attr::Str("window".to_string()))
                    .with("value", Attr::Str(format!("[{t_start}, {t_end}]")))
            }
            InversionError::InvalidOption { name, value, .. } => {
                Error::option(name, Attr::Float(value), message)
            }
            InversionError::Diverged {
                iteration,
                change,
                reason,
            } => Error::new(Kind::Divergence, message)
                .with("iteration", Attr::Int(iteration))
                .with("change", Attr::Float(change))
                .with("reason", Attr::Str(reason)),
            InversionError::IterationCap {
                iterations,
                change,
                tol,
            } => Error::new(Kind::IterationCap, message)
                .with("iteration", Attr::Int(iterations))
                .with("iterations", Attr::Int(iterations))
                .with("change", Attr::Float(change))
                .with("tol", Attr::Float(tol)),
            InversionError::InvalidTime { t } => Error::option("t", Attr::Float(t), message),
            InversionError::UnknownName(n) => n.into(),
            InversionError::GridTooLarge { name, dt, .. } => {
                Error::option(name, Attr::Float(dt), message)
            }
            InversionError::SplitMismatch { .. } => Error::new(Kind::Hyperbolicity, message),
            InversionError::RelativeDegree { order, .. } => {
                Error::option("relative_degree", Attr::Int(order), message)
            }
            // A cancelled run raises the Python exception that cancelled it (see `invert`);
            // this is the message if none is pending.
            InversionError::Sweep { .. }
            | InversionError::Replay(_)
            | InversionError::Cancelled { .. } => Error::new(Kind::Integration, message),
        }
    }
}

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Self {
        let message = e.to_string();
        let path = match &e {
            ConfigError::Io { path, .. } => Some(path.clone()),
            ConfigError::Parse { path, .. } => path.clone(),
            _ => None,
        };
        let (message, cause) = match e {
            ConfigError::Model(m) => (
                format!("invalid config: {message}"),
                Some(Box::new(Error::from(m))),
            ),
            ConfigError::Reference(t) => (
                format!("invalid config: {message}"),
                Some(Box::new(Error::from(t))),
            ),
            ConfigError::CartPole(c) => (
                format!("invalid config: {message}"),
                Some(Box::new(Error::from(c))),
            ),
            ConfigError::Linear(l) => (
                format!("invalid config: {message}"),
                Some(Box::new(Error::from(l))),
            ),
            ConfigError::Expression(x) => (
                format!("invalid config: {message}"),
                Some(Box::new(Error::from(x))),
            ),
            // The message says it all.
            ConfigError::Io { .. }
            | ConfigError::TooLarge { .. }
            | ConfigError::Parse { .. }
            | ConfigError::UnknownName(_)
            | ConfigError::Section { .. } => (message, None),
        };
        let mut err = Error::new(Kind::Config, message);
        if let Some(path) = path {
            err = err.with("path", Attr::Str(path));
        }
        if let Error::Stinv { cause: c, .. } = &mut err {
            *c = cause;
        }
        err
    }
}

impl From<SimulationError> for Error {
    fn from(e: SimulationError) -> Self {
        let message = e.to_string();
        match e {
            SimulationError::System(s) => s.into(),
            SimulationError::Inversion(i) => i.into(),
            SimulationError::InvalidOption { name, value, .. } => {
                Error::option(name, Attr::Float(value), message)
            }
            SimulationError::UnknownName(n) => n.into(),
            SimulationError::StateLength { got, .. } => {
                Error::option("x0", Attr::Int(got), message)
            }
            SimulationError::GainLength { got, .. } => {
                Error::option("gains", Attr::Int(got), message)
            }
            SimulationError::GridTooLarge { dt, .. } => {
                Error::option("dt", Attr::Float(dt), message)
            }
            SimulationError::UnavailableController { name, .. } => {
                Error::option("controller", Attr::Str(name), message)
            }
            SimulationError::UnsupportedRelativeDegree { order } => {
                Error::new(Kind::Option, message)
                    .with("name", Attr::Str("controller".to_string()))
                    .with("value", Attr::Int(order))
            }
            SimulationError::Integrate(_)
            | SimulationError::Design { .. }
            | SimulationError::Cancelled { .. } => Error::new(Kind::Integration, message),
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
