//! Systems, inverses and closed-loop runs chosen at run time from a configuration: what the
//! command line and the Python package work with.
//!
//! A configuration's plant becomes an `Arc<dyn DynSystem>` once ([`system_from_config`]); from
//! then on nothing here matches on a plant's kind: the zero dynamics, the inverse and the
//! closed loop are the [`DynSystem`] methods, and the paper's controllers (law (25),
//! input/output linearisation) are reached through the robot capability
//! (`<dyn DynSystem>::robot`). Nothing here is numerics.

mod discrete;
mod mimo;

pub use mimo::{
    MimoError, MimoModel, MimoReport, MimoRun, MimoRunReport, MimoScenario, MimoSolution,
    MimoStructure,
};

pub use discrete::{
    discrete_options, DiscreteReport, DiscreteRun, DiscreteScenario, DiscreteSummary, Unavailable,
    MAX_TAIL_SAMPLES,
};

use std::sync::Arc;

pub use crate::config::Role;
use crate::config::{
    Config, ConfigError, ControllerConfig, ControllerKind, SimulationSpec, SystemKind,
};
use crate::inversion::{InversionOptions, Observer};
use crate::plants::robot::IoLinearization;
use crate::reference::Trajectory;
pub use crate::simulate::RunRecord;
use crate::simulate::{
    run_closed_loop, simulate_recorded, ClosedLoop, ClosedLoopRun, FeedbackSpec, FeedforwardTable,
    SimOptions, SimulationError,
};
pub use crate::system::{DynInverse, DynSystem, Row, SampleGrid};

/// The system of a (continuous) configuration, built once.
///
/// # Errors
/// [`ConfigError`] for invalid parameters, or a plant the expressions do not describe.
pub fn system_from_config(cfg: &Config, role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
    cfg.system.section().system(cfg, role)
}

/// Everything a closed-loop run needs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The model the controller is designed on.
    pub model: Arc<dyn DynSystem>,
    /// The simulated plant (the model itself when no `[plant]` override changes it).
    pub plant: Arc<dyn DynSystem>,
    /// The desired output.
    pub trajectory: Trajectory,
    /// Inversion options (stable-inversion controller).
    pub solver: InversionOptions,
    /// The controller.
    pub controller: ControllerConfig,
    /// The run.
    pub simulation: SimulationSpec,
}

impl Scenario {
    /// The scenario of a configuration.
    ///
    /// # Errors
    /// [`ConfigError`] for invalid values.
    pub fn from_config(cfg: &Config) -> Result<Self, ConfigError> {
        cfg.validate_settings()?;
        let model = system_from_config(cfg, Role::Model)?;
        let plant = if cfg.plant.is_empty() {
            Arc::clone(&model)
        } else {
            system_from_config(cfg, Role::Plant)?
        };
        Ok(Self {
            model,
            plant,
            trajectory: cfg.trajectory()?,
            solver: cfg.solver,
            controller: cfg.controller.clone(),
            simulation: cfg.simulation.clone(),
        })
    }

    /// The run's options: the robot's unset times are the paper's `[0.5, 3]` s, other plants'
    /// the inverse's window.
    ///
    /// # Errors
    /// As [`DynSystem::window`].
    pub fn sim_options(&self) -> Result<SimOptions, SimulationError> {
        let window = if self.model.robot().is_some() {
            [0.5, 3.0]
        } else {
            self.model.window(&self.trajectory, &self.solver)?
        };
        Ok(self.simulation.options(window))
    }

    /// Run with the configured controller.
    ///
    /// # Errors
    /// As [`Scenario::run_with`].
    pub fn run(&self) -> Result<ClosedLoopRun, SimulationError> {
        self.run_with(self.controller.kind, &mut crate::inversion::NoObserver)
    }

    /// Run with the controller `kind`, reporting inversion progress to `observer`.
    ///
    /// # Errors
    /// [`SimulationError`], including the inversion's errors, a controller not available for
    /// the plant, and gains of the wrong length.
    pub fn run_with(
        &self,
        kind: ControllerKind,
        observer: &mut dyn Observer,
    ) -> Result<ClosedLoopRun, SimulationError> {
        self.run_reusing(kind, None, observer)
    }

