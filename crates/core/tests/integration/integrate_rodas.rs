//! Tests of the RODAS4 Rosenbrock integrator (`stinv::integrate::rodas4*`) against
//! independent truths: analytic solutions, matrix exponentials via eigenvectors, and the
//! explicit DOPRI5 for comparison of work.

use std::cell::Cell;

use nalgebra::{Const, SMatrix, Vector1};
use stinv::integrate::{
    dopri5, fd_jacobian, fd_jacobian_masked, keep_going, rodas4, Control, IntegrateError, Options,
    RodasStep, SVector, Stats, StepRecord,
};

type V1 = SVector<f64, 1>;
type V2 = SVector<f64, 2>;
type V3 = SVector<f64, 3>;
type M1 = SMatrix<f64, 1, 1>;
type M2 = SMatrix<f64, 2, 2>;

fn v1(x: f64) -> V1 {
    Vector1::new(x)
}

/// The unit-speed nonlinear oscillator `y1' = -y2 |y|², y2' = y1 |y|²`: from `(1, 0)` the
/// solution is `(cos t, sin t)`.
fn circle(_t: f64, y: &V2) -> V2 {
    let r2 = y[0] * y[0] + y[1] * y[1];
    V2::new(-y[1] * r2, y[0] * r2)
}

fn circle_jac(_t: f64, y: &V2, _fy: &V2) -> (M2, V2) {
    let r2 = y[0] * y[0] + y[1] * y[1];
    let j = M2::new(
        -2.0 * y[0] * y[1],
        -r2 - 2.0 * y[1] * y[1],
        r2 + 2.0 * y[0] * y[0],
        2.0 * y[0] * y[1],
    );
    (j, V2::zeros())
}

fn circle_truth(t: f64) -> V2 {
    V2::new(t.cos(), t.sin())
}

/// Non-autonomous nonlinear scalar problem `y' = -2 t y²`, `y = 1 / (1 + t²)` for `y(0) = 1`.
fn riccati(t: f64, y: &V1) -> V1 {
    v1(-2.0 * t * y[0] * y[0])
}

fn riccati_jac(t: f64, y: &V1, _fy: &V1) -> (M1, V1) {
    (M1::new(-4.0 * t * y[0]), v1(-2.0 * y[0] * y[0]))
}

fn riccati_truth(t: f64) -> f64 {
    1.0 / (1.0 + t * t)
}

/// `y' = -1e4 (y - cos t) - sin t`: `y = cos t` from `y(0) = 1`, stiff, with a large `f_t`.
const LAMBDA: f64 = -1e4;
fn prothero(t: f64, y: &V1) -> V1 {
    v1(LAMBDA * (y[0] - t.cos()) - t.sin())
}

fn prothero_jac(t: f64, _y: &V1, _fy: &V1) -> (M1, V1) {
    (M1::new(LAMBDA), v1(LAMBDA * t.sin() - t.cos()))
}

fn no_steps<const N: usize>(_: &RodasStep<Const<N>>) -> Control {
    Control::Continue
}

// ---------------------------------------------------------------------------------------
// Convergence order
// ---------------------------------------------------------------------------------------

/// Global error at `t = 2` with fixed steps `h`: the nonlinear oscillator, the linear one
/// (`y1' = -y2, y2' = y1`, same solution) and the non-autonomous Riccati problem from
/// `t = -1`; optionally with finite-difference Jacobians.
fn fixed_errors(h: f64, fd: bool) -> [f64; 3] {
    let opts = Options::with_fixed_step(h);
    let y0 = V2::new(1.0, 0.0);
    let circ = if fd {
        rodas4(
            circle,
            |t, y: &V2, fy: &V2| fd_jacobian(circle, t, y, fy),
            0.0,
            y0,
            2.0,
            &[],
            &opts,
            keep_going,
        )
    } else {
        rodas4(circle, circle_jac, 0.0, y0, 2.0, &[], &opts, keep_going)
    }
    .expect("integrates");
    let a = M2::new(0.0, -1.0, 1.0, 0.0);
    let lin = rodas4(
        move |_t, y: &V2| a * y,
        move |_t, _y: &V2, _fy: &V2| (a, V2::zeros()),
        0.0,
        y0,
        2.0,
        &[],
        &opts,
        keep_going,
    )
    .expect("integrates");
    let ric = if fd {
        rodas4(
            riccati,
            |t, y: &V1, fy: &V1| fd_jacobian(riccati, t, y, fy),
            -1.0,
            v1(0.5),
            2.0,
            &[],
            &opts,
            keep_going,
        )
    } else {
        rodas4(
            riccati,
            riccati_jac,
            -1.0,
            v1(0.5),
            2.0,
            &[],
            &opts,
            keep_going,
        )
    }
    .expect("integrates");
    [
        (circ.y_end - circle_truth(2.0)).amax(),
        (lin.y_end - circle_truth(2.0)).amax(),
        (ric.y_end[0] - riccati_truth(2.0)).abs(),
    ]
}

