//! `[system]`: which plant. An enum tagged by `kind`, each kind a struct of only its own keys,
//! so that serde refuses a key of another kind (`num` for the robot, `variant` for a linear
//! plant) with the list of the keys the kind takes; `kind` may be left out for the robot.

use std::collections::BTreeMap;

use std::sync::Arc;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

use super::mimo::MimoLinearSection;
use super::{Config, ConfigError, Role};
use crate::plants::expression::MechanicalSpec;
use crate::plants::linear::{delay, StateSpace};
use crate::plants::mimo_mechanical::MimoMechanicalSpec;
use crate::plants::robot::Variant;
use crate::system::DynSystem;

/// A column `B` or a row `C`, flat (`[b1, b2]`) or nested (`[[b1], [b2]]`, `[[c1, c2]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum VectorSpec {
    /// `[v1, v2, ..]`.
    Flat(Vec<f64>),
    /// `[[v1], [v2], ..]` or `[[v1, v2, ..]]`.
    Nested(Vec<Vec<f64>>),
}

impl VectorSpec {
    /// The values, from either form.
    ///
    /// # Errors
    /// [`ConfigError::Section`] for a nested matrix that is neither one column nor one row.
    pub fn values(&self, name: &str) -> Result<Vec<f64>, ConfigError> {
        match self {
            VectorSpec::Flat(v) => Ok(v.clone()),
            VectorSpec::Nested(rows) if rows.len() == 1 => Ok(rows[0].clone()),
            VectorSpec::Nested(rows) if rows.iter().all(|r| r.len() == 1) => {
                Ok(rows.iter().map(|r| r[0]).collect())
            }
            VectorSpec::Nested(rows) => Err(section(format!(
                "{name} must be one column or one row (a SISO plant), got {} rows of lengths {:?}",
                rows.len(),
                rows.iter().map(Vec::len).take(8).collect::<Vec<_>>()
            ))),
        }
    }
}

/// `[system] kind = "robot"`: the paper's robot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// The model variant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// Table 1 overrides by name.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
}

/// `[system] kind = "cart-pole"`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CartPoleSection {
    /// Overrides of `m_c, m_p, l, g, b_c, b_p` by name.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
}

/// `[system] kind = "linear"`: a transfer function `num`/`den` (with an optional delay) or the
/// matrices `A`/`B`/`C`/`D`; discrete with `dt`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinearSection {
    /// The transfer function's numerator, highest power first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub num: Option<Vec<f64>>,
    /// The denominator, highest power first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub den: Option<Vec<f64>>,
    /// `A`, as rows.
    #[serde(rename = "A", skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// `B`, the input column.
    #[serde(rename = "B", skip_serializing_if = "Option::is_none")]
    pub b: Option<VectorSpec>,
    /// `C`, the output row.
    #[serde(rename = "C", skip_serializing_if = "Option::is_none")]
    pub c: Option<VectorSpec>,
    /// `D` (default 0).
    #[serde(rename = "D", skip_serializing_if = "Option::is_none")]
    pub d: Option<f64>,
    /// The sample time of a discrete plant (unset: continuous time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// A continuous model sampled through a zero-order hold at this period (s): the plant is
    /// then the discrete one, [`LinearPlant::discretize`](crate::plants::linear::LinearPlant::discretize)
    /// (so that `stinv stream` streams a continuous plant); exclusive with `dt`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discretize: Option<f64>,
    /// With `num`/`den`: a delay `T` (s) in series: a Padé approximation of order `pade_order`
    /// in continuous time, `T / dt` samples exactly in discrete time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
    /// Continuous, with `delay`: the Padé order (default
    /// [`DEFAULT_PADE_ORDER`](crate::plants::linear::delay::DEFAULT_PADE_ORDER)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pade_order: Option<usize>,
}

fn section(message: String) -> ConfigError {
    ConfigError::Section {
        section: "system",
        message,
    }
}

