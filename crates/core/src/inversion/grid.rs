//! Uniform time grids (sampling, the iteration's check grid), with a size limit.

use super::error::InversionError;

/// The most points a uniform grid may have (10^7).
pub const MAX_GRID_POINTS: usize = 10_000_000;

/// `a, a + dt, ..., b`: both ends always (the last point is `b` exactly; a last gap below
/// `dt/1000` is merged into the one before it). A single point when `a == b`.
///
/// # Errors
/// [`InversionError::InvalidOption`] for a bad `dt` or window, [`InversionError::GridTooLarge`]
/// beyond [`MAX_GRID_POINTS`].
pub fn uniform_grid(a: f64, b: f64, dt: f64) -> Result<Vec<f64>, InversionError> {
    named_grid(a, b, dt, "dt")
}

/// The checks of [`uniform_grid`] without building it (cheap: for a front end to refuse a `dt`
/// too fine for a window before the work that gives the grid its use). Returns the number of
/// intervals `floor((b - a) / dt)`.
///
/// # Errors
/// As [`uniform_grid`].
pub fn check_grid(a: f64, b: f64, dt: f64) -> Result<usize, InversionError> {
    grid_size(a, b, dt, "dt")
}

/// [`check_grid`] naming the option `name` that set `dt`.
fn grid_size(a: f64, b: f64, dt: f64, name: &'static str) -> Result<usize, InversionError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(InversionError::InvalidOption {
            name,
            value: dt,
            reason: "must be finite and > 0",
        });
    }
    for (which, v) in [("window start", a), ("window end", b)] {
        if !v.is_finite() {
            return Err(InversionError::InvalidOption {
                name: which,
                value: v,
                reason: "must be finite",
            });
        }
    }
    if b < a {
        return Err(InversionError::InvalidOption {
            name: "window end",
            value: b,
            reason: "must not precede the window start",
        });
    }
    let n = ((b - a) / dt).floor();
    if !(n.is_finite() && n < MAX_GRID_POINTS as f64) {
        return Err(InversionError::GridTooLarge {
            name,
            dt,
            t_start: a,
            t_end: b,
            points: n + 1.0,
        });
    }
    Ok(n as usize)
}

/// [`uniform_grid`] whose errors name the option `name` that set `dt`.
pub(crate) fn named_grid(
    a: f64,
    b: f64,
    dt: f64,
    name: &'static str,
) -> Result<Vec<f64>, InversionError> {
    let n = grid_size(a, b, dt, name)?;
    let mut v: Vec<f64> = (0..=n).map(|i| a + i as f64 * dt).collect();
    if n == 0 {
        if b > a {
            v.push(b);
        }
    } else if b - v[n] > 1e-3 * dt {
        v.push(b);
    } else {
        v[n] = b;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_keep_both_ends() {
        assert_eq!(
            uniform_grid(0.0, 3.0, 1.0).unwrap(),
            vec![0.0, 1.0, 2.0, 3.0]
        );
        assert_eq!(uniform_grid(0.0, 3.0, 2500.0).unwrap(), vec![0.0, 3.0]);
        assert_eq!(uniform_grid(0.0, 1e-9, 1.0).unwrap(), vec![0.0, 1e-9]);
        assert_eq!(uniform_grid(1.0, 1.0, 0.1).unwrap(), vec![1.0]);
        let g = uniform_grid(0.0, 1.0, 0.3).unwrap();
        assert_eq!(g.first(), Some(&0.0));
        assert_eq!(g.last(), Some(&1.0));
        // A sliver below dt/1000 is merged.
        let g = uniform_grid(0.0, 1.0 + 1e-7, 0.25).unwrap();
        assert_eq!(g.len(), 5);
        assert_eq!(g[4], 1.0 + 1e-7);
    }

    #[test]
    fn bad_grids_name_what_is_wrong() {
        assert!(matches!(
            named_grid(0.0, 1.0, 0.0, "check_dt"),
            Err(InversionError::InvalidOption {
                name: "check_dt",
                ..
            })
        ));
        let e = named_grid(-1e6, 1e6, 1e-3, "check_dt").unwrap_err();
        assert!(matches!(
            e,
            InversionError::GridTooLarge {
                name: "check_dt",
                ..
            }
        ));
        let msg = e.to_string();
        assert!(msg.contains("check_dt") && msg.contains("window"), "{msg}");
        assert!(matches!(
            uniform_grid(1.0, 0.0, 0.1),
            Err(InversionError::InvalidOption {
                name: "window end",
                ..
            })
        ));
    }
}
