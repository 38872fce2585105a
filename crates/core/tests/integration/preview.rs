//! The streaming preview inverse against independent truths: the crate's exact discrete stable
//! inverse of the same plant, and the partial-fraction expansion of the inverse of
//! `(z - 2) / (z^2 - 1.3 z + 0.4)` derived by hand below.

use stinv::plants::linear::poly::mul;
use stinv::plants::linear::{DiscreteOptions, DiscretePlant};
use stinv::preview::{preview_for_tolerance, PreviewError, PreviewInverse};
use stinv::reference::RestToRest;

const DT: f64 = 0.01;
/// Samples 0..=LAST cover the move over [1, 2] s and a second of rest on each side.
const LAST: i64 = 300;

fn issue_plant() -> DiscretePlant {
    DiscretePlant::from_tf(&[1.0, -2.0], &[1.0, -1.3, 0.4], DT).unwrap()
}

/// The reference samples y[k] = y_d(k dt) and the exact stable inverse u[k], k = 0..=LAST.
fn exact(plant: &DiscretePlant) -> (Vec<f64>, Vec<f64>) {
    let move_up = RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = plant.invert(&move_up, &DiscreteOptions::default()).unwrap();
    let y = (0..=LAST).map(|k| inv.y(k)).collect();
    (y, inv.inputs(0, LAST).unwrap())
}