impl LinearSection {
    /// The model: `num`/`den` (with the delay) or `A`/`B`/`C`/`D`.
    ///
    /// # Errors
    /// [`ConfigError::Section`] for a missing or doubled form, [`ConfigError::Linear`] for
    /// invalid matrices, coefficients or delay.
    pub fn model(&self) -> Result<StateSpace, ConfigError> {
        let tf = self.num.is_some() || self.den.is_some();
        let ss = self.a.is_some() || self.b.is_some() || self.c.is_some() || self.d.is_some();
        match (tf, ss) {
            (true, true) => Err(section(
                "kind 'linear' takes either num/den or A/B/C/D, not both".into(),
            )),
            (false, false) => Err(section(
                "kind 'linear' needs num and den, or A, B and C (and optionally D)".into(),
            )),
            (true, false) => {
                let (Some(num), Some(den)) = (&self.num, &self.den) else {
                    let missing = if self.num.is_none() { "num" } else { "den" };
                    return Err(section(format!("kind 'linear' needs {missing} too")));
                };
                let (num, den) = delay::delayed(num, den, self.delay, self.pade_order, self.dt)?;
                Ok(StateSpace::from_tf(&num, &den)?)
            }
            (false, true) => {
                if self.delay.is_some() || self.pade_order.is_some() {
                    return Err(section(
                        "delay applies to num/den: put the Padé factor in the matrices, or give the transfer function".into(),
                    ));
                }
                let (Some(a), Some(b), Some(c)) = (&self.a, &self.b, &self.c) else {
                    let missing = [
                        ("A", &self.a.is_none()),
                        ("B", &self.b.is_none()),
                        ("C", &self.c.is_none()),
                    ]
                    .iter()
                    .filter(|(_, m)| **m)
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ");
                    return Err(section(format!(
                        "kind 'linear' with matrices needs {missing} too"
                    )));
                };
                Ok(StateSpace::from_rows(
                    a,
                    &b.values("B")?,
                    &c.values("C")?,
                    self.d.unwrap_or(0.0),
                )?)
            }
        }
    }
}

/// What a configuration does with one kind's `[system]` section: the one trait a new kind
/// implements (with its section struct), next to its line in the registry of kinds.
pub trait SystemSection {
    /// The parameters by name (`None` for a kind that has none).
    fn parameters(&self) -> Option<&BTreeMap<String, f64>>;
    /// The parameters by name, to change.
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>>;
    /// The system of `role` (the model, or the simulated plant with `cfg`'s `[plant]`
    /// overrides), built once.
    ///
    /// # Errors
    /// [`ConfigError`] for invalid parameters or a description without a normal form.
    fn system(&self, cfg: &Config, role: Role) -> Result<Arc<dyn DynSystem>, ConfigError>;
    /// Check the system of `role` (with `build`, as far as building it; without, without
    /// compiling expressions: whoever builds it next reports those errors).
    ///
    /// # Errors
    /// As [`system`](Self::system).
    fn check(&self, cfg: &Config, role: Role, build: bool) -> Result<(), ConfigError>;
}

