//! The TOML configuration file shared by the command line and the Python package.
//!
//! ```toml
//! [system]                     # the plant (default: the paper's robot)
//! kind = "robot"               # or "cart-pole", "linear", "mechanical"
//! variant = "printed"          # robot: or "lagrangian"
//! parameters = { k3 = 8.0 }    # robot: Table 1 names; cart-pole: m_c, m_p, l, g, b_c, b_p
//! # linear: num = [-1, 1], den = [1, 6, 11, 6] (highest power first), or
//! #         A = [[..], ..], B = [..], C = [..], D = 0; dt = 0.01 for discrete time
//! #         (discretize = 0.01: the continuous model sampled through a zero-order hold)
//! # mechanical: q = ["x", "theta"], dq = ["dx", "dtheta"], mass = [["m_c + m_p", ..], ..],
//! #         forces = [..], input = [1, 0], output = "x", parameters = { m_c = 1.0, .. }
//!
//! [trajectory]                 # the desired output
//! kind = "paper"               # or "septic", "polynomial" (with smoothness = k)
//! t0 = 1.0
//! tf = 2.0
//! height = 2.0
//!
//! [solver]                     # stable inversion options (see InversionOptions)
//! method = "auto"                # or "exact", "spectral", "paper"
//! padding = 1.0                # unset: the window is sized from the zero dynamics
//! rtol = 1e-10
//!
//! [controller]                 # closed loop (see ControllerConfig)
//! kind = "stable-inversion"    # pd, causal-inversion; io-linearization for the robot
//! ap = 30300.0                 # robot: the PD gains of law (25)
//! ad = 1616.0
//! # gains = [..]               # state feedback K (x_d - x), one gain per state
//!
//! [plant]                      # model mismatch: the simulated plant
//! parameters = { k3 = 8.4 }
//!
//! [simulation]                 # the run (see SimulationSpec)
//! t_start = 0.5
//! t_end = 3.0
//! ```
//!
//! For the robot the top-level `variant = ..` and `[parameters]` of earlier versions are still
//! read (they may not be combined with the same keys in `[system]`). Unknown keys anywhere
//! are errors; so are fields a system or trajectory kind does not take.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::inversion::InversionOptions;
use crate::names::UnknownName;
use crate::plants::cartpole::CartPoleError;
use crate::plants::expression::{ExpressionError, ExpressionPlant, MechanicalSpec};
use crate::plants::linear::{DiscretePlant, Hold, LinearPlant, StateSpace};
use crate::plants::robot::{ModelError, Parameters, Robot, Variant};
use crate::plants::CartPole;
use crate::reference::{ReferenceError, Trajectory};
use crate::simulate::{SimIntegrator, SimOptions};

mod mimo;
mod system;

pub use mimo::{MimoLinearSection, TrajectorySection};
pub use system::{
    CartPoleSection, LinearSection, RobotSection, SystemKind, SystemSection, SystemSpec, VectorSpec,
};

