//! A configuration's plant with several inputs and outputs, its references (one per output)
//! and its exact stable inverse: what `stinv invert` and `stinv eig` do with such a plant.
//! The linear plant is inverted by [`MimoPlant::invert`] (exponential convolution, or the
//! recursions of a discrete plant), the mechanical one by [`invert_vector`] (Chebyshev
//! collocation). Nothing here is numerics beyond choosing and reporting.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::config::{Config, ConfigError, ControllerConfig, ControllerKind, SimulationSpec};
use crate::inversion::vector::{invert_vector, VectorInverse};
use crate::inversion::{InversionError, InversionOptions, Method};
use crate::linalg::split::{eigenvalues, Eigenvalue, SplitError};
use crate::plants::linear::mimo::{MimoInverse, MimoPlant, MimoSamples};
use crate::plants::linear::LinearError;
use crate::plants::mimo_mechanical::MimoMechanicalPlant;
use crate::reference::{Reference, Trajectory};
use crate::simulate::{
    matrix_of, mimo_lqr_at_rest, simulate_mimo, MimoMetrics, MimoSimResult, SimulationError, Weight,
};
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
    /// The closed loop failed (or its feedback does not fit the plant).
    #[error("{0}")]
    Simulation(#[source] SimulationError),
    /// A closed loop of a discrete plant (not simulated: the closed loop integrates
    /// continuous plants).
    #[error("the closed loop of a plant with several inputs integrates continuous plants; this linear plant is discrete (dt = {dt} s)")]
    DiscreteClosedLoop {
        /// The plant's sample time.
        dt: f64,
    },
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
    /// `[controller]`: the feedback of the closed loop (`gains` a matrix of `m` rows, or the
    /// LQR weights).
    pub controller: ControllerConfig,
    /// `[simulation]`: the closed-loop run (unset times: the inverse's window).
    pub simulation: SimulationSpec,
}

/// A closed-loop run of a [`MimoScenario`] and the inverse that fed it.
#[derive(Debug, Clone)]
pub struct MimoRun {
    /// The run.
    pub sim: MimoSimResult,
    /// The stable inverse (the feedforward).
    pub solution: MimoSolution,
    /// `"gains"` (given) or `"lqr"` (designed at rest).
    pub feedback: &'static str,
}

