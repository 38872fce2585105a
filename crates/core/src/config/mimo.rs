//! Plants with several inputs and outputs in a configuration: `[system]` with the shape of
//! several inputs (a mechanical `input` matrix and `output` list, a linear `B` of several
//! columns), and one `[[trajectory]]` table per output.
//!
//! ```toml
//! [system]
//! kind = "linear"
//! A = [[-1, 0, 0], [0, -3, 0], [0, 0, -1]]
//! B = [[1, 0], [0, 2], [0, 1]]     # n x m, one column per input
//! C = [[1, 1, 0], [1, 0, 1]]       # m x n, one row per output
//! # D = [[0, 0], [0, 0]]           # m x m (default 0); dt = 0.01 for discrete time
//!
//! [[trajectory]]                   # y_0
//! kind = "septic"
//! t0 = 1.0
//! tf = 2.0
//! height = 1.0
//!
//! [[trajectory]]                   # y_1, held
//! kind = "septic"
//! t0 = 1.0
//! tf = 2.0
//! height = 0.0
//! ```
//!
//! Such a plant is inverted by `stinv invert`, described by `stinv eig` and simulated in
//! closed loop by `stinv simulate` (`[controller] gains` a matrix of `m` rows, or the LQR
//! design with `lqr.r` a list for the diagonal of `R` or an `m x m` matrix); sweeps,
//! learning and streaming take single-input plants only.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::de::{MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use super::system::{SystemSection, SystemSpec};
use super::{Config, ConfigError, Role, SystemKind};
use crate::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use crate::plants::mimo_mechanical::{MimoMechanicalPlant, MimoMechanicalSpec};
use crate::reference::{Trajectory, TrajectorySpec};
use crate::system::DynSystem;

/// `[system] kind = "linear"` with several inputs and outputs: `A` (`n x n`), `B` (`n x m`),
/// `C` (`m x n`), `D` (`m x m`, default 0), `m > 1`; discrete with `dt`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MimoLinearSection {
    /// `A`, as rows.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `B`, as rows: one column per input.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// `C`, as rows: one row per output.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// `D`, as rows (unset: zero).
    #[serde(rename = "D", default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
    /// The sample time of a discrete plant (unset: continuous time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
}

impl MimoLinearSection {
    /// The number of inputs (the columns of `B`).
    pub fn inputs(&self) -> usize {
        self.b.first().map_or(0, Vec::len)
    }

    /// The plant, continuous or (with `dt`) discrete.
    ///
    /// # Errors
    /// [`ConfigError::Linear`] for matrices of the wrong sizes, non-finite entries, a
    /// non-square plant or a singular decoupling matrix; [`ConfigError::Section`] for a single
    /// input (written as the SISO form).
    pub fn plant(&self) -> Result<MimoPlant, ConfigError> {
        let d = self.d.clone().unwrap_or_default();
        let ss = MimoStateSpace::from_rows(&self.a, &self.b, &self.c, &d)?;
        if ss.m() < 2 {
            return Err(ConfigError::Section {
                section: "system",
                message: format!(
                    "kind 'linear' with matrix B and D describes several inputs, got {}: write a single-input plant with B a column and D a number",
                    ss.m()
                ),
            });
        }
        Ok(match self.dt {
            Some(dt) => MimoPlant::discrete(ss, dt)?,
            None => MimoPlant::continuous(ss)?,
        })
    }
}

/// The error of a SISO-only use of a plant with `m` inputs.
fn single_input_only(kind: SystemKind, m: usize) -> ConfigError {
    ConfigError::Section {
        section: "system",
        message: format!(
            "kind '{kind}' with {m} inputs and outputs: only `stinv invert`, `stinv eig` and `stinv simulate` take it (and stinv.stable_inverse, stinv.simulate); sweeps, learning and streaming take single-input plants"
        ),
    }
}

/// A `[plant]` table is refused for a plant with several inputs: there is no closed loop to
/// simulate it in.
fn no_plant_overrides(cfg: &Config) -> Result<(), ConfigError> {
    if cfg.plant.is_empty() {
        Ok(())
    } else {
        Err(ConfigError::Section {
            section: "plant",
            message: format!(
                "kind '{}' with several inputs takes no [plant] overrides (its closed loop simulates the model itself)",
                cfg.system.kind()
            ),
        })
    }
}

