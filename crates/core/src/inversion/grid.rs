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

/// The round grid `k dt` covering `[a, b]`: from the last multiple of `dt` at or before `a` to
/// the first at or after `b` (a multiple within `1e-9 dt` of an end counts as that end), so that
/// a controller sampling at `t = k dt` reads its own instants. Each time is `k / (1/dt)` when
/// `1/dt` is a whole number (`dt = 1e-3`: `t = 1.259`, not `1.2590000000000001`), else
/// `k dt`. A single point when `a == b` is a multiple of `dt`.
///
/// # Errors
/// As [`uniform_grid`].
pub fn round_grid(a: f64, b: f64, dt: f64) -> Result<Vec<f64>, InversionError> {
    grid_size(a, b, dt, "dt")?;
    let snap = |x: f64, up: bool| {
        let k = x / dt;
        let r = k.round();
        if (k - r).abs() <= 1e-9 * r.abs().max(1.0) {
            r
        } else if up {
            k.ceil()
        } else {
            k.floor()
        }
    };
    let (first, last) = (snap(a, false), snap(b, true));
    // Exact integers in f64 up to 2^53; the size check bounds the count.
    if !(first.abs() < 4e15 && last.abs() < 4e15 && last - first < MAX_GRID_POINTS as f64) {
        return Err(InversionError::GridTooLarge {
            name: "dt",
            dt,
            t_start: a,
            t_end: b,
            points: last - first + 1.0,
        });
    }
    let per_second = (1.0 / dt).round();
    let divide = per_second >= 1.0 && (1.0 / dt - per_second).abs() <= 1e-9 * per_second;
    Ok((first as i64..=last as i64)
        .map(|k| {
            if divide {
                k as f64 / per_second
            } else {
                k as f64 * dt
            }
        })
        .collect())
}

/// Whether `times` is the uniform grid `a, a + dt, .., b` itself (as [`uniform_grid`] builds it):
/// the check grid on which an inverse's `u_max` is defined, when `dt` is its `check_dt`. The
/// ends are compared first, so a grid that is not it costs no second grid.
pub(crate) fn is_uniform_grid(times: &[f64], a: f64, b: f64, dt: f64) -> bool {
    times.first() == Some(&a)
        && times.last() == Some(&b)
        && uniform_grid(a, b, dt).is_ok_and(|g| g == times)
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
    fn a_round_grid_is_on_multiples_of_dt_and_covers_the_range() {
        // The robot's output window starts at -1.2587 s: by hand, 1e-3 s from -1.259 to 3.701.
        let g = round_grid(-1.2587, 3.7003, 1e-3).unwrap();
        assert_eq!(g.first(), Some(&-1.259));
        assert_eq!(g.last(), Some(&3.701));
        assert_eq!(g.len(), 4961);
        assert_eq!(g[1259], 0.0);
        assert_eq!(g[2259], 1.0);
        assert!(g.windows(2).all(|w| ((w[1] - w[0]) - 1e-3).abs() < 1e-15));
        // Printed as the user wrote them.
        assert_eq!(format!("{}", g[2518]), "1.259");
        // Ends on the grid stay ends (within 1e-9 of a step), also from rounding.
        assert_eq!(round_grid(0.0, 0.3, 0.1).unwrap(), vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(round_grid(0.3, 0.1 + 0.2, 0.1).unwrap(), vec![0.3]);
        // A dt that is not 1/N: k dt.
        let g = round_grid(0.5, 2.0, 0.75).unwrap();
        assert_eq!(g, vec![0.0, 0.75, 1.5, 2.25]);
        assert!(round_grid(0.0, 1.0, 0.0).is_err());
        assert!(round_grid(0.0, 1e9, 1e-3).is_err());
        assert!(round_grid(1.0, 0.0, 0.1).is_err());
        // The check grid is recognised bit for bit: the uniform grid itself, not the round
        // grid of the same window (k / 1000 and 0 + k 1e-3 differ in the last bit), nor a
        // window starting off the grid.
        let check = uniform_grid(0.0, 3.0, 1e-3).unwrap();
        assert!(is_uniform_grid(&check, 0.0, 3.0, 1e-3));
        let paper = round_grid(0.0, 3.0, 1e-3).unwrap();
        assert_eq!(paper.len(), 3001);
        assert!(!is_uniform_grid(&paper, 0.0, 3.0, 1e-3));
        let robot = round_grid(-1.2587, 3.7003, 1e-3).unwrap();
        assert!(!is_uniform_grid(&robot, -1.2587, 3.7003, 1e-3));
        assert!(!is_uniform_grid(&check, 0.0, 3.0, 0.0));
    }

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
