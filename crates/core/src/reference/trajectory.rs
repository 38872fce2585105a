//! The built-in references by name: what configuration files, the command line and the Python
//! package describe.

use serde::{Deserialize, Serialize};

use super::{
    PaperTrajectory, Reference, ReferenceError, RestToRest, SampleSequence, SampledReference,
};
use crate::system::Jet;

/// The names of the built-in kinds, as `[trajectory] kind = ..` takes them.
pub const KINDS: [&str; 5] = ["paper", "septic", "polynomial", "samples", "sequence"];

/// Any built-in reference.
// RestToRest carries its coefficient table (320 bytes): a reference is cloned once per inverse.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TrajectorySpec", into = "TrajectorySpec")]
pub enum Trajectory {
    /// The paper's `s - sin(2 pi s) / (2 pi)` ([`PaperTrajectory`]).
    Paper(PaperTrajectory),
    /// A rest-to-rest polynomial ([`RestToRest`]; `kind = "septic"` is smoothness 3).
    Polynomial(RestToRest),
    /// The spline through samples ([`SampledReference`]).
    Samples(SampledReference),
    /// Raw samples at a discrete plant's `dt` ([`SampleSequence`]; no spline).
    Sequence(SampleSequence),
}

impl Default for Trajectory {
    /// The paper's trajectory of section 4.
    fn default() -> Self {
        Trajectory::Paper(PaperTrajectory::default())
    }
}

impl Trajectory {
    /// The paper's trajectory from 0 to `height` over `[t0, tf]`.
    ///
    /// # Errors
    /// As [`PaperTrajectory::new`].
    pub fn paper(t0: f64, tf: f64, height: f64) -> Result<Self, ReferenceError> {
        Ok(Trajectory::Paper(PaperTrajectory::new(
            t0, tf, 0.0, height,
        )?))
    }

    /// The septic (`C^3`) move from `start` to `start + height` over `[t0, tf]`.
    ///
    /// # Errors
    /// As [`RestToRest::new`].
    pub fn septic(t0: f64, tf: f64, start: f64, height: f64) -> Result<Self, ReferenceError> {
        Ok(Trajectory::Polynomial(RestToRest::septic(
            t0, tf, start, height,
        )?))
    }

    /// The kind's name (`"paper"`, `"polynomial"`, `"samples"` or `"sequence"`).
    pub fn kind(&self) -> &'static str {
        match self {
            Trajectory::Paper(_) => "paper",
            Trajectory::Polynomial(_) => "polynomial",
            Trajectory::Samples(_) => "samples",
            Trajectory::Sequence(_) => "sequence",
        }
    }

    /// The reference as a trait object.
    pub fn as_reference(&self) -> &dyn Reference {
        match self {
            Trajectory::Paper(r) => r,
            Trajectory::Polynomial(r) => r,
            Trajectory::Samples(r) => r,
            Trajectory::Sequence(r) => r,
        }
    }
}

impl Reference for Trajectory {
    #[inline]
    fn jet(&self, t: f64, order: usize) -> Jet {
        match self {
            Trajectory::Paper(r) => r.jet(t, order),
            Trajectory::Polynomial(r) => r.jet(t, order),
            Trajectory::Samples(r) => r.jet(t, order),
            Trajectory::Sequence(r) => r.jet(t, order),
        }
    }
    #[inline]
    fn y(&self, t: f64) -> f64 {
        match self {
            Trajectory::Paper(r) => r.y(t),
            Trajectory::Polynomial(r) => r.y(t),
            Trajectory::Samples(r) => r.y(t),
            Trajectory::Sequence(r) => r.y(t),
        }
    }
    fn sample_uniform(&self, t_first: f64, dt: f64, count: usize, out: &mut Vec<f64>) {
        match self {
            Trajectory::Paper(r) => r.sample_uniform(t_first, dt, count, out),
            Trajectory::Polynomial(r) => r.sample_uniform(t_first, dt, count, out),
            Trajectory::Samples(r) => r.sample_uniform(t_first, dt, count, out),
            Trajectory::Sequence(r) => r.sample_uniform(t_first, dt, count, out),
        }
    }
    fn max_order(&self) -> usize {
        self.as_reference().max_order()
    }
    fn smoothness(&self) -> usize {
        self.as_reference().smoothness()
    }
    fn breakpoints(&self, order: usize) -> Vec<f64> {
        self.as_reference().breakpoints(order)
    }
    fn rest(&self) -> (f64, f64) {
        self.as_reference().rest()
    }
    fn transition(&self) -> (f64, f64) {
        self.as_reference().transition()
    }
    fn sample_time(&self) -> Option<f64> {
        self.as_reference().sample_time()
    }
    fn polynomial_degree(&self) -> Option<usize> {
        self.as_reference().polynomial_degree()
    }
}

