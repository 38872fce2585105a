//! The coefficients of a continuous linear plant as sweep parameters.
//!
//! A linear plant takes no `[plant]` overrides: a variant is the `[system]` table itself with
//! coefficients changed. The names are those of the table's entries: `num[i]` and `den[i]`
//! (highest power first, from 0) for a transfer function, `A[i][j]`, `B[i]`, `C[i]` and `D` for
//! the matrices, and `gain`, a factor on the output (the numerator, or `C` and `D`), applied
//! after the coefficients: the variant `gain = k` is the plant `k G`.

use crate::config::{LinearSection, VectorSpec};

/// The name of the output gain.
pub(super) const GAIN: &str = "gain";

/// The names `section` takes, and a short description of them for messages.
pub(super) fn coefficient_names(section: &LinearSection) -> (Vec<String>, String) {
    let mut names = vec![GAIN.to_string()];
    let mut describe = vec![GAIN.to_string()];
    let mut list = |name: &str, len: usize, names: &mut Vec<String>| {
        names.extend((0..len).map(|i| format!("{name}[{i}]")));
        if len > 0 {
            describe.push(format!("{name}[0..{}]", len - 1));
        }
    };
    if let Some(num) = &section.num {
        list("num", num.len(), &mut names);
    }
    if let Some(den) = &section.den {
        list("den", den.len(), &mut names);
    }
    if let Some(b) = vector(&section.b) {
        list("B", b.len(), &mut names);
    }
    if let Some(c) = vector(&section.c) {
        list("C", c.len(), &mut names);
    }
    if let Some(a) = &section.a {
        for (i, row) in a.iter().enumerate() {
            names.extend((0..row.len()).map(|j| format!("A[{i}][{j}]")));
        }
        if let Some(cols) = a.first().map(Vec::len).filter(|&c| c > 0) {
            describe.push(format!("A[0..{}][0..{}]", a.len() - 1, cols - 1));
        }
    }
    if section.a.is_some() || section.b.is_some() || section.c.is_some() {
        names.push("D".into());
        describe.push("D".into());
    }
    (names, describe.join(", "))
}

/// The values of a column `B` or row `C` (`None` when absent or not a vector).
fn vector(v: &Option<VectorSpec>) -> Option<Vec<f64>> {
    v.as_ref().and_then(|v| v.values("B/C").ok())
}

/// `(name, position)` of `num[3]`, or `(name, i, j)` of `A[1][2]`.
fn index_of(name: &str) -> Option<(&str, usize, Option<usize>)> {
    let (head, rest) = name.split_once('[')?;
    let (first, rest) = rest.split_once(']')?;
    let i = first.parse().ok()?;
    if rest.is_empty() {
        return Some((head, i, None));
    }
    let second = rest.strip_prefix('[')?.strip_suffix(']')?;
    Some((head, i, Some(second.parse().ok()?)))
}

/// `section` with the coefficients `names[k] = values[k]`, then the gain. Names not of the
/// section are left alone (they are checked against [`coefficient_names`] before).
pub(super) fn with_coefficients(
    section: &LinearSection,
    names: &[String],
    values: &[f64],
) -> LinearSection {
    let mut s = section.clone();
    let mut gain = None;
    let mut b = vector(&s.b);
    let mut c = vector(&s.c);
    for (name, &value) in names.iter().zip(values) {
        let slot: Option<&mut f64> = match (name.as_str(), index_of(name)) {
            (GAIN, _) => {
                gain = Some(value);
                None
            }
            ("D", _) => Some(s.d.get_or_insert(0.0)),
            (_, Some(("num", i, None))) => s.num.as_mut().and_then(|v| v.get_mut(i)),
            (_, Some(("den", i, None))) => s.den.as_mut().and_then(|v| v.get_mut(i)),
            (_, Some(("B", i, None))) => b.as_mut().and_then(|v| v.get_mut(i)),
            (_, Some(("C", i, None))) => c.as_mut().and_then(|v| v.get_mut(i)),
            (_, Some(("A", i, Some(j)))) => {
                s.a.as_mut()
                    .and_then(|a| a.get_mut(i))
                    .and_then(|r| r.get_mut(j))
            }
            _ => None,
        };
        if let Some(slot) = slot {
            *slot = value;
        }
    }
    if let Some(k) = gain {
        if let Some(num) = s.num.as_mut() {
            num.iter_mut().for_each(|v| *v *= k);
        }
        if let Some(c) = c.as_mut() {
            c.iter_mut().for_each(|v| *v *= k);
        }
        if let Some(d) = s.d.as_mut() {
            *d *= k;
        }
    }
    if s.b.is_some() {
        s.b = b.map(VectorSpec::Flat);
    }
    if s.c.is_some() {
        s.c = c.map(VectorSpec::Flat);
    }
    s
}

