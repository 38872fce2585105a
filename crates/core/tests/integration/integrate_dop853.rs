//! Tests of `stinv::integrate::dop853` (Dormand-Prince 8(5,3) with 7th-order dense output)
//! against analytic truths, and against DOPRI5 on the same problems.

use nalgebra::SMatrix;
use stinv::integrate::{
    dop853, dop853_step, dopri5, keep_going, Control, IntegrateError, Options, SVector,
};

type V1 = SVector<f64, 1>;
type V2 = SVector<f64, 2>;
type V4 = SVector<f64, 4>;

/// `y' = y cos t`, `y(0) = 1`: `y = exp(sin t)`.
fn expsin(t: f64, y: &V1) -> V1 {
    V1::new(y[0] * t.cos())
}

#[test]
fn fixed_step_global_error_is_eighth_order() {
    let exact = 1.0f64.sin().exp();
    let err = |n: usize| -> f64 {
        let h = 1.0 / n as f64;
        let sol = dop853(
            expsin,
            0.0,
            V1::new(1.0),
            1.0,
            &[],
            &Options::with_fixed_step(h),
            keep_going,
        )
        .expect("fixed-step run");
        (sol.y_end[0] - exact).abs()
    };
    let (e1, e2, e3) = (err(4), err(8), err(16));
    // Halving h divides an 8th-order global error by about 2^8 = 256.
    for (a, b) in [(e1, e2), (e2, e3)] {
        let ratio = a / b;
        assert!(
            (150.0..450.0).contains(&ratio),
            "ratio {ratio} ({a:e} / {b:e})"
        );
    }
}

#[test]
fn raw_step_matches_the_fixed_step_driver() {
    let y0 = V1::new(1.0);
    let mut f = expsin;
    let k1 = f(0.0, &y0);
    let raw = dop853_step(&mut f, 0.0, &y0, &k1, 0.25);
    let sol = dop853(
        expsin,
        0.0,
        y0,
        0.25,
        &[],
        &Options::with_fixed_step(0.25),
        keep_going,
    )
    .expect("one step");
    assert_eq!(raw.y_new, sol.y_end);
    // The 5th-order embedded difference is small but not zero.
    assert!(raw.err[0].abs() > 0.0 && raw.err[0].abs() < 1e-5);
}

#[test]
fn harmonic_oscillator_forward_and_backward_to_tolerance() {
    let f = |_t: f64, y: &V2| V2::new(y[1], -y[0]);
    let opts = Options::with_tolerances(1e-12, 1e-14);
    for t1 in [10.0, -10.0] {
        let sol =
            dop853(f, 0.0, V2::new(1.0, 0.0), t1, &[], &opts, keep_going).expect("oscillator");
        let want = V2::new(t1.cos(), -t1.sin());
        assert!(
            (sol.y_end - want).amax() < 1e-10,
            "t1 = {t1}: {}",
            sol.y_end
        );
        // The dense output is accurate everywhere (7th order), in both directions.
        let dense = sol.dense.as_ref().expect("dense");
        let mut worst = 0.0f64;
        for i in 0..=1000 {
            let t = t1 * i as f64 / 1000.0;
            let y = dense.eval(t).expect("inside");
            worst = worst
                .max((y[0] - t.cos()).abs())
                .max((y[1] + t.sin()).abs());
        }
        assert!(worst < 1e-10, "dense error {worst:e}");
    }
}

/// 4x4 linear system `y' = A y` against its matrix exponential, computed by the eigen
/// decomposition of a symmetric `A` (independent of the integrator).
#[test]
fn linear_4x4_matches_matrix_exponential() {
    let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
        -2.0, 1.0, 0.0, 0.0, 1.0, -2.0, 1.0, 0.0, 0.0, 1.0, -2.0, 1.0, 0.0, 0.0, 1.0, -2.0,
    ]);
    let eig = a.symmetric_eigen();
    let y0 = V4::new(1.0, -0.5, 0.25, 2.0);
    let t1 = 1.5;
    let expm = eig.eigenvectors
        * SMatrix::<f64, 4, 4>::from_diagonal(&eig.eigenvalues.map(|l| (l * t1).exp()))
        * eig.eigenvectors.transpose();
    let want = expm * y0;
    let sol = dop853(
        |_t, y: &V4| a * y,
        0.0,
        y0,
        t1,
        &[],
        &Options::with_tolerances(1e-12, 1e-14),
        keep_going,
    )
    .expect("linear");
    assert!((sol.y_end - want).amax() < 1e-11);
}

/// At tight tolerances the 8th-order pair needs far fewer evaluations than DOPRI5 for the same
/// accuracy: the reason the exact stable inverse uses it.
#[test]
fn fewer_evaluations_than_dopri5_at_tight_tolerances() {
    let exact = 10.0f64.sin().exp();
    let opts = Options::with_tolerances(1e-11, 1e-13);
    let a = dop853(expsin, 0.0, V1::new(1.0), 10.0, &[], &opts, keep_going).expect("dop853");
    let b = dopri5(expsin, 0.0, V1::new(1.0), 10.0, &[], &opts, keep_going).expect("dopri5");
    let (ea, eb) = (
        (a.y_end[0] - exact).abs() / exact,
        (b.y_end[0] - exact).abs() / exact,
    );
    assert!(ea < 1e-9 && ea <= 2.0 * eb, "errors {ea:e}, {eb:e}");
    // Dense records included (three extra evaluations a step): still less than two thirds.
    assert!(
        3 * a.stats.rhs_evals < 2 * b.stats.rhs_evals,
        "dop853 {} vs dopri5 {} evaluations",
        a.stats.rhs_evals,
        b.stats.rhs_evals
    );
}