/// The largest configuration file read (4 MiB); larger files are refused before reading.
pub const MAX_CONFIG_BYTES: u64 = 4 * 1024 * 1024;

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
    /// The file is larger than [`MAX_CONFIG_BYTES`].
    #[error("config file '{path}' is too large ({size} bytes; at most {max})")]
    TooLarge {
        /// The path.
        path: String,
        /// Its size (or the bytes read before giving up).
        size: u64,
        /// The limit.
        max: u64,
    },
    /// The TOML is malformed or has unknown keys / wrong types.
    #[error("invalid config{}: {message}", path.as_ref().map(|p| format!(" '{p}'")).unwrap_or_default())]
    Parse {
        /// The path, if from a file.
        path: Option<String>,
        /// The parser's message (with line and column), shortened.
        message: String,
    },
    /// A robot parameter is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A cart-pole parameter is invalid.
    #[error(transparent)]
    CartPole(#[from] CartPoleError),
    /// The trajectory is invalid.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// An unknown name.
    #[error(transparent)]
    UnknownName(#[from] UnknownName),
    /// A linear plant is invalid.
    #[error("[system] {0}")]
    Linear(#[from] crate::plants::linear::LinearError),
    /// A mechanical plant given as expressions is invalid.
    #[error("[system] {0}")]
    Expression(#[from] ExpressionError),
    /// A mechanical plant with several inputs and outputs is invalid.
    #[error("[system] {0}")]
    MimoMechanical(#[from] crate::plants::mimo_mechanical::MimoMechanicalError),
    /// An option of a section is invalid.
    #[error("[{section}] {message}")]
    Section {
        /// The section (`solver`, `controller`, `simulation`, `system`, `plant`).
        section: &'static str,
        /// What is wrong, naming the field.
        message: String,
    },
}

/// Shorten a parser message: at most a few lines and a few hundred characters (a deep array
/// would otherwise be echoed whole).
pub(crate) fn shorten(message: &str) -> String {
    const MAX: usize = 400;
    let mut out: String = message.lines().take(6).collect::<Vec<_>>().join("\n");
    if out.len() > MAX {
        let mut cut = MAX;
        while !out.is_char_boundary(cut) {
            cut -= 1;
        }
        out.truncate(cut);
        out.push_str(" ...");
    }
    out
}

/// `[plant]`: how the simulated plant differs from the model the controller was designed on.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// The robot plant's variant (default: the model's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// Parameter overrides on top of the model's, by name.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
}

pub use crate::simulate::ControllerKind;

/// Which of a configuration's two systems: the model the controller and the inverse are
/// designed on, or the simulated plant (the model with the `[plant]` overrides).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The model.
    Model,
    /// The simulated plant.
    Plant,
}

impl PlantConfig {
    /// Whether the plant is the model itself (no override).
    pub fn is_empty(&self) -> bool {
        self.variant.is_none() && self.parameters.is_empty()
    }
}

/// LQR weights of the default feedback of plants other than the robot: `Q = diag(q)` (one
/// weight per state; empty: the identity) and `r`.
///
/// For a plant with several inputs (issue 23) `q` may also be written as a full `n x n`
/// matrix ([`LqrSpec::q_matrix`]) and `r` as a list (the diagonal of `R`) or an `m x m`
/// matrix ([`LqrSpec::r_matrix`]); a number `r` is then `R = r I`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawLqr", into = "RawLqr")]
pub struct LqrSpec {
    /// The state weights (the diagonal of `Q`).
    pub q: Vec<f64>,
    /// The input weight (a number).
    pub r: f64,
    /// `Q` written as a matrix (rows), for a plant with several inputs.
    /// (Written as the key `lqr.q`, not a key of its own.)
    #[serde(skip)]
    pub q_matrix: Option<Vec<Vec<f64>>>,
    /// `R` written as a list (its diagonal) or a matrix, for a plant with several inputs.
    /// (Written as the key `lqr.r`, not a key of its own.)
    #[serde(skip)]
    pub r_matrix: Option<crate::simulate::Weight>,
}

impl Default for LqrSpec {
    fn default() -> Self {
        Self {
            q: Vec::new(),
            r: 1.0,
            q_matrix: None,
            r_matrix: None,
        }
    }
}

/// A list of numbers or a matrix, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a list of numbers or a matrix (a list of rows of numbers)"
)]
enum ListOrRows {
    List(Vec<f64>),
    Rows(Vec<Vec<f64>>),
}

/// A number, a list of numbers or a matrix, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number, a list of numbers (the diagonal) or a matrix (a list of rows)"
)]
enum NumberListOrRows {
    Number(f64),
    List(Vec<f64>),
    Rows(Vec<Vec<f64>>),
}

/// `[controller.lqr]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawLqr {
    #[serde(skip_serializing_if = "Option::is_none")]
    q: Option<ListOrRows>,
    r: NumberListOrRows,
}

impl Default for RawLqr {
    fn default() -> Self {
        LqrSpec::default().into()
    }
}

impl From<RawLqr> for LqrSpec {
    fn from(raw: RawLqr) -> Self {
        let (q, q_matrix) = match raw.q {
            None => (Vec::new(), None),
            Some(ListOrRows::List(q)) => (q, None),
            Some(ListOrRows::Rows(rows)) => (Vec::new(), Some(rows)),
        };
        let (r, r_matrix) = match raw.r {
            NumberListOrRows::Number(r) => (r, None),
            NumberListOrRows::List(d) => (1.0, Some(crate::simulate::Weight::Diagonal(d))),
            NumberListOrRows::Rows(m) => (1.0, Some(crate::simulate::Weight::Matrix(m))),
        };
        Self {
            q,
            r,
            q_matrix,
            r_matrix,
        }
    }
}

impl From<LqrSpec> for RawLqr {
    fn from(l: LqrSpec) -> Self {
        let q = match (l.q_matrix, l.q.is_empty()) {
            (Some(rows), _) => Some(ListOrRows::Rows(rows)),
            (None, true) => None,
            (None, false) => Some(ListOrRows::List(l.q)),
        };
        let r = match l.r_matrix {
            None => NumberListOrRows::Number(l.r),
            Some(crate::simulate::Weight::Diagonal(d)) => NumberListOrRows::List(d),
            Some(crate::simulate::Weight::Matrix(m)) => NumberListOrRows::Rows(m),
        };
        Self { q, r }
    }
}

