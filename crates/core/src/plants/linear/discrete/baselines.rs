//! The practitioners' feedforward baselines beside the stable inverse, each fed through the
//! plant.

use serde::Serialize;

use super::inverse::DiscreteInverse;
use super::plant::DiscretePlant;
use super::sample_count;
use crate::linalg::split::Eigenvalue;
use crate::plants::linear::{poly, LinearError};
use crate::reference::Reference;

impl<R: Reference> DiscreteInverse<R> {
    /// The tracking of `u` (inputs for `k = first, first + 1, ..`) fed through the plant from
    /// the rest state at `y_d(first dt)`: the output and the largest and rms `|y - y_d|`. On a
    /// plant with poles outside the unit circle the result carries a
    /// [`note`](BaselineResult::note) saying so: open loop from rest, any input error grows.
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`]; [`LinearError::Eigen`].
    pub fn track(
        &self,
        name: &str,
        first: i64,
        u: Vec<f64>,
    ) -> Result<BaselineResult, LinearError> {
        let x0 = self.plant.rest_state(self.y(first))?;
        let resp = self.plant.response(&x0, &u);
        let mut max = 0.0f64;
        let mut sum = 0.0;
        for (i, y) in resp.y.iter().enumerate() {
            let e = (y - self.y(first + i as i64)).abs();
            max = max.max(e);
            sum += e * e;
        }
        let n = resp.y.len().max(1) as f64;
        Ok(BaselineResult {
            name: name.to_string(),
            first,
            u_max: u.iter().fold(0.0f64, |a, v| a.max(v.abs())),
            u,
            y: resp.y,
            max_error: max,
            rms_error: (sum / n).sqrt(),
            diverged_at: None,
            note: self.plant.unstable_note()?,
        })
    }

    /// A baseline's input over `[first, last]` fed through the plant (see [`Baseline`]).
    ///
    /// # Errors
    /// As [`DiscreteInverse::track`]; [`LinearError::Eigen`].
    pub fn baseline(
        &self,
        kind: Baseline,
        first: i64,
        last: i64,
    ) -> Result<BaselineResult, LinearError> {
        let (p, dn) = self.plant.baseline_filter(kind)?;
        let g = self.plant.nf.g;
        let deg_p = p.len() as i64 - 1;
        let deg_d = dn.len() as i64 - 1;
        let rest_u = self.y(first) * poly::eval(&p, 1.0) / (g * poly::eval(&dn, 1.0));
        let count = sample_count(first, last)? as usize;
        let mut u: Vec<f64> = Vec::with_capacity(count);
        // Diverged: the input left 100 times the larger of the static inputs of the two rests
        // and the stable inverse's peak input (an integrating plant rests at u = 0; 1e8 when
        // all are zero).
        let static_u = match self.plant.dc_gain() {
            Ok(g) if g != 0.0 => self.rest.0.abs().max(self.rest.1.abs()) / g.abs(),
            _ => 0.0,
        };
        let peak = self.u.iter().fold(static_u, |a, v| a.max(v.abs()));
        let limit = if peak > 0.0 { 100.0 * peak } else { 1e8 };
        let mut diverged_at = None;
        for idx in 0..count {
            let j = first + idx as i64;
            // dn(z) u = p(z) y / g at output index j: sum_i dn_i u[j - i] = sum_i p_i y[j - deg_d + deg_p - i] / g.
            let mut rhs = 0.0;
            for (i, pi) in p.iter().enumerate() {
                rhs += pi * self.y(j - deg_d + deg_p - i as i64);
            }
            rhs /= g;
            for (i, di) in dn.iter().enumerate().skip(1) {
                let past = if idx >= i { u[idx - i] } else { rest_u };
                rhs -= di * past;
            }
            let v = rhs / dn[0];
            if !v.is_finite() || v.abs() > limit {
                diverged_at = Some(j as f64 * self.plant.dt);
                break;
            }
            u.push(v);
        }
        let mut result = self.track(kind.name(), first, u)?;
        if diverged_at.is_some() {
            // It does not track: no finite error to show (the samples before the divergence
            // may all match, as the rests do).
            result.max_error = f64::INFINITY;
            result.rms_error = f64::INFINITY;
        }
        result.diverged_at = diverged_at;
        Ok(result)
    }
}

crate::named_enum! {
    /// The feedforward baselines practitioners compare a discrete inverse with. Write
    /// `G = g A(z)^{-1} B_a(z) B_u(z)` with the stable zeros in `B_a` and the unstable ones in
    /// `B_u` (monic polynomials, `A` the poles'):
    pub enum Baseline: "baseline" {
        /// Tomizuka's zero-phase-error tracking controller (1987):
        /// `F = A(z) B_u(1/z) / (g B_a(z) B_u(1)^2)`, so that `G F = B_u(z) B_u(1/z) / B_u(1)^2`
        /// has zero phase and unit static gain but a gain error at higher frequencies.
        Zpetc = "zpetc",
        /// The zero-magnitude-error tracking controller: each unstable zero `(z - a)` is
        /// inverted as its reflection `(1 - a z)`, so that `G F` is all-pass (unit magnitude,
        /// a phase error).
        Zmetc = "zmetc",
        /// NPZ-ignore: the unstable zeros are replaced by their static gain,
        /// `F = A(z) / (g B_a(z) B_u(1) z^(m_u))` (gain and phase errors).
        NpzIgnore = "npz-ignore",
        /// The causal inverse `F = 1/G` recursed forward: unbounded for a zero outside the
        /// unit circle.
        Causal = "causal",
    }
}

/// A feedforward input and what it achieves through the plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineResult {
    /// `stable-inversion` or the baseline's name.
    pub name: String,
    /// The sample index of the first input.
    pub first: i64,
    /// The inputs (until divergence, for a diverging baseline).
    #[serde(skip)]
    pub u: Vec<f64>,
    /// The plant's output for them.
    #[serde(skip)]
    pub y: Vec<f64>,
    /// `max |u|`.
    pub u_max: f64,
    /// `max_k |y[k] - y_d(k dt)|`.
    pub max_error: f64,
    /// The rms of `y[k] - y_d(k dt)`.
    pub rms_error: f64,
    /// The time where the input exceeded 100 times the larger of the rests' static inputs and
    /// the stable inverse's peak input (the causal inverse of a non-minimum-phase plant); the
    /// errors are then infinite (the inputs and outputs are those up to there).
    pub diverged_at: Option<f64>,
    /// Why the errors may not mean what they seem: the plant is unstable (poles outside the
    /// unit circle), so the input fed open loop from rest amplifies any error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl DiscretePlant {
    /// The note of an unstable plant fed open loop (see [`BaselineResult::note`]), `None` for
    /// poles on or inside the unit circle.
    pub(in crate::plants::linear) fn unstable_note(&self) -> Result<Option<String>, LinearError> {
        let poles = self.poles()?;
        let unstable: Vec<f64> = poles
            .iter()
            .map(|p| p.re.hypot(p.im))
            .filter(|r| *r > 1.0 + 1e-12)
            .collect();
        let Some(largest) = unstable.iter().copied().reduce(f64::max) else {
            return Ok(None);
        };
        Ok(Some(format!(
            "the plant is unstable ({} of its {} poles outside the unit circle, the largest |p| = {largest:.6}): fed open loop from rest, any input error grows as {largest:.4}^k, so these errors measure that growth, not the feedforward; replay from the desired initial state or with feedback",
            unstable.len(),
            poles.len()
        )))
    }

    /// The baseline's filter `F = p(z) / (g dn(z))` (polynomials highest power first).
    fn baseline_filter(&self, kind: Baseline) -> Result<(Vec<f64>, Vec<f64>), LinearError> {
        let poles = self.poles()?;
        let zeros = self.zeros()?;
        let (stable, unstable): (Vec<Eigenvalue>, Vec<Eigenvalue>) =
            zeros.into_iter().partition(|z| z.re.hypot(z.im) < 1.0);
        let a = poly::from_roots(&poles);
        let ba = poly::from_roots(&stable);
        let bu = poly::from_roots(&unstable);
        let bu1 = poly::eval(&bu, 1.0);
        let mut rev = bu.clone();
        rev.reverse();
        let mut z_mu = vec![0.0; unstable.len() + 1];
        z_mu[0] = 1.0;
        Ok(match kind {
            Baseline::Zpetc => (
                poly::mul(&a, &rev),
                poly::mul(&ba, &z_mu.iter().map(|v| v * bu1 * bu1).collect::<Vec<_>>()),
            ),
            Baseline::Zmetc => (a, poly::mul(&ba, &rev)),
            Baseline::NpzIgnore => (
                a,
                poly::mul(&ba, &z_mu.iter().map(|v| v * bu1).collect::<Vec<_>>()),
            ),
            Baseline::Causal => (a, poly::mul(&ba, &bu)),
        })
    }
}