#[test]
fn stats_count_every_call_of_the_right_hand_side() {
    // A tolerance tight enough for rejected steps to occur, and a counter independent of the
    // integrator's own bookkeeping.
    let calls = std::cell::Cell::new(0usize);
    let f = |t: f64, y: &V1| {
        calls.set(calls.get() + 1);
        expsin(t, y)
    };
    let opts = Options::with_tolerances(1e-9, 1e-12);
    for dense in [true, false] {
        calls.set(0);
        let sol = dop853(
            f,
            0.0,
            V1::new(1.0),
            20.0,
            &[],
            &Options { dense, ..opts },
            keep_going,
        )
        .expect("run");
        let s = sol.stats;
        assert_eq!(s.rhs_evals, calls.get());
        // f(t0), HINIT, 11 per attempt, 1 per accepted step (its FSAL stage), 3 per dense record
        // (every accepted step's: the step callback receives it, kept or not).
        assert_eq!(
            s.rhs_evals,
            2 + 11 * (s.accepted + s.rejected) + s.accepted + 3 * s.accepted
        );
        assert_eq!(sol.dense.is_some(), dense);
    }
}

#[test]
fn piecewise_restarts_at_breakpoints_and_step_records_match_the_dense_output() {
    // y' = |t - 1| has a kink at t = 1; y(0) = 0 gives y(2) = 1.
    let f = |t: f64, _y: &V1| V1::new((t - 1.0).abs());
    let mut ends = Vec::new();
    let sol = dop853(
        f,
        0.0,
        V1::new(0.0),
        2.0,
        &[1.0],
        &Options::with_tolerances(1e-12, 1e-14),
        |step| {
            ends.push(step.t_new());
            Control::Continue
        },
    )
    .expect("piecewise");
    assert!((sol.y_end[0] - 1.0).abs() < 1e-13);
    assert!(ends.contains(&1.0), "a step ends on the breakpoint");
    let dense = sol.dense.as_ref().expect("dense");
    for t in [0.3f64, 0.99, 1.0, 1.7] {
        let want = if t <= 1.0 {
            t - 0.5 * t * t
        } else {
            0.5 + 0.5 * (t - 1.0).powi(2)
        };
        assert!((dense.eval(t).expect("inside")[0] - want).abs() < 1e-13);
    }
}

#[test]
fn errors_are_reported_promptly_with_their_values() {
    let nan = |t: f64, y: &V1| {
        if t > 0.5 {
            V1::new(f64::NAN)
        } else {
            V1::new(-y[0])
        }
    };
    match dop853(
        nan,
        0.0,
        V1::new(1.0),
        1.0,
        &[],
        &Options::default(),
        keep_going,
    ) {
        Err(IntegrateError::NonFinite { t, index, .. }) => {
            assert!(t > 0.5 && index == 0);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let stiff = |_t: f64, y: &V1| V1::new(-1e7 * y[0]);
    let opts = Options {
        max_steps: 200,
        ..Options::default()
    };
    assert!(matches!(
        dop853(stiff, 0.0, V1::new(1.0), 1.0, &[], &opts, keep_going),
        Err(IntegrateError::TooManySteps { max_steps: 200, .. })
    ));
    let bad = Options::with_tolerances(-1.0, 1e-10);
    assert!(matches!(
        dop853(expsin, 0.0, V1::new(1.0), 1.0, &[], &bad, keep_going),
        Err(IntegrateError::InvalidTolerance { name: "rtol", .. })
    ));
    assert!(matches!(
        dop853(
            expsin,
            1.0,
            V1::new(1.0),
            1.0,
            &[],
            &Options::default(),
            keep_going
        ),
        Err(IntegrateError::InvalidSpan { .. })
    ));
}

/// At a break the right-hand side is evaluated on the piece's own side: `y' = 0` before `t = 1`
/// and `1` from there on, with the value *at* `t = 1` from the left branch (as a trajectory's
/// jet at `t0` gives the rest branch). Fixed steps are exact for piecewise-constant slopes only if
/// no stage of the second piece sees the left branch: `y(2) = 1` exactly, forward; backward the
/// same for the mirrored jump.
#[test]
fn breaks_are_evaluated_one_sided() {
    let fwd = |t: f64, _y: &V1| V1::new(if t <= 1.0 { 0.0 } else { 1.0 });
    let opts = Options::with_fixed_step(0.25);
    let a = dop853(fwd, 0.0, V1::new(0.0), 2.0, &[1.0], &opts, |_| {
        Control::Continue
    })
    .expect("dop853");
    let b = dopri5(fwd, 0.0, V1::new(0.0), 2.0, &[1.0], &opts, |_| {
        Control::Continue
    })
    .expect("dopri5");
    assert!((a.y_end[0] - 1.0).abs() < 1e-14, "dop853 {}", a.y_end[0]);
    assert!((b.y_end[0] - 1.0).abs() < 1e-14, "dopri5 {}", b.y_end[0]);
    // Backward from 2 to 0: y' = 1 on [1, 2] with the value at t = 1 from the right branch.
    let bwd = |t: f64, _y: &V1| V1::new(if t >= 1.0 { 0.0 } else { 1.0 });
    let c = dop853(bwd, 2.0, V1::new(0.0), 0.0, &[1.0], &opts, |_| {
        Control::Continue
    })
    .expect("backward");
    assert!((c.y_end[0] + 1.0).abs() < 1e-14, "backward {}", c.y_end[0]);
}