/// `[controller]`: which controller and its feedback.
///
/// The feedback is `gains` (state feedback `K (x_d - x)`, one gain per state) when given;
/// otherwise for the robot the PD law of (25) with `ap`, `ad`, and for other plants the LQR
/// design `lqr` on the linearisation at the start equilibrium. For a plant with several
/// inputs `gains` is the matrix `K` of `m` rows (one per input) and `n` columns
/// ([`ControllerConfig::gain_matrix`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawController", into = "RawController")]
pub struct ControllerConfig {
    /// Which controller.
    pub kind: ControllerKind,
    /// `a_p` of (25) (robot).
    pub ap: f64,
    /// `a_d` of (25) (robot).
    pub ad: f64,
    /// Error-dynamics poles of io-linearization (as many as the reduced relative degree).
    pub poles: Vec<f64>,
    /// State feedback gains `K`, one per plant state.
    pub gains: Option<Vec<f64>>,
    /// The gains `K` written as a matrix (one row per input), for a plant with several inputs.
    /// (Written as the key `gains`, not a key of its own.)
    #[serde(skip)]
    pub gain_matrix: Option<Vec<Vec<f64>>>,
    /// LQR weights of the default feedback of plants other than the robot.
    pub lqr: LqrSpec,
}

/// `[controller]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawController {
    kind: ControllerKind,
    ap: f64,
    ad: f64,
    poles: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gains: Option<ListOrRows>,
    lqr: LqrSpec,
}

impl Default for RawController {
    fn default() -> Self {
        ControllerConfig::default().into()
    }
}

impl From<RawController> for ControllerConfig {
    fn from(raw: RawController) -> Self {
        let (gains, gain_matrix) = match raw.gains {
            None => (None, None),
            Some(ListOrRows::List(g)) => (Some(g), None),
            Some(ListOrRows::Rows(rows)) => (None, Some(rows)),
        };
        Self {
            kind: raw.kind,
            ap: raw.ap,
            ad: raw.ad,
            poles: raw.poles,
            gains,
            gain_matrix,
            lqr: raw.lqr,
        }
    }
}

impl From<ControllerConfig> for RawController {
    fn from(c: ControllerConfig) -> Self {
        let gains = match (c.gain_matrix, c.gains) {
            (Some(rows), _) => Some(ListOrRows::Rows(rows)),
            (None, Some(g)) => Some(ListOrRows::List(g)),
            (None, None) => None,
        };
        Self {
            kind: c.kind,
            ap: c.ap,
            ad: c.ad,
            poles: c.poles,
            gains,
            lqr: c.lqr,
        }
    }
}

impl Default for ControllerConfig {
    /// Stable inversion with the paper's `a_p = 30300`, `a_d = 1616`; io-linearization poles
    /// `-5, -5, -5` (faster error poles, somewhere between -10 and -20, destabilise the full
    /// plant through the neglected platform rotation); LQR with `Q = I`, `r = 1`.
    fn default() -> Self {
        let g = crate::plants::robot::PdGains::default();
        Self {
            kind: ControllerKind::StableInversion,
            ap: g.ap,
            ad: g.ad,
            poles: vec![-5.0; 3],
            gains: None,
            gain_matrix: None,
            lqr: LqrSpec::default(),
        }
    }
}

impl ControllerConfig {
    /// The robot's PD gains.
    pub fn pd_gains(&self) -> crate::plants::robot::PdGains {
        crate::plants::robot::PdGains {
            ap: self.ap,
            ad: self.ad,
        }
    }

    /// Check the gains.
    ///
    /// # Errors
    /// [`ConfigError::Section`] naming a non-finite gain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |message: String| ConfigError::Section {
            section: "controller",
            message,
        };
        for (name, value) in [("ap", self.ap), ("ad", self.ad), ("lqr.r", self.lqr.r)] {
            if !value.is_finite() {
                return Err(bad(format!("{name} = {value} must be finite")));
            }
        }
        if self.lqr.r <= 0.0 {
            return Err(bad(format!("lqr.r = {} must be > 0", self.lqr.r)));
        }
        for (i, v) in self.gains.iter().flatten().enumerate() {
            if !v.is_finite() {
                return Err(bad(format!("gains[{i}] = {v} must be finite")));
            }
        }
        for (i, v) in self.lqr.q.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(bad(format!("lqr.q[{i}] = {v} must be finite and >= 0")));
            }
        }
        let rows = self
            .gain_matrix
            .iter()
            .flatten()
            .map(|r| ("gains", r))
            .chain(self.lqr.q_matrix.iter().flatten().map(|r| ("lqr.q", r)));
        for (name, row) in rows {
            if let Some(v) = row.iter().find(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "{name} has the entry {v}: every entry must be finite"
                )));
            }
        }
        if let Some(w) = &self.lqr.r_matrix {
            let entries: Vec<f64> = match w {
                crate::simulate::Weight::Diagonal(d) => d.clone(),
                crate::simulate::Weight::Matrix(m) => m.iter().flatten().copied().collect(),
            };
            if let Some(v) = entries.iter().find(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "lqr.r has the entry {v}: every entry must be finite"
                )));
            }
        }
        for (i, p) in self.poles.iter().enumerate() {
            if !(p.is_finite() && *p < 0.0) {
                return Err(bad(format!("poles[{i}] = {p} must be finite and < 0")));
            }
        }
        Ok(())
    }
}

