//! The learning filter linearised along the desired trajectory (`linearisation = trajectory`)
//! against independent truths: on a linear plant it is the plant itself, so its correction
//! equals the at-rest filter's (the linearisation of a linear plant at rest is that plant); on
//! the cart-pole its correction equals a fourth-order finite difference of exact inverses at
//! other steps and a tighter tolerance (a different computation: its truncation error is
//! checked); the cart-pole with a 20 % heavier pole still learns 10x in 10 trials. And the
//! robot's stall at trial 1 (the paper's fixed span `[0.5, 3]` s starts the plant at rest where
//! the inverse is not).

use stinv::inversion::{InversionOptions, NoObserver};
use stinv::learn::{Correction, LearnOptions, Learning, LinearisationKind};
use stinv::reference::{SampledReference, Trajectory};
use stinv::scenario::Scenario;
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

fn options(linearisation: LinearisationKind, trials: usize, feedback: bool) -> LearnOptions {
    LearnOptions {
        trials,
        tol: 0.0,
        feedback,
        linearisation,
    }
}

/// The run's grid and desired output (trial 0's), and a smooth error bump on it.
fn grid_and_bump(cfg: &Config, amplitude: f64, centre: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let r = Learning::from_config(cfg, options(LinearisationKind::Rest, 1, true))
        .unwrap()
        .run(&mut NoObserver)
        .unwrap();
    let e =
        r.t.iter()
            .map(|t| amplitude * (-((t - centre) / 0.3).powi(2)).exp())
            .collect();
    (r.t, r.yd, e)
}

