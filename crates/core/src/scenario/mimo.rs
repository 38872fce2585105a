//! A configuration's plant with several inputs and outputs, its references (one per output)
//! and its exact stable inverse: what `stinv invert` and `stinv eig` do with such a plant.
//! The linear plant is inverted by [`MimoPlant::invert`] (exponential convolution, or the
//! recursions of a discrete plant), the mechanical one by [`invert_vector`] (Chebyshev
//! collocation). Nothing here is numerics beyond choosing and reporting.

use nalgebra::DVector;
use serde::Serialize;

use crate::config::{Config, ConfigError};
use crate::inversion::vector::{invert_vector, VectorInverse};
use crate::inversion::{InversionError, InversionOptions, Method};
use crate::linalg::split::{eigenvalues, Eigenvalue, SplitError};
use crate::plants::linear::mimo::{MimoInverse, MimoPlant, MimoSamples};
use crate::plants::linear::LinearError;
use crate::plants::mimo_mechanical::MimoMechanicalPlant;
use crate::reference::{Reference, Trajectory};
use crate::system::{vector_linearisation, SystemError, VectorNormalForm};

/// Errors of inverting or describing a plant with several inputs and outputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MimoError {
    /// The configuration is invalid.
    #[error("{0}")]
    Config(#[source] ConfigError),
    /// The linear plant's inverse failed.
    #[error("{0}")]
    Linear(#[source] LinearError),
    /// The mechanical plant's inverse failed.
    #[error("{0}")]
    Inversion(#[source] InversionError),
    /// The mechanical plant could not be evaluated at a rest.
    #[error("{0}")]
    System(#[source] SystemError),
    /// The eigenvalues of the zero dynamics did not converge.
    #[error("{0}")]
    Eigen(#[source] SplitError),
    /// A method that does not solve this plant.
    #[error("[solver] method = '{method}' does not apply to a {kind} plant with several inputs and outputs: use {accepted}")]
    Method {
        /// The method asked for.
        method: Method,
        /// `"linear"` or `"mechanical"`.
        kind: &'static str,
        /// The methods that do.
        accepted: &'static str,
    },
}

/// The plant of a configuration with several inputs and outputs.
#[derive(Debug, Clone)]
pub enum MimoModel {
    /// `[system] kind = "linear"` with matrices `B`, `C`, `D` of several inputs.
    Linear(MimoPlant),
    /// `[system] kind = "mechanical"` with an `input` matrix and an `output` list.
    Mechanical(MimoMechanicalPlant),
}

/// A plant with several inputs and outputs, its references and the solver's options.
#[derive(Debug, Clone)]
pub struct MimoScenario {
    /// The plant.
    pub model: MimoModel,
    /// One reference per output, in the order of the outputs.
    pub references: Vec<Trajectory>,
    /// The inversion options of `[solver]`.
    pub solver: InversionOptions,
    /// The inputs' names as the configuration gives them (`None`: `u_d_0, u_d_1, ..`).
    pub input_names: Option<Vec<String>>,
}

/// The exact stable inverse of a [`MimoScenario`].
#[derive(Debug, Clone)]
pub enum MimoSolution {
    /// A linear plant's.
    Linear(Box<MimoInverse<Trajectory>>),
    /// A mechanical plant's.
    Mechanical(Box<VectorInverse<MimoMechanicalPlant, Trajectory>>),
}

/// The summary of a [`MimoSolution`] (the JSON of `stinv invert`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MimoReport {
    /// `"linear"` or `"mechanical"`.
    pub system: &'static str,
    /// The number of inputs (and outputs).
    pub inputs: usize,
    /// The sample time of a discrete plant.
    pub dt: Option<f64>,
    /// The solver: `"modal"` (exponential convolution), `"recursion"` (discrete) or
    /// `"collocation"` (Chebyshev collocation and Newton's method).
    pub method: &'static str,
    /// The vector relative degree (per-output delays in discrete time).
    pub relative_degrees: Vec<usize>,
    /// The CSV's input columns.
    pub input_names: Vec<String>,
    /// The CSV's output columns.
    pub output_names: Vec<String>,
    /// The window's start (s).
    pub t_start: f64,
    /// The window's end (s).
    pub t_end: f64,
    /// The largest `|u_i|` of each input.
    pub u_max: Vec<f64>,
    /// Newton iterations (0 for a linear plant: no iteration).
    pub iterations: usize,
    /// Collocation pieces (0 for a linear plant).
    pub pieces: usize,
    /// The collocation equations' largest residual at the last Newton step (0 for a linear
    /// plant).
    pub residual: f64,
    /// A remark on the window, if any.
    pub note: Option<String>,
}

/// The structure of a plant with several inputs at the rest of its references' start (the
/// JSON of `stinv eig`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MimoStructure {
    /// `"linear"` or `"mechanical"`.
    pub system: &'static str,
    /// The number of inputs (and outputs).
    pub inputs: usize,
    /// The sample time of a discrete plant.
    pub dt: Option<f64>,
    /// The outputs at rest where the zero dynamics are linearised (a linear plant's do not
    /// depend on it).
    pub at: Vec<f64>,
    /// The vector relative degree.
    pub relative_degrees: Vec<usize>,
    /// The condition number of the decoupling matrix (a mechanical plant's with its rows and
    /// columns equilibrated, at the rest).
    pub decoupling_condition: f64,
    /// The zeros: the transmission zeros (linear) or the linearised zero dynamics'
    /// eigenvalues (mechanical), sorted by real part.
    pub zeros: Vec<Eigenvalue>,
    /// How many are stable (`Re < 0`, or `|z| < 1` in discrete time).
    pub stable: usize,
    /// How many are unstable.
    pub unstable: usize,
    /// The plant's poles (linear plants).
    pub poles: Vec<Eigenvalue>,
}

impl MimoScenario {
    /// The scenario of a configuration whose plant has several inputs (`None` for any other).
    ///
    /// # Errors
    /// [`ConfigError`] for an invalid plant or references.
    pub fn from_config(cfg: &Config) -> Result<Option<Self>, ConfigError> {
        use crate::config::SystemSpec;
        let (model, input_names) = match &cfg.system {
            SystemSpec::MimoLinear(_) => (MimoModel::Linear(cfg.mimo_linear_plant()?), None),
            SystemSpec::MimoMechanical(spec) => (
                MimoModel::Mechanical(cfg.mimo_mechanical_plant()?),
                spec.inputs.clone(),
            ),
            _ => return Ok(None),
        };
        Ok(Some(Self {
            model,
            references: cfg.references()?,
            solver: cfg.solver,
            input_names,
        }))
    }

    /// The number of inputs (and outputs).
    pub fn inputs(&self) -> usize {
        match &self.model {
            MimoModel::Linear(p) => p.m(),
            MimoModel::Mechanical(p) => p.outputs(),
        }
    }

    fn kind(&self) -> &'static str {
        match &self.model {
            MimoModel::Linear(_) => "linear",
            MimoModel::Mechanical(_) => "mechanical",
        }
    }

    /// The input columns: the configuration's names, else `u_d_0, u_d_1, ..`.
    pub fn input_names(&self) -> Vec<String> {
        self.input_names
            .clone()
            .unwrap_or_else(|| (0..self.inputs()).map(|i| format!("u_d_{i}")).collect())
    }

    /// The output columns `y_d_0, y_d_1, ..`.
    pub fn output_names(&self) -> Vec<String> {
        (0..self.inputs()).map(|i| format!("y_d_{i}")).collect()
    }

    /// The state columns: a mechanical plant's coordinates and rates, a linear plant's
    /// `x0, x1, ..`.
    pub fn state_names(&self) -> Vec<String> {
        match &self.model {
            MimoModel::Linear(p) => (0..p.n()).map(|i| format!("x{i}")).collect(),
            MimoModel::Mechanical(p) => p.state_names(),
        }
    }

    /// The exact stable inverse.
    ///
    /// # Errors
    /// [`MimoError::Method`] for a method other than `auto`, `exact` (and `modal` for a
    /// linear plant); [`MimoError::Linear`] or [`MimoError::Inversion`] as
    /// [`MimoPlant::invert`] and [`invert_vector`].
    pub fn invert(&self) -> Result<MimoSolution, MimoError> {
        let method = self.solver.method;
        match &self.model {
            MimoModel::Linear(p) => {
                if !matches!(method, Method::Auto | Method::Exact | Method::Modal) {
                    return Err(MimoError::Method {
                        method,
                        kind: "linear",
                        accepted: "auto, exact or modal (the exponential convolution)",
                    });
                }
                p.invert(self.references.clone(), &self.solver)
                    .map(|l| MimoSolution::Linear(Box::new(l)))
                    .map_err(MimoError::Linear)
            }
            MimoModel::Mechanical(p) => {
                if !matches!(method, Method::Auto | Method::Exact) {
                    return Err(MimoError::Method {
                        method,
                        kind: "mechanical",
                        accepted: "auto or exact (Chebyshev collocation)",
                    });
                }
                invert_vector(p, self.references.clone(), &self.solver)
                    .map(|v| MimoSolution::Mechanical(Box::new(v)))
                    .map_err(MimoError::Inversion)
            }
        }
    }

    /// The relative degrees, the decoupling matrix's condition and the zeros at the rest of
    /// the references' start.
    ///
    /// # Errors
    /// [`MimoError::Linear`], [`MimoError::System`] or [`MimoError::Eigen`] when the zeros
    /// cannot be computed.
    pub fn structure(&self) -> Result<MimoStructure, MimoError> {
        let at: Vec<f64> = self.references.iter().map(|r| r.rest().0).collect();
        let (relative_degrees, decoupling_condition, mut zeros, poles, dt) = match &self.model {
            MimoModel::Linear(p) => {
                let sv = p.normal_form().decoupling.clone().singular_values();
                let (hi, lo) = (sv.max(), sv.min());
                let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
                (
                    p.relative_degrees().to_vec(),
                    condition,
                    p.zeros().map_err(MimoError::Linear)?,
                    p.poles().map_err(MimoError::Linear)?,
                    p.dt(),
                )
            }
            MimoModel::Mechanical(p) => {
                let (w, a) = vector_linearisation(p, &at).map_err(MimoError::System)?;
                let jets = crate::system::constant_jets(&at, &p.relative_degrees());
                let x = p.full_state(&w, &jets);
                let q = DVector::from_iterator(p.dof(), x.iter().take(p.dof()).copied());
                let zeros = if a.nrows() == 0 {
                    Vec::new()
                } else {
                    eigenvalues(&a).map_err(MimoError::Eigen)?
                };
                (
                    p.relative_degrees(),
                    p.decoupling_condition(&q),
                    zeros,
                    Vec::new(),
                    None,
                )
            }
        };
        zeros.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        let stable = zeros
            .iter()
            .filter(|z| match dt {
                Some(_) => z.re.hypot(z.im) < 1.0,
                None => z.re < 0.0,
            })
            .count();
        Ok(MimoStructure {
            system: self.kind(),
            inputs: self.inputs(),
            dt,
            at,
            relative_degrees,
            decoupling_condition,
            unstable: zeros.len() - stable,
            stable,
            zeros,
            poles,
        })
    }
}

impl MimoSolution {
    /// Where results are shown by default.
    pub fn window(&self) -> [f64; 2] {
        match self {
            MimoSolution::Linear(l) => l.window(),
            MimoSolution::Mechanical(m) => m.window(),
        }
    }

    /// The inverse on the grid `k dt` over `range` (default: the window); a discrete plant's
    /// at its own samples (whatever `dt`).
    ///
    /// # Errors
    /// As [`MimoInverse::sample_range`] and [`VectorInverse::sample_range`].
    pub fn sample(&self, dt: f64, range: Option<[f64; 2]>) -> Result<MimoSamples, MimoError> {
        let range = range.unwrap_or_else(|| self.window());
        match self {
            MimoSolution::Linear(l) => l
                .sample_range(l.plant().dt().unwrap_or(dt), range)
                .map_err(MimoError::Linear),
            MimoSolution::Mechanical(m) => m.sample_range(dt, range).map_err(MimoError::Inversion),
        }
    }

    /// The summary, with the names of `scenario`.
    ///
    /// # Errors
    /// As [`MimoInverse::u_max`] and [`VectorInverse::u_max`].
    pub fn report(&self, scenario: &MimoScenario) -> Result<MimoReport, MimoError> {
        let [t_start, t_end] = self.window();
        let (method, dt, relative_degrees, u_max, iterations, pieces, residual, note) = match self {
            MimoSolution::Linear(l) => (
                if l.plant().dt().is_some() {
                    "recursion"
                } else {
                    "modal"
                },
                l.plant().dt(),
                l.plant().relative_degrees().to_vec(),
                l.u_max().map_err(MimoError::Linear)?,
                0,
                0,
                0.0,
                None,
            ),
            MimoSolution::Mechanical(m) => (
                "collocation",
                None,
                m.system().relative_degrees(),
                m.u_max().map_err(MimoError::Inversion)?,
                m.iterations(),
                m.pieces(),
                m.residual(),
                m.note().map(str::to_string),
            ),
        };
        Ok(MimoReport {
            system: scenario.kind(),
            inputs: scenario.inputs(),
            dt,
            method,
            relative_degrees,
            input_names: scenario.input_names(),
            output_names: scenario.output_names(),
            t_start,
            t_end,
            u_max,
            iterations,
            pieces,
            residual,
            note,
        })
    }
}
