//! Short display of numbers in error messages: a value the user typed is echoed in its
//! shortest round-trip form, in scientific notation when it is very large or very small
//! (`1e-320`, not a 320-digit decimal).

use std::fmt;

/// `f64` displayed shortly: plain for `1e-4 <= |v| < 1e7` (and zero), scientific otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if !v.is_finite() || a == 0.0 || (1e-4..1e7).contains(&a) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Short;

    #[test]
    fn extremes_are_scientific_and_round_trip() {
        assert_eq!(Short(1e-320).to_string(), "1e-320");
        assert_eq!(Short(1e-30).to_string(), "1e-30");
        assert_eq!(Short(-2.5e300).to_string(), "-2.5e300");
        assert_eq!(Short(0.5).to_string(), "0.5");
        assert_eq!(Short(30300.0).to_string(), "30300");
        assert_eq!(Short(f64::NAN).to_string(), "NaN");
        assert_eq!(Short(0.0).to_string(), "0");
        for v in [1.2345678901234567e-9, 3.0e12, 1e-4, 9.999e6] {
            assert_eq!(Short(v).to_string().parse::<f64>().unwrap(), v);
        }
    }
}
