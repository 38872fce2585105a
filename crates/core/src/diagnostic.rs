//! What an error means to a front end: its [`Category`] (the kind of failure, which becomes a
//! Python exception class or a CLI exit status) and the offending values as named [`Field`]s.
//!
//! Every layer keeps its own error enum, with the offending value in the variant; this module
//! reads them, in one place, so that the Python binding (and any program embedding the core)
//! maps errors generically instead of flattening each enum by hand:
//!
//! | category        | what failed                                                             |
//! |-----------------|-------------------------------------------------------------------------|
//! | `Parameter`     | a plant's description: Table 1 values, matrices, expressions, equilibria |
//! | `Trajectory`    | the desired output: values, samples, smoothness                          |
//! | `Option`        | solver or simulation options, names, windows, times                      |
//! | `Config`        | a configuration file or text (the specific error as the cause)           |
//! | `Hyperbolicity` | the stable/unstable split of the zero dynamics                           |
//! | `Divergence`    | the Picard iteration diverged (eq. (17)-(18) of the paper)               |
//! | `IterationCap`  | the iteration did not converge within its cap                            |
//! | `Numerical`     | an integration or evaluation failed along the way                        |
//!
//! ```
//! use stinv::diagnostic::{Category, Diagnose, Field};
//! use stinv::plants::robot::Parameters;
//!
//! let err = Parameters::default().set("k9", 1.0).unwrap_err();
//! let d = err.diagnose();
//! assert_eq!(d.category, Category::Parameter);
//! assert_eq!(d.field("name"), Some(&Field::Str("k9".into())));
//! ```

use std::convert::Infallible;
use std::fmt::Display;

#[cfg(feature = "frontend")]
use crate::config::ConfigError;
use crate::expr::ExprError;
use crate::inversion::InversionError;
use crate::linalg::SplitError;
use crate::names::UnknownName;
use crate::plants::cartpole::CartPoleError;
use crate::plants::expression::ExpressionError;
use crate::plants::linear::LinearError;
use crate::plants::robot::ModelError;
use crate::plants::MechanicalError;
use crate::preview::PreviewError;
use crate::reference::ReferenceError;
use crate::simulate::SimulationError;
use crate::system::SystemError;
use crate::zero_dynamics::ZeroDynamicsError;

/// The kind of failure (see the [module documentation](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Category {
    /// An invalid plant description.
    Parameter,
    /// An invalid desired output.
    Trajectory,
    /// An invalid option, name, window or time.
    Option,
    /// An unreadable or invalid configuration.
    Config,
    /// Zero dynamics that cannot be split into stable and unstable parts.
    Hyperbolicity,
    /// The iteration diverged.
    Divergence,
    /// The iteration reached its cap.
    IterationCap,
    /// A numerical integration or evaluation failed.
    Numerical,
}

impl Category {
    /// Every category.
    pub const ALL: [Category; 8] = [
        Category::Parameter,
        Category::Trajectory,
        Category::Option,
        Category::Config,
        Category::Hyperbolicity,
        Category::Divergence,
        Category::IterationCap,
        Category::Numerical,
    ];

    /// The exit status of a command that failed this way: 2 invalid input, 3 no stable
    /// inverse (zero dynamics not hyperbolic), 4 no convergence, 5 a numerical failure (the
    /// `stinv` command line and `python -m stinv`; a front end's, so only with the default
    /// feature `frontend`).
    #[cfg(feature = "frontend")]
    pub fn exit_status(self) -> i32 {
        match self {
            Category::Parameter | Category::Trajectory | Category::Option | Category::Config => 2,
            Category::Hyperbolicity => 3,
            Category::Divergence | Category::IterationCap => 4,
            Category::Numerical => 5,
        }
    }
}

/// A value attached to a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// A real number.
    Float(f64),
    /// A count or an index.
    Int(usize),
    /// A name, an expression, a path.
    Str(String),
    /// A complex number (an eigenvalue).
    Complex {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
}

/// An error as a front end sees it: category, message, named fields and a more specific cause.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    /// The kind of failure.
    pub category: Category,
    /// The message (the error's `Display`, or a summary when there is a `cause`).
    pub message: String,
    /// The offending values by name (`"name"`, `"value"`, `"iteration"`, ...).
    pub fields: Vec<(&'static str, Field)>,
    /// The specific error behind a summary (a configuration's invalid parameter, ...).
    pub cause: Option<Box<Diagnosis>>,
}

