//! The offline preview inverse of continuous linear plants against independent truths: the
//! partial-fraction expansion of `1/G` for `G = (1 - s)/((s+1)(s+2)(s+3))` with the
//! anti-causal part integrated in closed form below, and the crate's exact stable inverse
//! (the sweep solver, a different method) for a plant with stable and complex unstable zeros.

use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::linear::LinearPlant;
use stinv::preview::{continuous_preview, PreviewError};
use stinv::reference::RestToRest;

/// The septic move of 1 over [1, 2] in `s = t - 1`: `s^4 (35 - 84 s + 70 s^2 - 20 s^3)`,
/// coefficients lowest power first.
const SEPTIC: [f64; 8] = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];

fn deriv(p: &[f64]) -> Vec<f64> {
    p.iter()
        .enumerate()
        .skip(1)
        .map(|(k, c)| k as f64 * c)
        .collect()
}

fn eval(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// `y^(k)(t)` of the septic move (0 before, 1 after).
fn y(t: f64, k: usize) -> f64 {
    if t <= 1.0 {
        0.0
    } else if t >= 2.0 {
        if k == 0 {
            1.0
        } else {
            0.0
        }
    } else {
        let mut p = SEPTIC.to_vec();
        for _ in 0..k {
            p = deriv(&p);
        }
        eval(&p, t - 1.0)
    }
}

/// `int_a^b e^{-(tau - t)} y(tau) dtau` in closed form: on the polynomial piece the
/// antiderivative is `-e^{-(tau - t)} sum_k p^(k)(tau)`; after the move `y = 1`.
fn weighted(t: f64, a: f64, b: f64) -> f64 {
    let mut total = 0.0;
    let (lo, hi) = (a.max(1.0), b.min(2.0));
    if lo < hi {
        let anti = |tau: f64| {
            let mut p = SEPTIC.to_vec();
            let mut s = 0.0;
            while !p.is_empty() {
                s += eval(&p, tau - 1.0);
                p = deriv(&p);
            }
            -(-(tau - t)).exp() * s
        };
        total += anti(hi) - anti(lo);
    }
    let (lo, hi) = (a.max(2.0), b);
    if lo < hi {
        total += (-(lo - t)).exp() - (-(hi - t)).exp();
    }
    total
}

/// Hand-derived: `s^3 + 6 s^2 + 11 s + 6 = (s - 1)(s^2 + 7 s + 18) + 24`, so
/// `1/G = -(s^2 + 7 s + 18) + 24 / (1 - s)` and `u = -(y'' + 7 y' + 18 y) + 24 v` with
/// `v - v' = y`, bounded: `v(t) = int_t^inf e^{-(tau - t)} y dtau`. With a preview `T` the
/// reference is held at `y(t + T)` beyond: `v_T(t) = int_t^{t+T} .. + e^{-T} y(t + T)`.
fn truth(t: f64, preview: Option<f64>) -> f64 {
    let v = match preview {
        Some(p) => weighted(t, t, t + p) + (-p).exp() * y(t + p, 0),
        None => weighted(t, t, f64::INFINITY.min(t.max(2.0) + 60.0)),
    };
    -(y(t, 2) + 7.0 * y(t, 1) + 18.0 * y(t, 0)) + 24.0 * v
}

fn issue_plant() -> LinearPlant {
    LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap()
}

fn septic() -> RestToRest {
    RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap()
}

/// `t` from -9 to 4 s, including times inside the move.
fn grid() -> Vec<f64> {
    (0..=1300).map(|k| -9.0 + 0.01 * f64::from(k)).collect()
}

#[test]
fn the_preview_inverse_is_the_truncated_partial_fraction_expansion() {
    let (g, r, t) = (issue_plant(), septic(), grid());
    for preview in [0.0, 0.3, 1.0, 2.5, 4.0, 8.0] {
        let p = continuous_preview(&g, &r, preview, &t).unwrap();
        let mut worst = 0.0f64;
        let mut worst_exact = 0.0f64;
        for (k, &s) in t.iter().enumerate() {
            worst = worst.max((p.u[k] - truth(s, Some(preview))).abs());
            worst_exact = worst_exact.max((p.u_exact[k] - truth(s, None)).abs());
        }
        eprintln!("T = {preview}: max |u_T - truth| = {worst:e}, exact {worst_exact:e}");
        // The peak of u_d is about 110: 1e-10 of it.
        assert!(worst < 1e-8, "T = {preview}: {worst:e}");
        assert!(worst_exact < 1e-8, "T = {preview}: exact {worst_exact:e}");
    }
}

#[test]
fn the_error_falls_by_e_to_the_minus_4_from_4_to_8_seconds() {
    let (g, r, t) = (issue_plant(), septic(), grid());
    let e4 = continuous_preview(&g, &r, 4.0, &t).unwrap().max_error();
    let e8 = continuous_preview(&g, &r, 8.0, &t).unwrap().max_error();
    let ratio = e8 / e4;
    eprintln!(
        "max error: T = 4: {e4:e}, T = 8: {e8:e}, ratio {ratio:e} (e^-4 = {:e})",
        (-4f64).exp()
    );
    assert!((ratio / (-4f64).exp() - 1.0).abs() < 0.01, "{ratio:e}");
    // The error itself is 24 e^-T max |v - y| (hand-derived): nonzero, and a preview covering
    // the move from every t of the grid is exact.
    assert!(e4 > 1e-3);
    let whole = continuous_preview(&g, &r, 11.0, &t).unwrap().max_error();
    assert!(whole < 1e-9, "{whole:e}");
}

#[test]
fn stable_and_complex_unstable_zeros_against_the_exact_solver() {
    // Zeros at -2 and 0.5 +- 1.5 i, poles -1, -2.5, -3, -4 +- i: relative degree 2.
    let num = [1.0, 1.0, 0.5, 5.0]; // (s + 2)(s^2 - s + 2.5) = s^3 + s^2 + 0.5 s + 5
    let den = poly_from(&[-1.0, -2.5, -3.0]);
    let den = mul(&den, &[1.0, 8.0, 17.0]);
    let g = LinearPlant::from_tf(&num, &den).unwrap();
    let r = septic();
    // t + T covers the move for every preview below 9 s.
    let t: Vec<f64> = (0..=1100).map(|k| -8.0 + 0.01 * f64::from(k)).collect();
    let exact = invert(&g, &r, &InversionOptions::default(), &mut NoObserver).unwrap();
    let long = continuous_preview(&g, &r, 40.0, &t).unwrap();
    let mut peak = 0.0f64;
    let mut worst = 0.0f64;
    for (k, &s) in t.iter().enumerate() {
        let want = exact.eval(s).unwrap().u;
        peak = peak.max(want.abs());
        worst = worst
            .max((long.u_exact[k] - want).abs())
            .max((long.u[k] - want).abs());
    }
    eprintln!("mixed zeros: max |u - exact solver| = {worst:e}, peak {peak}");
    assert!(worst < 1e-7 * peak, "{worst:e} of {peak}");
    // The error decays like e^{-0.5 T} (the real part of the unstable pair), oscillating.
    let e = |p: f64| continuous_preview(&g, &r, p, &t).unwrap().max_error();
    let (e2, e6) = (e(2.0), e(6.0));
    let rate = (e2 / e6).ln() / 4.0;
    eprintln!("mixed zeros: max error T = 2: {e2:e}, T = 6: {e6:e}, rate {rate}");
    assert!((rate - 0.5).abs() < 0.25, "decay rate {rate}");
}

fn poly_from(roots: &[f64]) -> Vec<f64> {
    roots.iter().fold(vec![1.0], |p, r| mul(&p, &[1.0, -r]))
}

/// Product of polynomials, highest power first.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// `int_-inf^t e^{-2 (t - tau)} y(tau) dtau` in closed form: on the polynomial piece the
/// antiderivative is `e^{-2 (t - tau)} sum_k (-1)^k p^(k)(tau) / 2^(k+1)`; after it `y = 1`.
fn causal_filter(t: f64) -> f64 {
    let mut total = 0.0;
    let hi = t.min(2.0);
    if hi > 1.0 {
        let anti = |tau: f64| {
            let mut p = SEPTIC.to_vec();
            let (mut s, mut sign, mut scale) = (0.0, 1.0, 0.5);
            while !p.is_empty() {
                s += sign * scale * eval(&p, tau - 1.0);
                p = deriv(&p);
                sign = -sign;
                scale *= 0.5;
            }
            (-2.0 * (t - tau)).exp() * s
        };
        total += anti(hi) - anti(1.0);
    }
    if t > 2.0 {
        total += (1.0 - (-2.0 * (t - 2.0)).exp()) / 2.0;
    }
    total
}

#[test]
fn minimum_phase_and_relative_degree_0_plants() {
    // (s + 2)/(s + 1): relative degree 0, a stable zero; 1/G = 1 - 1/(s + 2), causal:
    // u = y - int e^{-2 (t - tau)} y, the same with any preview.
    let g = LinearPlant::from_tf(&[1.0, 2.0], &[1.0, 1.0]).unwrap();
    let r = septic();
    let t = grid();
    for preview in [0.0, 3.0] {
        let p = continuous_preview(&g, &r, preview, &t).unwrap();
        for (k, &s) in t.iter().enumerate() {
            let want = y(s, 0) - causal_filter(s);
            assert!(
                (p.u[k] - want).abs() < 1e-12,
                "t = {s}: {} vs {want}",
                p.u[k]
            );
            assert_eq!(p.u[k], p.u_exact[k]);
        }
    }
    // 1 / (s + 1): no zero dynamics, u = y' + y.
    let g = LinearPlant::from_tf(&[1.0], &[1.0, 1.0]).unwrap();
    let p = continuous_preview(&g, &r, 1.0, &t).unwrap();
    for (k, &s) in t.iter().enumerate() {
        assert!((p.u[k] - (y(s, 1) + y(s, 0))).abs() < 1e-12);
    }
}

#[test]
fn bad_input_is_an_error_naming_the_value() {
    let (g, r) = (issue_plant(), septic());
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = continuous_preview(&g, &r, bad, &[0.0]).unwrap_err();
        assert!(
            matches!(e, PreviewError::InvalidDuration { value } if value.to_bits() == bad.to_bits()),
            "{e}"
        );
        assert!(e.to_string().contains(&format!("preview = {bad}")));
    }
    let e = continuous_preview(&g, &r, 1.0, &[0.0, f64::NAN]).unwrap_err();
    assert!(
        matches!(e, PreviewError::InvalidTime { index: 1, .. }),
        "{e}"
    );
    // A zero on the imaginary axis: (s^2 + 1)/(s + 1)^3, no stable inverse.
    let g = LinearPlant::from_tf(&[1.0, 0.0, 1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let e = continuous_preview(&g, &r, 1.0, &[0.0]).unwrap_err();
    assert!(matches!(e, PreviewError::Plant(_)), "{e}");
    // Empty times: an empty answer.
    let p = continuous_preview(&issue_plant(), &r, 1.0, &[]).unwrap();
    assert!(p.u.is_empty() && p.max_error() == 0.0);
}
