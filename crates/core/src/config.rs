//! The TOML configuration file shared by the CLI and the Python package.
//!
//! ```toml
//! variant = "printed"          # or "lagrangian"
//!
//! [parameters]                 # Table 1 overrides, by the paper's names
//! k3 = 8.0
//!
//! [trajectory]                 # the desired output
//! kind = "paper"               # or "septic"
//! t0 = 1.0
//! tf = 2.0
//! height = 2.0
//!
//! [solver]                     # stable inversion options (see InversionOptions)
//! method = "exact"
//! padding = 1.0
//! rtol = 1e-10
//!
//! [controller]                 # closed loop (see ControllerConfig)
//! kind = "stable-inversion"    # pd, io-linearization, causal-inversion
//! ap = 30300.0
//! ad = 1616.0
//!
//! [plant]                      # model mismatch: the simulated plant
//! parameters = { k3 = 8.4 }
//!
//! [simulation]                 # the run (see SimOptions)
//! t_start = 0.5
//! t_end = 3.0
//! ```
//!
//! Unknown keys anywhere are errors.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::inversion::InversionOptions;
use crate::model::{ModelError, Parameters, Robot, Variant};
use crate::simulate::{ControllerConfig, PlantConfig, Scenario, SimOptions};
use crate::trajectory::{Trajectory, TrajectoryError};

/// Errors of reading a configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file '{path}': {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
    /// The TOML is malformed or has unknown keys / wrong types.
    #[error("invalid config{}: {message}", path.as_ref().map(|p| format!(" '{p}'")).unwrap_or_default())]
    Parse {
        /// The path, if from a file.
        path: Option<String>,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A parameter is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The trajectory is invalid.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// A solver option is invalid.
    #[error("{0}")]
    Solver(String),
}

/// A whole configuration: every section optional, defaults are the paper's case.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The model variant of the inverse (and of the plant unless `[plant]` says otherwise).
    pub variant: Variant,
    /// Table 1 overrides.
    pub parameters: Parameters,
    /// The desired output.
    pub trajectory: Trajectory,
    /// Inversion options.
    pub solver: InversionOptions,
    /// The closed-loop controller.
    pub controller: ControllerConfig,
    /// How the simulated plant differs from the model.
    pub plant: PlantConfig,
    /// The closed-loop run.
    pub simulation: SimOptions,
}

