//! The plant variants of a sweep: a full-factorial [`Grid`] or a seeded [`MonteCarlo`] draw,
//! both materialised as a [`VariantSet`] (the rows a run, or a chunk sent to a worker, takes).

use std::collections::BTreeSet;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::rng::SplitMix64;
use super::SweepError;

/// The most variants one sweep takes (a grid's product is checked before anything is
/// allocated).
pub const MAX_VARIANTS: usize = 1_000_000;

/// The distribution of one parameter of a Monte Carlo run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Distribution {
    /// Normal with mean `mean` and standard deviation `sd >= 0`.
    Normal {
        /// The mean.
        mean: f64,
        /// The standard deviation.
        sd: f64,
    },
    /// Uniform on `[lo, hi)` (`lo <= hi`).
    Uniform {
        /// The lower end.
        lo: f64,
        /// The upper end.
        hi: f64,
    },
    /// `exp(N(mu, sigma))` (`sigma >= 0`): positive, with median `exp(mu)`.
    #[serde(rename = "lognormal")]
    LogNormal {
        /// The mean of the logarithm.
        mu: f64,
        /// The standard deviation of the logarithm.
        sigma: f64,
    },
}

impl fmt::Display for Distribution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Distribution::Normal { mean, sd } => write!(f, "normal({mean}, {sd})"),
            Distribution::Uniform { lo, hi } => write!(f, "uniform({lo}, {hi})"),
            Distribution::LogNormal { mu, sigma } => write!(f, "lognormal({mu}, {sigma})"),
        }
    }
}

impl Distribution {
    /// Check the arguments for parameter `name`.
    ///
    /// # Errors
    /// [`SweepError::InvalidDistribution`] for a non-finite argument, `sd < 0`, `sigma < 0`
    /// or `lo > hi`.
    pub fn validate(&self, name: &str) -> Result<(), SweepError> {
        let bad = |reason| SweepError::InvalidDistribution {
            name: name.to_string(),
            distribution: self.to_string(),
            reason,
        };
        let (a, b) = match *self {
            Distribution::Normal { mean, sd } => (mean, sd),
            Distribution::Uniform { lo, hi } => (lo, hi),
            Distribution::LogNormal { mu, sigma } => (mu, sigma),
        };
        if !(a.is_finite() && b.is_finite()) {
            return Err(bad("its arguments must be finite"));
        }
        match *self {
            Distribution::Normal { sd, .. } if sd < 0.0 => Err(bad("sd must be >= 0")),
            Distribution::Uniform { lo, hi } if lo > hi => Err(bad("lo must be <= hi")),
            Distribution::LogNormal { sigma, mu } if sigma < 0.0 || mu > 700.0 => {
                Err(bad("sigma must be >= 0 and mu <= 700 (exp(mu) finite)"))
            }
            _ => Ok(()),
        }
    }

    /// One draw from `rng`.
    pub fn sample(&self, rng: &mut SplitMix64) -> f64 {
        match *self {
            Distribution::Normal { mean, sd } => mean + sd * rng.next_normal(),
            Distribution::Uniform { lo, hi } => lo + (hi - lo) * rng.next_f64(),
            Distribution::LogNormal { mu, sigma } => (mu + sigma * rng.next_normal()).exp(),
        }
    }
}

/// `n` equally spaced values from `lo` to `hi` inclusive (`n = 1`: `lo`, which must then equal
/// `hi`).
///
/// # Errors
/// [`SweepError::Parse`] naming the range for `n = 0`, non-finite ends, or `n = 1` with
/// `lo != hi`; [`SweepError::TooMany`] for `n` beyond [`MAX_VARIANTS`].
pub fn linspace(lo: f64, hi: f64, n: usize) -> Result<Vec<f64>, SweepError> {
    let bad = |reason: &str| SweepError::Parse {
        spec: format!("{lo}:{hi}:{n}"),
        reason: reason.to_string(),
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(bad("the ends must be finite"));
    }
    if n > MAX_VARIANTS {
        return Err(SweepError::TooMany {
            count: n as u128,
            max: MAX_VARIANTS,
        });
    }
    match n {
        0 => Err(bad("the count must be at least 1")),
        1 if lo != hi => Err(bad("a count of 1 needs lo = hi (or give the single value)")),
        1 => Ok(vec![lo]),
        _ => {
            let step = (hi - lo) / (n - 1) as f64;
            // The last value is hi exactly, not lo + (n - 1) step rounded.
            Ok((0..n)
                .map(|i| if i + 1 == n { hi } else { lo + step * i as f64 })
                .collect())
        }
    }
}

