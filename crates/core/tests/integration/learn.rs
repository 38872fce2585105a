//! Inversion-based learning against independent truths: the cart-pole with a heavier pole
//! learns its error away, a linear plant with a gain mismatch `k` contracts by `|1 - k|` per
//! trial (hand-derived: open loop, `e_{k+1} = (1 - k) e_k`), and every bad option is an error
//! naming its value.

use stinv::inversion::NoObserver;
use stinv::learn::{LearnError, LearnOptions, Learning, StopReason};
use stinv::Config;

const CART_POLE: &str = r#"
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[plant]
parameters = { m_p = 0.12 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
start = 0.0
height = 0.5
"#;

/// The cart-pole learning run: the nominal model, the 20 % heavier pole as the plant.
fn cart_pole_learning(options: LearnOptions) -> stinv::learn::LearnResult {
    let cfg = Config::from_toml_str(CART_POLE).unwrap();
    Learning::from_config(&cfg, options)
        .unwrap()
        .run(&mut NoObserver)
        .unwrap()
}

#[test]
fn cart_pole_heavier_pole_error_falls_tenfold_in_ten_trials() {
    let r = cart_pole_learning(LearnOptions {
        trials: 10,
        tol: 0.0,
        feedback: true,
        ..LearnOptions::default()
    });
    assert!(r.trials.len() <= 11, "{:?}", r.trials);
    let first = r.trials[0].max_abs_error;
    // The nominal inverse alone leaves a visible error on the heavier pole.
    assert!(first > 1e-3, "{first}");
    assert!(r.reduction() >= 10.0, "{:?}", r.trials);
    // The first update alone already cuts it (a contraction, not luck at one trial).
    assert!(r.trials[1].max_abs_error < 0.1 * first, "{:?}", r.trials);
    // The learned input stays of the nominal input's size (no spike from the filter).
    let u_nominal = r.trials[0].u_max;
    let u_learned = r.u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    assert!(u_learned < 1.5 * u_nominal, "{u_learned} vs {u_nominal}");
    assert_eq!(r.t.len(), r.u.len());
    assert_eq!(r.t.len(), r.y.len());
    // The best output tracks to the best error.
    let e =
        r.y.iter()
            .zip(&r.yd)
            .fold(0.0f64, |m, (y, d)| m.max((d - y).abs()));
    assert!((e - r.trials[r.best].max_abs_error).abs() <= 1e-12 + 1e-9 * e);
}

#[test]
fn learning_stops_when_the_error_stalls() {
    // With a tolerance of 50 %, the loop stops at the first trial that falls less than that.
    let r = cart_pole_learning(LearnOptions {
        trials: 50,
        tol: 0.5,
        feedback: true,
        ..LearnOptions::default()
    });
    assert_eq!(r.stop, StopReason::Stalled);
    let n = r.trials.len();
    assert!((2..51).contains(&n), "{n}");
    let (p, l) = (r.trials[n - 2].max_abs_error, r.trials[n - 1].max_abs_error);
    assert!(p - l <= 0.5 * p, "{p} -> {l}");
    for w in r.trials[..n - 1].windows(2) {
        assert!(w[0].max_abs_error - w[1].max_abs_error > 0.5 * w[0].max_abs_error);
    }
    // A cap of one update runs two trials.
    let r = cart_pole_learning(LearnOptions {
        trials: 1,
        tol: 0.0,
        feedback: true,
        ..LearnOptions::default()
    });
    assert_eq!(r.trials.len(), 2);
    assert_eq!(r.stop, StopReason::TrialCap);
}

const LINEAR: &str = r#"
[system]
kind = "linear"
num = [-1.0, 1.0]
den = [1.0, 6.0, 11.0, 6.0]
[trajectory]
kind = "septic"
t0 = 1.0
tf = 3.0
start = 0.0
height = 1.0
"#;

/// Open loop on `G_true = k G`: `y_k = k G u_k`, `u_{k+1} = u_k + G^-1 e_k`, so
/// `e_{k+1} = e_k - k e_k = (1 - k) e_k`, and `e_0 = y_d - k y_d = (1 - k) y_d`.
fn linear_gain_mismatch(k: f64) -> stinv::learn::LearnResult {
    use std::sync::Arc;
    let cfg = Config::from_toml_str(LINEAR).unwrap();
    let mut scenario = stinv::scenario::Scenario::from_config(&cfg).unwrap();
    let plant =
        stinv::plants::linear::LinearPlant::from_tf(&[-k, k], &[1.0, 6.0, 11.0, 6.0]).unwrap();
    scenario.plant = Arc::new(plant);
    let options = LearnOptions {
        trials: 4,
        tol: 0.0,
        feedback: false,
        ..LearnOptions::default()
    };
    Learning::new(scenario, options)
        .unwrap()
        .run(&mut NoObserver)
        .unwrap()
}

#[test]
fn linear_gain_mismatch_contracts_by_one_minus_k_per_trial() {
    for k in [1.5, 0.7] {
        let r = linear_gain_mismatch(k);
        let c = (1.0 - k).abs();
        // Trial 0: the error is (1 - k) y_d, whose max is |1 - k| times the height 1.
        let e0 = r.trials[0].max_abs_error;
        assert!((e0 - c).abs() < 1e-3 * c, "k = {k}: {e0}");
        for w in r.trials.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ratio = b.rms_error / a.rms_error;
            assert!(
                (ratio - c).abs() < 0.02 * c,
                "k = {k}: trial {} rms ratio {ratio}, expected {c}",
                b.trial
            );
            let ratio = b.max_abs_error / a.max_abs_error;
            assert!((ratio - c).abs() < 0.02 * c, "k = {k}: max ratio {ratio}");
        }
    }
}

#[test]
fn linear_model_equal_to_plant_needs_no_learning() {
    // k = 1: the nominal inverse is exact; the error is the integration's, and learning cannot
    // improve it much (the loop stops at once).
    let r = linear_gain_mismatch(1.0);
    assert!(r.trials[0].max_abs_error < 1e-6, "{:?}", r.trials);
}

#[test]
fn bad_options_are_errors_naming_the_value() {
    let cfg = Config::from_toml_str(CART_POLE).unwrap();
    let bad = [
        (
            LearnOptions {
                trials: 0,
                ..LearnOptions::default()
            },
            "trials = 0",
        ),
        (
            LearnOptions {
                trials: 1001,
                ..LearnOptions::default()
            },
            "trials = 1001",
        ),
        (
            LearnOptions {
                tol: 1.5,
                ..LearnOptions::default()
            },
            "tol = 1.5",
        ),
        (
            LearnOptions {
                tol: -0.1,
                ..LearnOptions::default()
            },
            "tol = -0.1",
        ),
        (
            LearnOptions {
                tol: f64::NAN,
                ..LearnOptions::default()
            },
            "tol = NaN",
        ),
    ];
    for (o, text) in bad {
        let e = Learning::from_config(&cfg, o).unwrap_err();
        assert!(matches!(e, LearnError::InvalidOption { .. }), "{e:?}");
        assert!(e.to_string().contains(text), "{e} lacks {text}");
    }
    let mut pd = cfg.clone();
    pd.controller.kind = stinv::simulate::ControllerKind::Pd;
    let e = Learning::from_config(&pd, LearnOptions::default()).unwrap_err();
    assert!(e.to_string().contains("'pd'"), "{e}");
}