/// The registry of system kinds: one line per kind, `Variant = "name" => Section`, from which
/// [`SystemKind`], [`SystemSpec`], its `kind`, `section` and reading by `kind` follow.
///
/// After the `;`, the sections of the same kinds for plants with several inputs and outputs:
/// `#[kind(Kind)] Variant = "name" => Section`, read in place of the kind's own section when
/// the table has the shape of several inputs (`SystemSpec::read_mimo`); their kind is `Kind`.
macro_rules! system_kinds {
    ($( $(#[$doc:meta])* $variant:ident = $name:literal => $section:ty, )+ ;
     $( #[kind($mkind:ident)] $(#[$mdoc:meta])* $mvariant:ident = $mname:literal => $msection:ty, )+) => {
        crate::named_enum! {
            /// The kinds of system a configuration can select.
            pub enum SystemKind: "system kind" {
                $( $(#[$doc])* $variant = $name ),+
            }
        }

        /// `[system]`: which plant, and its own keys. An enum tagged by `kind`, each kind a
        /// struct of only its own keys, so that serde refuses a key of another kind (`num` for
        /// the robot, `variant` for a linear plant) with the list of the keys the kind takes.
        ///
        /// Serialised with `kind` as the tag; read with `kind` defaulting to `"robot"`.
        #[derive(Debug, Clone, PartialEq, Serialize)]
        #[serde(tag = "kind")]
        pub enum SystemSpec {
            $( $(#[$doc])* #[serde(rename = $name)] $variant($section), )+
            $( $(#[$mdoc])* #[serde(rename = $mname)] $mvariant($msection), )+
        }

        impl SystemSpec {
            /// The kind.
            pub fn kind(&self) -> SystemKind {
                match self {
                    $( SystemSpec::$variant(_) => SystemKind::$variant, )+
                    $( SystemSpec::$mvariant(_) => SystemKind::$mkind, )+
                }
            }

            /// The section, as what a configuration does with it.
            pub fn section(&self) -> &dyn SystemSection {
                match self {
                    $( SystemSpec::$variant(s) => s, )+
                    $( SystemSpec::$mvariant(s) => s, )+
                }
            }

            /// The section, to change.
            pub fn section_mut(&mut self) -> &mut dyn SystemSection {
                match self {
                    $( SystemSpec::$variant(s) => s, )+
                    $( SystemSpec::$mvariant(s) => s, )+
                }
            }

            /// The section of `kind` read from a table without its `kind`.
            fn read<E: serde::de::Error>(kind: SystemKind, rest: serde_json::Value) -> Result<Self, E> {
                let fail = |e: serde_json::Error| E::custom(format!("kind '{kind}': {e}"));
                Ok(match kind {
                    $( SystemKind::$variant => SystemSpec::$variant(serde_json::from_value(rest).map_err(fail)?) ),+
                })
            }
        }
    };
}

system_kinds! {
    /// The paper's flexible-joint robot on a wobbly platform.
    Robot = "robot" => RobotSection,
    /// The cart-pole (output: the cart position).
    CartPole = "cart-pole" => CartPoleSection,
    /// A linear plant, from `num`/`den` or `A`/`B`/`C`/`D`; discrete with `dt`.
    Linear = "linear" => LinearSection,
    /// A mechanical plant given as expressions ([`MechanicalSpec`]).
    Mechanical = "mechanical" => MechanicalSpec,
    ;
    #[kind(Linear)]
    /// A square linear plant with several inputs and outputs (`B` of several columns).
    MimoLinear = "linear" => MimoLinearSection,
    #[kind(Mechanical)]
    /// A mechanical plant with several inputs and outputs (`input` a matrix, `output` a list).
    MimoMechanical = "mechanical" => MimoMechanicalSpec,
}

impl Default for SystemKind {
    /// The paper's robot.
    fn default() -> Self {
        SystemKind::Robot
    }
}

impl Default for SystemSpec {
    /// The paper's robot with Table 1's values.
    fn default() -> Self {
        SystemSpec::Robot(RobotSection::default())
    }
}

impl SystemSpec {
    /// The parameters by name (`None` for a linear plant, which has none).
    pub fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        self.section().parameters()
    }

    /// The parameters by name, to change (`None` for a linear plant).
    pub fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        self.section_mut().parameters_mut()
    }

    /// The linear section, if the plant is linear.
    pub fn linear(&self) -> Option<&LinearSection> {
        match self {
            SystemSpec::Linear(l) => Some(l),
            _ => None,
        }
    }

    /// The sample time of a discrete linear plant, `dt` or `discretize` (`None` for every
    /// continuous plant).
    pub fn dt(&self) -> Option<f64> {
        self.linear().and_then(|l| l.dt.or(l.discretize))
    }
}

impl<'de> Deserialize<'de> for SystemSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(deserializer)?;
        let serde_json::Value::Object(mut table) = value else {
            return Err(D::Error::custom(format!(
                "[system] must be a table, got {}",
                shown(&value)
            )));
        };
        let kind = match table.remove("kind") {
            None => SystemKind::Robot,
            Some(k) => SystemKind::deserialize(k).map_err(D::Error::custom)?,
        };
        if let Some(spec) = SystemSpec::read_mimo(kind, &table) {
            return spec.map_err(D::Error::custom);
        }
        SystemSpec::read(kind, serde_json::Value::Object(table))
    }
}

impl SystemSection for RobotSection {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        Some(&self.parameters)
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        Some(&mut self.parameters)
    }
    fn system(&self, cfg: &Config, role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Ok(Arc::new(cfg.robot(role)?.plant()))
    }
    fn check(&self, cfg: &Config, role: Role, _build: bool) -> Result<(), ConfigError> {
        cfg.robot(role).map(drop)
    }
}

impl SystemSection for CartPoleSection {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        Some(&self.parameters)
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        Some(&mut self.parameters)
    }
    fn system(&self, cfg: &Config, role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Ok(Arc::new(cfg.cart_pole(role)?.plant()?))
    }
    fn check(&self, cfg: &Config, role: Role, _build: bool) -> Result<(), ConfigError> {
        cfg.check_no_robot_fields()?;
        cfg.cart_pole(role).map(drop)
    }
}

impl SystemSection for LinearSection {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        None
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        None
    }
    fn system(&self, cfg: &Config, _role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Ok(Arc::new(cfg.linear_plant()?))
    }
    fn check(&self, cfg: &Config, role: Role, _build: bool) -> Result<(), ConfigError> {
        cfg.check_no_robot_fields()?;
        if !cfg.plant.is_empty() {
            return Err(ConfigError::Section {
                section: "plant",
                message:
                    "kind 'linear' takes no [plant] overrides: the simulated plant is the model"
                        .into(),
            });
        }
        match (role, cfg.discrete_plant()?) {
            (Role::Plant, _) | (Role::Model, Some(_)) => Ok(()),
            (Role::Model, None) => cfg.linear_plant().map(drop),
        }
    }
}

impl SystemSection for MechanicalSpec {
    fn parameters(&self) -> Option<&BTreeMap<String, f64>> {
        Some(&self.parameters)
    }
    fn parameters_mut(&mut self) -> Option<&mut BTreeMap<String, f64>> {
        Some(&mut self.parameters)
    }
    fn system(&self, cfg: &Config, role: Role) -> Result<Arc<dyn DynSystem>, ConfigError> {
        Ok(cfg.mechanical_spec(role)?.system()?)
    }
    fn check(&self, cfg: &Config, role: Role, build: bool) -> Result<(), ConfigError> {
        cfg.check_no_robot_fields()?;
        match (build, role) {
            (true, Role::Model) => cfg.mechanical_plant(role).map(drop),
            // A plant without overrides is the model: compiled once.
            (true, Role::Plant) if !cfg.plant.parameters.is_empty() => {
                cfg.mechanical_plant(role).map(drop)
            }
            _ => cfg.mechanical_spec(role).map(drop),
        }
    }
}

/// A value as a short text for a message.
fn shown(value: &serde_json::Value) -> String {
    let text = value.to_string();
    match text.char_indices().nth(60) {
        Some((i, _)) => format!("{}..", &text[..i]),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::expression::Entry;

    fn parse(text: &str) -> Result<SystemSpec, String> {
        #[derive(Deserialize)]
        struct File {
            system: SystemSpec,
        }
        toml::from_str::<File>(text)
            .map(|f| f.system)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn kind_is_the_tag_and_defaults_to_the_robot() {
        assert_eq!(
            parse("[system]\nvariant = \"lagrangian\"\n").unwrap(),
            SystemSpec::Robot(RobotSection {
                variant: Some(Variant::Lagrangian),
                parameters: BTreeMap::new()
            })
        );
        let l = parse("[system]\nkind = \"linear\"\nnum = [1]\nden = [1, 2]\ndt = 0.1\n").unwrap();
        assert_eq!(l.kind(), SystemKind::Linear);
        assert_eq!(l.dt(), Some(0.1));
        assert_eq!(l.linear().unwrap().den, Some(vec![1.0, 2.0]));
        let m = parse("[system]\nkind = \"mechanical\"\nq = [\"x\"]\nmass = [[\"m\"]]\nforces = [0]\ninput = [1]\noutput = \"x\"\nparameters = { m = 2.0 }\n").unwrap();
        let SystemSpec::Mechanical(spec) = &m else {
            panic!("{m:?}")
        };
        assert!(matches!(spec.mass[0][0], Entry::Text(_)));
        assert_eq!(m.parameters().unwrap()["m"], 2.0);
        // Round trip through the tagged form.
        let back: SystemSpec = serde_json::from_value(serde_json::to_value(&l).unwrap()).unwrap();
        assert_eq!(back, l);
        let back: SystemSpec = serde_json::from_value(serde_json::to_value(&m).unwrap()).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn a_key_of_another_kind_is_refused_by_name_with_the_keys_the_kind_takes() {
        let e = parse("[system]\nnum = [1]\n").unwrap_err();
        assert!(
            e.contains("kind 'robot'") && e.contains("`num`") && e.contains("variant"),
            "{e}"
        );
        let e =
            parse("[system]\nkind = \"linear\"\nnum = [1]\nden = [1, 1]\nvariant = \"printed\"\n")
                .unwrap_err();
        assert!(
            e.contains("kind 'linear'") && e.contains("`variant`"),
            "{e}"
        );
        let e = parse("[system]\nkind = \"cart-pole\"\nmass = [[1]]\n").unwrap_err();
        assert!(
            e.contains("kind 'cart-pole'") && e.contains("`mass`"),
            "{e}"
        );
        let e = parse("[system]\nkind = \"mechanical\"\nq = [\"x\"]\n").unwrap_err();
        assert!(e.contains("kind 'mechanical'") && e.contains("mass"), "{e}");
        let e = parse("[system]\nkind = \"boat\"\n").unwrap_err();
        assert!(e.contains("boat") && e.contains("cart-pole"), "{e}");
        let e = parse("system = 3\n").unwrap_err();
        assert!(e.contains("must be a table, got 3"), "{e}");
    }

    #[test]
    fn the_linear_forms_are_read_once() {
        let l = |text: &str| match parse(text).unwrap() {
            SystemSpec::Linear(l) => l.model().map_err(|e| e.to_string()),
            other => panic!("{other:?}"),
        };
        let tf = l("[system]\nkind = \"linear\"\nnum = [-1, 1]\nden = [1, 3, 2]\n").unwrap();
        let ss =
            l("[system]\nkind = \"linear\"\nA = [[0, 1], [-2, -3]]\nB = [0, 1]\nC = [[1, -1]]\n")
                .unwrap();
        // Both are (1 - s)/((s+1)(s+2)): the same first Markov parameters C B, C A B.
        for m in [&tf, &ss] {
            let cb = m.c().dot(m.b());
            let cab = m.c().dot(&(m.a() * m.b()));
            assert!(
                (cb + 1.0).abs() < 1e-14 && (cab - 4.0).abs() < 1e-13,
                "{cb} {cab}"
            );
        }
        let e = l("[system]\nkind = \"linear\"\nnum = [1]\n").unwrap_err();
        assert!(e.contains("needs den"), "{e}");
        let e = l("[system]\nkind = \"linear\"\nA = [[1]]\n").unwrap_err();
        assert!(e.contains("needs B, C"), "{e}");
        let e = l("[system]\nkind = \"linear\"\nnum = [1]\nden = [1, 1]\nA = [[1]]\n").unwrap_err();
        assert!(e.contains("not both"), "{e}");
        let e = l("[system]\nkind = \"linear\"\nnum = [1]\nden = [1, 1]\npade_order = 3\n")
            .unwrap_err();
        assert!(e.contains("pade_order = 3 needs a delay"), "{e}");
    }
}