impl SystemSection for MimoLinearSection {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        None
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        None
    }
    fn system(&self, _cfg: &Config, _role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Err(single_input_only(SystemKind::Linear, self.inputs()))
    }
    fn check(&self, cfg: &Config, role: Role, _build: bool) -> Result<(), ConfigError> {
        cfg.check_no_robot_fields()?;
        no_plant_overrides(cfg)?;
        match role {
            Role::Model => self.plant().map(drop),
            Role::Plant => Ok(()),
        }
    }
}

impl SystemSection for MimoMechanicalSpec {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        Some(&self.parameters)
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        Some(&mut self.parameters)
    }
    fn system(&self, _cfg: &Config, _role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Err(single_input_only(SystemKind::Mechanical, self.output.len()))
    }
    fn check(&self, cfg: &Config, role: Role, build: bool) -> Result<(), ConfigError> {
        cfg.check_no_robot_fields()?;
        no_plant_overrides(cfg)?;
        match (build, role) {
            (true, Role::Model) => self.plant().map(drop).map_err(ConfigError::from),
            _ => Ok(()),
        }
    }
}

/// Whether a JSON value is an array of arrays, one of which has more than one entry.
fn is_matrix(value: Option<&serde_json::Value>, rows_at_least: usize) -> bool {
    match value {
        Some(serde_json::Value::Array(rows)) => {
            rows.len() >= rows_at_least
                && rows.iter().all(serde_json::Value::is_array)
                && rows
                    .iter()
                    .any(|r| r.as_array().is_some_and(|r| r.len() > 1))
        }
        _ => false,
    }
}

impl SystemSpec {
    /// The section with several inputs and outputs when `table` (a `[system]` table without
    /// its `kind`) has their shape: for `kind = "mechanical"` an `output` list or an `input`
    /// with rows; for `kind = "linear"` a `B` or `C` of several rows and columns, or a matrix
    /// `D`. `None` for every other table (read as the kind's own section).
    pub(crate) fn read_mimo(
        kind: SystemKind,
        table: &serde_json::Map<String, serde_json::Value>,
    ) -> Option<Result<SystemSpec, String>> {
        let rest = || serde_json::Value::Object(table.clone());
        let fail = |e: serde_json::Error| format!("kind '{kind}' with several inputs: {e}");
        match kind {
            SystemKind::Mechanical => {
                let output_list = table.get("output").is_some_and(serde_json::Value::is_array);
                let input_rows = match table.get("input") {
                    Some(serde_json::Value::Array(rows)) => rows.iter().any(|r| r.is_array()),
                    _ => false,
                };
                (output_list || input_rows).then(|| {
                    serde_json::from_value(rest())
                        .map(SystemSpec::MimoMechanical)
                        .map_err(fail)
                })
            }
            SystemKind::Linear => {
                let shaped = is_matrix(table.get("B"), 2)
                    || is_matrix(table.get("C"), 2)
                    || table.get("D").is_some_and(serde_json::Value::is_array);
                shaped.then(|| {
                    serde_json::from_value(rest())
                        .map(SystemSpec::MimoLinear)
                        .map_err(fail)
                })
            }
            _ => None,
        }
    }

    /// The number of outputs of a plant with several inputs and outputs (`None` for a
    /// single-input plant), read off the section without building the plant.
    pub fn mimo_outputs(&self) -> Option<usize> {
        match self {
            SystemSpec::MimoLinear(l) => Some(l.inputs()),
            SystemSpec::MimoMechanical(m) => Some(m.output.len()),
            _ => None,
        }
    }
}

/// `[trajectory]`: one table (the desired output of a single-output plant) or `[[trajectory]]`,
/// one table per output in the order of the outputs.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum TrajectorySection {
    /// `[trajectory]`.
    One(TrajectorySpec),
    /// `[[trajectory]]`, one per output.
    PerOutput(Vec<TrajectorySpec>),
}

impl Default for TrajectorySection {
    /// The paper's trajectory.
    fn default() -> Self {
        TrajectorySection::One(TrajectorySpec::default())
    }
}