/// The summary of a [`MimoRun`] (the JSON of `stinv simulate`): the metrics per output and
/// per input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MimoRunReport {
    /// `"linear"` or `"mechanical"`.
    pub system: &'static str,
    /// The controller (`"stable-inversion"`).
    pub controller: &'static str,
    /// `"gains"` or `"lqr"`.
    pub feedback: &'static str,
    /// The integrator's name.
    pub integrator: &'static str,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The number of inputs (and outputs).
    pub inputs: usize,
    /// The inputs' names.
    pub input_names: Vec<String>,
    /// The outputs' names.
    pub output_names: Vec<String>,
    /// The gains `K`, one row per input.
    pub gains: Vec<Vec<f64>>,
    /// The run's start (s).
    pub t_start: f64,
    /// The run's end (s).
    pub t_end: f64,
    /// The metrics, one entry per output (errors) or input (`u_max`).
    #[serde(flatten)]
    pub metrics: MimoMetrics,
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand side evaluations.
    pub rhs_evals: usize,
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
            controller: cfg.controller.clone(),
            simulation: cfg.simulation.clone(),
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

    /// The closed loop's gains `K` (`m x n`): `[controller] gains` as given (a matrix of `m`
    /// rows; a flat list is one row), else the LQR design at the rest of the references'
    /// start with `lqr.q` (a diagonal or an `n x n` matrix; empty: the identity) and `lqr.r`
    /// (a list for the diagonal, an `m x m` matrix, or a number `r` for `r I`).
    ///
    /// # Errors
    /// [`MimoError::Simulation`] with [`SimulationError::MatrixShape`] naming the shape given
    /// against `m` rows and `n` columns, or the LQR design's errors.
    pub fn gains(&self) -> Result<(DMatrix<f64>, &'static str), MimoError> {
        let (n, m) = match &self.model {
            MimoModel::Linear(p) => (p.n(), p.m()),
            MimoModel::Mechanical(p) => (p.state_dim(), VectorNormalForm::outputs(p)),
        };
        let c = &self.controller;
        let sim = MimoError::Simulation;
        if let Some(rows) = &c.gain_matrix {
            return Ok((matrix_of("K", rows, m, n).map_err(sim)?, "gains"));
        }
        if let Some(row) = &c.gains {
            return Ok((
                matrix_of("K", std::slice::from_ref(row), m, n).map_err(sim)?,
                "gains",
            ));
        }
        let q = match &c.lqr.q_matrix {
            Some(rows) => Weight::Matrix(rows.clone()),
            None => Weight::Diagonal(c.lqr.q.clone()),
        };
        let r = match &c.lqr.r_matrix {
            Some(w) => w.clone(),
            None => Weight::Diagonal(vec![c.lqr.r; m]),
        };
        let at: Vec<f64> = self.references.iter().map(|r| r.rest().0).collect();
        let k = match &self.model {
            MimoModel::Linear(p) => mimo_lqr_at_rest(p, &at, &q, &r),
            MimoModel::Mechanical(p) => mimo_lqr_at_rest(p, &at, &q, &r),
        }
        .map_err(sim)?;
        Ok((k, "lqr"))
    }

    /// The closed loop `u = u_d + K (x_d - x)` of `[controller]` (stable inversion only) and
    /// `[simulation]` (unset times: the inverse's window; unset `x0`: the inverse's state at
    /// the start), with the gains of [`MimoScenario::gains`].
    ///
    /// # Errors
    /// [`MimoError::DiscreteClosedLoop`] for a discrete plant; [`MimoError::Simulation`] for a
    /// controller other than `stable-inversion`, feedback of the wrong shape or a failed run;
    /// as [`MimoScenario::invert`].
    pub fn simulate(&self) -> Result<MimoRun, MimoError> {
        if let MimoModel::Linear(p) = &self.model {
            if let Some(dt) = p.dt() {
                return Err(MimoError::DiscreteClosedLoop { dt });
            }
        }
        if self.controller.kind != ControllerKind::StableInversion {
            return Err(MimoError::Simulation(
                SimulationError::UnavailableController {
                    name: self.controller.kind.name().to_string(),
                    system: format!(
                        "{} plant with several inputs (stable-inversion only)",
                        self.kind()
                    ),
                },
            ));
        }
        let (k, feedback) = self.gains()?;
        let solution = self.invert()?;
        let opts = self.simulation.options(solution.window());
        let sim = match &solution {
            MimoSolution::Linear(l) => simulate_mimo(l.plant(), l.as_ref(), &k, &opts),
            MimoSolution::Mechanical(v) => simulate_mimo(v.system(), v.as_ref(), &k, &opts),
        }
        .map_err(MimoError::Simulation)?;
        Ok(MimoRun {
            sim,
            solution,
            feedback,
        })
    }

    /// The outputs' names: a mechanical plant's output expressions, else `y_0, y_1, ..`.
    pub fn plant_output_names(&self) -> Vec<String> {
        match &self.model {
            MimoModel::Mechanical(p) => p.output_names(),
            MimoModel::Linear(_) => (0..self.inputs()).map(|i| format!("y_{i}")).collect(),
        }
    }

    /// The inputs' names: the configuration's, else `u_0, u_1, ..`.
    pub fn plant_input_names(&self) -> Vec<String> {
        self.input_names
            .clone()
            .unwrap_or_else(|| (0..self.inputs()).map(|i| format!("u_{i}")).collect())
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

impl MimoRun {
    /// The summary, with the names of `scenario`.
    pub fn report(&self, scenario: &MimoScenario) -> MimoRunReport {
        let s = &self.sim;
        MimoRunReport {
            system: scenario.kind(),
            controller: "stable-inversion",
            feedback: self.feedback,
            integrator: s.integrator.name(),
            rtol: s.tolerances.0,
            atol: s.tolerances.1,
            inputs: scenario.inputs(),
            input_names: scenario.plant_input_names(),
            output_names: scenario.plant_output_names(),
            gains: s
                .gains
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            t_start: s.t.first().copied().unwrap_or(f64::NAN),
            t_end: s.t.last().copied().unwrap_or(f64::NAN),
            metrics: s.metrics.clone(),
            steps: s.stats.accepted,
            rhs_evals: s.stats.rhs_evals,
        }
    }
}
