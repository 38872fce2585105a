//! The paper's desired output (section 4).

use serde::{Deserialize, Serialize};

use super::{check_transition, Reference, ReferenceError};
use crate::system::{Jet, MAX_ORDER};

const TAU: f64 = std::f64::consts::TAU;

/// The paper's rest-to-rest output: `y_d = start + h (s - sin(2 pi s) / (2 pi))` on
/// `s = (t - t0) / (tf - t0) in [0, 1]`, `start` before `t0`, `start + h` after `tf`; with
/// `t0 = 1`, `tf = 2`, `h = 2` this is `2 (t - t0) - sin(2 pi (t - t0)) / pi` (section 4).
///
/// It is `C^2`: the third derivative jumps at `t0` and `tf` by `(2 pi)^2 h / T^3`; derivatives
/// of every order exist inside.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperTrajectory {
    t0: f64,
    tf: f64,
    start: f64,
    height: f64,
}

impl Default for PaperTrajectory {
    /// Section 4: `t0 = 1`, `tf = 2`, `start = 0`, `height = 2`.
    fn default() -> Self {
        Self {
            t0: 1.0,
            tf: 2.0,
            start: 0.0,
            height: 2.0,
        }
    }
}

impl PaperTrajectory {
    /// The move from `start` to `start + height` over `[t0, tf]`.
    ///
    /// # Errors
    /// [`ReferenceError::NonFinite`] or [`ReferenceError::EmptyTransition`].
    pub fn new(t0: f64, tf: f64, start: f64, height: f64) -> Result<Self, ReferenceError> {
        check_transition(t0, tf, start, height)?;
        Ok(Self {
            t0,
            tf,
            start,
            height,
        })
    }

    /// `(t0, tf, start, height)`.
    pub fn fields(&self) -> (f64, f64, f64, f64) {
        (self.t0, self.tf, self.start, self.height)
    }
}

impl Reference for PaperTrajectory {
    #[inline]
    fn jet(&self, t: f64, order: usize) -> Jet {
        let order = order.min(MAX_ORDER);
        if t <= self.t0 {
            return Jet::constant(self.start, order);
        }
        if t >= self.tf {
            return Jet::constant(self.start + self.height, order);
        }
        let dur = self.tf - self.t0;
        let s = (t - self.t0) / dur;
        let h = self.height;
        let (sn, cs) = (TAU * s).sin_cos();
        Jet::from_fn(order, |v| {
            v[0] = self.start + h * (s - sn / TAU);
            let mut scale = 1.0;
            for (k, slot) in v.iter_mut().enumerate().skip(1) {
                scale = if k == 1 { dur } else { scale * dur };
                // p' = 1 - cos, p^(k) = (2 pi)^(k-1) (sin, cos, -sin, -cos)[(k - 2) % 4].
                let p = match k {
                    1 => 1.0 - cs,
                    2 => TAU * sn,
                    3 => TAU * TAU * cs,
                    _ => {
                        let mag = TAU.powi(k as i32 - 1);
                        match (k - 2) % 4 {
                            0 => mag * sn,
                            1 => mag * cs,
                            2 => -mag * sn,
                            _ => -mag * cs,
                        }
                    }
                };
                *slot = h * p / scale;
            }
        })
    }

    fn max_order(&self) -> usize {
        MAX_ORDER
    }

    fn smoothness(&self) -> usize {
        2
    }

    fn breakpoints(&self, order: usize) -> Vec<f64> {
        if order >= 3 {
            vec![self.t0, self.tf]
        } else {
            Vec::new()
        }
    }

    fn rest(&self) -> (f64, f64) {
        (self.start, self.start + self.height)
    }

    fn transition(&self) -> (f64, f64) {
        (self.t0, self.tf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_formula_and_rest_to_rest() {
        let tr = PaperTrajectory::default();
        for &t in &[1.1, 1.37, 1.5, 1.93] {
            let want = 2.0 * (t - 1.0) - (TAU * (t - 1.0)).sin() / std::f64::consts::PI;
            assert!((tr.y(t) - want).abs() < 1e-14);
        }
        assert_eq!(tr.y(0.3), 0.0);
        assert_eq!(tr.y(2.5), 2.0);
        assert!((tr.y(2.0 - 1e-12) - 2.0).abs() < 1e-10);
    }

    #[test]
    fn derivatives_of_every_order_match_finite_differences() {
        let tr = PaperTrajectory::new(0.5, 1.7, -0.3, 1.4).unwrap();
        let h = 1e-6;
        for k in 1..20 {
            let t = 0.5 + 1.2 * k as f64 / 20.0;
            let (jp, jm, j) = (tr.jet(t + h, 8), tr.jet(t - h, 8), tr.jet(t, 8));
            for d in 0..8 {
                let fd = (jp.d(d) - jm.d(d)) / (2.0 * h);
                let scale = 1.0 + j.d(d + 1).abs();
                assert!(
                    (fd - j.d(d + 1)).abs() < 1e-6 * scale,
                    "d{d} at {t}: {fd} vs {}",
                    j.d(d + 1)
                );
            }
        }
    }

    #[test]
    fn the_third_derivative_jumps_at_the_ends() {
        let tr = PaperTrajectory::default();
        let inside = tr.jet(1.0 + 1e-12, 3);
        assert!(inside.d(1).abs() < 1e-9 && inside.d(2).abs() < 1e-9);
        assert!((inside.d(3) - TAU * TAU * 2.0).abs() < 1e-6);
        assert_eq!(tr.jet(1.0, 3).d(3), 0.0);
        assert_eq!(tr.breakpoints(3), vec![1.0, 2.0]);
        assert!(tr.breakpoints(2).is_empty());
    }

    #[test]
    fn validation_names_the_value() {
        assert_eq!(
            PaperTrajectory::new(2.0, 1.0, 0.0, 1.0),
            Err(ReferenceError::EmptyTransition { t0: 2.0, tf: 1.0 })
        );
        assert!(matches!(
            PaperTrajectory::new(0.0, 1.0, f64::NAN, 1.0),
            Err(ReferenceError::NonFinite { name: "start", .. })
        ));
    }
}