impl Diagnosis {
    /// A diagnosis without fields.
    pub fn new(category: Category, message: impl Display) -> Self {
        Self {
            category,
            message: message.to_string(),
            fields: Vec::new(),
            cause: None,
        }
    }

    /// Add a field.
    pub fn with(mut self, name: &'static str, value: Field) -> Self {
        self.fields.push((name, value));
        self
    }

    /// Add the `name` field (a string) and the `value` field.
    pub fn named(self, name: &str, value: Field) -> Self {
        self.with("name", Field::Str(name.to_string()))
            .with("value", value)
    }

    /// A field by name.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }
}

/// An error that can say what it means to a front end.
///
/// A plant's own error type implements it (the bound of
/// [`Plant::Error`](crate::system::Plant::Error) and
/// [`Mechanical::Error`](crate::plants::Mechanical::Error)); the provided method calls every
/// such error [`Category::Numerical`] (it failed during an evaluation), so
/// `impl Diagnose for MyError {}` is enough, and a `diagnose` of one's own names the category
/// and the offending values:
///
/// ```
/// use stinv::diagnostic::{Category, Diagnose, Diagnosis, Field};
///
/// #[derive(Debug, Clone, thiserror::Error)]
/// #[error("friction coefficient {0} must be >= 0")]
/// struct Friction(f64);
///
/// impl Diagnose for Friction {
///     fn diagnose(&self) -> Diagnosis {
///         Diagnosis::new(Category::Parameter, self).named("friction", Field::Float(self.0))
///     }
/// }
/// assert_eq!(Friction(-1.0).diagnose().category, Category::Parameter);
/// ```
pub trait Diagnose: Display {
    /// The category, message and fields of this error (default: a numerical failure, with the
    /// error's message and no fields).
    fn diagnose(&self) -> Diagnosis {
        Diagnosis::new(Category::Numerical, self)
    }
}

impl Diagnose for Infallible {
    fn diagnose(&self) -> Diagnosis {
        match *self {}
    }
}

impl Diagnose for ModelError {
    fn diagnose(&self) -> Diagnosis {
        let d = |c| Diagnosis::new(c, self);
        match self {
            ModelError::InvalidParameter { name, value, .. } => {
                d(Category::Parameter).named(name, Field::Float(*value))
            }
            ModelError::UnknownParameter { name } => {
                d(Category::Parameter).with("name", Field::Str(name.clone()))
            }
            ModelError::NotPositiveDefinite { .. } | ModelError::NoRelativeDegree { .. } => {
                d(Category::Parameter)
            }
            // Evaluations that failed: numerical.
            ModelError::NonFinite { .. } | ModelError::Singular { .. } => d(Category::Numerical),
        }
    }
}

impl Diagnose for CartPoleError {
    fn diagnose(&self) -> Diagnosis {
        let d = Diagnosis::new(Category::Parameter, self);
        match self {
            CartPoleError::InvalidParameter { name, value, .. } => {
                d.named(name, Field::Float(*value))
            }
            CartPoleError::UnknownParameter { name } => d.with("name", Field::Str(name.clone())),
        }
    }
}

impl Diagnose for ReferenceError {
    fn diagnose(&self) -> Diagnosis {
        let d = Diagnosis::new(Category::Trajectory, self);
        match self {
            ReferenceError::NonFinite { name, value } => d.named(name, Field::Float(*value)),
            ReferenceError::EmptyTransition { tf, .. } => d.named("tf", Field::Float(*tf)),
            ReferenceError::UnknownKind { name } => d.named("kind", Field::Str(name.clone())),
            ReferenceError::OutOfRange { name, value, .. } => d.named(name, Field::Float(*value)),
            ReferenceError::UnusedField { field, .. }
            | ReferenceError::MissingField { field, .. } => {
                d.with("name", Field::Str(field.to_string()))
            }
            ReferenceError::NonFiniteSample { index, name, value } => d
                .named(name, Field::Float(*value))
                .with("index", Field::Int(*index)),
            ReferenceError::Unsorted { index, t, .. } => d
                .named("t", Field::Float(*t))
                .with("index", Field::Int(*index)),
            ReferenceError::NotSmoothEnough { .. }
            | ReferenceError::NonFiniteValue { .. }
            | ReferenceError::TooFewSamples { .. }
            | ReferenceError::LengthMismatch { .. }
            | ReferenceError::Spline { .. } => d,
            ReferenceError::SequenceForContinuous { dt } => d.named("dt", Field::Float(*dt)),
            ReferenceError::SequenceDt { sequence, .. } => d.named("dt", Field::Float(*sequence)),
            ReferenceError::UnreadFile { file } => d.named("file", Field::Str(file.clone())),
            ReferenceError::SamplesCsv { line, .. } => d.with("line", Field::Int(*line)),
            ReferenceError::Interrupted => Diagnosis::new(Category::Numerical, self),
        }
    }
}