/// A [`Trajectory`] as configuration files write it: `kind` and the kind's fields, every one
/// optional (defaults: the paper's `kind = "paper"`, `t0 = 1`, `tf = 2`, `start = 0`,
/// `height = 2`; `smoothness = 3` for `"polynomial"`), except that `"samples"` needs `times`
/// and `values` (and takes `degree`, default 5, and nothing else). Fields a kind does not take
/// are errors.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// `"paper"`, `"septic"` or `"polynomial"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Start of the transition (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t0: Option<f64>,
    /// End of the transition (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tf: Option<f64>,
    /// Output before `t0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Change of the output over the transition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// `k` of the `C^k` polynomial (`"polynomial"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothness: Option<usize>,
    /// Sample times, strictly increasing (`"samples"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
    /// Sample values (`"samples"` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// The spline's odd degree (`"samples"` only; default 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree: Option<usize>,
    /// The sample time of `"sequence"` values (s; required there, and equal to the plant's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// A CSV file with the `"sequence"` values instead of `values` (relative to the
    /// configuration file; read by `Config::from_file`, format as
    /// [`parse_sequence_csv`](super::parse_sequence_csv)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The weight of the Whittaker-Henderson smoothing of the samples before the spline
    /// (`"samples"` only; default 0: the spline interpolates). See
    /// [`smoothing::whittaker`](super::smoothing::whittaker).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothing: Option<f64>,
}

impl TryFrom<TrajectorySpec> for Trajectory {
    type Error = ReferenceError;

    fn try_from(spec: TrajectorySpec) -> Result<Self, ReferenceError> {
        let kind = spec.kind.clone().unwrap_or_else(|| "paper".to_string());
        let t0 = spec.t0.unwrap_or(1.0);
        let tf = spec.tf.unwrap_or(2.0);
        let start = spec.start.unwrap_or(0.0);
        let height = spec.height.unwrap_or(2.0);
        let unused = |field: &'static str| ReferenceError::UnusedField {
            kind: kind.clone(),
            field,
        };
        // The fields each kind takes; any other field given is named (in this order).
        let takes: &[&str] = match kind.as_str() {
            "samples" => &["times", "values", "degree", "smoothing"],
            "sequence" => &["values", "dt", "file"],
            _ => &["t0", "tf", "start", "height", "smoothness"],
        };
        for (field, given) in [
            ("dt", spec.dt.is_some()),
            ("file", spec.file.is_some()),
            ("times", spec.times.is_some()),
            ("values", spec.values.is_some()),
            ("degree", spec.degree.is_some()),
            ("smoothing", spec.smoothing.is_some()),
            ("t0", spec.t0.is_some()),
            ("tf", spec.tf.is_some()),
            ("start", spec.start.is_some()),
            ("height", spec.height.is_some()),
            ("smoothness", spec.smoothness.is_some()),
        ] {
            if given && !takes.contains(&field) {
                return Err(unused(field));
            }
        }
        let missing = |field| ReferenceError::MissingField {
            kind: kind.clone(),
            field,
        };
        match kind.as_str() {
            "sequence" => {
                if let Some(file) = spec.file {
                    return Err(ReferenceError::UnreadFile { file });
                }
                let values = spec.values.ok_or_else(|| missing("values"))?;
                let dt = spec.dt.ok_or_else(|| missing("dt"))?;
                Ok(Trajectory::Sequence(SampleSequence::new(values, dt)?))
            }
            "samples" => {
                let times = spec.times.ok_or_else(|| missing("times"))?;
                let values = spec.values.ok_or_else(|| missing("values"))?;
                let degree = spec.degree.unwrap_or(super::DEFAULT_DEGREE);
                match spec.smoothing {
                    None => Ok(Trajectory::Samples(SampledReference::new(
                        times, values, degree,
                    )?)),
                    Some(lambda) => Ok(Trajectory::Samples(SampledReference::smoothed(
                        times, values, degree, lambda,
                    )?)),
                }
            }
            "paper" => {
                if spec.smoothness.is_some() {
                    return Err(unused("smoothness"));
                }
                Ok(Trajectory::Paper(PaperTrajectory::new(
                    t0, tf, start, height,
                )?))
            }
            "septic" => {
                if spec.smoothness.is_some_and(|k| k != 3) {
                    return Err(unused("smoothness"));
                }
                Trajectory::septic(t0, tf, start, height)
            }
            "polynomial" => Ok(Trajectory::Polynomial(RestToRest::new(
                t0,
                tf,
                start,
                height,
                spec.smoothness.unwrap_or(3),
            )?)),
            _ => Err(ReferenceError::UnknownKind { name: kind }),
        }
    }
}

