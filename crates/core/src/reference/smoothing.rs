//! Smoothing of noisy samples before the spline: the Whittaker-Henderson smoother.
//!
//! Given samples `(t_i, y_i)`, the smoothed values `z` minimise
//!
//! ```text
//! sum_i (z_i - y_i)^2 + lambda sum_j (6 h^3 z[t_j, .., t_j+3])^2
//! ```
//!
//! where `z[t_j, .., t_j+3]` is the third divided difference and `h` the mean sample spacing
//! (on a uniform grid the penalty is the classic third difference `(Delta^3 z)_j`). The normal
//! equations `(I + lambda D^T D) z = y` are banded (seven diagonals) and symmetric positive
//! definite: one banded Cholesky factorisation, `O(n)`. Quadratics pass unchanged (their third
//! differences vanish); as `lambda` grows the result tends to the least-squares quadratic (weights
//! above [`MAX_LAMBDA`] are refused: the normal equations lose accuracy). On a
//! uniform grid, components of period `P` samples are attenuated by
//! `1 / (1 + lambda (2 sin(pi / P))^6)`: `lambda = 1e4` halves a period of about 29 samples.

use super::ReferenceError;

/// The largest weight accepted: the normal equations square the conditioning, and beyond
/// `1e10` the solution's error passes `1e-6` of the data (measured against a least-squares
/// solve on 201 samples).
pub const MAX_LAMBDA: f64 = 1e10;

/// The smoothed values of `y` at the times `t` (strictly increasing, checked by the caller),
/// with the weight `lambda >= 0` (0 returns `y`).
///
/// # Errors
/// [`ReferenceError::OutOfRange`] for a negative or non-finite `lambda`.
pub fn whittaker(t: &[f64], y: &[f64], lambda: f64) -> Result<Vec<f64>, ReferenceError> {
    if !(lambda.is_finite() && (0.0..=MAX_LAMBDA).contains(&lambda)) {
        return Err(ReferenceError::OutOfRange {
            name: "smoothing",
            value: lambda,
            reason: "must be from 0 to 1e10 (the normal equations lose accuracy beyond)",
        });
    }
    let n = y.len();
    if lambda == 0.0 || n < 4 {
        return Ok(y.to_vec());
    }
    let h = (t[n - 1] - t[0]) / (n - 1) as f64;
    // The rows of D: 6 h^3 times the third divided difference on t_j .. t_j+3.
    let rows: Vec<[f64; 4]> = (0..n - 3)
        .map(|j| {
            let mut w = [0.0; 4];
            for (a, wa) in w.iter_mut().enumerate() {
                let mut denom = 1.0;
                for b in 0..4 {
                    if b != a {
                        denom *= t[j + a] - t[j + b];
                    }
                }
                *wa = 6.0 * h * h * h / denom;
            }
            w
        })
        .collect();
    // A = I + lambda D^T D, lower band: band[i][k] = A[i][i - k], k = 0..=3.
    let mut band = vec![[0.0f64; 4]; n];
    for b in band.iter_mut() {
        b[0] = 1.0;
    }
    for (j, w) in rows.iter().enumerate() {
        for a in 0..4 {
            for b in 0..=a {
                band[j + a][a - b] += lambda * w[a] * w[b];
            }
        }
    }
    // Banded Cholesky A = L L^T, in place (L's band in `band`).
    for i in 0..n {
        if i % 65_536 == 65_535 && super::interrupted() {
            return Err(ReferenceError::Interrupted);
        }
        for k in (1..=3.min(i)).rev() {
            // L[i][i-k] = (A[i][i-k] - sum_{m > k} L[i][i-m] L[i-k][i-m]) / L[i-k][i-k]
            let col = i - k;
            let mut s = band[i][k];
            for m in k + 1..=3.min(i) {
                s -= band[i][m] * band[col][m - k];
            }
            band[i][k] = s / band[col][0];
        }
        let d = band[i][0] - band[i][1..=3.min(i)].iter().map(|l| l * l).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            // Rounding made the (positive definite) matrix lose definiteness.
            return Err(ReferenceError::OutOfRange {
                name: "smoothing",
                value: lambda,
                reason: "too large for these samples: the smoothing system lost definiteness",
            });
        }
        band[i][0] = d.sqrt();
    }
    // Forward and back substitution.
    let mut z = y.to_vec();
    for i in 0..n {
        let mut s = z[i];
        for m in 1..=3.min(i) {
            s -= band[i][m] * z[i - m];
        }
        z[i] = s / band[i][0];
    }
    for i in (0..n).rev() {
        let mut s = z[i];
        for m in 1..=3.min(n - 1 - i) {
            s -= band[i + m][m] * z[i + m];
        }
        z[i] = s / band[i][0];
    }
    Ok(z)
}