impl TrajectorySection {
    /// The number of tables (1 for `[trajectory]`).
    pub fn count(&self) -> usize {
        match self {
            TrajectorySection::One(_) => 1,
            TrajectorySection::PerOutput(v) => v.len(),
        }
    }
}

impl<'de> Deserialize<'de> for TrajectorySection {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct OneOrMany;
        impl<'de> Visitor<'de> for OneOrMany {
            type Value = TrajectorySection;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [trajectory] table or [[trajectory]] tables (one per output)")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                TrajectorySpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(TrajectorySection::One)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<TrajectorySpec>::deserialize(serde::de::value::SeqAccessDeserializer::new(
                    seq,
                ))
                .map(TrajectorySection::PerOutput)
            }
        }
        deserializer.deserialize_any(OneOrMany)
    }
}

impl Config {
    /// The desired outputs, one per output of the plant in the order of its outputs: the
    /// `[[trajectory]]` tables (or the one `[trajectory]` of a single-output plant).
    ///
    /// # Errors
    /// [`ConfigError::Section`] for a number of tables other than the plant's outputs (naming
    /// both), or naming the table of an invalid trajectory.
    pub fn references(&self) -> Result<Vec<Trajectory>, ConfigError> {
        let outputs = self.system.mimo_outputs().unwrap_or(1);
        let given = self.trajectory.count();
        let bad = |message: String| ConfigError::Section {
            section: "trajectory",
            message,
        };
        if given != outputs {
            let written = match &self.trajectory {
                TrajectorySection::One(_) => "one [trajectory] table".to_string(),
                TrajectorySection::PerOutput(v) => format!(
                    "{} [[trajectory]] table{}",
                    v.len(),
                    if v.len() == 1 { "" } else { "s" }
                ),
            };
            return Err(bad(format!(
                "{written} for a plant with {outputs} output{}: give one [[trajectory]] table per output, in the order of output",
                if outputs == 1 { "" } else { "s" }
            )));
        }
        match &self.trajectory {
            TrajectorySection::One(spec) => Ok(vec![Trajectory::try_from(spec.clone())?]),
            TrajectorySection::PerOutput(specs) => specs
                .iter()
                .enumerate()
                .map(|(i, spec)| {
                    Trajectory::try_from(spec.clone())
                        .map_err(|e| bad(format!("[[trajectory]] {i} (output {i}): {e}")))
                })
                .collect(),
        }
    }

    /// A single-input plant's `[controller]` written with the matrices of several inputs
    /// (`gains` of rows, `lqr.q` of rows, `lqr.r` a list or matrix) is refused naming the key.
    ///
    /// # Errors
    /// [`ConfigError::Section`] naming the key.
    pub(crate) fn check_feedback_shape(&self) -> Result<(), ConfigError> {
        if self.system.mimo_outputs().is_some() {
            return Ok(());
        }
        let c = &self.controller;
        let key = if c.gain_matrix.is_some() {
            Some("gains is a matrix (one row per input); give one gain per state")
        } else if c.lqr.q_matrix.is_some() {
            Some("lqr.q is a matrix; give one weight per state (the diagonal of Q)")
        } else if c.lqr.r_matrix.is_some() {
            Some("lqr.r is a list or a matrix (R of several inputs); give a number")
        } else {
            None
        };
        match key {
            Some(what) => Err(ConfigError::Section {
                section: "controller",
                message: format!(
                    "{what}: the plant (kind '{}') has one input",
                    self.system.kind()
                ),
            }),
            None => Ok(()),
        }
    }

    /// The mechanical plant with several inputs and outputs of this configuration.
    ///
    /// # Errors
    /// [`ConfigError::Section`] for another kind of plant; [`ConfigError::MimoMechanical`]
    /// as [`MimoMechanicalSpec::plant`].
    pub fn mimo_mechanical_plant(&self) -> Result<MimoMechanicalPlant, ConfigError> {
        match &self.system {
            SystemSpec::MimoMechanical(spec) => Ok(spec.plant()?),
            other => Err(ConfigError::Section {
                section: "system",
                message: format!(
                    "the system is kind '{}' with one input, not a mechanical plant with several",
                    other.kind()
                ),
            }),
        }
    }