/// How one parameter varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamSpec {
    /// A list of values (a grid axis).
    Values(Vec<f64>),
    /// A distribution (Monte Carlo).
    Distribution(Distribution),
}

/// Parse `name=spec`, the command line's `--param`: `spec` is one value (`0.1`), a list
/// (`0.08,0.1,0.12`), a range `lo:hi:n` ([`linspace`]), or a distribution `normal(mean, sd)`,
/// `uniform(lo, hi)`, `lognormal(mu, sigma)`.
///
/// # Errors
/// [`SweepError::Parse`] naming the text and what is wrong; as [`linspace`] and
/// [`Distribution::validate`].
pub fn parse_param(text: &str) -> Result<(String, ParamSpec), SweepError> {
    let bad = |reason: String| SweepError::Parse {
        spec: text.to_string(),
        reason,
    };
    let Some((name, spec)) = text.split_once('=') else {
        return Err(bad(
            "expected name=values, e.g. m_p=0.08:0.12:5 or l=normal(0.5,0.01)".into(),
        ));
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(bad("the parameter name is empty".into()));
    }
    let spec = spec.trim();
    let number = |s: &str| -> Result<f64, SweepError> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| bad(format!("'{}' is not a number", s.trim())))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(format!("'{}' is not finite", s.trim())))
        }
    };
    if let Some(open) = spec.find('(') {
        let kind = spec[..open].trim().to_ascii_lowercase();
        let Some(args) = spec[open + 1..].strip_suffix(')') else {
            return Err(bad("a distribution ends with ')'".into()));
        };
        let args: Vec<&str> = args.split(',').collect();
        if args.len() != 2 {
            return Err(bad(format!(
                "{kind}(..) takes 2 arguments, got {}",
                args.len()
            )));
        }
        let (a, b) = (number(args[0])?, number(args[1])?);
        let d = match kind.as_str() {
            "normal" => Distribution::Normal { mean: a, sd: b },
            "uniform" => Distribution::Uniform { lo: a, hi: b },
            "lognormal" => Distribution::LogNormal { mu: a, sigma: b },
            other => {
                return Err(bad(format!(
                    "unknown distribution '{other}' (normal, uniform, lognormal)"
                )))
            }
        };
        d.validate(name)?;
        return Ok((name.to_string(), ParamSpec::Distribution(d)));
    }
    let values = if spec.contains(':') {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("a range is lo:hi:n".into()));
        }
        let n: usize = parts[2].trim().parse().map_err(|_| {
            bad(format!(
                "the count '{}' is not a whole number",
                parts[2].trim()
            ))
        })?;
        let (lo, hi) = (number(parts[0])?, number(parts[1])?);
        linspace(lo, hi, n).map_err(|e| match e {
            SweepError::Parse { reason, .. } => bad(reason),
            other => other,
        })?
    } else {
        if spec.is_empty() {
            return Err(bad("no values after '='".into()));
        }
        spec.split(',').map(number).collect::<Result<Vec<_>, _>>()?
    };
    Ok((name.to_string(), ParamSpec::Values(values)))
}

/// The variants' parameter names and values: row `k` is variant `first + k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantSet {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
    first: usize,
}

