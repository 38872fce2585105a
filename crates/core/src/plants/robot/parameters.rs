//! Physical parameters of the flexible-joint robot on a wobbly platform (paper, Table 1).

use serde::{Deserialize, Serialize};

use super::ModelError;

/// The thirteen physical quantities of Table 1.
///
/// Field names are the paper's symbols (`I_l` is written `i_l` in Rust, but serialises as
/// `I_l`, so TOML and JSON files use the paper's names). Units are SI: kg, m, kg m^2, N/m,
/// N m/rad, N s/m, N m s/rad.
///
/// Construct with [`Parameters::default`] (Table 1) or [`Parameters::new`] / [`Parameters::validated`],
/// which check the physical constraints listed on [`Parameters::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Parameters {
    /// `M`: total mass of link, rotor and platform (5.0 kg).
    #[serde(rename = "M")]
    pub mass_total: f64,
    /// `m`: mass of the link (0.5 kg).
    #[serde(rename = "m")]
    pub mass_link: f64,
    /// `r`: distance from the link's centre of mass to `(x_p, y_p)` (0.3 m).
    pub r: f64,
    /// `I_l`: moment of inertia of the link about `(x_p, y_p)` (0.6 kg m^2).
    #[serde(rename = "I_l")]
    pub i_l: f64,
    /// `I_r`: moment of inertia of the rotor about `(x_p, y_p)` (0.05 kg m^2).
    #[serde(rename = "I_r")]
    pub i_r: f64,
    /// `I_p`: moment of inertia of the platform about `(x_p, y_p)` (5.0 kg m^2).
    #[serde(rename = "I_p")]
    pub i_p: f64,
    /// `k1`: linear spring constant between platform and base (2600 N/m).
    pub k1: f64,
    /// `k2`: angular spring constant between platform and base (2960 N m/rad).
    pub k2: f64,
    /// `k3`: spring constant between link and rotor (8.0 N m/rad).
    pub k3: f64,
    /// `b1`: linear friction coefficient between platform and base (14.0 N s/m).
    pub b1: f64,
    /// `b2`: angular friction coefficient between platform and base (15.0 N m s/rad).
    pub b2: f64,
    /// `b3`: friction coefficient between link and rotor (0.04 N m s/rad).
    pub b3: f64,
    /// `b4`: friction coefficient between platform and rotor (0.007 N m s/rad).
    pub b4: f64,
}

impl Default for Parameters {
    /// Table 1 of the paper.
    fn default() -> Self {
        Self {
            mass_total: 5.0,
            mass_link: 0.5,
            r: 0.3,
            i_l: 0.6,
            i_r: 0.05,
            i_p: 5.0,
            k1: 2600.0,
            k2: 2960.0,
            k3: 8.0,
            b1: 14.0,
            b2: 15.0,
            b3: 0.04,
            b4: 0.007,
        }
    }
}

/// The paper's names of the parameters, in Table 1 order.
pub const PARAMETER_NAMES: [&str; 13] = [
    "M", "m", "r", "I_l", "I_r", "I_p", "k1", "k2", "k3", "b1", "b2", "b3", "b4",
];

impl Parameters {
    /// Build from explicit values (Table 1 order) and validate them.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] or [`ModelError::NotPositiveDefinite`], see
    /// [`Parameters::validate`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mass_total: f64,
        mass_link: f64,
        r: f64,
        i_l: f64,
        i_r: f64,
        i_p: f64,
        k: [f64; 3],
        b: [f64; 4],
    ) -> Result<Self, ModelError> {
        Self {
            mass_total,
            mass_link,
            r,
            i_l,
            i_r,
            i_p,
            k1: k[0],
            k2: k[1],
            k3: k[2],
            b1: b[0],
            b2: b[1],
            b3: b[2],
            b4: b[3],
        }
        .validated()
    }

    /// Validate and return `self`.
    ///
    /// # Errors
    /// As [`Parameters::validate`].
    pub fn validated(self) -> Result<Self, ModelError> {
        self.validate()?;
        Ok(self)
    }

    /// The values in Table 1 order, paired with the paper's names.
    pub fn entries(&self) -> [(&'static str, f64); 13] {
        let v = [
            self.mass_total,
            self.mass_link,
            self.r,
            self.i_l,
            self.i_r,
            self.i_p,
            self.k1,
            self.k2,
            self.k3,
            self.b1,
            self.b2,
            self.b3,
            self.b4,
        ];
        let mut out = [("", 0.0); 13];
        for (i, o) in out.iter_mut().enumerate() {
            *o = (PARAMETER_NAMES[i], v[i]);
        }
        out
    }

    /// Read a parameter by its paper name (`"M"`, `"I_l"`, `"k1"`, ...).
    pub fn get(&self, name: &str) -> Option<f64> {
        self.entries()
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    /// Set a parameter by its paper name, without validating.
    ///
    /// # Errors
    /// [`ModelError::UnknownParameter`] when `name` is not one of [`PARAMETER_NAMES`].
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let slot = match name {
            "M" => &mut self.mass_total,
            "m" => &mut self.mass_link,
            "r" => &mut self.r,
            "I_l" => &mut self.i_l,
            "I_r" => &mut self.i_r,
            "I_p" => &mut self.i_p,
            "k1" => &mut self.k1,
            "k2" => &mut self.k2,
            "k3" => &mut self.k3,
            "b1" => &mut self.b1,
            "b2" => &mut self.b2,
            "b3" => &mut self.b3,
            "b4" => &mut self.b4,
            _ => {
                return Err(ModelError::UnknownParameter {
                    name: name.to_string(),
                })
            }
        };
        *slot = value;
        Ok(())
    }

    /// Check the physical constraints:
    ///
    /// * every value finite;
    /// * `M, m, r, I_l, I_r, I_p > 0`;
    /// * springs `k1, k2, k3` and frictions `b1..b4` `>= 0`;
    /// * `M > m` (the link is part of the total mass);
    /// * the inertia matrix `M1(psi)` of (5) positive definite for every `theta_l`, which is
    ///   `M I_l > (m r)^2` (Schur complement of its upper 3x3 block).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending parameter and its value, or
    /// [`ModelError::NotPositiveDefinite`].
    pub fn validate(&self) -> Result<(), ModelError> {
        for (i, (name, value)) in self.entries().iter().enumerate() {
            if !value.is_finite() {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: *value,
                    reason: "must be finite",
                });
            }
            if i < 6 && *value <= 0.0 {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: *value,
                    reason: "must be > 0",
                });
            }
            if i >= 6 && *value < 0.0 {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: *value,
                    reason: "must be >= 0",
                });
            }
        }
        if self.mass_total <= self.mass_link {
            return Err(ModelError::InvalidParameter {
                name: "M",
                value: self.mass_total,
                reason: "must exceed the link mass m",
            });
        }
        let mr = self.mass_link * self.r;
        if self.mass_total * self.i_l <= mr * mr {
            return Err(ModelError::NotPositiveDefinite {
                m_times_i_l: self.mass_total * self.i_l,
                mr_squared: mr * mr,
            });
        }
        Ok(())
    }
}
