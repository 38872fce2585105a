//! Desired output trajectories `y_d(t)` with analytic derivatives.
//!
//! Both kinds are rest-to-rest: constant `start` before `t0`, constant `start + height` after
//! `tf`. With `s = (t - t0) / (tf - t0)` and `T = tf - t0`:
//!
//! * [`TrajectoryKind::Paper`], section 4: `y_d = start + h (s - sin(2 pi s) / (2 pi))`; with
//!   `t0 = 1, tf = 2, h = 2` this is `2 (t - t0) - sin(2 pi (t - t0)) / pi`. It is `C^2`
//!   (its third derivative jumps at `t0` and `tf`).
//! * [`TrajectoryKind::Septic`]: `y_d = start + h (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)`, `C^3`.

use serde::{Deserialize, Serialize};

use crate::model::OutputDerivatives;

/// Which shape the transition has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrajectoryKind {
    /// The paper's `s - sin(2 pi s) / (2 pi)`.
    #[default]
    Paper,
    /// The septic `C^3` rest-to-rest polynomial.
    Septic,
}

impl std::str::FromStr for TrajectoryKind {
    type Err = TrajectoryError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(Self::Paper),
            "septic" => Ok(Self::Septic),
            other => Err(TrajectoryError::UnknownKind {
                name: other.to_string(),
            }),
        }
    }
}

/// Errors of trajectory construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// A non-finite value.
    #[error("trajectory {name} = {value} is not finite")]
    NonFinite {
        /// Field name.
        name: &'static str,
        /// Value.
        value: f64,
    },
    /// `tf <= t0`.
    #[error("trajectory needs tf > t0, got t0 = {t0}, tf = {tf}")]
    EmptyTransition {
        /// Start of the transition.
        t0: f64,
        /// End of the transition.
        tf: f64,
    },
    /// Unknown kind name.
    #[error("unknown trajectory kind '{name}' (expected 'paper' or 'septic')")]
    UnknownKind {
        /// The name given.
        name: String,
    },
}

/// A rest-to-rest desired output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Trajectory {
    /// Shape of the transition.
    pub kind: TrajectoryKind,
    /// Start of the transition `t0` (s). Default 1.
    pub t0: f64,
    /// End of the transition `tf` (s). Default 2.
    pub tf: f64,
    /// Output before `t0` (rad). Default 0.
    pub start: f64,
    /// Change of output over the transition (rad). Default 2.
    pub height: f64,
}

impl Default for Trajectory {
    /// The paper's trajectory of section 4.
    fn default() -> Self {
        Self {
            kind: TrajectoryKind::Paper,
            t0: 1.0,
            tf: 2.0,
            start: 0.0,
            height: 2.0,
        }
    }
}

const TAU: f64 = std::f64::consts::TAU;

impl Trajectory {
    /// The paper's trajectory with settable timing and height.
    ///
    /// # Errors
    /// See [`Trajectory::validate`].
    pub fn paper(t0: f64, tf: f64, height: f64) -> Result<Self, TrajectoryError> {
        Self {
            kind: TrajectoryKind::Paper,
            t0,
            tf,
            start: 0.0,
            height,
        }
        .validated()
    }

    /// The septic rest-to-rest polynomial from `start` to `start + height` over `[t0, tf]`.
    ///
    /// # Errors
    /// See [`Trajectory::validate`].
    pub fn septic(t0: f64, tf: f64, start: f64, height: f64) -> Result<Self, TrajectoryError> {
        Self {
            kind: TrajectoryKind::Septic,
            t0,
            tf,
            start,
            height,
        }
        .validated()
    }

    /// Validate and return `self`.
    ///
    /// # Errors
    /// See [`Trajectory::validate`].
    pub fn validated(self) -> Result<Self, TrajectoryError> {
        self.validate()?;
        Ok(self)
    }