#[test]
fn fixed_step_convergence_order_is_four() {
    // The nonlinear problems have large 5th-order error terms (C5/C4 ~ -20): their observed
    // order approaches 4 from below only for h ~ 1e-2; the linear one is clean at once.
    let hs = [0.0125, 0.00625, 0.003125];
    let errs: Vec<[f64; 3]> = hs.iter().map(|&h| fixed_errors(h, false)).collect();
    for w in errs.windows(2) {
        for (k, name) in ["circle", "linear", "riccati"].iter().enumerate() {
            let order = (w[0][k] / w[1][k]).log2();
            let band = if k == 1 { 3.95..4.05 } else { 3.6..4.3 };
            assert!(band.contains(&order), "{name}: order {order:.3}, {errs:?}");
        }
    }
    let coarse: Vec<f64> = [0.1, 0.05]
        .iter()
        .map(|&h| fixed_errors(h, false)[1])
        .collect();
    assert!(
        ((coarse[0] / coarse[1]).log2() - 4.0).abs() < 0.05,
        "{coarse:?}"
    );
}

#[test]
fn finite_difference_jacobian_reproduces_the_analytic_one() {
    // fd_jacobian's O(sqrt(eps)) Jacobian error adds an O(h * 1e-8) global error (the method
    // becomes a W-method): negligible at these step sizes.
    for h in [0.1, 0.05, 0.025] {
        let exact = fixed_errors(h, false);
        let fd = fixed_errors(h, true);
        for k in [0, 2] {
            let rel = (fd[k] - exact[k]).abs() / exact[k];
            assert!(
                rel < 0.1,
                "h {h}, problem {k}: {:e} vs {:e}",
                fd[k],
                exact[k]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Stiff problems
// ---------------------------------------------------------------------------------------

/// `y' = A y` with `A = V diag(-1, -1e3, -1e5) V⁻¹`; exact solution by the eigenvectors.
struct StiffLinear {
    a: SMatrix<f64, 3, 3>,
    v: SMatrix<f64, 3, 3>,
    vinv: SMatrix<f64, 3, 3>,
    lambda: [f64; 3],
}

impl StiffLinear {
    fn new() -> Self {
        let v = SMatrix::<f64, 3, 3>::new(1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0);
        let vinv = v.try_inverse().expect("invertible");
        let lambda = [-1.0, -1e3, -1e5];
        let d = SMatrix::<f64, 3, 3>::from_diagonal(&V3::new(lambda[0], lambda[1], lambda[2]));
        Self {
            a: v * d * vinv,
            v,
            vinv,
            lambda,
        }
    }

    fn exact(&self, t: f64, y0: &V3) -> V3 {
        let c = self.vinv * y0;
        let e = V3::new(
            c[0] * (self.lambda[0] * t).exp(),
            c[1] * (self.lambda[1] * t).exp(),
            c[2] * (self.lambda[2] * t).exp(),
        );
        self.v * e
    }
}

#[test]
fn stiff_linear_system_in_few_steps_where_dopri5_needs_tens_of_thousands() {
    let sys = StiffLinear::new();
    let a = sys.a;
    let f = move |_t: f64, y: &V3| a * y;
    let jac = move |_t: f64, _y: &V3, _fy: &V3| (a, V3::zeros());
    let y0 = V3::new(1.0, 2.0, -1.0);
    let opts = Options::with_tolerances(1e-8, 1e-10);
    let mut worst = 0.0f64;
    let sol = rodas4(
        f,
        jac,
        0.0,
        y0,
        2.0,
        &[],
        &opts,
        |s: &RodasStep<Const<3>>| {
            // Check the solution inside every step (the transient included).
            for j in 0..=4 {
                let t = s.t_old + 0.25 * j as f64 * s.h;
                let e = (s.eval(t) - sys.exact(t, &y0)).amax();
                worst = worst.max(e);
            }
            Control::Continue
        },
    )
    .expect("integrates");
    let err = (sol.y_end - sys.exact(2.0, &y0)).amax();
    assert!(err < 1e-8, "end error {err:e}");
    assert!(worst < 1e-6, "dense error {worst:e}");
    assert!(
        sol.stats.accepted < 400,
        "RODAS4 took {} steps",
        sol.stats.accepted
    );
    // The explicit method is stability-limited (|h λ| <= 3.3): > 2e4 steps even when loose.
    let d = dopri5(
        f,
        0.0,
        y0,
        2.0,
        &[],
        &Options::with_tolerances(1e-6, 1e-8),
        keep_going,
    )
    .expect("dopri5");
    assert!(
        d.stats.accepted > 20_000,
        "dopri5 took {} steps",
        d.stats.accepted
    );
    assert!(d.stats.accepted > 100 * sol.stats.accepted);
}

#[test]
fn stiff_non_autonomous_problem_needs_the_time_derivative() {
    // The Prothero-Robinson problem shows RODAS4's known order reduction for |h λ| >> 1
    // (the fixed-step error falls only like h^1.3 here, the embedded estimate likewise), so
    // tight tolerances cost many steps: rtol 1e-6 takes ~130 steps, 1e-8 ~7000.
    let opts = Options::with_tolerances(1e-6, 1e-8);
    let (mut worst_end, mut worst_inside) = (0.0f64, 0.0f64);
    let sol = rodas4(
        prothero,
        prothero_jac,
        0.0,
        v1(1.0),
        10.0,
        &[],
        &opts,
        |s: &RodasStep<Const<1>>| {
            let t1 = s.t_new();
            let e0 = (s.eval(s.t_old)[0] - s.t_old.cos()).abs();
            let e1 = (s.eval(t1)[0] - t1.cos()).abs();
            worst_end = worst_end.max(e1);
            // Inside a step the extension is only 2nd-order accurate in the stiff limit
            // |h λ| >> 1 (interpolation error O(h^3) beyond the global error at the ends;
            // the internal stages have stage order 1).
            for j in (1..8).filter(|_| (s.h * LAMBDA).abs() > 100.0) {
                let t = s.t_old + j as f64 / 8.0 * s.h;
                let excess = ((s.eval(t)[0] - t.cos()).abs() - e0.max(e1)).max(0.0);
                worst_inside = worst_inside.max(excess / s.h.abs().powi(3));
            }
            Control::Continue
        },
    )
    .expect("integrates");
    assert!(
        (sol.y_end[0] - 10f64.cos()).abs() < 1e-5,
        "{:e}",
        sol.y_end[0] - 10f64.cos()
    );
    // The global error at the step ends is within a few rtol.
    assert!(worst_end < 1e-5, "step ends {worst_end:e}");
    assert!(
        worst_inside < 0.02,
        "inside: error / h^3 up to {worst_inside:e}"
    );
    assert!(sol.stats.accepted < 300, "{:?}", sol.stats);
    // With fixed steps h = 0.05 (|h λ| = 500), the f_t terms make the difference between
    // an accurate solution and an O(h) one.
    let fixed = Options::with_fixed_step(0.05);
    let good = rodas4(
        prothero,
        prothero_jac,
        0.0,
        v1(1.0),
        10.0,
        &[],
        &fixed,
        keep_going,
    )
    .expect("ok");
    let no_ft = |t: f64, y: &V1, fy: &V1| (prothero_jac(t, y, fy).0, v1(0.0));
    let bad = rodas4(prothero, no_ft, 0.0, v1(1.0), 10.0, &[], &fixed, keep_going).expect("ok");
    let e_good = (good.y_end[0] - 10f64.cos()).abs();
    let e_bad = (bad.y_end[0] - 10f64.cos()).abs();
    assert!(e_good < 1e-7, "with f_t: {e_good:e}");
    assert!(
        e_bad > 100.0 * e_good,
        "without f_t: {e_bad:e} vs {e_good:e}"
    );
}

// ---------------------------------------------------------------------------------------
// Directions, dense output, breaks, stop
// ---------------------------------------------------------------------------------------

#[test]
fn backward_in_time() {
    // Riccati from t = 2 back to t = -1 (through the turning point t = 0).
    let opts = Options::with_tolerances(1e-10, 1e-12);
    let mut last_t = 2.0;
    let mut hs_negative = true;
    let sol = rodas4(
        riccati,
        riccati_jac,
        2.0,
        v1(riccati_truth(2.0)),
        -1.0,
        &[],
        &opts,
        |s: &RodasStep<Const<1>>| {
            hs_negative &= s.h < 0.0;
            assert_eq!(s.t_old, last_t, "contiguous steps");
            last_t = s.t_new();
            let tm = s.t_old + 0.5 * s.h;
            assert!((s.eval(tm)[0] - riccati_truth(tm)).abs() < 1e-8);
            Control::Continue
        },
    )
    .expect("integrates");
    assert!(hs_negative);
    assert_eq!(sol.t_end, -1.0);
    assert!((sol.y_end[0] - 0.5).abs() < 1e-9, "{}", sol.y_end[0]);
    // Exponential growth backward = decay forward.
    let f = |_t: f64, y: &V1| -y;
    let j = |_t: f64, _y: &V1, _fy: &V1| (M1::new(-1.0), v1(0.0));
    let sol = rodas4(f, j, 0.0, v1(1.0), -3.0, &[], &opts, keep_going).expect("ok");
    assert!(((sol.y_end[0] - 3f64.exp()) / 3f64.exp()).abs() < 1e-9);
}

#[test]
fn dense_output_is_continuous_and_third_order() {
    // Continuity: eval at the ends reproduces the step's states.
    let opts = Options::with_tolerances(1e-10, 1e-12);
    let mut prev_end: Option<V2> = None;
    let mut worst = 0.0f64;
    rodas4(
        circle,
        circle_jac,
        0.0,
        V2::new(1.0, 0.0),
        6.0,
        &[],
        &opts,
        |s: &RodasStep<Const<2>>| {
            assert_eq!(s.eval(s.t_old), s.r[0]);
            assert!((s.eval(s.t_old + s.h) - s.r[1]).amax() < 1e-15);
            if let Some(p) = prev_end {
                assert_eq!(p, s.r[0]);
            }
            prev_end = Some(s.r[1]);
            for j in 1..10 {
                let t = s.t_old + j as f64 / 10.0 * s.h;
                worst = worst.max((StepRecord::eval(s, t) - circle_truth(t)).amax());
            }
            Control::Continue
        },
    )
    .expect("integrates");
    assert!(worst < 1e-8, "dense error {worst:e}");
    // Order: with fixed steps the interpolation error at mid-step behaves like h^4 (local
    // error of a 3rd-order extension), dominated by it for small steps relative to the
    // global error h^4 too: check the ratio of the max mid-step errors.
    let mid_error = |h: f64| -> f64 {
        let mut e = 0.0f64;
        rodas4(
            circle,
            circle_jac,
            0.0,
            V2::new(1.0, 0.0),
            1.0,
            &[],
            &Options::with_fixed_step(h),
            |s: &RodasStep<Const<2>>| {
                let t = s.t_old + 0.4 * s.h;
                e = e.max((s.eval(t) - circle_truth(t)).amax());
                Control::Continue
            },
        )
        .expect("ok");
        e
    };
    let (e1, e2) = (mid_error(0.1), mid_error(0.05));
    let order = (e1 / e2).log2();
    assert!(order > 3.5 && order < 4.6, "order {order}: {e1:e} {e2:e}");
}

#[test]
fn breaks_restart_the_integration_and_the_stats_add_up() {
    // y' = |t - 1|: a cubic-free piecewise polynomial that the 4th-order quadrature of each
    // piece integrates exactly (y(2) = 1 from y(0) = 0), but not across the kink.
    let f = |t: f64, _y: &V1| v1((t - 1.0).abs());
    // f_t = sign(t - 1), taken on the side of the piece in the integration direction.
    let fwd = |t: f64, _y: &V1, _fy: &V1| (M1::new(0.0), v1(if t < 1.0 { -1.0 } else { 1.0 }));
    let bwd = |t: f64, _y: &V1, _fy: &V1| (M1::new(0.0), v1(if t <= 1.0 { -1.0 } else { 1.0 }));
    let opts = Options::with_fixed_step(0.3);
    let mut starts = Vec::new();
    let mut pieces = Stats::default();
    let sol = rodas4(f, fwd, 0.0, v1(0.0), 2.0, &[1.0, 5.0, -1.0], &opts, |s| {
        starts.push(s.t_old);
        Control::Continue
    })
    .expect("ok");
    assert!(
        starts.contains(&1.0),
        "a step starts at the break: {starts:?}"
    );
    assert!((sol.y_end[0] - 1.0).abs() < 1e-14, "{}", sol.y_end[0]);
    for (a, b) in [(0.0, 1.0), (1.0, 2.0)] {
        let p = rodas4(f, fwd, a, v1(0.0), b, &[], &opts, keep_going).expect("ok");
        pieces += p.stats;
    }
    assert_eq!(sol.stats, pieces, "the stats are the sum over the pieces");
    let across = rodas4(f, fwd, 0.0, v1(0.0), 2.0, &[], &opts, keep_going).expect("ok");
    assert!((across.y_end[0] - 1.0).abs() > 1e-6, "{}", across.y_end[0]);
    // Backward over the same break.
    let sol = rodas4(f, bwd, 2.0, v1(1.0), 0.0, &[1.0], &opts, no_steps).expect("ok");
    assert!(sol.y_end[0].abs() < 1e-14, "{}", sol.y_end[0]);
}

#[test]
fn a_jump_at_a_break_is_seen_one_sidedly() {
    // f jumps at t = 1 and is evaluated branch-wise (t <= 1 is the left branch): each piece
    // sees its own branch, also in the finite-difference f_t at its start, so a tight
    // tolerance costs a handful of steps, forward and backward.
    let f = |t: f64, _y: &V1| v1(if t <= 1.0 { 0.0 } else { 1.0 });
    let j = |t: f64, y: &V1, fy: &V1| fd_jacobian(f, t, y, fy);
    let opts = Options::with_tolerances(1e-12, 1e-14);
    let fwd = rodas4(f, j, 0.0, v1(0.0), 2.0, &[1.0], &opts, no_steps).expect("ok");
    assert!((fwd.y_end[0] - 1.0).abs() < 1e-11, "{}", fwd.y_end[0]);
    assert!(fwd.stats.accepted < 40, "{:?}", fwd.stats);
    // Backward, the time difference must look backward too.
    let jb = |t: f64, y: &V1, fy: &V1| fd_jacobian_masked(f, t, y, fy, Some(&[true]), -1.0);
    let bwd = rodas4(f, jb, 2.0, v1(1.0), 0.0, &[1.0], &opts, no_steps).expect("ok");
    assert!(bwd.y_end[0].abs() < 1e-11, "{}", bwd.y_end[0]);
    assert!(bwd.stats.accepted < 40, "{:?}", bwd.stats);
    // A break at the start of the span counts too.
    let g = |t: f64, _y: &V1| v1(if t <= 0.0 { 5.0 } else { 1.0 });
    let jg = |t: f64, y: &V1, fy: &V1| fd_jacobian(g, t, y, fy);
    let s = rodas4(g, jg, 0.0, v1(0.0), 1.0, &[0.0], &opts, no_steps).expect("ok");
    assert!((s.y_end[0] - 1.0).abs() < 1e-11, "{}", s.y_end[0]);
}

#[test]
fn stop_ends_the_run_at_the_step() {
    let opts = Options::with_tolerances(1e-8, 1e-10);
    let sol = rodas4(
        circle,
        circle_jac,
        0.0,
        V2::new(1.0, 0.0),
        10.0,
        &[3.0],
        &opts,
        |s: &RodasStep<Const<2>>| {
            if s.t_new() > 2.0 {
                Control::Stop
            } else {
                Control::Continue
            }
        },
    )
    .expect("ok");
    assert!(sol.stopped);
    assert!(sol.t_end > 2.0 && sol.t_end < 3.0, "{}", sol.t_end);
    assert!((sol.y_end - circle_truth(sol.t_end)).amax() < 1e-7);
    assert!(sol.dense.is_none());
}

// ---------------------------------------------------------------------------------------
// Work accounting
// ---------------------------------------------------------------------------------------

#[test]
fn work_counters_match_the_calls() {
    let calls = Cell::new(0usize);
    let jcalls = Cell::new(0usize);
    let f = |t: f64, y: &V2| {
        calls.set(calls.get() + 1);
        circle(t, y)
    };
    let j = |t: f64, y: &V2, fy: &V2| {
        jcalls.set(jcalls.get() + 1);
        circle_jac(t, y, fy)
    };
    let opts = Options::with_tolerances(1e-9, 1e-11);
    let sol = rodas4(f, j, 0.0, V2::new(1.0, 0.0), 5.0, &[], &opts, keep_going).expect("ok");
    let s = sol.stats;
    assert_eq!(s.rhs_evals, calls.get());
    assert_eq!(s.jacobian_evals, jcalls.get());
    // f(t0), HINIT, 5 per attempt, f at every accepted step's end but the last.
    assert_eq!(
        s.rhs_evals,
        2 + 5 * (s.accepted + s.rejected) + s.accepted - 1
    );
    assert_eq!(s.jacobian_evals, s.accepted);
    assert_eq!(s.lu_decompositions, s.accepted + s.rejected);
    // Fixed steps: 4 steps, no HINIT.
    calls.set(0);
    let sol = rodas4(
        f,
        j,
        0.0,
        V2::new(1.0, 0.0),
        1.0,
        &[],
        &Options::with_fixed_step(0.3),
        keep_going,
    )
    .unwrap();
    assert_eq!(sol.stats.accepted, 4);
    assert_eq!(sol.stats.rhs_evals, 1 + 5 * 4 + 3);
    assert_eq!(calls.get(), sol.stats.rhs_evals);
}

// ---------------------------------------------------------------------------------------
// Error paths
// ---------------------------------------------------------------------------------------

#[test]
fn nan_from_f_is_reported_promptly() {
    let calls = Cell::new(0usize);
    let f = |t: f64, y: &V1| {
        calls.set(calls.get() + 1);
        if t > 0.5 {
            v1(f64::NAN)
        } else {
            -y
        }
    };
    let j = |_t: f64, _y: &V1, _fy: &V1| (M1::new(-1.0), v1(0.0));
    match rodas4(
        f,
        j,
        0.0,
        v1(1.0),
        1.0,
        &[],
        &Options::default(),
        keep_going,
    ) {
        Err(IntegrateError::NonFinite { t, index, value }) => {
            assert!(t > 0.5 && t < 0.7, "t = {t}");
            assert_eq!(index, 0);
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(calls.get() < 1000, "{} evaluations", calls.get());
    // A NaN at the start, and a NaN Jacobian entry (index i + N j).
    let f0 = |_t: f64, _y: &V1| v1(f64::NAN);
    assert!(matches!(
        rodas4(f0, j, 0.0, v1(1.0), 1.0, &[], &Options::default(), keep_going),
        Err(IntegrateError::NonFinite { t, .. }) if t == 0.0
    ));
    let g = |_t: f64, y: &V2| -y;
    let jbad = |_t: f64, _y: &V2, _fy: &V2| (M2::new(-1.0, 0.0, f64::INFINITY, -1.0), V2::zeros());
    match rodas4(
        g,
        jbad,
        0.0,
        V2::new(1.0, 1.0),
        1.0,
        &[],
        &Options::default(),
        keep_going,
    ) {
        Err(IntegrateError::NonFinite { index, value, .. }) => {
            assert_eq!(index, 1, "entry (1, 0) is index 1 + 2*0");
            assert_eq!(value, f64::INFINITY);
        }
        other => panic!("{other:?}"),
    }
    let jbad_t = |_t: f64, _y: &V2, _fy: &V2| (-M2::identity(), V2::new(0.0, f64::NAN));
    assert!(matches!(
        rodas4(
            g,
            jbad_t,
            0.0,
            V2::new(1.0, 1.0),
            1.0,
            &[],
            &Options::default(),
            keep_going
        ),
        Err(IntegrateError::NonFinite { index: 5, .. })
    ));
}

#[test]
fn step_and_option_limits() {
    let j = |_t: f64, y: &V2, fy: &V2| circle_jac(_t, y, fy);
    let y0 = V2::new(1.0, 0.0);
    let o = Options {
        max_steps: 5,
        ..Options::with_tolerances(1e-10, 1e-12)
    };
    match rodas4(circle, j, 0.0, y0, 100.0, &[], &o, keep_going) {
        Err(IntegrateError::TooManySteps { t, max_steps }) => {
            assert_eq!(max_steps, 5);
            assert!(t > 0.0 && t < 100.0);
        }
        other => panic!("{other:?}"),
    }
    let fixed = Options {
        max_steps: 3,
        ..Options::with_fixed_step(0.1)
    };
    assert!(matches!(
        rodas4(circle, j, 0.0, y0, 1.0, &[], &fixed, keep_going),
        Err(IntegrateError::TooManySteps { max_steps: 3, .. })
    ));
    // h_min larger than what the controller needs.
    let o = Options {
        h_min: 0.5,
        h_init: Some(0.5),
        ..Options::with_tolerances(1e-12, 1e-14)
    };
    assert!(matches!(
        rodas4(circle, j, 0.0, y0, 10.0, &[], &o, keep_going),
        Err(IntegrateError::StepSizeTooSmall { .. })
    ));
    // Spans, initial states, options.
    for (t0, t1) in [(1.0, 1.0), (0.0, f64::NAN), (f64::INFINITY, 1.0)] {
        assert!(matches!(
            rodas4(circle, j, t0, y0, t1, &[], &Options::default(), keep_going),
            Err(IntegrateError::InvalidSpan { .. })
        ));
    }
    assert!(matches!(
        rodas4(
            circle,
            j,
            0.0,
            V2::new(1.0, f64::NAN),
            1.0,
            &[],
            &Options::default(),
            keep_going
        ),
        Err(IntegrateError::InvalidInitialState { index: 1, .. })
    ));
    for (name, o) in [
        ("rtol", Options::with_tolerances(0.0, 1e-10)),
        ("atol", Options::with_tolerances(1e-8, f64::NAN)),
        ("fixed_step", Options::with_fixed_step(-0.1)),
        (
            "max_steps",
            Options {
                max_steps: 0,
                ..Options::default()
            },
        ),
    ] {
        match rodas4(circle, j, 0.0, y0, 1.0, &[], &o, keep_going) {
            Err(IntegrateError::InvalidTolerance { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    // Breaks do not bypass the validation.
    assert!(matches!(
        rodas4(
            circle,
            j,
            0.0,
            y0,
            0.0,
            &[0.5],
            &Options::default(),
            no_steps
        ),
        Err(IntegrateError::InvalidSpan { .. })
    ));
}

#[test]
fn singular_iteration_matrix() {
    // y' = 40 y: with h = 0.1, E = I/(h γ) - J = 40 - 40 = 0.
    let f = |_t: f64, y: &V1| y * 40.0;
    let j = |_t: f64, _y: &V1, _fy: &V1| (M1::new(40.0), v1(0.0));
    match rodas4(
        f,
        j,
        0.0,
        v1(1.0),
        1.0,
        &[],
        &Options::with_fixed_step(0.1),
        keep_going,
    ) {
        Err(IntegrateError::SingularMatrix { t, h }) => assert_eq!((t, h), (0.0, 0.1)),
        other => panic!("{other:?}"),
    }
    let msg = IntegrateError::SingularMatrix { t: 0.0, h: 0.1 }.to_string();
    assert!(msg.contains("t = 0") && msg.contains("1e-1"), "{msg}");
    // Adaptive: the step is halved and the integration goes on.
    let o = Options {
        h_init: Some(0.1),
        ..Options::with_tolerances(1e-8, 1e-10)
    };
    let sol = rodas4(f, j, 0.0, v1(1.0), 0.2, &[], &o, keep_going).expect("recovers");
    assert!(((sol.y_end[0] - 8f64.exp()) / 8f64.exp()).abs() < 1e-6);
    assert!(sol.stats.rejected >= 1);
}
