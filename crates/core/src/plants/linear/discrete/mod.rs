//! Discrete-time linear plants: the bounded inverse by forward and backward recursion, the
//! practitioners' baselines (ZPETC, ZMETC, NPZ-ignore, the causal inverse) and the plant's
//! response to any input sequence.
//!
//! With delay `d` the normal form ([`LinearNormalForm`](super::LinearNormalForm)) reads, on the
//! samples `y[k] = y_d(k dt)`,
//!
//! ```text
//! eta[k+1] = Q eta[k] + R (y[k], .., y[k+d-1]) + b y[k+d],    u[k] = (y[k+d] - C A^d x[k]) / g
//! ```
//!
//! Split `Q` at the unit circle, `eta = T_s z_s + T_u z_u`: the stable modes are recursed
//! forward from the rest before the move, the unstable ones backward from the rest after it.
//! Both boundary values are exact (the reference rests there), so the inverse sequence gives
//! `y[k] = y_d(k dt)` for every `k` to round-off, and outside the computed range the modes
//! follow their exact tails (`z_u[k] = z_u* + L_u^(k - ka) (z_u[ka] - z_u*)` before it, the
//! stable part after it).
//!
//! By concern: the plant and its inversion set-up (`plant`), the recursions in general sizes
//! and the modal coordinates (`recursion`), the same recursions fused for small sizes known at
//! compile time (`fused`), the inverse as a sequence over every integer `k` (`inverse`) and the
//! baselines (`baselines`).

mod baselines;
mod fused;
mod inverse;
mod plant;
mod recursion;

pub use baselines::{Baseline, BaselineResult};
pub use inverse::{DiscreteInverse, DiscretePoint, DiscreteSamples};
pub use plant::{DiscretePlant, Response};

use serde::Serialize;

use super::LinearError;

/// The most samples one inverse or baseline computes (1e7, as the continuous grids).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// Options of [`DiscretePlant::invert`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiscreteOptions {
    /// The default output range extends until the tails have decayed to this fraction
    /// (default `1e-12`).
    pub tail_tol: f64,
    /// Zeros with `||z| - 1| <= hyperbolicity_tol` are refused (default `1e-8`).
    pub hyperbolicity_tol: f64,
    /// The longest automatic pre-actuation or settling range, in samples (default 100000).
    pub max_tail_samples: u64,
}

impl Default for DiscreteOptions {
    fn default() -> Self {
        Self {
            tail_tol: 1e-12,
            hyperbolicity_tol: 1e-8,
            max_tail_samples: 100_000,
        }
    }
}

impl DiscreteOptions {
    /// Check the options, naming the bad one.
    ///
    /// # Errors
    /// [`LinearError::InvalidOption`].
    pub fn validate(&self) -> Result<(), LinearError> {
        let bad = |name, value, reason| {
            Err(LinearError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if !(self.tail_tol.is_finite() && self.tail_tol > 0.0 && self.tail_tol < 1.0) {
            return bad("tail_tol", self.tail_tol, "must be in (0, 1)");
        }
        if !(self.hyperbolicity_tol.is_finite() && (0.0..1.0).contains(&self.hyperbolicity_tol)) {
            return bad(
                "hyperbolicity_tol",
                self.hyperbolicity_tol,
                "must be in [0, 1)",
            );
        }
        if self.max_tail_samples > MAX_SAMPLES / 2 {
            return bad(
                "max_tail_samples",
                self.max_tail_samples as f64,
                "must be at most 5e6",
            );
        }
        Ok(())
    }
}

/// The number of samples in `[first, last]` (0 when empty), refusing ranges that overflow or
/// exceed [`MAX_SAMPLES`].
pub(in crate::plants::linear) fn sample_count(first: i64, last: i64) -> Result<u64, LinearError> {
    if last < first {
        return Ok(0);
    }
    let count = last.abs_diff(first).saturating_add(1);
    if count > MAX_SAMPLES || first.checked_add(count as i64).is_none() {
        return Err(LinearError::TooManySamples {
            samples: count,
            max: MAX_SAMPLES,
        });
    }
    Ok(count)
}

/// The index `k` of a sample time, checked to be representable.
fn sample_index(v: f64, what: &'static str) -> Result<i64, LinearError> {
    if v.is_finite() && v.abs() < 4e15 {
        Ok(v as i64)
    } else {
        Err(LinearError::InvalidOption {
            name: what,
            value: v,
            reason: "the transition is too far from t = 0 for the sample time",
        })
    }
}
