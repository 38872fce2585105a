//! The paper's feedback: the PD part of law (25) on the rotor angle relative to the platform.

use nalgebra::{SVector, U10};
use serde::{Deserialize, Serialize};

use super::NX;
use crate::simulate::Feedback;

/// PD gains of (25) on the rotor angle relative to the platform, `theta_r - theta_p`:
/// `u_fb = a_p [(theta_r - theta_p)_d - (theta_r - theta_p)] + a_d [rate error]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdGains {
    /// `a_p` (N m/rad); the paper's 30300.
    pub ap: f64,
    /// `a_d` (N m s/rad); the paper's 1616.
    pub ad: f64,
}

impl Default for PdGains {
    fn default() -> Self {
        Self {
            ap: 30300.0,
            ad: 1616.0,
        }
    }
}

impl PdGains {
    /// The same law as a gain row `K` of state feedback `K (x_d - x)`:
    /// `(0, 0, 0, a_p, -a_p, 0, 0, 0, a_d, -a_d)`.
    pub fn state_feedback(&self) -> SVector<f64, NX> {
        let mut k = SVector::<f64, NX>::zeros();
        k[3] = self.ap;
        k[4] = -self.ap;
        k[8] = self.ad;
        k[9] = -self.ad;
        k
    }
}

impl Feedback<U10> for PdGains {
    /// `a_p [(theta_r - theta_p)_d - (theta_r - theta_p)] + a_d [(..)_d' - (..)']`.
    #[inline]
    fn feedback(&self, x_d: &SVector<f64, NX>, x: &SVector<f64, NX>) -> f64 {
        let (rel_d, rate_d) = (x_d[3] - x_d[4], x_d[8] - x_d[9]);
        let rel = x[3] - x[4];
        let rel_rate = x[8] - x[9];
        self.ap * (rel_d - rel) + self.ad * (rate_d - rel_rate)
    }

    fn gains(&self) -> SVector<f64, NX> {
        self.state_feedback()
    }
}
