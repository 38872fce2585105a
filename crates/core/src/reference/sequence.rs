//! A raw sequence of output samples `y[k]`, `k = 0 .. n-1`, at the sample time `dt` of a
//! discrete plant: no spline, no derivatives. Before `k = 0` it holds `y[0]`, after `n - 1`
//! it holds `y[n-1]`; between samples it is the nearest sample's value (a staircase).

use super::{Reference, ReferenceError};
use crate::system::Jet;

/// The most samples a sequence takes (8 bytes each: 800 MB).
pub const MAX_SEQUENCE: usize = 100_000_000;

/// `y[k]` at `t = k dt`, held before the first and after the last sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSequence {
    dt: f64,
    values: Vec<f64>,
}

impl SampleSequence {
    /// The sequence `values[k]` at `t = k dt`.
    ///
    /// # Errors
    /// [`ReferenceError::NonFinite`] for a non-finite or non-positive `dt`,
    /// [`ReferenceError::NonFiniteSample`] naming the first non-finite value,
    /// [`ReferenceError::TooFewSamples`] for an empty sequence, and
    /// [`ReferenceError::OutOfRange`] beyond [`MAX_SEQUENCE`] samples.
    pub fn new(values: Vec<f64>, dt: f64) -> Result<Self, ReferenceError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ReferenceError::OutOfRange {
                name: "dt",
                value: dt,
                reason: "the sample time of a sequence must be finite and positive",
            });
        }
        if values.is_empty() {
            return Err(ReferenceError::TooFewSamples {
                got: 0,
                needed: 1,
                degree: 0,
            });
        }
        if values.len() > MAX_SEQUENCE {
            return Err(ReferenceError::OutOfRange {
                name: "values",
                value: values.len() as f64,
                reason: "a sequence takes at most 1e8 samples",
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(ReferenceError::NonFiniteSample {
                index,
                name: "y",
                value: values[index],
            });
        }
        Ok(Self { dt, values })
    }

    /// The sample time.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The samples.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The sample nearest to `t` (clamped to the sequence).
    #[inline]
    fn at(&self, t: f64) -> f64 {
        let k = (t / self.dt).round();
        let last = self.values.len() - 1;
        if k.is_nan() || k <= 0.0 {
            self.values[0]
        } else if k >= last as f64 {
            self.values[last]
        } else {
            self.values[k as usize]
        }
    }
}

impl Reference for SampleSequence {
    fn jet(&self, t: f64, order: usize) -> Jet {
        Jet::constant(self.at(t), order)
    }
    fn max_order(&self) -> usize {
        0
    }
    fn smoothness(&self) -> usize {
        0
    }
    /// The midpoints between samples where the value changes.
    fn breakpoints(&self, _order: usize) -> Vec<f64> {
        self.values
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[0] != w[1])
            .map(|(k, _)| (k as f64 + 0.5) * self.dt)
            .collect()
    }
    fn rest(&self) -> (f64, f64) {
        (self.values[0], self.values[self.values.len() - 1])
    }
    /// From the sample before the first change to the sample after the last (the whole
    /// sequence's span, at least one sample, when it never changes).
    fn transition(&self) -> (f64, f64) {
        let (first, last) = self.rest();
        let n = self.values.len();
        let start = self.values.iter().position(|v| *v != first);
        let end = self.values.iter().rposition(|v| *v != last);
        match (start, end) {
            (Some(a), Some(b)) => {
                let a = a.saturating_sub(1);
                let b = (b + 1).min(n - 1).max(a + 1);
                (a as f64 * self.dt, b as f64 * self.dt)
            }
            _ => (0.0, (n.max(2) - 1) as f64 * self.dt),
        }
    }
    fn y(&self, t: f64) -> f64 {
        self.at(t)
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_held_and_named() {
        let s = SampleSequence::new(vec![0.0, 0.0, 0.5, 1.0, 1.0], 0.1).unwrap();
        assert_eq!(s.rest(), (0.0, 1.0));
        let (a, b) = s.transition();
        // From the sample before the first change (k = 1) to the first at rest (k = 3).
        assert!(
            (a - 0.1).abs() < 1e-15 && (b - 0.3).abs() < 1e-15,
            "{a} {b}"
        );
        for (k, want) in [(-5i64, 0.0), (2, 0.5), (3, 1.0), (40, 1.0)] {
            assert_eq!(s.y(k as f64 * 0.1), want);
        }
        assert_eq!(s.breakpoints(3), vec![0.15000000000000002, 0.25]);
        assert!(matches!(
            SampleSequence::new(vec![0.0, f64::NAN], 0.1),
            Err(ReferenceError::NonFiniteSample { index: 1, .. })
        ));
        assert!(SampleSequence::new(vec![], 0.1).is_err());
        assert!(SampleSequence::new(vec![1.0], 0.0).is_err());
    }
}