/// `[simulation]`: the closed-loop run. Unset times default to the paper's `[0.5, 3]` s for the
/// robot and to the stable inverse's window for other plants; the rest as [`SimOptions`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSpec {
    /// Start time (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_start: Option<f64>,
    /// End time (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_end: Option<f64>,
    /// Initial plant state, one value per state; unset: rest at `y_d(t_start)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
    /// Relative tolerance; unset: the integrator's default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Absolute tolerance; unset: the integrator's default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// Output grid spacing (s).
    pub dt: f64,
    /// State magnitude that counts as divergence.
    pub divergence_bound: f64,
    /// Step limit.
    pub max_steps: usize,
    /// The integrator.
    pub integrator: SimIntegrator,
}

impl Default for SimulationSpec {
    fn default() -> Self {
        let d = SimOptions::default();
        Self {
            t_start: None,
            t_end: None,
            x0: None,
            rtol: None,
            atol: None,
            dt: d.dt,
            divergence_bound: d.divergence_bound,
            max_steps: d.max_steps,
            integrator: d.integrator,
        }
    }
}

impl SimulationSpec {
    /// The options of a run, with `window` for the unset times.
    pub fn options(&self, window: [f64; 2]) -> SimOptions {
        SimOptions {
            t_start: self.t_start.unwrap_or(window[0]),
            t_end: self.t_end.unwrap_or(window[1]),
            x0: self.x0.clone(),
            rtol: self.rtol,
            atol: self.atol,
            dt: self.dt,
            divergence_bound: self.divergence_bound,
            max_steps: self.max_steps,
            integrator: self.integrator,
        }
    }

    /// Check the options that do not depend on the system.
    ///
    /// # Errors
    /// [`ConfigError::Section`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.options([0.0, 1.0])
            .validate()
            .map_err(|e| ConfigError::Section {
                section: "simulation",
                message: e.to_string(),
            })
    }
}

/// A whole configuration: every section optional, defaults are the paper's case.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The plant.
    pub system: SystemSpec,
    /// The robot's model variant (the form of earlier versions; same as `[system] variant`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// The robot's Table 1 overrides (the form of earlier versions; same as
    /// `[system] parameters`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameters: Option<BTreeMap<String, f64>>,
    /// The desired output, as written ([`Config::trajectory`] builds it); for a plant with
    /// several outputs, one `[[trajectory]]` table per output ([`Config::references`]).
    pub trajectory: TrajectorySection,
    /// Inversion options.
    pub solver: InversionOptions,
    /// The closed-loop controller.
    pub controller: ControllerConfig,
    /// How the simulated plant differs from the model.
    pub plant: PlantConfig,
    /// The closed-loop run.
    pub simulation: SimulationSpec,
}