/// [`whittaker`] for a rest-to-rest reference: the samples are extended at both ends by their
/// rest values (as many samples as the smoother's reach, about `4 lambda^(1/6)`, spaced by the
/// mean spacing), so that the smoothed path arrives at rest instead of being pulled towards a
/// quadratic trend; the smoothed values at the given times are returned.
///
/// # Errors
/// As [`whittaker`].
pub fn whittaker_at_rest(t: &[f64], y: &[f64], lambda: f64) -> Result<Vec<f64>, ReferenceError> {
    let n = y.len();
    if lambda == 0.0 || n < 2 {
        return whittaker(t, y, lambda);
    }
    let h = (t[n - 1] - t[0]) / (n - 1) as f64;
    let reach = (4.0 * lambda.max(1.0).powf(1.0 / 6.0)).ceil().min(10_000.0) as usize + 4;
    let mut tt = Vec::with_capacity(n + 2 * reach);
    let mut yy = Vec::with_capacity(n + 2 * reach);
    for k in (1..=reach).rev() {
        tt.push(t[0] - k as f64 * h);
        yy.push(y[0]);
    }
    tt.extend_from_slice(t);
    yy.extend_from_slice(y);
    for k in 1..=reach {
        tt.push(t[n - 1] + k as f64 * h);
        yy.push(y[n - 1]);
    }
    let z = whittaker(&tt, &yy, lambda)?;
    Ok(z[reach..reach + n].to_vec())
}

#[cfg(test)]
mod tests {
    use super::{whittaker, whittaker_at_rest};

    fn grid(n: usize, uneven: bool) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                if uneven {
                    x + 0.3 * x * x
                } else {
                    x
                }
            })
            .collect()
    }

    #[test]
    fn quadratics_pass_unchanged_on_any_grid() {
        for uneven in [false, true] {
            let t = grid(50, uneven);
            let y: Vec<f64> = t.iter().map(|x| 1.0 - 2.0 * x + 3.0 * x * x).collect();
            // (rounding in the divided differences, amplified by lambda, is the only change)
            let z = whittaker(&t, &y, 1e4).unwrap();
            for (a, b) in y.iter().zip(&z) {
                assert!((a - b).abs() < 1e-9, "{a} {b}");
            }
        }
    }

    /// A rest-to-rest move sampled with noise: the smoothed path's second derivative (by the
    /// same finite differences) is much closer to the truth than the noisy one's, and the
    /// ends stay at rest.
    #[test]
    fn noise_is_removed_and_the_ends_stay_at_rest() {
        let n = 151;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let truth: Vec<f64> = t
            .iter()
            .map(|s| s * s * s * (10.0 - 15.0 * s + 6.0 * s * s))
            .collect();
        // Deterministic "noise" of amplitude 1e-3.
        let y: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-3 * ((i * 7919 % 101) as f64 / 50.0 - 1.0))
            .collect();
        let z = whittaker_at_rest(&t, &y, 1e5).unwrap();
        let dd = |v: &[f64], i: usize| v[i + 1] - 2.0 * v[i] + v[i - 1];
        let (mut noisy, mut smooth) = (0.0f64, 0.0f64);
        for i in 1..n - 1 {
            noisy = noisy.max((dd(&y, i) - dd(&truth, i)).abs());
            smooth = smooth.max((dd(&z, i) - dd(&truth, i)).abs());
        }
        assert!(smooth < noisy / 20.0, "{smooth:e} vs {noisy:e}");
        assert!((z[0] - y[0]).abs() < 2e-3 && (z[n - 1] - y[n - 1]).abs() < 2e-3);
        assert!(
            (z[1] - z[0]).abs() < 3e-4,
            "the path leaves rest gently: {}",
            z[1] - z[0]
        );
    }

    /// The dense normal equations solved by nalgebra's LU: the same values.
    #[test]
    fn the_banded_solve_equals_the_dense_one() {
        let t = grid(40, true);
        let y: Vec<f64> = t
            .iter()
            .map(|x| (7.0 * x).sin() + 0.1 * (91.0 * x).cos())
            .collect();
        let lambda = 30.0;
        let z = whittaker(&t, &y, lambda).unwrap();
        let n = t.len();
        let h = (t[n - 1] - t[0]) / (n - 1) as f64;
        let mut d = nalgebra::DMatrix::<f64>::zeros(n - 3, n);
        for j in 0..n - 3 {
            for a in 0..4 {
                let denom: f64 = (0..4)
                    .filter(|&b| b != a)
                    .map(|b| t[j + a] - t[j + b])
                    .product();
                d[(j, j + a)] = 6.0 * h.powi(3) / denom;
            }
        }
        let a = nalgebra::DMatrix::<f64>::identity(n, n) + d.transpose() * &d * lambda;
        let want = a.lu().solve(&nalgebra::DVector::from_vec(y)).unwrap();
        for i in 0..n {
            assert!((z[i] - want[i]).abs() < 1e-12, "{i}: {} {}", z[i], want[i]);
        }
    }

    /// On a uniform grid a pure tone of period P samples is attenuated by
    /// 1 / (1 + lambda (2 sin(pi / P))^6) away from the ends.
    #[test]
    fn a_tone_is_attenuated_by_the_transfer_function() {
        let n = 400;
        let t = grid(n, false);
        let p = 20.0;
        let y: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 / p).cos())
            .collect();
        let lambda = 1e3;
        let z = whittaker(&t, &y, lambda).unwrap();
        let gain = 1.0 / (1.0 + lambda * (2.0 * (std::f64::consts::PI / p).sin()).powi(6));
        for i in 150..250 {
            assert!(
                (z[i] - gain * y[i]).abs() < 1e-6,
                "{i}: {} vs {}",
                z[i],
                gain * y[i]
            );
        }
        assert!(whittaker(&t, &y, -1.0).is_err());
        assert!(whittaker(&t, &y, 1e11).is_err());
        assert!(whittaker(&t, &y, f64::NAN).is_err());
        assert_eq!(whittaker(&t, &y, 0.0).unwrap(), y);
    }
}
