//! A pure delay `e^{-s T}` in a transfer function: a Padé approximation of a chosen order in
//! continuous time (stated as such: it adds `order` right-half-plane zeros near `2 order / T`),
//! exact in discrete time (`z^{-d}` with `d = T / dt` samples).

use super::{poly, LinearError};

/// The highest Padé order accepted (the coefficients of higher orders lose digits to
/// cancellation in `f64`).
pub const MAX_PADE_ORDER: usize = 10;

/// The Padé order used when a delay is given without one.
pub const DEFAULT_PADE_ORDER: usize = 2;

/// The `[N/N]` Padé approximation of `e^{-s T}`: `(num, den)`, highest power first, with
/// `den = sum_k c_k (s T)^k`, `c_k = (2N - k)! N! / ((2N)! k! (N - k)!)`, and `num(s) = den(-s)`
/// (an all-pass: `|e^{-j w T}| = 1` is kept exactly). `N = 1` is `(1 - s T/2)/(1 + s T/2)`.
///
/// # Errors
/// [`LinearError::InvalidDelay`] for a delay that is not finite and positive, or an order
/// outside `1..=MAX_PADE_ORDER`.
pub fn pade(delay: f64, order: usize) -> Result<(Vec<f64>, Vec<f64>), LinearError> {
    check_delay(delay)?;
    if order == 0 || order > MAX_PADE_ORDER {
        return Err(LinearError::InvalidDelay {
            value: delay,
            reason: format!("pade_order = {order} must be 1 to {MAX_PADE_ORDER}"),
        });
    }
    // c_0 = 1, c_{k+1} = c_k (N - k) / ((2N - k)(k + 1)), times T per power.
    let n = order as f64;
    let mut c = vec![1.0];
    for k in 0..order {
        let kf = k as f64;
        let next = c[k] * (n - kf) / ((2.0 * n - kf) * (kf + 1.0)) * delay;
        c.push(next);
    }
    let den: Vec<f64> = c.iter().rev().copied().collect();
    let num: Vec<f64> = c
        .iter()
        .enumerate()
        .rev()
        .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
        .collect();
    Ok((num, den))
}

fn check_delay(delay: f64) -> Result<(), LinearError> {
    if delay.is_finite() && delay > 0.0 {
        Ok(())
    } else {
        Err(LinearError::InvalidDelay {
            value: delay,
            reason: "a delay must be finite and positive".into(),
        })
    }
}

/// `num / den` in series with the delay `T`: the Padé factor of `order` in continuous time
/// (`dt = None`), `z^{-d}` in discrete time, where `T` must be a whole number `d` of samples.
///
/// # Errors
/// As [`pade`]; [`LinearError::InvalidDelay`] for a discrete delay that is not a multiple of
/// `dt` (to 1e-9 of a sample), or a Padé order given for a discrete plant.
pub fn with_delay(
    num: &[f64],
    den: &[f64],
    delay: f64,
    order: Option<usize>,
    dt: Option<f64>,
) -> Result<(Vec<f64>, Vec<f64>), LinearError> {
    check_delay(delay)?;
    match dt {
        None => {
            let (pn, pd) = pade(delay, order.unwrap_or(DEFAULT_PADE_ORDER))?;
            Ok((poly::mul(num, &pn), poly::mul(den, &pd)))
        }
        Some(dt) => {
            if order.is_some() {
                return Err(LinearError::InvalidDelay {
                    value: delay,
                    reason:
                        "pade_order applies to continuous plants only (a discrete delay is exact)"
                            .into(),
                });
            }
            let samples = delay / dt;
            let d = samples.round();
            if (samples - d).abs() > 1e-9 * samples.max(1.0) || d < 1.0 {
                return Err(LinearError::InvalidDelay {
                    value: delay,
                    reason: format!(
                        "a discrete delay must be a whole number of samples (delay / dt = {samples})"
                    ),
                });
            }
            let mut den = den.to_vec();
            den.extend(std::iter::repeat_n(0.0, d as usize));
            Ok((num.to_vec(), den))
        }
    }
}

