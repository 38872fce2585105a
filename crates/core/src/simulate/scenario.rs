//! Scenarios: a configured plant, controller and trajectory, run end to end (what the CLI's
//! `simulate` and `reproduce`, and the Python package, call).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{
    simulate, CausalInversion, Controller, IoLinearization, PdFeedback, PdGains, SimOptions,
    SimResult, SimulationError, StableInversionControl,
};
use crate::inversion::{invert, InversionOptions, NoObserver, Observer, StableInverse};
use crate::model::{ModelError, Parameters, Robot, Variant, NW, NX};
use crate::trajectory::Trajectory;

/// Which controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Law (25): `u_d` from the stable inverse plus PD feedback.
    #[default]
    StableInversion,
    /// The PD feedback of (25) on the output reference, no feed-forward.
    Pd,
    /// Input/output linearisation on the reduced model (Figure 3).
    IoLinearization,
    /// Classical causal inversion (diverges).
    CausalInversion,
}

impl ControllerKind {
    /// All four, in the order of the comparison table.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::StableInversion,
        ControllerKind::Pd,
        ControllerKind::IoLinearization,
        ControllerKind::CausalInversion,
    ];

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::StableInversion => "stable-inversion",
            ControllerKind::Pd => "pd",
            ControllerKind::IoLinearization => "io-linearization",
            ControllerKind::CausalInversion => "causal-inversion",
        }
    }
}

impl std::str::FromStr for ControllerKind {
    type Err = SimulationError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| SimulationError::UnknownController {
                name: s.to_string(),
            })
    }
}

/// `[controller]`: which controller and its gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Which controller.
    pub kind: ControllerKind,
    /// `a_p` of (25) (stable-inversion, pd, causal-inversion).
    pub ap: f64,
    /// `a_d` of (25).
    pub ad: f64,
    /// Error-dynamics poles of io-linearization (as many as the reduced relative degree).
    pub poles: Vec<f64>,
}

impl Default for ControllerConfig {
    /// Stable inversion with the paper's `a_p = 30300`, `a_d = 1616`; io-linearization poles
    /// `-5, -5, -5` (faster error poles, somewhere between -10 and -20, destabilise the full plant through the
    /// neglected platform rotation).
    fn default() -> Self {
        let g = PdGains::default();
        Self {
            kind: ControllerKind::StableInversion,
            ap: g.ap,
            ad: g.ad,
            poles: vec![-5.0; 3],
        }
    }
}

impl ControllerConfig {
    /// The PD gains.
    pub fn gains(&self) -> PdGains {
        PdGains {
            ap: self.ap,
            ad: self.ad,
        }
    }

    /// Check the gains.
    ///
    /// # Errors
    /// [`SimulationError::InvalidOption`] for a non-finite gain.
    pub fn validate(&self) -> Result<(), SimulationError> {
        for (name, value) in [("ap", self.ap), ("ad", self.ad)] {
            if !value.is_finite() {
                return Err(SimulationError::InvalidOption {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        Ok(())
    }
}

/// `[plant]`: how the simulated plant differs from the model the controller was designed on.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// The plant's variant (default: the model's).
    pub variant: Option<Variant>,
    /// Parameter overrides on top of the model's, by the paper's names.
    pub parameters: BTreeMap<String, f64>,
}

impl PlantConfig {
    /// The plant for a model robot.
    ///
    /// # Errors
    /// [`ModelError`] for unknown names or invalid values.
    pub fn plant(&self, model: &Robot) -> Result<Robot, ModelError> {
        let mut p: Parameters = *model.params();
        for (name, value) in &self.parameters {
            p.set(name, *value)?;
        }
        Robot::new(p, self.variant.unwrap_or(model.variant()))
    }
}

/// Everything a closed-loop run needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The model the controller is designed on.
    pub model: Robot,
    /// The simulated plant.
    pub plant: Robot,
    /// The desired output.
    pub trajectory: Trajectory,
    /// Inversion options (stable-inversion controller).
    pub solver: InversionOptions,
    /// The controller.
    pub controller: ControllerConfig,
    /// The run.
    pub simulation: SimOptions,
}

/// A run's results: the simulation and, for stable inversion, the inverse used.
#[derive(Debug, Clone)]
pub struct ScenarioResult {
    /// The closed-loop run.
    pub sim: SimResult,
    /// The stable inverse (stable-inversion controller only).
    pub inverse: Option<StableInverse<Robot, NW, NX>>,
}

impl Scenario {
    /// Run with the configured controller.
    ///
    /// # Errors
    /// [`SimulationError`], including the inversion's errors and a simulation span outside the
    /// inverse's window.
    pub fn run(&self) -> Result<ScenarioResult, SimulationError> {
        self.run_with(self.controller.kind, &mut NoObserver)
    }

    /// Run with another controller kind, reporting inversion progress to `observer`.
    ///
    /// # Errors
    /// As [`Scenario::run`].
    pub fn run_with(
        &self,
        kind: ControllerKind,
        observer: &mut dyn Observer,
    ) -> Result<ScenarioResult, SimulationError> {
        self.controller.validate()?;
        self.simulation.validate()?;
        let breaks = self.trajectory.breakpoints();
        let gains = self.controller.gains();
        let mut inverse = None;
        let mut ctrl: Box<dyn Controller> = match kind {
            ControllerKind::StableInversion => {
                let inv =
                    invert::<_, NW, NX>(&self.model, &self.trajectory, &self.solver, observer)?;
                let (a, b) = (self.simulation.t_start, self.simulation.t_end);
                if a < inv.t_start - 1e-12 || b > inv.t_end + 1e-12 {
                    return Err(SimulationError::OutsideInverseWindow {
                        t_start: a,
                        t_end: b,
                        w_start: inv.t_start,
                        w_end: inv.t_end,
                    });
                }
                inverse = Some(inv.clone());
                Box::new(StableInversionControl::new(inv, gains))
            }
            ControllerKind::Pd => Box::new(PdFeedback::new(self.trajectory, gains)),
            ControllerKind::IoLinearization => Box::new(IoLinearization::new(
                self.model,
                self.trajectory,
                &self.controller.poles,
            )?),
            ControllerKind::CausalInversion => {
                Box::new(CausalInversion::new(self.model, self.trajectory, gains))
            }
        };
        let sim = simulate(&self.plant, ctrl.as_mut(), &breaks, &self.simulation)?;
        Ok(ScenarioResult { sim, inverse })
    }
}