impl Config {
    /// Parse TOML text.
    ///
    /// # Errors
    /// [`ConfigError::Parse`] for syntax errors, unknown keys or wrong types; the other
    /// variants for invalid values.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::parse(text, None)
    }

    /// Parse `text`; with `base` (the configuration file's folder) the `file` of a
    /// `kind = "sequence"` trajectory is read from there first.
    fn parse(text: &str, base: Option<&Path>) -> Result<Self, ConfigError> {
        let mut cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: None,
            message: shorten(&e.to_string()),
        })?;
        if let Some(base) = base {
            cfg.read_sample_files(base)?;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read the `file` of each `kind = "sequence"` trajectory (relative to `base`) into its
    /// `values` ([`crate::reference::parse_sequence_csv`], with the trajectory's `dt`).
    ///
    /// # Errors
    /// [`ConfigError::Io`] when the file cannot be read, [`ConfigError::Parse`] naming the file
    /// and its bad line, [`ConfigError::Section`] for `file` beside `values` or without `dt`.
    fn read_sample_files(&mut self, base: &Path) -> Result<(), ConfigError> {
        let specs: Vec<&mut crate::reference::TrajectorySpec> = match &mut self.trajectory {
            TrajectorySection::One(spec) => vec![spec],
            TrajectorySection::PerOutput(v) => v.iter_mut().collect(),
        };
        for spec in specs {
            let section = |message: String| ConfigError::Section {
                section: "trajectory",
                message,
            };
            let Some(file) = spec.file.take() else {
                continue;
            };
            if spec.kind.as_deref() != Some("sequence") {
                return Err(section(format!(
                    "file = \"{file}\" gives the samples of kind = \"sequence\", not of kind = {:?}",
                    spec.kind.as_deref().unwrap_or("paper")
                )));
            }
            if spec.values.is_some() {
                return Err(section(format!(
                    "file = \"{file}\" and values both give the samples: keep one"
                )));
            }
            let Some(dt) = spec.dt else {
                return Err(section(format!(
                    "file = \"{file}\" needs the samples' dt (the plant's)"
                )));
            };
            let path = base.join(&file);
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(&path).map_err(|e| ConfigError::Io {
                path: shown.clone(),
                message: e.to_string(),
            })?;
            let values = crate::reference::parse_sequence_csv(&text, dt).map_err(|e| {
                ConfigError::Parse {
                    path: None,
                    message: format!("{shown}: {e}"),
                }
            })?;
            spec.values = Some(values);
        }
        Ok(())
    }

    /// Read and parse a TOML file (at most [`MAX_CONFIG_BYTES`]).
    ///
    /// # Errors
    /// [`ConfigError::Io`] if it cannot be read, [`ConfigError::TooLarge`], else as
    /// [`Config::from_toml_str`].
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let shown = path.display().to_string();
        let io = |e: std::io::Error| ConfigError::Io {
            path: shown.clone(),
            message: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(io)?;
        if let Ok(meta) = file.metadata() {
            if meta.is_file() && meta.len() > MAX_CONFIG_BYTES {
                return Err(ConfigError::TooLarge {
                    path: shown,
                    size: meta.len(),
                    max: MAX_CONFIG_BYTES,
                });
            }
        }
        // Devices and pipes have no size: read at most one byte past the limit.
        let mut bytes = Vec::new();
        file.take(MAX_CONFIG_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > MAX_CONFIG_BYTES {
            return Err(ConfigError::TooLarge {
                path: shown,
                size: bytes.len() as u64,
                max: MAX_CONFIG_BYTES,
            });
        }
        let text = String::from_utf8(bytes).map_err(|e| ConfigError::Parse {
            path: Some(shown.clone()),
            message: format!("not UTF-8 text: {e}"),
        })?;
        let base = path.parent().unwrap_or_else(|| Path::new(""));
        Self::parse(&text, Some(base)).map_err(|e| match e {
            ConfigError::Parse { message, .. } => ConfigError::Parse {
                path: Some(shown),
                message,
            },
            other => other,
        })
    }

    /// The desired output (of a single-output plant).
    ///
    /// # Errors
    /// [`ConfigError::Reference`] naming the bad field; [`ConfigError::Section`] for a plant
    /// with several outputs or `[[trajectory]]` tables (see [`Config::references`]).
    pub fn trajectory(&self) -> Result<Trajectory, ConfigError> {
        match (&self.trajectory, self.system.mimo_outputs()) {
            (TrajectorySection::One(spec), None) => Ok(Trajectory::try_from(spec.clone())?),
            _ => {
                let mut refs = self.references()?;
                match (refs.pop(), refs.is_empty()) {
                    (Some(one), true) => Ok(one),
                    _ => Err(ConfigError::Section {
                        section: "trajectory",
                        message: format!(
                            "the plant has {} outputs: one desired output does not describe it (this use takes single-output plants)",
                            refs.len() + 1
                        ),
                    }),
                }
            }
        }
    }

    /// The robot's variant and parameter overrides, from `[system]` or the top-level keys.
    ///
    /// # Errors
    /// [`ConfigError::Section`] when both give the same key, or when the system is not the
    /// robot.
    pub fn robot_spec(&self) -> Result<(Variant, BTreeMap<String, f64>), ConfigError> {
        let SystemSpec::Robot(sys) = &self.system else {
            return Err(self.not_kind(SystemKind::Robot));
        };
        let both = |what: &str| ConfigError::Section {
            section: "system",
            message: format!("{what} is given both at the top level and in [system]"),
        };
        let variant = match (self.variant, sys.variant) {
            (Some(_), Some(_)) => return Err(both("variant")),
            (a, b) => a.or(b).unwrap_or_default(),
        };
        let parameters = match &self.parameters {
            Some(_) if !sys.parameters.is_empty() => return Err(both("parameters")),
            Some(p) => p.clone(),
            None => sys.parameters.clone(),
        };
        Ok((variant, parameters))
    }

    /// The error of asking this configuration for a system of another kind.
    fn not_kind(&self, wanted: SystemKind) -> ConfigError {
        ConfigError::Section {
            section: "system",
            message: format!(
                "the system is kind '{}', not '{wanted}'",
                self.system.kind()
            ),
        }
    }

    /// The robot of this configuration (with the plant's overrides for [`Role::Plant`]).
    ///
    /// # Errors
    /// [`ConfigError::Model`] for unknown names or invalid values.
    pub fn robot(&self, role: Role) -> Result<Robot, ConfigError> {
        let plant = role == Role::Plant;
        let (variant, overrides) = self.robot_spec()?;
        let mut p = Parameters::default();
        for (name, value) in &overrides {
            p.set(name, *value)?;
        }
        let variant = if plant {
            for (name, value) in &self.plant.parameters {
                p.set(name, *value)?;
            }
            self.plant.variant.unwrap_or(variant)
        } else {
            variant
        };
        Ok(Robot::new(p, variant)?)
    }

    /// The cart-pole of this configuration (with the plant's overrides for [`Role::Plant`]).
    ///
    /// # Errors
    /// [`ConfigError::CartPole`] for unknown names or invalid values.
    pub fn cart_pole(&self, role: Role) -> Result<CartPole, ConfigError> {
        let plant = role == Role::Plant;
        let SystemSpec::CartPole(sys) = &self.system else {
            return Err(self.not_kind(SystemKind::CartPole));
        };
        let mut c = CartPole::default();
        for (name, value) in &sys.parameters {
            c.set(name, *value)?;
        }
        if plant {
            for (name, value) in &self.plant.parameters {
                c.set(name, *value)?;
            }
        }
        Ok(c.validated()?)
    }

    /// The model of `[system] kind = "mechanical"` (with the `[plant]` parameter overrides for
    /// [`Role::Plant`]; each must name a parameter of the model).
    ///
    /// # Errors
    /// [`ConfigError::Section`] for an unknown override or another kind of system.
    pub fn mechanical_spec(&self, role: Role) -> Result<MechanicalSpec, ConfigError> {
        let plant = role == Role::Plant;
        let SystemSpec::Mechanical(spec) = &self.system else {
            return Err(self.not_kind(SystemKind::Mechanical));
        };
        let mut spec = spec.clone();
        if plant {
            for (name, value) in &self.plant.parameters {
                match spec.parameters.get_mut(name) {
                    Some(v) => *v = *value,
                    None => {
                        return Err(ConfigError::Section {
                            section: "plant",
                            message: format!(
                                "'{name}' is not a parameter of the model (its parameters: {})",
                                spec.parameters
                                    .keys()
                                    .cloned()
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        })
                    }
                }
            }
        }
        Ok(spec)
    }

    /// The plant of `[system] kind = "mechanical"` (see [`Config::mechanical_spec`]).
    ///
    /// # Errors
    /// As [`Config::mechanical_spec`] and [`MechanicalSpec::plant`].
    pub fn mechanical_plant(&self, role: Role) -> Result<ExpressionPlant, ConfigError> {
        Ok(self.mechanical_spec(role)?.plant()?)
    }

    /// The linear model of `[system] kind = "linear"` ([`LinearSection::model`]).
    ///
    /// # Errors
    /// As [`LinearSection::model`]; [`ConfigError::Section`] for another kind of system.
    pub fn linear_model(&self) -> Result<StateSpace, ConfigError> {
        self.system
            .linear()
            .ok_or_else(|| self.not_kind(SystemKind::Linear))?
            .model()
    }

    /// The discrete plant of a linear configuration with `dt` (`None` for any other).
    ///
    /// # Errors
    /// As [`Config::linear_model`] and [`DiscretePlant::new`].
    /// With `discretize` instead of `dt`, the continuous model sampled through a zero-order
    /// hold ([`LinearPlant::discretize`]).
    pub fn discrete_plant(&self) -> Result<Option<DiscretePlant>, ConfigError> {
        let Some(l) = self.system.linear() else {
            return Ok(None);
        };
        match (l.dt, l.discretize) {
            (Some(_), Some(_)) => Err(ConfigError::Section {
                section: "system",
                message: "give dt (a discrete model) or discretize (a continuous model sampled through a zero-order hold), not both".into(),
            }),
            (Some(dt), None) => Ok(Some(DiscretePlant::new(self.linear_model()?, dt)?)),
            (None, Some(dt)) => Ok(Some(
                LinearPlant::new(self.linear_model()?)?.discretize(dt, Hold::Zoh)?,
            )),
            (None, None) => Ok(None),
        }
    }

    /// The continuous linear plant of a linear configuration without `dt`.
    ///
    /// # Errors
    /// As [`Config::linear_model`] and [`LinearPlant::new`]; [`ConfigError::Section`] for a
    /// discrete one.
    pub fn linear_plant(&self) -> Result<LinearPlant, ConfigError> {
        if self.system.dt().is_some() {
            return Err(ConfigError::Section {
                section: "system",
                message: "this plant is discrete (dt or discretize is set): it is inverted by recursion, not as a continuous system".into(),
            });
        }
        Ok(LinearPlant::new(self.linear_model()?)?)
    }

    /// Whether the plant is discrete (`kind = "linear"` with `dt`).
    pub fn is_discrete(&self) -> bool {
        self.system.dt().is_some()
    }

    /// A mechanical plant other than the robot takes no model variant and no top-level
    /// `[parameters]` (the robot's legacy table), in `[system]` or in `[plant]`.
    pub(crate) fn check_no_robot_fields(&self) -> Result<(), ConfigError> {
        let kind = self.system.kind();
        let not_for = |field: &str| ConfigError::Section {
            section: "system",
            message: format!("{field} does not apply to kind '{kind}'"),
        };
        if self.variant.is_some() {
            return Err(not_for("the top-level variant"));
        }
        if self.parameters.is_some() {
            return Err(not_for("the top-level [parameters]"));
        }
        if self.plant.variant.is_some() {
            return Err(ConfigError::Section {
                section: "plant",
                message: format!("variant does not apply to kind '{kind}'"),
            });
        }
        Ok(())
    }

    /// Check the system of `role` (the model, or the simulated plant with the `[plant]`
    /// overrides): the one place that reads each kind's section. With `build`, a mechanical
    /// plant's expressions are compiled too (a plant without overrides is the model: compiled
    /// once); without, only its description and overrides are checked.
    ///
    /// # Errors
    /// As the builders of each kind ([`Config::robot`], [`Config::cart_pole`],
    /// [`Config::mechanical_spec`], [`Config::linear_plant`], [`Config::discrete_plant`]).
    pub fn check_system(&self, role: Role, build: bool) -> Result<(), ConfigError> {
        self.system.section().check(self, role, build)
    }

    /// Validate every section.
    ///
    /// # Errors
    /// As [`Config::from_toml_str`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check(true)
    }

    /// [`Config::validate`] without compiling a mechanical plant's expressions (whoever builds
    /// the plants next reports their errors): a plant is compiled once, not once to check it
    /// and again to use it.
    ///
    /// # Errors
    /// As [`Config::validate`], except the errors of compiling the expressions.
    pub fn validate_settings(&self) -> Result<(), ConfigError> {
        self.check(false)
    }

    fn check(&self, build: bool) -> Result<(), ConfigError> {
        self.check_system(Role::Model, build)?;
        self.check_system(Role::Plant, build)?;
        self.references()?;
        self.solver.validate().map_err(|e| ConfigError::Section {
            section: "solver",
            message: e.to_string(),
        })?;
        self.controller.validate()?;
        self.check_feedback_shape()?;
        self.simulation.validate()?;
        Ok(())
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
        let r = c.robot(Role::Model).unwrap();
        assert_eq!(r.variant(), Variant::Lagrangian);
        assert_eq!(r.params().k3, 9.5);
        assert_eq!(r.params().i_l, 0.7);
        assert_eq!(r.params().k1, 2600.0);
        // The same in [system].
        let s = Config::from_toml_str(
            "[system]\nkind = \"robot\"\nvariant = \"lagrangian\"\nparameters = { k3 = 9.5, I_l = 0.7 }\n",
        )
        .unwrap();
        assert_eq!(s.robot(Role::Model).unwrap(), r);
        let e = Config::from_toml_str("variant = \"printed\"\n[system]\nvariant = \"printed\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("both"), "{e}");
    }

    #[test]
    fn cart_pole_section() {
        let c = Config::from_toml_str("[system]\nkind = \"cart-pole\"\nparameters = { m_p = 0.2 }\n[plant]\nparameters = { l = 0.6 }\n").unwrap();
        assert_eq!(c.cart_pole(Role::Model).unwrap().m_p, 0.2);
        assert_eq!(c.cart_pole(Role::Plant).unwrap().l, 0.6);
        let e = Config::from_toml_str("[system]\nkind = \"cart-pole\"\nvariant = \"printed\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("variant"), "{e}");
        let e =
            Config::from_toml_str("[system]\nkind = \"cart-pole\"\nparameters = { k3 = 1.0 }\n")
                .unwrap_err();
        assert!(e.to_string().contains("k3"), "{e}");
        let e =
            Config::from_toml_str("[system]\nkind = \"cart-pole\"\nparameters = { l = -1.0 }\n")
                .unwrap_err();
        assert!(e.to_string().contains("l = -1"), "{e}");
        let e = Config::from_toml_str("[system]\nkind = \"boat\"\n").unwrap_err();
        assert!(
            e.to_string().contains("boat") && e.to_string().contains("cart-pole"),
            "{e}"
        );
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
        assert!(
            e.to_string().contains("rtol") && e.to_string().contains("[solver]"),
            "{e}"
        );
        let e = Config::from_toml_str("[controller]\nap = nan\n").unwrap_err();
        assert!(e.to_string().contains("[controller] ap"), "{e}");
        for w in ["[0.5, 2.5, 99]", "[0.5]", "[]"] {
            let e = Config::from_toml_str(&format!("[solver]\nwindow = {w}\n")).unwrap_err();
            assert!(e.to_string().contains("exactly 2 values"), "{w}: {e}");
        }
        let c = Config::from_toml_str("[solver]\nwindow = [0.5, 2.5]\n").unwrap();
        assert_eq!(c.solver.window, Some([0.5, 2.5]));
        let e = Config::from_toml_str("[solver]\nrtol = 1e-320\n").unwrap_err();
        assert!(
            e.to_string().contains("rtol = 1e-320") && e.to_string().len() < 200,
            "{e}"
        );
        let e = Config::from_toml_str("[simulation]\nt_start = nan\n").unwrap_err();
        assert!(
            e.to_string().contains("[simulation]") && e.to_string().contains("t_start"),
            "{e}"
        );
    }

    #[test]
    fn plant_and_controller_sections() {
        let c = Config::from_toml_str("[controller]\nkind = \"pd\"\nap = 100.0\n[plant]\nvariant = \"lagrangian\"\nparameters = { k3 = 8.4 }\n[simulation]\nt_start = 0.0\n").unwrap();
        assert_eq!(c.robot(Role::Plant).unwrap().params().k3, 8.4);
        assert_eq!(c.robot(Role::Model).unwrap().params().k3, 8.0);
        assert_eq!(c.robot(Role::Plant).unwrap().variant(), Variant::Lagrangian);
        assert_eq!(c.controller.ap, 100.0);
        assert_eq!(c.simulation.t_start, Some(0.0));
        let e = Config::from_toml_str("[plant]\nparameters = { k7 = 1.0 }\n").unwrap_err();
        assert!(e.to_string().contains("k7"), "{e}");
        let e = Config::from_toml_str("[controller]\nkind = \"lqr\"\n").unwrap_err();
        assert!(e.to_string().contains("lqr"), "{e}");
    }

    #[test]
    fn integrators_by_name() {
        use crate::inversion::Integrator;
        let c = Config::from_toml_str("[solver]\nintegrator = \"dop853\"\n").unwrap();
        assert_eq!(c.solver.integrator, Integrator::Dop853);
        let e = Config::from_toml_str("[solver]\nintegrator = \"rk4\"\n").unwrap_err();
        assert!(e.to_string().contains("rk4"), "{e}");
        let c =
            Config::from_toml_str("[simulation]\nintegrator = \"rodas4\"\nrtol = 1e-6\n").unwrap();
        assert_eq!(c.simulation.integrator, SimIntegrator::Rodas4);
        assert_eq!(c.simulation.rtol, Some(1e-6));
        let e = Config::from_toml_str("[simulation]\nintegrator = \"euler\"\n").unwrap_err();
        assert!(matches!(e, ConfigError::Parse { .. }), "{e}");
        assert!(e.to_string().contains("euler"), "{e}");
    }

    #[test]
    fn files_are_named_and_capped() {
        let e = Config::from_file(Path::new("/nonexistent/stinv.toml")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/stinv.toml"), "{e}");
        let e = Config::from_file(Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(e, ConfigError::TooLarge { .. }), "{e}");
    }

    #[test]
    fn long_parser_messages_are_shortened() {
        let deep = format!(
            "[solver]\nwindow = {}1{}\n",
            "[".repeat(5000),
            "]".repeat(5000)
        );
        let e = Config::from_toml_str(&deep).unwrap_err().to_string();
        assert!(e.len() < 600, "{} characters", e.len());
    }
}
