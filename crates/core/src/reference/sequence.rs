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

/// The samples `y[0], y[1], ..` of a CSV text, for a sequence of sample time `dt`.
///
/// Blank lines and lines starting with `#` are skipped; fields are separated by commas (or, on
/// a line without one, by white space). The first line is a header when any of its fields is
/// not a number. The samples are:
/// - the only column, with or without a header;
/// - with a header, the column named `y` or `y_d` (as `stinv invert` writes it; a header with
///   both is refused, as it does not say which is meant); a column named `t` (or `time`) is
///   then checked: its times must be `t = (k0 + k) dt` for a whole `k0 >= 0` (to `1e-6 dt`),
///   and `k0` copies of the first sample are put in front (the sequence holds `y[0]` before its
///   first sample anyway), so that sample `k` is at `t = k dt`. Only these two columns must
///   hold numbers.
///
/// # Errors
/// [`ReferenceError::SamplesCsv`] naming the line and what is wrong (a field read that is not
/// a number, a row of another width, several columns without a header naming `y`, both `y`
/// and `y_d`, a time off the grid or before 0), or no sample at all.
pub fn parse_sequence_csv(text: &str, dt: f64) -> Result<Vec<f64>, ReferenceError> {
    let bad = |line: usize, message: String| ReferenceError::SamplesCsv { line, message };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let fields = |l: &str| -> Vec<String> {
        if l.contains(',') {
            l.split(',').map(|f| f.trim().to_string()).collect()
        } else {
            l.split_whitespace().map(str::to_string).collect()
        }
    };
    let Some((first_line, first)) = rows.next() else {
        return Err(bad(1, "no samples".into()));
    };
    let head = fields(first);
    let header = head.iter().any(|f| f.parse::<f64>().is_err());
    let width = head.len();
    let (y_col, t_col) = if header {
        let names: Vec<String> = head.iter().map(|f| f.to_ascii_lowercase()).collect();
        let find = |n: &str| names.iter().position(|x| x == n);
        let t = find("t").or_else(|| find("time"));
        let y = match (find("y"), find("y_d")) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    first_line,
                    "both a column y and a column y_d: which is the desired output? Keep one"
                        .into(),
                ))
            }
            (Some(y), None) | (None, Some(y)) => Some(y),
            (None, None) if width == 1 && t.is_none() => Some(0),
            (None, None) => None,
        };
        let Some(y) = y else {
            return Err(bad(
                first_line,
                format!("no column named y (or y_d) among {head:?}"),
            ));
        };
        (y, t)
    } else if width == 1 {
        (0, None)
    } else {
        return Err(bad(
            first_line,
            format!(
                "{width} columns without a header: name them (a column y, and t for the times)"
            ),
        ));
    };
    let number = |line: usize, v: &str| -> Result<f64, ReferenceError> {
        v.parse::<f64>()
            .map_err(|_| bad(line, format!("'{v}' is not a number")))
    };
    let mut values = Vec::new();
    let mut times = Vec::new();
    let body = (!header)
        .then_some((first_line, first))
        .into_iter()
        .chain(rows);
    for (line, l) in body {
        let f = fields(l);
        if f.len() != width {
            return Err(bad(
                line,
                format!("{} fields where the first row has {width}", f.len()),
            ));
        }
        // Only the columns read are numbers; others may be empty (a diverged baseline).
        values.push(number(line, &f[y_col])?);
        if let Some(tc) = t_col {
            times.push((line, number(line, &f[tc])?));
        }
        if values.len() > MAX_SEQUENCE {
            return Err(bad(line, "more than 1e8 samples".into()));
        }
    }
    if values.is_empty() {
        return Err(bad(first_line, "a header and no samples".into()));
    }
    if let Some(&(line0, t0)) = times.first() {
        let k0 = (t0 / dt).round();
        let off = (t0 - k0 * dt).abs();
        if off.is_nan() || off > 1e-6 * dt {
            return Err(bad(
                line0,
                format!("t = {t0} is not a whole number of dt = {dt}: sample k is at t = k dt"),
            ));
        }
        if k0 < 0.0 {
            return Err(bad(
                line0,
                format!("t = {t0} is before t = 0: a sequence's first sample is at k = 0 (y is held at its first value before it, so start the file at t = 0 or later)"),
            ));
        }
        if k0 + values.len() as f64 > MAX_SEQUENCE as f64 {
            return Err(bad(
                line0,
                format!("t = {t0} puts {k0} holds before the samples: more than 1e8 in all"),
            ));
        }
        for (k, &(line, t)) in times.iter().enumerate() {
            let want = (k0 + k as f64) * dt;
            if (t - want).abs() > 1e-6 * dt {
                return Err(bad(
                    line,
                    format!("t = {t} where the samples' grid of dt = {dt} has {want}"),
                ));
            }
        }
        if k0 > 0.0 {
            let mut padded = vec![values[0]; k0 as usize];
            padded.extend(values);
            values = padded;
        }
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_samples_by_column_with_times_checked() {
        // One bare column; comments and blank lines skipped.
        let v = parse_sequence_csv("# y\n0\n\n0.5\n1.0\n", 0.1).unwrap();
        assert_eq!(v, vec![0.0, 0.5, 1.0]);
        // `stinv invert`'s own CSV: t, y_d, states, u_d; times from 0.2 put two holds first.
        let text = "t,y_d,x0,u_d\n0.2,0.0,9,9\n0.3,0.25,9,9\n0.4,1.0,9,9\n";
        let v = parse_sequence_csv(text, 0.1).unwrap();
        assert_eq!(v, vec![0.0, 0.0, 0.0, 0.25, 1.0]);
        // White space separated, a column named y beside t.
        let v = parse_sequence_csv("t y\n0 1\n0.01 2\n", 0.01).unwrap();
        assert_eq!(v, vec![1.0, 2.0]);
        let err = |text: &str| parse_sequence_csv(text, 0.1).unwrap_err().to_string();
        assert!(err("y\n0\nabc\n").contains("line 3: 'abc' is not a number"));
        assert!(err("0,1\n1,2\n").contains("2 columns without a header"));
        assert!(err("a,b\n0,1\n").contains("no column named y"));
        assert!(err("t,y\n0,0\n0.15,1\n").contains("line 3: t = 0.15"));
        assert!(err("t,y\n-0.1,0\n").contains("t = -0.1 is before t = 0"));
        assert!(err("t,y\n0.05,0\n").contains("t = 0.05 is not a whole number"));
        assert!(err("t,y,y_d\n0,0,0\n").contains("both a column y and a column y_d"));
        assert!(err("t\n0\n").contains("no column named y"));
        // A byte-order mark, `time` for the times, empty cells in columns not read.
        let v = parse_sequence_csv("\u{feff}time,y_d,u_zpetc\n0.1,0.5,\n0.2,1.0,\n", 0.1).unwrap();
        assert_eq!(v, vec![0.5, 0.5, 1.0]);
        assert!(err("y\n0\n1,2\n").contains("line 3: 2 fields"));
        assert!(err("# nothing\n").contains("no samples"));
        assert!(err("y\n").contains("a header and no samples"));
    }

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