impl VariantSet {
    /// Variants `first, first + 1, ..` with the given rows (one value per name each), checked.
    ///
    /// # Errors
    /// [`SweepError::NoParameters`], [`SweepError::Duplicate`], [`SweepError::RowLength`],
    /// [`SweepError::NonFinite`], [`SweepError::TooMany`].
    pub fn new(names: Vec<String>, rows: Vec<Vec<f64>>, first: usize) -> Result<Self, SweepError> {
        check_names(names.iter().map(String::as_str))?;
        if rows.len() > MAX_VARIANTS {
            return Err(SweepError::TooMany {
                count: rows.len() as u128,
                max: MAX_VARIANTS,
            });
        }
        for (k, row) in rows.iter().enumerate() {
            if row.len() != names.len() {
                return Err(SweepError::RowLength {
                    index: first + k,
                    got: row.len(),
                    expected: names.len(),
                });
            }
            if let Some((j, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(SweepError::NonFinite {
                    name: names[j].clone(),
                    value: *v,
                });
            }
        }
        Ok(Self { names, rows, first })
    }

    /// The parameter names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The rows, one per variant.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// The index of the first variant.
    pub fn first(&self) -> usize {
        self.first
    }

    /// The number of variants.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The variants `range` (positions in this set) as a set of their own, keeping their
    /// indices: what one worker runs. A range past the end is cut to it.
    pub fn chunk(&self, range: std::ops::Range<usize>) -> VariantSet {
        let end = range.end.min(self.rows.len());
        let start = range.start.min(end);
        VariantSet {
            names: self.names.clone(),
            rows: self.rows[start..end].to_vec(),
            first: self.first + start,
        }
    }

    /// Variant `k`'s parameters as `name = value, ..` (for messages).
    pub fn describe(&self, k: usize) -> String {
        self.names
            .iter()
            .zip(&self.rows[k])
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn check_names<'a>(names: impl Iterator<Item = &'a str>) -> Result<(), SweepError> {
    let mut seen = BTreeSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(SweepError::Duplicate {
                name: n.to_string(),
            });
        }
    }
    if seen.is_empty() {
        return Err(SweepError::NoParameters);
    }
    Ok(())
}

/// The full factorial of per-parameter value lists. Variant order: the first parameter varies
/// slowest and the last fastest (nested loops in the order given, like `itertools.product`):
/// variant `k` takes, for parameter `j`, the value at position `(k / s_j) % n_j` with `s_j` the
/// product of the list lengths after `j`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    axes: Vec<(String, Vec<f64>)>,
    len: usize,
}

impl Grid {
    /// The grid of `axes`, checked.
    ///
    /// # Errors
    /// [`SweepError::NoParameters`], [`SweepError::Duplicate`], [`SweepError::EmptyValues`],
    /// [`SweepError::NonFinite`], [`SweepError::TooMany`] (the product is computed without
    /// overflow, before anything is allocated).
    pub fn new(axes: Vec<(String, Vec<f64>)>) -> Result<Self, SweepError> {
        check_names(axes.iter().map(|(n, _)| n.as_str()))?;
        let mut count: u128 = 1;
        for (name, values) in &axes {
            if values.is_empty() {
                return Err(SweepError::EmptyValues { name: name.clone() });
            }
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(SweepError::NonFinite {
                    name: name.clone(),
                    value: *v,
                });
            }
            count = count.saturating_mul(values.len() as u128);
        }
        if count > MAX_VARIANTS as u128 {
            return Err(SweepError::TooMany {
                count,
                max: MAX_VARIANTS,
            });
        }
        Ok(Self {
            axes,
            len: count as usize,
        })
    }

    /// The number of variants (the product of the list lengths).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (never: every list has a value).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The values of variant `k` (see the type's order).
    pub fn variant(&self, k: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.axes.len()];
        let mut rest = k;
        for (j, (_, values)) in self.axes.iter().enumerate().rev() {
            out[j] = values[rest % values.len()];
            rest /= values.len();
        }
        out
    }

    /// All the variants.
    pub fn variants(&self) -> VariantSet {
        VariantSet {
            names: self.axes.iter().map(|(n, _)| n.clone()).collect(),
            rows: (0..self.len).map(|k| self.variant(k)).collect(),
            first: 0,
        }
    }
}