/// `num / den` with an optional delay: [`with_delay`] when `delay` is given, the transfer
/// function itself when not. The one reading of a front end's `delay` and `pade_order`
/// (TOML `[system]`, Python `LinearSystem.from_tf`).
///
/// # Errors
/// As [`with_delay`]; [`LinearError::PadeOrderWithoutDelay`] for an order without a delay.
pub fn delayed(
    num: &[f64],
    den: &[f64],
    delay: Option<f64>,
    order: Option<usize>,
    dt: Option<f64>,
) -> Result<(Vec<f64>, Vec<f64>), LinearError> {
    match (delay, order) {
        (Some(delay), _) => with_delay(num, den, delay, order, dt),
        (None, Some(order)) => Err(LinearError::PadeOrderWithoutDelay { order }),
        (None, None) => Ok((num.to_vec(), den.to_vec())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_coefficients_by_hand() {
        // N = 1: (1 - sT/2)/(1 + sT/2); N = 2: (1 - sT/2 + (sT)^2/12)/(1 + sT/2 + (sT)^2/12).
        let (n1, d1) = pade(0.2, 1).unwrap();
        assert_eq!(d1, vec![0.1, 1.0]);
        assert_eq!(n1, vec![-0.1, 1.0]);
        let (n2, d2) = pade(0.2, 2).unwrap();
        let t = 0.2f64;
        for (got, want) in d2.iter().zip([t * t / 12.0, t / 2.0, 1.0]) {
            assert!((got - want).abs() < 1e-16, "{d2:?}");
        }
        for (got, want) in n2.iter().zip([t * t / 12.0, -t / 2.0, 1.0]) {
            assert!((got - want).abs() < 1e-16, "{n2:?}");
        }
    }

    #[test]
    fn pade_matches_the_delay_at_low_frequency() {
        // The phase of e^{-j w T} is -w T; order N is accurate to (w T)^(2N+1).
        let t = 1e-3;
        for order in 1..=MAX_PADE_ORDER {
            let (num, den) = pade(t, order).unwrap();
            let w = 0.5 / t;
            let eval = |p: &[f64]| {
                // p(j w) as (re, im), highest power first.
                p.iter()
                    .fold((0.0f64, 0.0f64), |(re, im), c| (-im * w + c, re * w))
            };
            let (nr, ni) = eval(&num);
            let (dr, di) = eval(&den);
            let phase = ni.atan2(nr) - di.atan2(dr);
            let gain = nr.hypot(ni) / dr.hypot(di);
            assert!((gain - 1.0).abs() < 1e-13, "order {order}: |G| = {gain}");
            let bound = 0.5f64.powi(2 * order as i32 + 1);
            assert!(
                (phase + w * t).abs() < bound,
                "order {order}: phase {phase}"
            );
        }
    }

    #[test]
    fn bad_delays_are_named() {
        for (delay, order, dt) in [
            (0.0, None, None),
            (f64::NAN, None, None),
            (1e-3, Some(0), None),
            (1e-3, Some(11), None),
            (1.5e-3, None, Some(1e-3)),
            (2e-3, Some(2), Some(1e-3)),
        ] {
            let e = with_delay(&[1.0], &[1.0, 1.0], delay, order, dt).unwrap_err();
            assert!(matches!(e, LinearError::InvalidDelay { .. }), "{e}");
        }
        let (num, den) = with_delay(&[1.0], &[1.0, -0.5], 3e-3, None, Some(1e-3)).unwrap();
        assert_eq!((num, den), (vec![1.0], vec![1.0, -0.5, 0.0, 0.0, 0.0]));
    }

    #[test]
    fn an_order_without_a_delay_is_named() {
        let e = delayed(&[1.0], &[1.0, 1.0], None, Some(3), None).unwrap_err();
        assert_eq!(e, LinearError::PadeOrderWithoutDelay { order: 3 });
        assert!(e.to_string().contains("pade_order = 3"), "{e}");
        let (n, d) = delayed(&[1.0], &[1.0, 1.0], None, None, None).unwrap();
        assert_eq!((n, d), (vec![1.0], vec![1.0, 1.0]));
        // With a delay: the same as with_delay.
        assert_eq!(
            delayed(&[1.0], &[1.0, 1.0], Some(0.1), Some(1), None).unwrap(),
            with_delay(&[1.0], &[1.0, 1.0], 0.1, Some(1), None).unwrap()
        );
    }
}