impl Diagnose for UnknownName {
    /// An [`Category::Option`] named by the option that takes the name.
    fn diagnose(&self) -> Diagnosis {
        let option = match self.what {
            "inversion method" => "method",
            "sweep integrator" | "closed-loop integrator" => "integrator",
            "model variant" => "variant",
            "system kind" => "kind",
            other => other,
        };
        Diagnosis::new(Category::Option, self).named(option, Field::Str(self.name.clone()))
    }
}

/// A split failure, with the constant output `at` of the equilibrium if known; `message` is
/// the message of the error that carries the split's.
fn split_diagnosis(e: &SplitError, at: Option<f64>, message: impl Display) -> Diagnosis {
    let d = match e {
        SplitError::InvalidTolerance { value } => {
            return Diagnosis::new(Category::Option, message)
                .named("hyperbolicity_tol", Field::Float(*value))
        }
        SplitError::NotHyperbolic { re, im, .. } => {
            Diagnosis::new(Category::Hyperbolicity, message)
                .with("eigenvalue", Field::Complex { re: *re, im: *im })
        }
        SplitError::NonFinite { .. }
        | SplitError::NoConvergence
        | SplitError::Defective { .. }
        | SplitError::InvariantSubspaces { .. } => Diagnosis::new(Category::Hyperbolicity, message),
    };
    match at {
        Some(at) => d.with("at", Field::Float(at)),
        None => d,
    }
}

impl Diagnose for SplitError {
    fn diagnose(&self) -> Diagnosis {
        split_diagnosis(self, None, self)
    }
}

impl Diagnose for LinearError {
    fn diagnose(&self) -> Diagnosis {
        let d = |c| Diagnosis::new(c, self);
        match self {
            LinearError::NonFinite { name, value, .. } => {
                d(Category::Parameter).named(name, Field::Float(*value))
            }
            LinearError::Dimension { name, rows, .. } => {
                d(Category::Parameter).named(name, Field::Int(*rows))
            }
            LinearError::Improper { num, .. } => {
                d(Category::Parameter).named("num", Field::Int(*num))
            }
            LinearError::ZeroDenominator { .. } => {
                d(Category::Parameter).with("name", Field::Str("den".into()))
            }
            LinearError::InvalidDt { value }
            | LinearError::DiscretizationOverflow { dt: value } => {
                d(Category::Parameter).named("dt", Field::Float(*value))
            }
            LinearError::InvalidDelay { value, .. } => {
                d(Category::Parameter).named("delay", Field::Float(*value))
            }
            LinearError::GainOutOfRange { gain } => {
                d(Category::Parameter).named("gain", Field::Float(*gain))
            }
            LinearError::PadeOrderWithoutDelay { order } => {
                d(Category::Parameter).named("pade_order", Field::Int(*order))
            }
            LinearError::NoStates
            | LinearError::TooLarge { .. }
            | LinearError::ZeroTransferFunction
            | LinearError::SingularCoordinates { .. }
            | LinearError::ZeroAtRest { .. }
            | LinearError::PoleAtRest { .. } => d(Category::Parameter),
            LinearError::Split(s) => split_diagnosis(s, None, self),
            LinearError::TailTooLong { re, im, .. } => {
                d(Category::Hyperbolicity).with("eigenvalue", Field::Complex { re: *re, im: *im })
            }
            LinearError::InvalidOption { name, value, .. } => {
                d(Category::Option).named(name, Field::Float(*value))
            }
            LinearError::TooManySamples { samples, .. } => {
                d(Category::Option).named("samples", Field::Int(*samples as usize))
            }
            LinearError::Reference(_) => d(Category::Trajectory),
            LinearError::Eigen(_) => d(Category::Numerical),
            LinearError::NotSquare { outputs, .. } => {
                d(Category::Parameter).named("C", Field::Int(*outputs))
            }
            LinearError::OutputNotReached { output } => {
                d(Category::Parameter).with("output", Field::Int(*output))
            }
            LinearError::SingularDecoupling { condition, .. } => {
                d(Category::Parameter).with("condition", Field::Float(*condition))
            }
            LinearError::ReferenceCount { given, .. } => {
                d(Category::Trajectory).with("references", Field::Int(*given))
            }
            LinearError::Options(e) | LinearError::PtcInverse(e) => e.diagnose(),
            LinearError::NotSampled { dt } => d(Category::Parameter).named("dt", Field::Float(*dt)),
            LinearError::Uncontrollable { condition, .. } => {
                d(Category::Parameter).with("condition", Field::Float(*condition))
            }
        }
    }
}