/// Hand-derived: (z^2 - 1.3 z + 0.4) = (z - 2)(z + 0.7) + 1.8, so
/// `U = (z + 0.7 + 1.8 / (z - 2)) Y`, and the bounded (anti-causal) expansion
/// `1 / (z - 2) = -sum_{j >= 0} z^j / 2^(j+1)` gives
/// `u[k] = y[k+1] + 0.7 y[k] - 1.8 sum_{j >= 0} y[k+j] / 2^(j+1)`.
/// With `preview = Some(N)` the reference is held at `y[k+N]` beyond (the tail sums to
/// `y[k+N] / 2^N`); with `None` at the last sample of `y`.
fn partial_fractions(y: &[f64], preview: Option<usize>) -> Vec<f64> {
    let at = |i: usize| y[i.min(y.len() - 1)];
    (0..y.len())
        .map(|k| {
            let horizon = preview.unwrap_or(y.len() - 1 - k);
            let mut s = 0.0;
            for j in 0..horizon {
                s += at(k + j) / 2f64.powi(j as i32 + 1);
            }
            s += at(k + horizon) / 2f64.powi(horizon as i32);
            at(k + 1) + 0.7 * at(k) - 1.8 * s
        })
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn peak(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

#[test]
fn the_exact_inverse_is_the_partial_fraction_expansion() {
    // The truth itself first: the crate's exact inverse against the hand expansion.
    let (y, u) = exact(&issue_plant());
    let pf = partial_fractions(&y, None);
    assert!(
        max_diff(&u, &pf) < 1e-12 * peak(&u),
        "{}",
        max_diff(&u, &pf)
    );
}

#[test]
fn a_preview_of_40_agrees_with_the_exact_stable_inverse() {
    let plant = issue_plant();
    let (y, u) = exact(&plant);
    let got = PreviewInverse::new(&plant, 40).unwrap().run(&y).unwrap();
    let err = max_diff(&got, &u);
    assert!(err <= 1e-9 * peak(&u), "error {err:e} of peak {}", peak(&u));
    // Not vacuous: the inputs reach at least the final rest input 1 / G(1) = -0.1.
    assert!(peak(&u) >= 0.1 - 1e-12, "{}", peak(&u));
}

#[test]
fn a_finite_preview_is_the_truncated_partial_fraction_sum() {
    let plant = issue_plant();
    let (y, _) = exact(&plant);
    for n in [1, 2, 5, 10, 20] {
        let got = PreviewInverse::new(&plant, n).unwrap().run(&y).unwrap();
        let truth = partial_fractions(&y, Some(n));
        let err = max_diff(&got, &truth);
        assert!(err < 1e-12 * peak(&truth), "preview {n}: {err:e}");
    }
}

#[test]
fn the_error_falls_by_about_2_to_the_minus_10_from_10_to_20_samples() {
    let plant = issue_plant();
    let (y, u) = exact(&plant);
    let err = |n| {
        max_diff(
            &PreviewInverse::new(&plant, n).unwrap().run(&y).unwrap(),
            &u,
        )
    };
    let ratio = err(10) / err(20);
    let expected = 2f64.powi(10);
    assert!(
        ratio > expected / 1.5 && ratio < expected * 1.5,
        "ratio {ratio} (expected about {expected})"
    );
}

#[test]
fn push_gives_the_inputs_of_run_preview_samples_later() {
    let plant = issue_plant();
    let (y, _) = exact(&plant);
    let mut inv = PreviewInverse::new(&plant, 20).unwrap();
    let by_run = inv.run(&y).unwrap();
    assert_eq!(inv.latency(), 20);
    let mut by_push = Vec::new();
    let held = std::iter::repeat_n(*y.last().unwrap(), 20);
    for (i, v) in y.iter().copied().chain(held).enumerate() {
        match inv.push(v).unwrap() {
            None => assert!(i < 20, "no input at sample {i}"),
            Some(u) => {
                assert!(i >= 20, "an input at sample {i}");
                by_push.push(u);
            }
        }
    }
    assert_eq!(by_push, by_run);
    // reset starts a new stream: the same inputs again.
    inv.reset();
    let again: Vec<f64> = y.iter().filter_map(|v| inv.push(*v).unwrap()).collect();
    assert_eq!(again[..], by_run[..y.len() - 20]);
}

/// A plant with a complex pair of unstable zeros `1.5 +- 0.5 i`, a stable zero 0.3, delay 2
/// and five stable poles.
fn mixed_plant() -> DiscretePlant {
    // (z - 0.3)(z^2 - 3 z + 2.5) over (z - 0.5)(z - 0.6)(z + 0.2)(z^2 - z + 0.5).
    let num = [1.0, -3.3, 3.4, -0.75];
    let mut den = vec![1.0];
    for f in [[1.0, -0.5, 0.0], [1.0, -0.6, 0.0], [1.0, 0.2, 0.0]] {
        den = mul(&den, &f[..2]);
    }
    den = mul(&den, &[1.0, -1.0, 0.5]);
    DiscretePlant::from_tf(&num, &den, DT).unwrap()
}

#[test]
fn complex_unstable_zeros_stable_zeros_and_delay_2() {
    let plant = mixed_plant();
    assert_eq!(plant.delay(), 2);
    let (y, u) = exact(&plant);
    // |z_u| = sqrt(2.5): 2.5^(-40) = 1e-16.
    let got = PreviewInverse::new(&plant, 80).unwrap().run(&y).unwrap();
    let err = max_diff(&got, &u);
    assert!(err <= 1e-10 * peak(&u), "{err:e} of {}", peak(&u));
    // The short preview is visibly worse, and the rate is |z_u|^-1 per sample.
    let e10 = max_diff(
        &PreviewInverse::new(&plant, 10).unwrap().run(&y).unwrap(),
        &u,
    );
    let e20 = max_diff(
        &PreviewInverse::new(&plant, 20).unwrap().run(&y).unwrap(),
        &u,
    );
    let expected = 2.5f64.powi(5); // sqrt(2.5)^10
    assert!(e10 > 1e-6 * peak(&u));
    assert!(
        e10 / e20 > expected / 3.0 && e10 / e20 < expected * 3.0,
        "{}",
        e10 / e20
    );
}

#[test]
fn a_minimum_phase_plant_needs_only_its_delay() {
    // (z - 0.5) / (z^2 - 1.3 z + 0.4): u[k] = y[k+1] + 0.7 y[k] + 0.75 sum_j 0.5^j ... causal,
    // exact with preview d = 1.
    let plant = DiscretePlant::from_tf(&[1.0, -0.5], &[1.0, -1.3, 0.4], DT).unwrap();
    assert_eq!(preview_for_tolerance(&plant, 1e-12).unwrap(), 1);
    let (y, u) = exact(&plant);
    let got = PreviewInverse::new(&plant, 1).unwrap().run(&y).unwrap();
    assert!(max_diff(&got, &u) < 1e-12 * peak(&u));
}

#[test]
fn the_preview_for_a_tolerance_from_the_unstable_zero() {
    let plant = issue_plant();
    // Hand: d + ceil(log2(1 / tol)) for the zero at 2.
    assert_eq!(preview_for_tolerance(&plant, 2f64.powi(-10)).unwrap(), 11);
    assert_eq!(preview_for_tolerance(&plant, 1e-6).unwrap(), 1 + 20);
    // At that preview the error relative to the change of the reference (1) is below tol.
    let (y, u) = exact(&plant);
    for tol in [1e-3, 1e-6, 1e-9] {
        let n = preview_for_tolerance(&plant, tol).unwrap();
        let got = PreviewInverse::new(&plant, n).unwrap().run(&y).unwrap();
        assert!(
            max_diff(&got, &u) <= tol,
            "tol {tol}: {}",
            max_diff(&got, &u)
        );
    }
    for bad in [0.0, 1.0, -1.0, f64::NAN] {
        assert!(matches!(
            preview_for_tolerance(&plant, bad),
            Err(PreviewError::InvalidTolerance { .. })
        ));
    }
}

#[test]
fn bad_input_is_an_error_naming_the_value() {
    let plant = mixed_plant();
    let e = PreviewInverse::new(&plant, 1).unwrap_err();
    assert_eq!(
        e,
        PreviewError::TooShort {
            preview: 1,
            delay: 2
        }
    );
    assert!(e.to_string().contains("preview = 1"), "{e}");
    assert!(matches!(
        PreviewInverse::new(&plant, 2_000_000),
        Err(PreviewError::TooLong { .. })
    ));
    let mut inv = PreviewInverse::new(&issue_plant(), 3).unwrap();
    inv.push(0.0).unwrap();
    let e = inv.push(f64::NAN).unwrap_err();
    assert!(matches!(e, PreviewError::NonFinite { index: 1, .. }), "{e}");
    assert!(e.to_string().contains("sample 1 = NaN"), "{e}");
    assert_eq!(inv.pushed(), 1);
    let e = inv.run(&[0.0, 1.0, f64::INFINITY]).unwrap_err();
    assert!(e.to_string().contains("sample 2 = inf"), "{e}");
    assert!(inv.run(&[]).unwrap().is_empty());
    // A zero on the unit circle cannot be split.
    let circle = DiscretePlant::from_tf(&[1.0, 1.0], &[1.0, -1.3, 0.4], DT).unwrap();
    let e = PreviewInverse::new(&circle, 5).unwrap_err();
    assert!(matches!(e, PreviewError::Plant(_)), "{e}");
}