impl From<Trajectory> for TrajectorySpec {
    fn from(t: Trajectory) -> Self {
        match t {
            Trajectory::Paper(p) => {
                let (t0, tf, start, height) = p.fields();
                TrajectorySpec {
                    kind: Some("paper".into()),
                    t0: Some(t0),
                    tf: Some(tf),
                    start: Some(start),
                    height: Some(height),
                    ..TrajectorySpec::default()
                }
            }
            Trajectory::Polynomial(p) => {
                let (t0, tf, start, height) = p.fields();
                TrajectorySpec {
                    kind: Some("polynomial".into()),
                    t0: Some(t0),
                    tf: Some(tf),
                    start: Some(start),
                    height: Some(height),
                    smoothness: Some(p.smoothness()),
                    ..TrajectorySpec::default()
                }
            }
            Trajectory::Sequence(r) => TrajectorySpec {
                kind: Some("sequence".into()),
                values: Some(r.values().to_vec()),
                dt: Some(r.dt()),
                ..TrajectorySpec::default()
            },
            Trajectory::Samples(r) => TrajectorySpec {
                kind: Some("samples".into()),
                times: Some(r.times().to_vec()),
                values: Some(r.values().to_vec()),
                degree: Some(r.degree()),
                ..TrajectorySpec::default()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_round_trip_and_name_their_mistakes() {
        let t: Trajectory = serde_json::from_str(r#"{"kind": "septic", "t0": 0.5}"#).unwrap();
        assert_eq!(t, Trajectory::septic(0.5, 2.0, 0.0, 2.0).unwrap());
        let back: Trajectory = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
        let d: Trajectory = serde_json::from_str("{}").unwrap();
        assert_eq!(d, Trajectory::default());
        let e = serde_json::from_str::<Trajectory>(r#"{"kind": "paper", "smoothness": 4}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("smoothness"), "{e}");
        let e = serde_json::from_str::<Trajectory>(r#"{"kind": "cubic"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cubic") && e.contains("polynomial"), "{e}");
        let e = serde_json::from_str::<Trajectory>(r#"{"tf": 0.5}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("tf > t0"), "{e}");
        let p: Trajectory =
            serde_json::from_str(r#"{"kind": "polynomial", "smoothness": 5}"#).unwrap();
        assert_eq!(p.smoothness(), 5);
    }

    #[test]
    fn samples_by_name() {
        let t: Trajectory =
            toml::from_str("kind = \"samples\"\ntimes = [1.0, 1.5, 2.0]\nvalues = [0.0, 0.4, 1.0]")
                .unwrap();
        assert_eq!(t.kind(), "samples");
        assert_eq!((t.rest(), t.transition()), ((0.0, 1.0), (1.0, 2.0)));
        assert!((t.y(1.5) - 0.4).abs() < 1e-15);
        let back: Trajectory = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
        for (text, needle) in [
            (r#"{"kind": "samples", "times": [0, 1]}"#, "needs 'values'"),
            (
                r#"{"kind": "samples", "times": [0, 1], "values": [0, 1], "t0": 0}"#,
                "'t0'",
            ),
            (r#"{"kind": "paper", "times": [0, 1]}"#, "'times'"),
            (
                r#"{"kind": "samples", "times": [0, 2, 1], "values": [0, 1, 1]}"#,
                "t[2] = 1",
            ),
            (
                r#"{"kind": "samples", "times": [0], "values": [0]}"#,
                "too few",
            ),
        ] {
            let e = serde_json::from_str::<Trajectory>(text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