impl Diagnose for ExpressionError {
    fn diagnose(&self) -> Diagnosis {
        let d = Diagnosis::new(Category::Parameter, self);
        let text = |s: &str| Field::Str(s.to_string());
        match self {
            ExpressionError::Expr { field, source } => {
                let d = d.with("name", text(field));
                match source {
                    ExprError::Syntax { expr, position, .. } => d
                        .with("expression", text(expr))
                        .with("position", Field::Int(*position)),
                    ExprError::NonFinite {
                        expr,
                        position,
                        value,
                    } => d
                        .with("expression", text(expr))
                        .with("position", Field::Int(*position))
                        .with("value", Field::Float(*value)),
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
                    }
                    | ExprError::NonSmooth {
                        expr,
                        name,
                        position,
                    } => d
                        .with("expression", text(expr))
                        .with("position", Field::Int(*position))
                        .with("symbol", text(name)),
                }
            }
            ExpressionError::Parameter { name, value } => d.named(name, Field::Float(*value)),
            ExpressionError::OutputNotLinear { field, output, .. } => {
                d.with("name", text(field)).with("expression", text(output))
            }
            ExpressionError::SingularMass { pivot, .. } => d.named("mass", Field::Float(*pivot)),
            ExpressionError::NonFiniteAtRest { field, expr, value } => d
                .named(field, Field::Float(*value))
                .with("expression", text(expr)),
            ExpressionError::Shape { .. } | ExpressionError::Plant(_) => d,
        }
    }
}

impl<E: std::error::Error + Diagnose> Diagnose for MechanicalError<E> {
    fn diagnose(&self) -> Diagnosis {
        match self {
            // The model's own error, as the model says.
            MechanicalError::Model(m) => m.diagnose(),
            // The description of the plant.
            MechanicalError::InvalidOutput { .. }
            | MechanicalError::InvalidComplement { .. }
            | MechanicalError::NoRelativeDegree { .. }
            | MechanicalError::NoEquilibrium { .. } => Diagnosis::new(Category::Parameter, self),
            // Evaluations along a trajectory.
            MechanicalError::Singular { .. } | MechanicalError::NonFinite { .. } => {
                Diagnosis::new(Category::Numerical, self)
            }
        }
    }
}

impl Diagnose for crate::system::StateLengthError {
    /// A state vector of the wrong length given to a plant chosen at run time.
    fn diagnose(&self) -> Diagnosis {
        Diagnosis::new(Category::Option, self)
            .with("got", Field::Int(self.got))
            .with("states", Field::Int(self.states))
    }
}

impl Diagnose for ZeroDynamicsError {
    fn diagnose(&self) -> Diagnosis {
        match self {
            ZeroDynamicsError::System(s) => s.diagnose(),
            ZeroDynamicsError::Split(s) => split_diagnosis(s, None, self),
            ZeroDynamicsError::NonFiniteOutput { value } => {
                Diagnosis::new(Category::Option, self).named("at", Field::Float(*value))
            }
        }
    }
}