/// `(dx, du)` of a correction at `times`.
fn sampled(c: &Correction, times: &[f64]) -> Vec<(Vec<f64>, f64)> {
    c.sample(times).unwrap()
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn on_a_linear_plant_the_trajectory_filter_is_the_rest_filter() {
    let cfg = Config::from_toml_str(LINEAR).unwrap();
    let (t, yd, e) = grid_and_bump(&cfg, 0.1, 2.0);
    let times: Vec<f64> = t.iter().step_by(25).copied().collect();
    let mut out = Vec::new();
    for kind in [LinearisationKind::Rest, LinearisationKind::Trajectory] {
        let learning = Learning::from_config(&cfg, options(kind, 1, false)).unwrap();
        let c = learning
            .correction(&t, &yd, &e, 0, &mut NoObserver)
            .unwrap()
            .unwrap();
        assert_eq!(
            matches!(c, Correction::Trajectory { .. }),
            kind == LinearisationKind::Trajectory
        );
        out.push(sampled(&c, &times));
    }
    let size = max_abs(out[0].iter().map(|(_, u)| *u));
    assert!(size > 1e-2, "{size}");
    let du = max_abs(out[0].iter().zip(&out[1]).map(|(a, b)| a.1 - b.1));
    let dx = max_abs(
        out[0]
            .iter()
            .zip(&out[1])
            .flat_map(|(a, b)| a.0.iter().zip(&b.0).map(|(p, q)| p - q).collect::<Vec<_>>()),
    );
    eprintln!("linear: |du| {size:.3e}, rest vs trajectory du {du:.3e}, dx {dx:.3e}");
    // The two solvers (the rest filter's exact sweeps, the model's default for the
    // trajectory's inverses) agree to their tolerances, not to round-off: 6e-8 measured.
    assert!(du <= 1e-6 * size, "{du} vs {size}");
    assert!(dx <= 1e-6 * size, "{dx}");
    // The learning runs agree trial by trial (gain mismatch 1.5, open loop: |1 - k| = 0.5).
    let mut scenario = Scenario::from_config(&cfg).unwrap();
    scenario.plant = std::sync::Arc::new(
        stinv::plants::linear::LinearPlant::from_tf(&[-1.5, 1.5], &[1.0, 6.0, 11.0, 6.0]).unwrap(),
    );
    let runs: Vec<_> = [LinearisationKind::Rest, LinearisationKind::Trajectory]
        .into_iter()
        .map(|kind| {
            Learning::new(scenario.clone(), options(kind, 3, false))
                .unwrap()
                .run(&mut NoObserver)
                .unwrap()
        })
        .collect();
    for (a, b) in runs[0].trials.iter().zip(&runs[1].trials) {
        eprintln!(
            "trial {}: rest {:.6e} trajectory {:.6e}",
            a.trial, a.max_abs_error, b.max_abs_error
        );
        // Both contract by |1 - k| = 0.5 per trial from 0.5 (max |y_d| = 1): 0.5^(k+1), to
        // their solvers' tolerances (measured: 1.8e-6 and 4.8e-7 relative at trial 3).
        let truth = 0.5f64.powi(a.trial as i32 + 1);
        for e in [a.max_abs_error, b.max_abs_error] {
            assert!(
                (e - truth).abs() <= 1e-5 * truth,
                "trial {}: {e} vs {truth}",
                a.trial
            );
        }
    }
    assert_eq!(runs[0].trials.len(), 4);
    assert_eq!(runs[1].trials.len(), 4);
}

/// The model's inverse along the spline of `yd + h e` on `t`, at a tight tolerance on `window`.
fn inverse_along(
    scenario: &Scenario,
    t: &[f64],
    yd: &[f64],
    e: &[f64],
    h: f64,
    window: [f64; 2],
) -> std::sync::Arc<dyn stinv::system::DynInverse> {
    let n = t.len();
    // The grid's last interval may be a sliver (t_end off the dt grid): drop the sample
    // before it, so the spline does not ring.
    let keep: Vec<usize> = (0..n)
        .filter(|&i| !(n >= 3 && i == n - 2 && t[n - 1] - t[n - 2] < 0.5e-3))
        .collect();
    let kt = keep.iter().map(|&i| t[i]).collect();
    let ky = keep.iter().map(|&i| yd[i] + h * e[i]).collect();
    let reference = Trajectory::Samples(SampledReference::quintic(kt, ky).unwrap());
    // The iteration's change stalls near 1e-9 on the cart-pole: the last iterate is kept.
    let opts = InversionOptions {
        tol: 1e-11,
        rtol: 1e-12,
        atol: 1e-14,
        replay: false,
        accept_unconverged: true,
        window: Some(window),
        ..scenario.solver
    };
    scenario
        .model
        .invert(&reference, &opts, &mut NoObserver)
        .unwrap()
}

#[test]
fn on_the_cart_pole_the_trajectory_filter_is_the_derivative_of_the_exact_inverse() {
    let cfg = Config::from_toml_str(CART_POLE).unwrap();
    let (t, yd, e) = grid_and_bump(&cfg, 0.02, 1.75);
    let learning =
        Learning::from_config(&cfg, options(LinearisationKind::Trajectory, 1, true)).unwrap();
    let c = learning
        .correction(&t, &yd, &e, 0, &mut NoObserver)
        .unwrap()
        .unwrap();
    let Correction::Trajectory { plus, eps, .. } = &c else {
        panic!("not a trajectory correction: {c:?}");
    };
    // The scale-aware step: the output moves by 1e-3 of the motion (0.5 m), whatever max |e|.
    assert!(
        (eps * 0.02 - 1e-3 * 0.5).abs() < 1e-9,
        "eps = {eps}: the output moves by {}",
        eps * 0.02
    );
    let window = plus.window();
    let times: Vec<f64> = t.iter().step_by(20).copied().collect();
    let learned = sampled(&c, &times);
    // The truth: the fourth-order central difference at twice and four times the step, at
    // tolerances 100x tighter.
    let scenario = Scenario::from_config(&cfg).unwrap();
    let rows = |h: f64| {
        inverse_along(&scenario, &t, &yd, &e, h, window)
            .rows(&times)
            .unwrap()
    };
    let mut truths = Vec::new();
    for h in [2.0 * eps, 4.0 * eps] {
        let (p1, m1, p2, m2) = (rows(h), rows(-h), rows(2.0 * h), rows(-2.0 * h));
        let du: Vec<f64> = (0..times.len())
            .map(|i| (8.0 * (p1[i].u - m1[i].u) - (p2[i].u - m2[i].u)) / (12.0 * h))
            .collect();
        truths.push(du);
    }
    let size = max_abs(truths[0].iter().copied());
    let gap = max_abs(learned.iter().zip(&truths[0]).map(|(a, b)| a.1 - b));
    let truth_gap = max_abs(truths[0].iter().zip(&truths[1]).map(|(a, b)| a - b));
    eprintln!(
        "cart-pole: |du| {size:.3e}, learned vs truth {gap:.3e} ({:.2e} relative), truths apart {truth_gap:.3e}",
        gap / size
    );
    assert!(size > 1e-2, "{size}");
    // The truths agree with each other below the check (their own error is small).
    assert!(truth_gap < 1e-5 * size, "{truth_gap} vs {size}");
    assert!(gap < 1e-4 * size, "{gap} vs {size}");
    // The at-rest filter differs from the derivative by far more: the linearisations differ.
    let rest = Learning::from_config(&cfg, options(LinearisationKind::Rest, 1, true))
        .unwrap()
        .correction(&t, &yd, &e, 0, &mut NoObserver)
        .unwrap()
        .unwrap();
    let rest_gap = max_abs(
        sampled(&rest, &times)
            .iter()
            .zip(&truths[0])
            .map(|(a, b)| a.1 - b),
    );
    eprintln!("cart-pole: at-rest filter vs truth {rest_gap:.3e}");
    assert!(rest_gap > 10.0 * gap, "{rest_gap} vs {gap}");
}

#[test]
fn cart_pole_heavier_pole_learns_tenfold_in_ten_trials_along_the_trajectory() {
    let cfg = Config::from_toml_str(CART_POLE).unwrap();
    let mut reductions = Vec::new();
    for kind in [LinearisationKind::Rest, LinearisationKind::Trajectory] {
        let r = Learning::from_config(&cfg, options(kind, 10, true))
            .unwrap()
            .run(&mut NoObserver)
            .unwrap();
        let errors: Vec<f64> = r.trials.iter().map(|t| t.max_abs_error).collect();
        eprintln!("{}: {errors:?} stop {:?}", kind.name(), r.stop);
        assert!(r.trials.len() <= 11);
        assert!(r.reduction() >= 10.0, "{kind:?}: {errors:?}");
        reductions.push(r.reduction());
    }
    eprintln!("reductions {reductions:?}");
}

/// The robot's learning run (the paper's model and trajectory), the plant's `k3` given, the
/// run from `t_start` (the paper's fixed span `[0.5, 3]` s by default).
fn robot_learning(
    k3: Option<f64>,
    t_start: Option<f64>,
    kind: LinearisationKind,
    trials: usize,
) -> stinv::learn::LearnResult {
    let mut text = String::from("[system]\nkind = \"robot\"\n");
    if let Some(k3) = k3 {
        text += &format!("[plant]\nparameters = {{ k3 = {k3} }}\n");
    }
    if let Some(t) = t_start {
        text += &format!("[simulation]\nt_start = {t}\n");
    }
    let cfg = Config::from_toml_str(&text).unwrap();
    Learning::from_config(&cfg, options(kind, trials, true))
        .unwrap()
        .run(&mut NoObserver)
        .unwrap()
}

/// Session 13 found the robot's learning stalling at trial 1. Measured here: the paper's fixed
/// span starts the plant at rest at `t = 0.5` s, where the inverse is already moving
/// (`|x_d(0.5)| = 8.9e-3` against `3.9e-6` at the window's start, the pre-actuation of the
/// non-minimum-phase zero dynamics). With model = plant the nominal inverse leaves 3.386e-3 from
/// 0.5 s but 3.5e-8 from the window's start; with `k3 = 8.4` the learning from 0.5 s falls 3.9x
/// and stalls (5.1e-3) whichever linearisation, and from the window's start it falls 15,000x in
/// 3 updates (1.72e-2 to 1.1e-6 at rest, 9.5e-7 along the trajectory). The cause is the
/// initial-state mismatch, not the filter's linearisation: start the run at the inverse's
/// window (`[simulation] t_start`).
#[test]
fn robot_learning_stalls_from_the_initial_state_mismatch_of_the_fixed_span() {
    let cfg = Config::from_toml_str("[system]\nkind = \"robot\"\n").unwrap();
    let s = Scenario::from_config(&cfg).unwrap();
    let inv = s
        .model
        .invert(&s.trajectory, &s.solver, &mut NoObserver)
        .unwrap();
    let start = inv.window()[0];
    let rows = inv.rows(&[0.5, start]).unwrap();
    let size = |x: &[f64]| max_abs(x.iter().copied());
    let (at_half, at_start) = (size(&rows[0].x), size(&rows[1].x));
    eprintln!(
        "robot window {:?}; |x_d(0.5)| {at_half:.3e}, |x_d(start)| {at_start:.3e}",
        inv.window()
    );
    assert!(at_half > 1e-3 && at_start < 1e-5, "{at_half} {at_start}");
    // Model = plant: the error from 0.5 s is the initial state's, and learning cannot remove it.
    let r = robot_learning(None, None, LinearisationKind::Rest, 1);
    let e: Vec<f64> = r.trials.iter().map(|t| t.max_abs_error).collect();
    assert!(e[0] > 1e-3 && e[1] > 0.9 * e[0], "{e:?}");
    let r = robot_learning(None, Some(start), LinearisationKind::Rest, 1);
    assert!(r.trials[0].max_abs_error < 1e-6, "{:?}", r.trials);
    // k3 = 8.4: stalls from 0.5 s under either filter, learns from the window's start.
    for kind in [LinearisationKind::Rest, LinearisationKind::Trajectory] {
        let stalled = robot_learning(Some(8.4), None, kind, 2);
        let learned = robot_learning(Some(8.4), Some(start), kind, 3);
        eprintln!(
            "{}: from 0.5 s {:.1}x, from the window's start {:.1}x",
            kind.name(),
            stalled.reduction(),
            learned.reduction()
        );
        assert!(stalled.reduction() < 5.0, "{:?}", stalled.trials);
        assert!(learned.reduction() > 1000.0, "{:?}", learned.trials);
    }
}