impl Config {
    /// Parse TOML text.
    ///
    /// # Errors
    /// [`ConfigError::Parse`] for syntax errors, unknown keys or wrong types;
    /// [`ConfigError::Model`] / [`ConfigError::Trajectory`] / [`ConfigError::Solver`] for
    /// invalid values.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: None,
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read and parse a TOML file.
    ///
    /// # Errors
    /// [`ConfigError::Io`] if it cannot be read, else as [`Config::from_toml_str`].
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            ConfigError::Parse { message, .. } => ConfigError::Parse {
                path: Some(path.display().to_string()),
                message,
            },
            other => other,
        })
    }

    /// Validate every section.
    ///
    /// # Errors
    /// As [`Config::from_toml_str`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.parameters.validate()?;
        self.trajectory.validate()?;
        self.solver
            .validate()
            .map_err(|e| ConfigError::Solver(e.to_string()))?;
        self.controller
            .validate()
            .map_err(|e| ConfigError::Solver(e.to_string()))?;
        self.simulation
            .validate()
            .map_err(|e| ConfigError::Solver(e.to_string()))?;
        self.plant.plant(&self.robot()?)?;
        Ok(())
    }

    /// The closed-loop scenario of this configuration.
    ///
    /// # Errors
    /// [`ConfigError::Model`] for invalid model or plant parameters.
    pub fn scenario(&self) -> Result<Scenario, ConfigError> {
        let model = self.robot()?;
        Ok(Scenario {
            model,
            plant: self.plant.plant(&model)?,
            trajectory: self.trajectory,
            solver: self.solver,
            controller: self.controller.clone(),
            simulation: self.simulation,
        })
    }

    /// The robot of this configuration.
    ///
    /// # Errors
    /// [`ConfigError::Model`] for invalid parameters.
    pub fn robot(&self) -> Result<Robot, ConfigError> {
        Ok(Robot::new(self.parameters, self.variant)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_overrides() {
        let c = Config::from_toml_str("").unwrap();
        assert_eq!(c, Config::default());
        let c =
            Config::from_toml_str("variant = \"lagrangian\"\n[parameters]\nk3 = 9.5\nI_l = 0.7\n")
                .unwrap();
        assert_eq!(c.variant, Variant::Lagrangian);
        assert_eq!(c.parameters.k3, 9.5);
        assert_eq!(c.parameters.i_l, 0.7);
        assert_eq!(c.parameters.k1, 2600.0);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Config::from_toml_str("[parameters]\nk4 = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("k4"), "{e}");
        let e = Config::from_toml_str("[solver]\nfoo = 1\n").unwrap_err();
        assert!(e.to_string().contains("foo"), "{e}");
    }

    #[test]
    fn bad_values_are_named() {
        let e = Config::from_toml_str("[parameters]\nM = -1.0\n").unwrap_err();
        assert!(
            matches!(
                e,
                ConfigError::Model(ModelError::InvalidParameter { name: "M", .. })
            ),
            "{e}"
        );
        let e = Config::from_toml_str("[parameters]\nm = \"x\"\n").unwrap_err();
        assert!(matches!(e, ConfigError::Parse { .. }), "{e}");
        let e = Config::from_toml_str("[trajectory]\nt0 = 3.0\n").unwrap_err();
        assert!(e.to_string().contains("t0 = 3"), "{e}");
        let e = Config::from_toml_str("[solver]\nrtol = -1.0\n").unwrap_err();
        assert!(e.to_string().contains("rtol"), "{e}");
    }

    #[test]
    fn plant_and_controller_sections() {
        let c = Config::from_toml_str("[controller]\nkind = \"pd\"\nap = 100.0\n[plant]\nvariant = \"lagrangian\"\nparameters = { k3 = 8.4 }\n[simulation]\nt_start = 0.0\n").unwrap();
        let s = c.scenario().unwrap();
        assert_eq!(s.plant.params().k3, 8.4);
        assert_eq!(s.model.params().k3, 8.0);
        assert_eq!(s.plant.variant(), Variant::Lagrangian);
        assert_eq!(s.controller.ap, 100.0);
        assert_eq!(s.simulation.t_start, 0.0);
        let e = Config::from_toml_str("[plant]\nparameters = { k7 = 1.0 }\n").unwrap_err();
        assert!(e.to_string().contains("k7"), "{e}");
        let e = Config::from_toml_str("[controller]\nkind = \"lqr\"\n").unwrap_err();
        assert!(e.to_string().contains("lqr"), "{e}");
    }

    #[test]
    fn solver_integrator_by_name() {
        use crate::inversion::Integrator;
        let c = Config::from_toml_str("[solver]\nintegrator = \"dop853\"\n").unwrap();
        assert_eq!(c.solver.integrator, Integrator::Dop853);
        let c = Config::from_toml_str("[solver]\nmethod = \"paper\"\n").unwrap();
        assert_eq!(c.solver.integrator, Integrator::Auto);
        let e = Config::from_toml_str("[solver]\nintegrator = \"rk4\"\n").unwrap_err();
        assert!(e.to_string().contains("rk4"), "{e}");
    }

    #[test]
    fn simulation_integrator_by_name() {
        use crate::simulate::SimIntegrator;
        let c =
            Config::from_toml_str("[simulation]\nintegrator = \"rodas4\"\nrtol = 1e-6\n").unwrap();
        assert_eq!(c.simulation.integrator, SimIntegrator::Rodas4);
        assert_eq!(c.simulation.rtol, Some(1e-6));
        let c = Config::from_toml_str("[simulation]\nintegrator = \"rk45\"\n").unwrap();
        assert_eq!(c.simulation.integrator, SimIntegrator::Rk45);
        // Absent: the paper's Dormand-Prince.
        let c = Config::from_toml_str("[simulation]\nt_end = 2.5\n").unwrap();
        assert_eq!(c.simulation.integrator, SimIntegrator::Rk45);
        let e = Config::from_toml_str("[simulation]\nintegrator = \"euler\"\n").unwrap_err();
        assert!(matches!(e, ConfigError::Parse { .. }), "{e}");
        assert!(e.to_string().contains("euler"), "{e}");
        // The names round-trip through FromStr / Display and serde.
        for i in [SimIntegrator::Rk45, SimIntegrator::Rodas4] {
            assert_eq!(i.name().parse::<SimIntegrator>().unwrap(), i);
            assert_eq!(i.to_string(), i.name());
            let json = serde_json::to_string(&i).unwrap();
            assert_eq!(json, format!("\"{}\"", i.name()));
        }
        let e = "euler".parse::<SimIntegrator>().unwrap_err();
        assert!(e.to_string().contains("euler"), "{e}");
    }

    #[test]
    fn missing_file_is_named() {
        let e = Config::from_file(Path::new("/nonexistent/stinv.toml")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/stinv.toml"), "{e}");
    }
}