impl Diagnose for InversionError {
    fn diagnose(&self) -> Diagnosis {
        let d = |c| Diagnosis::new(c, self);
        match self {
            InversionError::Reference(t) => t.diagnose(),
            InversionError::System(s) => s.diagnose(),
            InversionError::UnknownName(n) => n.diagnose(),
            InversionError::Split { at, error } => split_diagnosis(error, Some(*at), self),
            InversionError::SlowZeroDynamics { at, re, im, .. } => d(Category::Hyperbolicity)
                .with("eigenvalue", Field::Complex { re: *re, im: *im })
                .with("at", Field::Float(*at)),
            InversionError::InvalidWindow { t_start, t_end, .. } => {
                d(Category::Option).named("window", Field::Str(format!("[{t_start}, {t_end}]")))
            }
            InversionError::InvalidOption { name, value, .. } => {
                d(Category::Option).named(name, Field::Float(*value))
            }
            InversionError::Diverged {
                iteration,
                change,
                reason,
            } => d(Category::Divergence)
                .with("iteration", Field::Int(*iteration))
                .with("change", Field::Float(*change))
                .with("reason", Field::Str(reason.clone())),
            InversionError::IterationCap {
                iterations,
                change,
                tol,
            } => d(Category::IterationCap)
                .with("iteration", Field::Int(*iterations))
                .with("iterations", Field::Int(*iterations))
                .with("change", Field::Float(*change))
                .with("tol", Field::Float(*tol)),
            InversionError::InvalidTime { t } => d(Category::Option).named("t", Field::Float(*t)),
            InversionError::GridTooLarge { name, dt, .. } => {
                d(Category::Option).named(name, Field::Float(*dt))
            }
            InversionError::SplitMismatch { .. } => d(Category::Hyperbolicity),
            InversionError::VectorSplit { error, .. } => split_diagnosis(error, None, self),
            InversionError::ReferenceCount { given, .. } => {
                d(Category::Trajectory).named("references", Field::Int(*given))
            }
            InversionError::TooManySamples { samples, .. } => {
                d(Category::Option).named("t", Field::Int(*samples))
            }
            InversionError::CollocationUnresolved { .. } => d(Category::Numerical),
            InversionError::TooManyPieces { pieces, .. }
            | InversionError::TooManyModalPieces { pieces, .. } => {
                d(Category::Numerical).with("pieces", Field::Float(*pieces))
            }
            InversionError::NotLinear { .. } => {
                d(Category::Option).named("method", Field::Str("modal".to_string()))
            }
            InversionError::Unresolved {
                pieces, tail, at, ..
            } => d(Category::Numerical)
                .with("pieces", Field::Int(*pieces))
                .with("tail", Field::Float(*tail))
                .with("t", Field::Float(*at)),
            InversionError::RelativeDegree { order, .. } => {
                d(Category::Option).named("relative_degree", Field::Int(*order))
            }
            InversionError::Sweep { .. }
            | InversionError::Replay(_)
            | InversionError::ReplayTooUnstable { .. }
            | InversionError::Cancelled { .. } => d(Category::Numerical),
        }
    }
}

impl Diagnose for SimulationError {
    fn diagnose(&self) -> Diagnosis {
        let d = || Diagnosis::new(Category::Option, self);
        match self {
            SimulationError::System(s) => s.diagnose(),
            SimulationError::Inversion(i) => i.diagnose(),
            SimulationError::UnknownName(n) => n.diagnose(),
            SimulationError::InvalidOption { name, value, .. } => {
                d().named(name, Field::Float(*value))
            }
            SimulationError::StateLength { got, .. } => d().named("x0", Field::Int(*got)),
            SimulationError::GainLength { got, .. } => d().named("gains", Field::Int(*got)),
            SimulationError::MatrixShape { what, rows, .. } => d().named(what, Field::Int(*rows)),
            SimulationError::GridTooLarge { dt, .. } => d().named("dt", Field::Float(*dt)),
            SimulationError::UnavailableController { name, .. } => {
                d().named("controller", Field::Str(name.clone()))
            }
            SimulationError::PlantMismatch { plant, .. } => {
                d().named("plant", Field::Str(plant.clone()))
            }
            SimulationError::UnsupportedRelativeDegree { order } => {
                d().named("controller", Field::Int(*order))
            }
            SimulationError::Integrate(_)
            | SimulationError::Design { .. }
            | SimulationError::Cancelled { .. } => Diagnosis::new(Category::Numerical, self),
        }
    }
}

