//! Closed-loop tracking, paper section 4: the ten-state plant (7) under a controller, from a
//! start time and state (the paper: `t = 0.5`, at rest) to an end time, integrated with the
//! project's Dormand-Prince 5(4) (the default) or, for this stiff loop much faster, the
//! Rosenbrock method RODAS4 ([`SimIntegrator`]).
//!
//! The closed-loop state is `(x, c)`: the plant state `x` (10) and a controller state `c` (8),
//! used by [`CausalInversion`] (the reference dynamics integrated forward in time) and ignored
//! by the others. The plant may differ from the model the controller was designed with (model
//! mismatch).

mod controllers;
mod io_linearization;
mod run;
mod scenario;

pub use controllers::{
    closed_loop_matrix, CausalInversion, Controller, PdFeedback, PdGains, StableInversionControl,
};
pub use io_linearization::{IoLinearization, IoOptions, LieData, ReducedModel};
pub use run::{simulate, Metrics, SimIntegrator, SimOptions, SimResult};
pub use scenario::{ControllerConfig, ControllerKind, PlantConfig, Scenario, ScenarioResult};

use crate::integrate::IntegrateError;
use crate::inversion::InversionError;
use crate::model::ModelError;

/// Dimension of the controller state.
pub const NC: usize = 8;

/// Errors of the simulation layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// From the model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// From the inversion (the stable-inversion controller's inverse).
    #[error(transparent)]
    Inversion(#[from] InversionError),
    /// The integration failed.
    #[error("closed-loop integration failed: {0}")]
    Integrate(#[from] IntegrateError),
    /// An invalid option.
    #[error("invalid simulation option {name} = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Constraint.
        reason: &'static str,
    },
    /// The simulation span is not inside the window of the stable inverse.
    #[error(
        "simulation span [{t_start}, {t_end}] is outside the inverse's window [{w_start}, {w_end}]"
    )]
    OutsideInverseWindow {
        /// Simulation start.
        t_start: f64,
        /// Simulation end.
        t_end: f64,
        /// Window start.
        w_start: f64,
        /// Window end.
        w_end: f64,
    },
    /// The reduced model of the input/output linearisation has a relative degree the controller
    /// does not handle.
    #[error("reduced model has relative degree {order}; input/output linearisation supports 2 or 3 (is b3 = 0?)")]
    UnsupportedRelativeDegree {
        /// The relative degree found (5 means none up to 4).
        order: usize,
    },
    /// An integrator name that is not known.
    #[error("unknown integrator '{name}' (expected rk45 or rodas4)")]
    UnknownIntegrator {
        /// The name given.
        name: String,
    },
    /// A controller name that is not known.
    #[error("unknown controller '{name}' (expected stable-inversion, pd, io-linearization or causal-inversion)")]
    UnknownController {
        /// The name given.
        name: String,
    },
}