    /// Check that every value is finite and `tf > t0`.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] or [`TrajectoryError::EmptyTransition`].
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        for (name, value) in [
            ("t0", self.t0),
            ("tf", self.tf),
            ("start", self.start),
            ("height", self.height),
        ] {
            if !value.is_finite() {
                return Err(TrajectoryError::NonFinite { name, value });
            }
        }
        if self.tf <= self.t0 {
            return Err(TrajectoryError::EmptyTransition {
                t0: self.t0,
                tf: self.tf,
            });
        }
        Ok(())
    }

    /// Output before the transition.
    pub fn y_start(&self) -> f64 {
        self.start
    }

    /// Output after the transition.
    pub fn y_end(&self) -> f64 {
        self.start + self.height
    }

    /// Times where the trajectory is not smooth (`t0`, `tf`): integrators stop there.
    pub fn breakpoints(&self) -> [f64; 2] {
        [self.t0, self.tf]
    }

    /// `y_d(t)` and its derivatives up to the third: `[y, y', y'', y''']`.
    #[inline]
    pub fn jet(&self, t: f64) -> [f64; 4] {
        if t <= self.t0 {
            return [self.start, 0.0, 0.0, 0.0];
        }
        if t >= self.tf {
            return [self.y_end(), 0.0, 0.0, 0.0];
        }
        let dur = self.tf - self.t0;
        let s = (t - self.t0) / dur;
        let h = self.height;
        let (p0, p1, p2, p3) = match self.kind {
            TrajectoryKind::Paper => {
                let (sn, cs) = (TAU * s).sin_cos();
                (s - sn / TAU, 1.0 - cs, TAU * sn, TAU * TAU * cs)
            }
            TrajectoryKind::Septic => {
                let s2 = s * s;
                let s3 = s2 * s;
                let s4 = s3 * s;
                (
                    s4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s))),
                    s3 * (140.0 + s * (-420.0 + s * (420.0 - 140.0 * s))),
                    s2 * (420.0 + s * (-1680.0 + s * (2100.0 - 840.0 * s))),
                    s * (840.0 + s * (-5040.0 + s * (8400.0 - 4200.0 * s))),
                )
            }
        };
        [
            self.start + h * p0,
            h * p1 / dur,
            h * p2 / (dur * dur),
            h * p3 / (dur * dur * dur),
        ]
    }

    /// `(y_d, y_d', y_d'')` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> OutputDerivatives {
        let j = self.jet(t);
        OutputDerivatives {
            y: j[0],
            dy: j[1],
            ddy: j[2],
        }
    }

    /// The largest `|y_d'|` over the transition (attained at its middle for both kinds).
    pub fn max_rate(&self) -> f64 {
        self.jet(0.5 * (self.t0 + self.tf))[1].abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_formula_and_rest_to_rest() {
        let tr = Trajectory::default();
        for &t in &[1.1, 1.37, 1.5, 1.93] {
            let want = 2.0 * (t - 1.0) - (TAU * (t - 1.0)).sin() / std::f64::consts::PI;
            assert!((tr.eval(t).y - want).abs() < 1e-14);
        }
        assert_eq!(tr.eval(0.3).y, 0.0);
        assert_eq!(tr.eval(2.5).y, 2.0);
        assert!((tr.eval(2.0 - 1e-12).y - 2.0).abs() < 1e-10);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for kind in [TrajectoryKind::Paper, TrajectoryKind::Septic] {
            let tr = Trajectory {
                kind,
                t0: 0.5,
                tf: 1.7,
                start: -0.3,
                height: 1.4,
            };
            let h = 1e-5;
            for k in 1..20 {
                let t = 0.5 + 1.2 * k as f64 / 20.0;
                let jp = tr.jet(t + h);
                let jm = tr.jet(t - h);
                let j = tr.jet(t);
                for d in 0..3 {
                    let fd = (jp[d] - jm[d]) / (2.0 * h);
                    assert!(
                        (fd - j[d + 1]).abs() < 1e-5 * (1.0 + j[d + 1].abs()),
                        "{kind:?} d{d} at {t}"
                    );
                }
            }
        }
    }

    #[test]
    fn septic_is_c3_at_the_ends() {
        let tr = Trajectory::septic(0.0, 1.0, 0.0, 1.0).unwrap();
        let a = tr.jet(1e-9);
        let b = tr.jet(1.0 - 1e-9);
        for d in 1..4 {
            assert!(a[d].abs() < 1e-6 && b[d].abs() < 1e-6);
        }
    }

    #[test]
    fn validation_names_the_value() {
        assert_eq!(
            Trajectory::paper(2.0, 1.0, 1.0),
            Err(TrajectoryError::EmptyTransition { t0: 2.0, tf: 1.0 })
        );
        assert!(matches!(
            Trajectory::septic(0.0, 1.0, f64::NAN, 1.0),
            Err(TrajectoryError::NonFinite { name: "start", .. })
        ));
        assert!("cubic".parse::<TrajectoryKind>().is_err());
    }
}