#[cfg(feature = "frontend")]
impl Diagnose for ConfigError {
    /// [`Category::Config`], with the path (if any) as `path`; an invalid section's specific
    /// error (a parameter, the trajectory, a plant's expressions) is the cause.
    fn diagnose(&self) -> Diagnosis {
        let cause = match self {
            ConfigError::Model(m) => Some(m.diagnose()),
            ConfigError::Reference(t) => Some(t.diagnose()),
            ConfigError::CartPole(c) => Some(c.diagnose()),
            ConfigError::Linear(l) => Some(l.diagnose()),
            ConfigError::Expression(x) => Some(x.diagnose()),
            ConfigError::MimoMechanical(x) => Some(x.diagnose()),
            // The message says it all.
            ConfigError::Io { .. }
            | ConfigError::TooLarge { .. }
            | ConfigError::Parse { .. }
            | ConfigError::UnknownName(_)
            | ConfigError::Section { .. } => None,
        };
        let path = match self {
            ConfigError::Io { path, .. } => Some(path.clone()),
            ConfigError::Parse { path, .. } => path.clone(),
            _ => None,
        };
        let mut d = match &cause {
            Some(_) => Diagnosis::new(Category::Config, format!("invalid config: {self}")),
            None => Diagnosis::new(Category::Config, self),
        };
        if let Some(path) = path {
            d = d.with("path", Field::Str(path));
        }
        d.cause = cause.map(Box::new);
        d
    }
}

/// The diagnosis of `error` if it is one of the core's error types (for front ends that hold
/// errors as `dyn Error`, such as a chain of `anyhow` causes); `None` for any other error.
pub fn diagnose_dyn(error: &(dyn std::error::Error + 'static)) -> Option<Diagnosis> {
    macro_rules! first_of {
        ($($t:ty),* $(,)?) => {
            $(if let Some(e) = error.downcast_ref::<$t>() {
                return Some(e.diagnose());
            })*
        };
    }
    #[cfg(feature = "frontend")]
    first_of!(ConfigError);
    first_of!(
        InversionError,
        SimulationError,
        ZeroDynamicsError,
        SystemError,
        ReferenceError,
        ModelError,
        CartPoleError,
        LinearError,
        PreviewError,
        ExpressionError,
        MechanicalError<Infallible>,
        MechanicalError<ModelError>,
        MechanicalError<CartPoleError>,
        SplitError,
        UnknownName,
    );
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_names_its_cause() {
        let err = crate::Config::from_toml_str("[parameters]\nk3 = -2.0\n").unwrap_err();
        let d = err.diagnose();
        assert_eq!(d.category, Category::Config);
        assert!(d.message.starts_with("invalid config: "), "{}", d.message);
        let cause = d.cause.expect("the parameter error");
        assert_eq!(cause.category, Category::Parameter);
        assert_eq!(cause.field("name"), Some(&Field::Str("k3".into())));
        assert_eq!(cause.field("value"), Some(&Field::Float(-2.0)));
    }

    #[test]
    fn a_boxed_core_error_is_found_and_others_are_not() {
        let err = "newton".parse::<crate::Method>().unwrap_err();
        let boxed: Box<dyn std::error::Error> = Box::new(InversionError::UnknownName(err));
        let d = diagnose_dyn(boxed.as_ref()).expect("a core error");
        assert_eq!(d.category, Category::Option);
        let io = std::io::Error::other("disk full");
        assert!(diagnose_dyn(&io).is_none());
    }

    #[test]
    fn an_unknown_method_names_the_option() {
        let err = "newton".parse::<crate::Method>().unwrap_err();
        let d = err.diagnose();
        assert_eq!(d.category, Category::Option);
        assert_eq!(d.field("name"), Some(&Field::Str("method".into())));
        assert_eq!(d.field("value"), Some(&Field::Str("newton".into())));
    }

    #[test]
    fn the_system_error_of_a_plant_keeps_its_category() {
        let boxed = SystemError::new(MechanicalError::<Infallible>::Singular {
            what: "mass matrix",
            q: vec![0.0],
        });
        assert_eq!(boxed.diagnose().category, Category::Numerical);
        let model = SystemError::new(MechanicalError::Model(ModelError::UnknownParameter {
            name: "k9".into(),
        }));
        let d = model.diagnose();
        assert_eq!(d.category, Category::Parameter);
        assert_eq!(d.field("name"), Some(&Field::Str("k9".into())));
    }
}