/// The order of a transfer function's denominator: its degree once the leading zeros are
/// dropped (as the plant's construction drops them), `None` for a state-space section.
fn tf_order(section: &LinearSection) -> Option<usize> {
    let den = section.den.as_ref()?;
    let first = den.iter().position(|&c| c != 0.0).unwrap_or(den.len());
    Some((den.len() - first).saturating_sub(1))
}

/// Why `varied` is not a variant of `nominal`'s plant: a transfer function whose leading
/// denominator coefficient vanishes would be built as a plant of lower order (fewer states;
/// one whose leading zero becomes non-zero, of higher order), which neither the nominal
/// inverse nor the feedback fits; `None` when it keeps the order. The text names the
/// coefficient and both orders.
pub(super) fn order_change(nominal: &LinearSection, varied: &LinearSection) -> Option<String> {
    let (n, m) = (tf_order(nominal)?, tf_order(varied)?);
    if m == n {
        return None;
    }
    let lead = |s: &LinearSection| {
        s.den
            .as_deref()
            .and_then(|d| d.iter().position(|&c| c != 0.0))
            .unwrap_or(0)
    };
    // The coefficient that changed the order: the nominal leading one that vanished, or the
    // variant's new leading one.
    let at = if m < n { lead(nominal) } else { lead(varied) };
    let value = varied
        .den
        .as_deref()
        .and_then(|d| d.get(at))
        .copied()
        .unwrap_or(0.0);
    let what = if m < n {
        "makes the denominator's leading coefficient vanish"
    } else {
        "gives the denominator a new leading coefficient"
    };
    Some(format!(
        "den[{at}] = {value} {what}: the plant would be of order {m}, not {n} (a different plant with other states, which the nominal inverse and the feedback do not fit)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_their_slots() {
        let tf = LinearSection {
            num: Some(vec![-1.0, 1.0]),
            den: Some(vec![1.0, 6.0, 11.0, 6.0]),
            ..LinearSection::default()
        };
        let (names, describe) = coefficient_names(&tf);
        assert_eq!(
            names,
            ["gain", "num[0]", "num[1]", "den[0]", "den[1]", "den[2]", "den[3]"]
        );
        assert_eq!(describe, "gain, num[0..1], den[0..3]");
        let v = with_coefficients(
            &tf,
            &["gain".into(), "den[2]".into(), "num[1]".into()],
            &[2.0, 12.0, 3.0],
        );
        // The gain after the coefficients: 2 (-s + 3).
        assert_eq!(v.num, Some(vec![-2.0, 6.0]));
        assert_eq!(v.den, Some(vec![1.0, 6.0, 12.0, 6.0]));
        let ss = LinearSection {
            a: Some(vec![vec![0.0, 1.0], vec![-2.0, -3.0]]),
            b: Some(VectorSpec::Nested(vec![vec![0.0], vec![1.0]])),
            c: Some(VectorSpec::Flat(vec![1.0, -1.0])),
            ..LinearSection::default()
        };
        let (names, _) = coefficient_names(&ss);
        assert!(names.contains(&"A[1][0]".to_string()) && names.contains(&"D".to_string()));
        let v = with_coefficients(
            &ss,
            &["A[1][0]".into(), "B[1]".into(), "gain".into()],
            &[-5.0, 2.0, 0.5],
        );
        assert_eq!(v.a.unwrap()[1], [-5.0, -3.0]);
        assert_eq!(v.b, Some(VectorSpec::Flat(vec![0.0, 2.0])));
        assert_eq!(v.c, Some(VectorSpec::Flat(vec![0.5, -0.5])));
        assert_eq!(index_of("A[1][2]"), Some(("A", 1, Some(2))));
        // A vanishing leading coefficient lowers the order (3 to 2) and is named; any other
        // zero coefficient keeps it.
        let lower = with_coefficients(&tf, &["den[0]".into()], &[0.0]);
        let why = order_change(&tf, &lower).unwrap();
        assert!(
            why.contains("den[0] = 0") && why.contains("order 2, not 3"),
            "{why}"
        );
        let same = with_coefficients(&tf, &["den[3]".into()], &[0.0]);
        assert_eq!(order_change(&tf, &same), None);
        assert_eq!(order_change(&ss, &ss), None);
        assert_eq!(index_of("A[1]x"), None);
    }
}
