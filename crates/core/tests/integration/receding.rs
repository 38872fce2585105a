//! The receding-horizon preview inverse (`stinv::preview::receding_horizon`): on a linear
//! plant against the closed-form preview of Zou & Devasia (`continuous_preview`, a different
//! method: exponential integrators of the modal equations and the closing formula
//! `z_u,T(t) = z_u(t) - e^{-L_u T} (z_u(t + T) - z_u*)`), and on the cart-pole against the decay
//! `e^{-sigma T}` of the linearised zero dynamics, `sigma = sqrt(g / l)`.

use stinv::inversion::{InversionOptions, Method};
use stinv::plants::linear::LinearPlant;
use stinv::plants::CartPole;
use stinv::preview::{
    continuous_preview, receding_horizon, receding_horizon_with, Past, PreviewError,
};
use stinv::reference::RestToRest;

#[test]
fn on_a_linear_plant_it_is_the_closed_form_preview() {
    // (1 - s)/((s+1)(s+2)(s+3)): a zero at s = 1. One sample per block: the sample is the
    // block's start, so its horizon is exactly t + T, as in the closed form.
    let g = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
    let y = RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let opts = InversionOptions::default();
    for preview in [0.5, 2.0] {
        let rh = receding_horizon(&g, &y, preview, 0.05, 1, &opts).unwrap();
        let cf = continuous_preview(&g, &y, preview, &rh.t).unwrap();
        let peak = cf.u_exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let diff =
            rh.u.iter()
                .zip(&cf.u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(diff < 1e-6 * peak, "T = {preview}: {diff:e} of {peak}");
        // Not vacuous: the preview costs something at these horizons.
        assert!(
            rh.max_error() > 1e-3 * peak,
            "T = {preview}: {}",
            rh.max_error()
        );
        assert!(rh.inversions > 0 && rh.t.len() == rh.u.len());
    }
}

#[test]
fn a_carried_stable_part_on_a_linear_plant_is_the_closed_form_preview() {
    // The exact sweeps and the spectral collocation start each block from the stable part the
    // previous block computed (the exponential convolution recomputes it, the same numbers):
    // on a linear plant the stable part does not depend on the horizon, so carrying it from
    // block to block must give Zou & Devasia's closed form too, for blocks of one sample and
    // of several, and the same inputs as recomputing it.
    let g = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
    let y = RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    for method in [Method::Exact, Method::Spectral] {
        let opts = InversionOptions {
            method,
            ..InversionOptions::default()
        };
        for (block, samples) in [(0.05, 1), (0.2, 4)] {
            let carried = receding_horizon(&g, &y, 1.0, block, samples, &opts).unwrap();
            let cf = continuous_preview(&g, &y, 1.0, &carried.t).unwrap();
            // Samples inside a block see less than T ahead: compare where the closed form's
            // horizon is the block's (the blocks' starts), and everything with the recomputed run.
            let peak = cf.u_exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let diff = carried
                .u
                .iter()
                .zip(&cf.u)
                .step_by(samples)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                diff < 1e-6 * peak,
                "{method:?} block {block}: {diff:e} of {peak}"
            );
            let recomputed =
                receding_horizon_with(&g, &y, 1.0, block, samples, &opts, Past::Recomputed)
                    .unwrap();
            let gap = carried
                .u
                .iter()
                .zip(&recomputed.u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(gap < 1e-6 * peak, "{method:?} block {block}: {gap:e}");
            assert!(carried.max_error() > 1e-3 * peak);
        }
    }
}

#[test]
fn a_carried_stable_part_on_the_cart_pole_decays_like_the_recomputed_one() {
    // Nonlinear: the stable part carried from the previous block saw that block's horizon,
    // one block shorter than this one's; the error still decays like e^(-sigma T), and the
    // carried inputs differ from the recomputed ones by about what the preview costs.
    let p = CartPole::default();
    let plant = p.plant().unwrap();
    let sigma = (p.g / p.l).sqrt();
    let y = RestToRest::septic(1.0, 2.0, 0.0, 0.5).unwrap();
    let opts = InversionOptions::default();
    let run =
        |t: f64, past: Past| receding_horizon_with(&plant, &y, t, 0.05, 5, &opts, past).unwrap();
    let (c1, c2) = (run(0.5, Past::Carried), run(1.0, Past::Carried));
    let ratio = c2.relative_error() / c1.relative_error();
    let predicted = (-sigma * 0.5).exp();
    assert!(
        (ratio / predicted - 1.0).abs() < 0.1,
        "ratio {ratio:e} vs e^(-sigma 0.5) = {predicted:e}"
    );
    let r1 = run(0.5, Past::Recomputed);
    let peak = r1.u_exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let gap =
        c1.u.iter()
            .zip(&r1.u)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
    eprintln!(
        "carried {:e} / {:e}, recomputed {:e}, gap {:e}",
        c1.relative_error(),
        c2.relative_error(),
        r1.relative_error(),
        gap / peak
    );
    assert!(gap > 0.0 && gap < 2.0 * r1.max_error(), "gap {gap:e}");
    // The paper's method cannot start from a carried part: it recomputes (and still runs).
    let paper = InversionOptions {
        method: Method::Paper,
        ..opts
    };
    let pr = receding_horizon(&plant, &y, 1.0, 0.05, 5, &paper).unwrap();
    assert!(pr.inversions > 0);
}

#[test]
fn the_robot_carries_its_stable_part_through_blocks_near_rest() {
    // Late blocks of the robot's receding horizon solve for a stable part of about 1e-5: the
    // sweeps' tolerance continuation once stayed loose there and called its own noise a
    // divergence (at T = 0.1 s, block 174). Every preview runs now, and the error falls with
    // the preview (by 0.069 from 0.5 to 1 s with the stable part recomputed from the past).
    let robot = stinv::plants::robot::Robot::default().plant();
    let y = stinv::reference::Trajectory::paper(1.0, 2.0, 2.0).unwrap();
    let opts = InversionOptions::default();
    let err = |t: f64| {
        receding_horizon(&robot, &y, t, 0.05f64.min(t), 5, &opts)
            .unwrap()
            .relative_error()
    };
    let (e01, e05, e10) = (err(0.1), err(0.5), err(1.0));
    eprintln!("robot: e(0.1) = {e01:e}, e(0.5) = {e05:e}, e(1.0) = {e10:e}");
    assert!(
        e01 > e05 && (e10 / e05) < 0.1 && e10 < 2e-2,
        "{e01} {e05} {e10}"
    );
}

#[test]
fn on_the_cart_pole_the_error_decays_like_e_to_the_minus_sigma_t() {
    // The cart moved by 0.5 m over [1, 2] s; the rod's zero dynamics are a saddle at rest with
    // sigma = sqrt(g / l) = 4.43 1/s. Blocks of 0.05 s with 5 samples: the worst sample of a
    // block sees T - 0.04 s ahead, the same offset for every T, so it leaves the ratio alone.
    let p = CartPole::default();
    let plant = p.plant().unwrap();
    let sigma = (p.g / p.l).sqrt();
    let y = RestToRest::septic(1.0, 2.0, 0.0, 0.5).unwrap();
    let opts = InversionOptions::default();
    let err = |t: f64| {
        receding_horizon(&plant, &y, t, 0.05, 5, &opts)
            .unwrap()
            .relative_error()
    };
    let (e1, e2) = (err(0.5), err(1.0));
    let predicted = (-sigma * 0.5).exp();
    let ratio = e2 / e1;
    eprintln!("e(0.5) = {e1:e}, e(1.0) = {e2:e}, ratio {ratio:e} vs {predicted:e}");
    // The tolerance, 5 %: the rod swings by a few degrees, so the local rate along the move,
    // sqrt((g cos(theta) + sin(theta) y_d'') / l), and the closing on the linearised manifold
    // differ from the rest values by second-order terms (measured: 0.05 %); 5 % still pins
    // sigma to +-0.1 1/s (a rod of l = 0.45 or 0.55 m fails).
    assert!(
        (ratio / predicted - 1.0).abs() < 0.05,
        "ratio {ratio:e} vs e^(-sigma 0.5) = {predicted:e}"
    );
}

#[test]
fn bad_previews_and_blocks_are_errors_naming_them() {
    let p = CartPole::default();
    let plant = p.plant().unwrap();
    let y = RestToRest::septic(1.0, 2.0, 0.0, 0.5).unwrap();
    let opts = InversionOptions::default();
    for bad in [0.0, -1.0, f64::NAN] {
        match receding_horizon(&plant, &y, bad, 0.05, 5, &opts) {
            Err(PreviewError::InvalidDuration { value }) => {
                assert_eq!(value.to_bits(), bad.to_bits())
            }
            other => panic!("{other:?}"),
        }
    }
    for bad in [0.0, 2.0, f64::INFINITY] {
        let e = receding_horizon(&plant, &y, 1.0, bad, 5, &opts).unwrap_err();
        assert!(matches!(e, PreviewError::InvalidBlock { .. }), "{e:?}");
        assert!(e.to_string().contains("block = "), "{e}");
    }
    assert!(receding_horizon(&plant, &y, 1.0, 0.1, 0, &opts).is_err());
}