    /// The linear plant with several inputs and outputs of this configuration.
    ///
    /// # Errors
    /// [`ConfigError::Section`] for another kind of plant; as [`MimoLinearSection::plant`].
    pub fn mimo_linear_plant(&self) -> Result<MimoPlant, ConfigError> {
        match &self.system {
            SystemSpec::MimoLinear(section) => section.plant(),
            other => Err(ConfigError::Section {
                section: "system",
                message: format!(
                    "the system is kind '{}' with one input, not a linear plant with several",
                    other.kind()
                ),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PVTOL: &str = r#"
[system]
kind = "mechanical"
q = ["x", "z", "th"]
mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
forces = [0, 1, 0]
input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
output = ["x", "z"]
parameters = { eps = 0.1 }
"#;

    const MOVE_AND_HOLD: &str =
        "[[trajectory]]\nkind = \"septic\"\nt0 = 1.0\ntf = 3.0\nheight = 1.0\n\
        [[trajectory]]\nkind = \"septic\"\nt0 = 1.0\ntf = 3.0\nheight = 0.0\n";

    const TWO_BY_TWO: &str =
        "[system]\nkind = \"linear\"\nA = [[-1, 0, 0], [0, -3, 0], [0, 0, -1]]\n\
        B = [[1, 0], [0, 2], [0, 1]]\nC = [[1, 1, 0], [1, 0, 1]]\n";

    #[test]
    fn the_pvtol_is_read_as_a_mechanical_plant_with_two_inputs() {
        let cfg = Config::from_toml_str(&format!("{PVTOL}{MOVE_AND_HOLD}")).unwrap();
        assert_eq!(cfg.system.kind(), SystemKind::Mechanical);
        assert_eq!(cfg.system.mimo_outputs(), Some(2));
        let plant = cfg.mimo_mechanical_plant().unwrap();
        assert_eq!(plant.dof(), 3);
        assert_eq!(cfg.system.parameters().unwrap()["eps"], 0.1);
        let refs = cfg.references().unwrap();
        assert_eq!(refs.len(), 2);
        use crate::reference::Reference;
        // The tables in order: y_0 moves by 1, y_1 is held.
        assert_eq!(refs[0].rest(), (0.0, 1.0));
        assert_eq!(refs[1].rest(), (0.0, 0.0));
        // The SISO paths refuse it by name.
        let e = crate::scenario::system_from_config(&cfg, Role::Model).unwrap_err();
        assert!(e.to_string().contains("2 inputs and outputs"), "{e}");
        assert!(cfg.trajectory().is_err());
        // A flat input and one output stay the SISO mechanical plant.
        let siso = Config::from_toml_str("[system]\nkind = \"mechanical\"\nq = [\"x\"]\nmass = [[1]]\nforces = [0]\ninput = [1]\noutput = \"x\"\n").unwrap();
        assert!(matches!(siso.system, SystemSpec::Mechanical(_)));
        assert_eq!(siso.system.mimo_outputs(), None);
        assert_eq!(siso.references().unwrap().len(), 1);
    }

    #[test]
    fn the_2x2_linear_plant_is_read_with_its_matrices() {
        let cfg = Config::from_toml_str(&format!("{TWO_BY_TWO}{MOVE_AND_HOLD}")).unwrap();
        assert_eq!(cfg.system.kind(), SystemKind::Linear);
        let plant = cfg.mimo_linear_plant().unwrap();
        assert_eq!((plant.n(), plant.m(), plant.dt()), (3, 2, None));
        assert_eq!(plant.state_space().b()[(1, 1)], 2.0);
        // G(0) = [[1, 2/3], [1, 1]] by hand.
        let g = plant.dc_gain().unwrap();
        assert!((g[(0, 1)] - 2.0 / 3.0).abs() < 1e-15 && (g[(1, 0)] - 1.0).abs() < 1e-15);
        let d = Config::from_toml_str(&format!(
            "{TWO_BY_TWO}D = [[0, 0], [0, 0]]\ndt = 0.1\n{MOVE_AND_HOLD}"
        ))
        .unwrap();
        assert_eq!(d.mimo_linear_plant().unwrap().dt(), Some(0.1));
        // A single-input plant's column forms stay the SISO section.
        let siso = Config::from_toml_str(
            "[system]\nkind = \"linear\"\nA = [[0, 1], [-2, -3]]\nB = [[0], [1]]\nC = [[1, -1]]\n",
        )
        .unwrap();
        assert!(matches!(siso.system, SystemSpec::Linear(_)));
        // Serialised and read back: the same plant.
        let back: Config = serde_json::from_value(serde_json::to_value(&cfg).unwrap()).unwrap();
        assert_eq!(back, cfg);
    }

    #[test]
    fn every_refusal_names_the_bad_key_or_value() {
        let err = |text: String| Config::from_toml_str(&text).unwrap_err().to_string();
        // Counts of references.
        let e = err(format!("{PVTOL}[trajectory]\nkind = \"septic\"\n"));
        assert!(
            e.contains("one [trajectory] table") && e.contains("2 outputs"),
            "{e}"
        );
        let three = format!("{MOVE_AND_HOLD}[[trajectory]]\nkind = \"septic\"\n");
        let e = err(format!("{PVTOL}{three}"));
        assert!(
            e.contains("3 [[trajectory]] tables") && e.contains("2 outputs"),
            "{e}"
        );
        let e = err(format!(
            "[system]\nkind = \"linear\"\nnum = [1]\nden = [1, 1]\n{MOVE_AND_HOLD}"
        ));
        assert!(
            e.contains("2 [[trajectory]] tables") && e.contains("1 output"),
            "{e}"
        );
        // A bad reference names its table.
        let e = err(format!(
            "{PVTOL}{}",
            MOVE_AND_HOLD.replacen("t0 = 1.0", "t0 = 5.0", 2)
        ));
        assert!(
            e.contains("[[trajectory]] 0") && e.contains("t0 = 5"),
            "{e}"
        );
        let e = err(format!(
            "{PVTOL}[[trajectory]]\nheigth = 1.0\n[[trajectory]]\n"
        ));
        assert!(e.contains("heigth"), "{e}");
        // The input matrix of the wrong width, an unknown key, a singular decoupling matrix.
        let e = err(format!(
            "{}{MOVE_AND_HOLD}",
            PVTOL.replace("[0, 1]]", "[0]]")
        ));
        assert!(
            e.contains("rows of 2 entries") && e.contains("[2, 2, 1]"),
            "{e}"
        );
        let e = err(format!("{PVTOL}variant = \"printed\"\n{MOVE_AND_HOLD}"));
        assert!(
            e.contains("several inputs") && e.contains("`variant`"),
            "{e}"
        );
        let e = err(format!(
            "{}{MOVE_AND_HOLD}",
            PVTOL.replace("[0, 1]]", "[0, 0]]").replace("eps*", "0*")
        ));
        assert!(e.contains("condition number"), "{e}");
        let e = err(format!(
            "{PVTOL}{MOVE_AND_HOLD}[plant]\nparameters = {{ eps = 0.2 }}\n"
        ));
        assert!(e.contains("[plant]") && e.contains("several inputs"), "{e}");
        // Linear: sizes, a missing matrix, a key of the SISO form, a bad dt.
        let e = err(format!(
            "{}{MOVE_AND_HOLD}",
            TWO_BY_TWO.replace("C = [[1, 1, 0], [1, 0, 1]]", "C = [[1, 1], [1, 0]]")
        ));
        assert!(e.contains("C"), "{e}");
        let e = err(format!(
            "[system]\nkind = \"linear\"\nB = [[1, 0], [0, 2], [0, 1]]\nC = [[1, 1, 0], [1, 0, 1]]\n{MOVE_AND_HOLD}"
        ));
        assert!(e.contains("missing field `A`"), "{e}");
        let e = err(format!("{TWO_BY_TWO}delay = 0.1\n{MOVE_AND_HOLD}"));
        assert!(e.contains("`delay`"), "{e}");
        let e = err(format!("{TWO_BY_TWO}dt = -1.0\n{MOVE_AND_HOLD}"));
        assert!(e.contains("-1"), "{e}");
        let e = err(
            "[system]\nkind = \"linear\"\nA = [[-1]]\nB = [[1]]\nC = [[1]]\nD = [[0]]\n"
                .to_string(),
        );
        assert!(e.contains("got 1"), "{e}");
    }
}