    /// [`run_with`](Self::run_with), feeding forward `inverse` (an inverse of the model along
    /// the scenario's trajectory, computed before) instead of inverting again.
    ///
    /// # Errors
    /// As [`run_with`](Self::run_with).
    pub fn run_reusing(
        &self,
        kind: ControllerKind,
        inverse: Option<&Arc<dyn DynInverse>>,
        observer: &mut dyn Observer,
    ) -> Result<ClosedLoopRun, SimulationError> {
        let options = self.sim_options()?;
        let feedback = self.feedback_spec();
        let prepared = Prepared {
            options: &options,
            feedback: &feedback,
            record: true,
            table: None,
        };
        self.run_prepared(kind, inverse, &prepared, observer)
    }

    /// The generic controllers' feedback as configured: the gains given, or the LQR design.
    pub fn feedback_spec(&self) -> FeedbackSpec {
        match &self.controller.gains {
            Some(g) => FeedbackSpec::Gains(g.clone()),
            None => FeedbackSpec::Lqr {
                q: self.controller.lqr.q.clone(),
                r: self.controller.lqr.r,
            },
        }
    }

    /// [`run_reusing`](Self::run_reusing) with what many runs share prepared by the caller
    /// once (a sweep): see [`Prepared`].
    ///
    /// # Errors
    /// As [`run_with`](Self::run_with).
    pub fn run_prepared(
        &self,
        kind: ControllerKind,
        inverse: Option<&Arc<dyn DynInverse>>,
        prepared: &Prepared<'_>,
        observer: &mut dyn Observer,
    ) -> Result<ClosedLoopRun, SimulationError> {
        let Prepared {
            options: opts,
            feedback,
            record,
            table,
        } = *prepared;
        let setup = ClosedLoop {
            controller: kind,
            reference: &self.trajectory,
            solver: &self.solver,
            feedback,
            options: opts,
            inverse,
            record,
            table,
        };
        // The robot's capabilities: its own controller and its PD law (25) as the default
        // feedback.
        if let (Some(model), Some(plant)) = (self.model.robot(), self.plant.robot()) {
            if kind == ControllerKind::IoLinearization {
                let mut c = IoLinearization::new(
                    *model.model(),
                    self.trajectory.clone(),
                    &self.controller.poles,
                )?;
                let sim = simulate_recorded(plant, &mut c, opts, observer, record)?;
                return Ok(ClosedLoopRun {
                    sim: sim.into(),
                    inverse: None,
                });
            }
            if self.controller.gains.is_none() {
                let pd = Box::new(self.controller.pd_gains());
                return run_closed_loop(model, plant, pd, &setup, observer);
            }
        }
        if kind == ControllerKind::IoLinearization {
            return Err(SimulationError::UnavailableController {
                name: kind.name().to_string(),
                system: self.model.kind().to_string(),
            });
        }
        self.model.closed_loop(&*self.plant, &setup, observer)
    }
}

/// What many runs of one scenario share, prepared once by the caller
/// ([`Scenario::run_prepared`]): the metrics are those of [`Scenario::run_reusing`].
#[derive(Debug, Clone, Copy)]
pub struct Prepared<'a> {
    /// The run's options ([`Scenario::sim_options`]).
    pub options: &'a SimOptions,
    /// The generic controllers' feedback ([`Scenario::feedback_spec`], or the LQR gains
    /// designed once).
    pub feedback: &'a FeedbackSpec,
    /// Whether to keep the output grid's record (`false`: the metrics alone).
    pub record: bool,
    /// The shared inverse sampled at the options' output grid ([`FeedforwardTable`]).
    pub table: Option<&'a FeedforwardTable>,
}

/// The controller's name is checked against the plant: `io-linearization` only for the robot.
pub fn controller_available(system: SystemKind, kind: ControllerKind) -> bool {
    kind != ControllerKind::IoLinearization || system == SystemKind::Robot
}