/// A Monte Carlo draw: each parameter from its distribution, `samples` variants, seeded.
/// Variant `k` draws its parameters in the order given from its own stream
/// ([`SplitMix64::for_variant`]`(seed, k)`), so its values depend on the seed and `k` only.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    params: Vec<(String, Distribution)>,
    samples: usize,
    seed: u64,
}

impl MonteCarlo {
    /// The draw, checked.
    ///
    /// # Errors
    /// [`SweepError::NoParameters`], [`SweepError::Duplicate`],
    /// [`SweepError::InvalidDistribution`], [`SweepError::NoSamples`], [`SweepError::TooMany`].
    pub fn new(
        params: Vec<(String, Distribution)>,
        samples: usize,
        seed: u64,
    ) -> Result<Self, SweepError> {
        check_names(params.iter().map(|(n, _)| n.as_str()))?;
        for (name, d) in &params {
            d.validate(name)?;
        }
        if samples == 0 {
            return Err(SweepError::NoSamples { samples });
        }
        if samples > MAX_VARIANTS {
            return Err(SweepError::TooMany {
                count: samples as u128,
                max: MAX_VARIANTS,
            });
        }
        Ok(Self {
            params,
            samples,
            seed,
        })
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.samples
    }

    /// Whether there are none (never).
    pub fn is_empty(&self) -> bool {
        self.samples == 0
    }

    /// The values of variant `k`.
    pub fn variant(&self, k: usize) -> Vec<f64> {
        let mut rng = SplitMix64::for_variant(self.seed, k as u64);
        self.params
            .iter()
            .map(|(_, d)| d.sample(&mut rng))
            .collect()
    }

    /// All the variants.
    pub fn variants(&self) -> VariantSet {
        VariantSet {
            names: self.params.iter().map(|(n, _)| n.clone()).collect(),
            rows: (0..self.samples).map(|k| self.variant(k)).collect(),
            first: 0,
        }
    }
}

/// The variants of parameter specifications: a [`Grid`] when every parameter has a list of
/// values, a [`MonteCarlo`] draw of `samples` when every one has a distribution.
///
/// # Errors
/// [`SweepError::Mixed`] for lists mixed with distributions, or `samples` given for a grid;
/// [`SweepError::NoSamples`] for distributions without `samples`; as [`Grid::new`] and
/// [`MonteCarlo::new`].
pub fn variants_of(
    specs: Vec<(String, ParamSpec)>,
    samples: Option<usize>,
    seed: u64,
) -> Result<VariantSet, SweepError> {
    let first_dist = specs
        .iter()
        .find(|(_, s)| matches!(s, ParamSpec::Distribution(_)));
    if first_dist.is_none() {
        if let (Some(_), Some((name, _))) = (samples, specs.first()) {
            return Err(SweepError::Mixed {
                name: name.clone(),
                reason: "samples applies to a Monte Carlo run (distributions); a list of values makes a grid",
            });
        }
        // Every spec is a list here.
        let axes = specs
            .into_iter()
            .filter_map(|(n, s)| match s {
                ParamSpec::Values(v) => Some((n, v)),
                ParamSpec::Distribution(_) => None,
            })
            .collect();
        return Ok(Grid::new(axes)?.variants());
    }
    let mut params = Vec::with_capacity(specs.len());
    for (name, s) in specs {
        match s {
            ParamSpec::Distribution(d) => params.push((name, d)),
            ParamSpec::Values(_) => {
                return Err(SweepError::Mixed {
                    name,
                    reason: "a list of values cannot be mixed with distributions (a Monte Carlo run draws every parameter)",
                })
            }
        }
    }
    let samples = samples.ok_or(SweepError::NoSamples { samples: 0 })?;
    Ok(MonteCarlo::new(params, samples, seed)?.variants())
}
