//! Tests of `stinv::integrate` (Dormand-Prince 5(4) with dense output) against
//! independent analytic truths.

use std::cell::Cell;

use nalgebra::Const;
use nalgebra::{SMatrix, Vector1};
use stinv::integrate::{
    dopri5, dopri5_step, keep_going, Control, DenseSolution, IntegrateError, Options, SVector,
    Stats,
};

use crate::common::until;

type V1 = SVector<f64, 1>;
type V2 = SVector<f64, 2>;
type V4 = SVector<f64, 4>;

fn v1(x: f64) -> V1 {
    Vector1::new(x)
}

fn tight() -> Options {
    Options::with_tolerances(1e-11, 1e-13)
}

fn dense_of<const N: usize>(
    sol: &stinv::integrate::Solution<Const<N>>,
) -> &DenseSolution<Const<N>> {
    sol.dense.as_ref().expect("dense output requested")
}

/// Max-norm of a vector difference.
fn dist<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> f64 {
    (a - b).amax()
}

// ---------------------------------------------------------------------------------------
// Scalar exponentials, both directions
// ---------------------------------------------------------------------------------------

#[test]
fn exponential_growth_and_decay_forward_and_backward() {
    // (lambda, t0, t1): y' = lambda y, y(t0) = exp(lambda t0).
    let cases = [
        (1.0, 0.0, 5.0),
        (1.0, 5.0, 0.0),
        (1.0, 0.0, -3.0),
        (-1.0, 0.0, 5.0),
        (-1.0, 5.0, 0.0),
        (-1.0, 2.0, -3.0),
    ];
    for &(lambda, t0, t1) in &cases {
        let f = |_t: f64, y: &V1| y * lambda;
        let sol = dopri5(
            f,
            t0,
            v1((lambda * t0).exp()),
            t1,
            &[],
            &tight(),
            keep_going,
        )
        .expect("integrates");
        let truth = (lambda * t1).exp();
        let rel = (sol.y_end[0] - truth).abs() / truth;
        assert!(rel < 1e-9, "lambda {lambda}, {t0} -> {t1}: rel err {rel:e}");
        assert_eq!(sol.t_end, t1, "lands exactly on t1");
        assert!(!sol.stopped);
        let d = dense_of(&sol);
        assert_eq!(d.direction(), if t1 > t0 { 1.0 } else { -1.0 });
        assert_eq!((d.t_start(), d.t_end()), (t0, t1));
        // Dense output inside the span against the truth.
        for j in 0..=40 {
            let t = t0 + (t1 - t0) * j as f64 / 40.0;
            let y = d.eval(t).expect("inside")[0];
            let truth = (lambda * t).exp();
            assert!((y - truth).abs() / truth < 1e-9, "t = {t}: {y} vs {truth}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Harmonic oscillator over many periods
// ---------------------------------------------------------------------------------------

#[test]
fn harmonic_oscillator_many_periods_and_energy() {
    let w = 2.0;
    let f = move |_t: f64, y: &V2| V2::new(y[1], -w * w * y[0]);
    let periods = 25.0;
    let t1 = periods * 2.0 * std::f64::consts::PI / w;
    let y0 = V2::new(1.0, 0.0);
    let sol = dopri5(
        f,
        0.0,
        y0,
        t1,
        &[],
        &Options::with_tolerances(1e-10, 1e-12),
        keep_going,
    )
    .expect("ok");
    let truth = |t: f64| V2::new((w * t).cos(), -w * (w * t).sin());
    let e_end = dist(&sol.y_end, &truth(t1));
    assert!(e_end < 1e-7, "end error {e_end:e}");
    let energy = |y: &V2| 0.5 * (y[1] * y[1] + w * w * y[0] * y[0]);
    let e0 = energy(&y0);
    let drift = (energy(&sol.y_end) - e0).abs() / e0;
    assert!(drift < 1e-8, "energy drift {drift:e}");
    // Dense output over the whole span, and the maximum energy deviation along it.
    let d = dense_of(&sol);
    let mut hint = 0;
    let mut max_err: f64 = 0.0;
    let mut max_drift: f64 = 0.0;
    for j in 0..=5000 {
        let t = t1 * j as f64 / 5000.0;
        let y = d.eval_hint(t, &mut hint);
        max_err = max_err.max(dist(&y, &truth(t)));
        max_drift = max_drift.max((energy(&y) - e0).abs() / e0);
    }
    assert!(max_err < 1e-7, "dense error {max_err:e}");
    assert!(max_drift < 1e-8, "dense energy drift {max_drift:e}");
}

// ---------------------------------------------------------------------------------------
// 4x4 linear system with an analytic matrix exponential
// ---------------------------------------------------------------------------------------

/// A = Q B Q with Q = H/2 (H the 4x4 Sylvester-Hadamard matrix, Q symmetric orthogonal)
/// and B = blockdiag([[a, w], [-w, a]], l3, l4): exp(A t) = Q exp(B t) Q analytically.
struct Linear4 {
    q: SMatrix<f64, 4, 4>,
    a: f64,
    w: f64,
    l3: f64,
    l4: f64,
}

impl Linear4 {
    fn new() -> Self {
        #[rustfmt::skip]
        let h = SMatrix::<f64, 4, 4>::new(
            1.0,  1.0,  1.0,  1.0,
            1.0, -1.0,  1.0, -1.0,
            1.0,  1.0, -1.0, -1.0,
            1.0, -1.0, -1.0,  1.0,
        );
        Self {
            q: h * 0.5,
            a: -0.1,
            w: 3.0,
            l3: -0.5,
            l4: 0.2,
        }
    }

    fn b(&self) -> SMatrix<f64, 4, 4> {
        let mut b = SMatrix::<f64, 4, 4>::zeros();
        b[(0, 0)] = self.a;
        b[(0, 1)] = self.w;
        b[(1, 0)] = -self.w;
        b[(1, 1)] = self.a;
        b[(2, 2)] = self.l3;
        b[(3, 3)] = self.l4;
        b
    }

    fn matrix(&self) -> SMatrix<f64, 4, 4> {
        self.q * self.b() * self.q
    }

    fn expm(&self, t: f64) -> SMatrix<f64, 4, 4> {
        let mut e = SMatrix::<f64, 4, 4>::zeros();
        let (c, s) = ((self.w * t).cos(), (self.w * t).sin());
        let ea = (self.a * t).exp();
        e[(0, 0)] = ea * c;
        e[(0, 1)] = ea * s;
        e[(1, 0)] = -ea * s;
        e[(1, 1)] = ea * c;
        e[(2, 2)] = (self.l3 * t).exp();
        e[(3, 3)] = (self.l4 * t).exp();
        self.q * e * self.q
    }
}

#[test]
fn linear_4x4_matches_matrix_exponential() {
    let sys = Linear4::new();
    // Sanity of the construction: Q orthogonal.
    assert!((sys.q * sys.q - SMatrix::<f64, 4, 4>::identity()).amax() < 1e-15);
    let a = sys.matrix();
    let f = move |_t: f64, y: &V4| a * y;
    let y0 = V4::new(1.0, -0.5, 0.25, 2.0);
    for &t1 in &[6.0, -4.0] {
        let sol = dopri5(f, 0.0, y0, t1, &[], &tight(), keep_going).expect("ok");
        let truth = sys.expm(t1) * y0;
        let e = dist(&sol.y_end, &truth) / truth.amax();
        assert!(e < 1e-9, "t1 = {t1}: rel err {e:e}");
        let d = dense_of(&sol);
        let mut hint = 0;
        for j in 0..=300 {
            let t = t1 * j as f64 / 300.0;
            let truth = sys.expm(t) * y0;
            let y = d.eval_hint(t, &mut hint);
            assert!(dist(&y, &truth) < 1e-9 * truth.amax().max(1.0), "t = {t}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Convergence and tolerance proportionality
// ---------------------------------------------------------------------------------------

/// y' = y cos t, y(0) = 1: y = exp(sin t).
fn expsin(t: f64, y: &V1) -> V1 {
    y * t.cos()
}

#[test]
fn global_error_scales_with_tolerance() {
    let sys = Linear4::new();
    let a = sys.matrix();
    let y0 = V4::new(1.0, -0.5, 0.25, 2.0);
    let t1 = 10.0;
    let truth = sys.expm(t1) * y0;
    let err_at = |tol: f64| {
        let sol = dopri5(
            move |_t: f64, y: &V4| a * y,
            0.0,
            y0,
            t1,
            &[],
            &Options::with_tolerances(tol, tol),
            keep_going,
        )
        .expect("ok");
        (dist(&sol.y_end, &truth), sol.stats)
    };
    let (e6, s6) = err_at(1e-6);
    let (e9, s9) = err_at(1e-9);
    let ratio = e6 / e9;
    println!("tolerance scaling: err(1e-6) = {e6:e}, err(1e-9) = {e9:e}, ratio {ratio:.1}; steps {} vs {}", s6.accepted, s9.accepted);
    // Ideal tolerance proportionality gives 1000.
    assert!((150.0..6000.0).contains(&ratio), "ratio {ratio}");
    assert!(s9.accepted > s6.accepted);

    // Same on a nonlinear scalar problem.
    let err1 = |tol: f64| {
        let sol = dopri5(
            expsin,
            0.0,
            v1(1.0),
            20.0,
            &[],
            &Options::with_tolerances(tol, tol),
            keep_going,
        )
        .expect("ok");
        (sol.y_end[0] - 20f64.sin().exp()).abs()
    };
    let ratio = err1(1e-6) / err1(1e-9);
    println!("tolerance scaling (exp(sin t)): ratio {ratio:.1}");
    assert!((150.0..6000.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn fixed_step_global_error_is_fifth_order() {
    let t1: f64 = 5.0;
    let truth = t1.sin().exp();
    let err = |h: f64| {
        let sol = dopri5(
            expsin,
            0.0,
            v1(1.0),
            t1,
            &[],
            &Options::with_fixed_step(h),
            keep_going,
        )
        .expect("ok");
        assert_eq!(sol.t_end, t1);
        assert_eq!(sol.stats.accepted, (t1 / h).round() as usize);
        assert_eq!(sol.stats.rejected, 0);
        (sol.y_end[0] - truth).abs()
    };
    let hs = [0.2, 0.1, 0.05, 0.025];
    let errs: Vec<f64> = hs.iter().map(|&h| err(h)).collect();
    for i in 0..hs.len() - 1 {
        let ratio = errs[i] / errs[i + 1];
        println!(
            "fixed step h = {} -> {}: err {:e} -> {:e}, ratio {ratio:.2}",
            hs[i],
            hs[i + 1],
            errs[i],
            errs[i + 1]
        );
        assert!(
            (20.0..45.0).contains(&ratio),
            "ratio {ratio} at h = {}",
            hs[i]
        );
    }
}

#[test]
fn dense_output_is_fourth_order_between_steps() {
    // Max error at the step mid-points, fixed steps h and h/2, on the oscillator
    // (non-trivial dense error in every component).
    let f = |_t: f64, y: &V2| V2::new(y[1], -y[0]);
    let truth = |t: f64| V2::new(t.cos(), -t.sin());
    let t1 = 4.0;
    let mid_err = |h: f64, t1: f64| {
        let sol = dopri5(
            f,
            0.0,
            V2::new(1.0, 0.0),
            t1,
            &[],
            &Options::with_fixed_step(h),
            keep_going,
        )
        .expect("ok");
        let d = dense_of(&sol);
        let mut m: f64 = 0.0;
        for s in d.steps() {
            let t = s.t_old + 0.5 * s.h;
            m = m.max(dist(&d.eval(t).expect("inside"), &truth(t)));
        }
        m
    };
    let hs = [0.4, 0.2, 0.1, 0.05];
    for &dir in &[1.0, -1.0] {
        let errs: Vec<f64> = hs.iter().map(|&h| mid_err(h, dir * t1)).collect();
        for i in 0..hs.len() - 1 {
            let ratio = errs[i] / errs[i + 1];
            println!(
                "dense mid-step (dir {dir}) h = {} -> {}: {:e} -> {:e}, ratio {ratio:.2}",
                hs[i],
                hs[i + 1],
                errs[i],
                errs[i + 1]
            );
            assert!(ratio > 14.0, "ratio {ratio} at h = {}", hs[i]);
        }
    }
}

#[test]
fn dense_local_errors_have_the_expected_orders() {
    // Against the exact flow from each step's own start value (oscillator: a rotation),
    // which separates the interpolant's local error from the global error: an order-4
    // continuous extension has local error O(h^5) (ratio 32 per halving) at theta = 1/2,
    // the order-5 step O(h^6) (ratio 64) at theta = 1.
    let f = |_t: f64, y: &V2| V2::new(y[1], -y[0]);
    let flow = |tau: f64, y: &V2| {
        let (c, s) = (tau.cos(), tau.sin());
        V2::new(c * y[0] + s * y[1], -s * y[0] + c * y[1])
    };
    let local = |h: f64, theta: f64| {
        let sol = dopri5(
            f,
            0.0,
            V2::new(1.0, 0.5),
            -3.2,
            &[],
            &Options::with_fixed_step(h),
            keep_going,
        )
        .expect("ok");
        let mut m: f64 = 0.0;
        for s in dense_of(&sol).steps() {
            let y = s.r[0];
            let t = s.t_old + theta * s.h;
            m = m.max(dist(
                &dense_of(&sol).eval(t).expect("inside"),
                &flow(theta * s.h, &y),
            ));
        }
        m
    };
    for &(theta, lo, hi) in &[(0.5, 26.0, 40.0), (0.3, 26.0, 40.0), (1.0, 52.0, 80.0)] {
        for &h in &[0.4, 0.2, 0.1] {
            let ratio = local(h, theta) / local(h / 2.0, theta);
            println!(
                "local dense error, theta = {theta}, h = {h} -> {}: ratio {ratio:.2}",
                h / 2.0
            );
            assert!(
                (lo..hi).contains(&ratio),
                "theta {theta}, h {h}: ratio {ratio}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Round trips, backward dense output, extend
// ---------------------------------------------------------------------------------------

fn van_der_pol(_t: f64, y: &V2) -> V2 {
    V2::new(y[1], (1.0 - y[0] * y[0]) * y[1] - y[0])
}

fn pendulum(_t: f64, y: &V2) -> V2 {
    V2::new(y[1], -y[0].sin())
}

#[test]
fn forward_then_backward_returns_to_start() {
    // Well-conditioned both ways: the nonlinear pendulum (conservative) over 20 time
    // units, and Van der Pol over a short span (its limit cycle attracts forward, so
    // backward integration amplifies errors: keep the span short).
    let opts = Options::with_tolerances(1e-10, 1e-12);
    type Rhs = fn(f64, &V2) -> V2;
    let cases: [(Rhs, V2, f64, f64); 3] = [
        (pendulum, V2::new(2.5, 0.0), 20.0, 1e-8),
        (pendulum, V2::new(1.0, -0.3), -20.0, 1e-8),
        (van_der_pol, V2::new(2.0, 0.0), 3.0, 1e-8),
    ];
    for (f, y0, t1, tol) in cases {
        let fwd = dopri5(f, 0.0, y0, t1, &[], &opts, keep_going).expect("fwd");
        let back = dopri5(f, t1, fwd.y_end, 0.0, &[], &opts, keep_going).expect("back");
        assert_eq!(back.t_end, 0.0);
        let e = dist(&back.y_end, &y0);
        println!("round trip 0 -> {t1} -> 0: error {e:e}");
        assert!(e < tol, "round trip error {e:e}");
    }
}

#[test]
fn backward_dense_eval_and_cursor_in_both_query_orders() {
    // y' = -y integrated backward from t = 2 (y = e^-2) to t = -1.
    let f = |_t: f64, y: &V1| -y;
    let sol = dopri5(f, 2.0, v1((-2.0f64).exp()), -1.0, &[], &tight(), keep_going).expect("ok");
    let d = dense_of(&sol);
    assert_eq!(d.direction(), -1.0);
    assert!(d.len() > 3 && !d.is_empty());
    assert!(d.steps().iter().all(|s| s.h < 0.0));
    assert!(d.contains(2.0) && d.contains(-1.0) && d.contains(0.3));
    assert!(!d.contains(2.1) && !d.contains(-1.1) && !d.contains(f64::NAN));

    let n = 2001;
    let ts_inc: Vec<f64> = (0..n)
        .map(|j| -1.0 + 3.0 * j as f64 / (n - 1) as f64)
        .collect();
    let ts_dec: Vec<f64> = ts_inc.iter().rev().copied().collect();
    for ts in [&ts_inc, &ts_dec] {
        let mut hint = 0;
        let mut hint_far = usize::MAX; // any hint value is fine
        for &t in ts.iter() {
            let a = d.eval(t).expect("inside")[0];
            let b = d.eval_hint(t, &mut hint)[0];
            let c = d.eval_hint(t, &mut hint_far)[0];
            let truth = (-t).exp();
            assert!((a - b).abs() <= 1e-15 * truth, "eval vs eval_hint at {t}");
            assert_eq!(b, c);
            assert!((a - truth).abs() < 1e-9 * truth, "t = {t}: {a} vs {truth}");
        }
    }
    // sample() in arbitrary order.
    let ts = [0.0, 1.5, -0.7, 2.0, -1.0];
    let vals = d.sample(&ts).expect("inside");
    for (t, v) in ts.iter().zip(&vals) {
        assert!((v[0] - (-t).exp()).abs() < 1e-9 * (-t).exp());
    }
    // Ends: exact values, clamping, slack, and OutOfRange.
    assert_eq!(d.eval(2.0).expect("start")[0], (-2.0f64).exp());
    assert_eq!(d.eval(-1.0).expect("end")[0], sol.y_end[0]);
    assert!(d.eval(-1.0 - 1e-14).is_ok(), "within slack");
    let mut hint = 0;
    assert_eq!(
        d.eval_hint(-5.0, &mut hint),
        sol.y_end,
        "clamped to the end"
    );
    assert_eq!(
        d.eval_hint(7.0, &mut hint)[0],
        (-2.0f64).exp(),
        "clamped to the start"
    );
    assert!(d.eval_hint(f64::NAN, &mut hint)[0].is_nan());
    match d.eval(2.5) {
        Err(IntegrateError::OutOfRange { t, t_start, t_end }) => {
            assert_eq!((t, t_start, t_end), (2.5, 2.0, -1.0));
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    assert!(matches!(
        d.eval(-1.5),
        Err(IntegrateError::OutOfRange { .. })
    ));
    assert!(matches!(d.sample(&[0.0, 3.0]), Err(IntegrateError::OutOfRange { t, .. }) if t == 3.0));
}

#[test]
fn dense_continuity_and_end_values() {
    let sol = dopri5(
        van_der_pol,
        0.0,
        V2::new(2.0, 0.0),
        7.0,
        &[],
        &Options::default(),
        keep_going,
    )
    .expect("ok");
    let d = dense_of(&sol);
    for w in d.steps().windows(2) {
        let (a, b) = (&w[0], &w[1]);
        // End of step a (theta = 1) equals the start of step b (r1 = y_old).
        let end_a = a.r[0] + a.r[1];
        assert!(dist(&end_a, &b.r[0]) < 1e-14);
        assert!((a.t_old + a.h - b.t_old).abs() < 1e-14);
    }
    assert_eq!(d.eval(7.0).expect("end"), sol.y_end);
}

#[test]
fn extend_contiguous_pieces_both_directions() {
    let f = |_t: f64, y: &V2| V2::new(y[1], -y[0]);
    let truth = |t: f64| V2::new(t.cos(), -t.sin());
    let opts = tight();
    for &dir in &[1.0, -1.0] {
        let (ta, tb, tc) = (0.0, dir * 1.3, dir * 3.0);
        let a = dopri5(f, ta, truth(ta), tb, &[], &opts, keep_going).expect("a");
        let b = dopri5(f, a.t_end, a.y_end, tc, &[], &opts, keep_going).expect("b");
        let mut d = a.dense.clone().expect("dense");
        let (la, lb) = (d.len(), b.dense.as_ref().expect("dense").len());
        d.extend(b.dense.clone().expect("dense"))
            .expect("contiguous");
        assert_eq!(d.len(), la + lb);
        assert_eq!((d.t_start(), d.t_end()), (ta, tc));
        let mut hint = 0;
        for j in 0..=600 {
            let t = tc * j as f64 / 600.0;
            let y = d.eval(t).expect("inside");
            assert!(dist(&y, &truth(t)) < 1e-9, "t = {t}");
            assert_eq!(d.eval_hint(t, &mut hint), y);
        }
        // Not contiguous: a gap.
        let c = dopri5(
            f,
            dir * 3.5,
            truth(dir * 3.5),
            dir * 4.0,
            &[],
            &opts,
            keep_going,
        )
        .expect("c");
        let before = d.clone();
        match d.extend(c.dense.expect("dense")) {
            Err(IntegrateError::InvalidSpan { t0, t1 }) => assert_eq!((t0, t1), (tc, dir * 3.5)),
            other => panic!("expected InvalidSpan, got {other:?}"),
        }
        assert_eq!(d, before, "unchanged on error");
        // Wrong direction (starts at the end but runs back).
        let r = dopri5(f, tc, truth(tc), 0.0, &[], &opts, keep_going).expect("r");
        assert!(matches!(
            d.extend(r.dense.expect("dense")),
            Err(IntegrateError::InvalidSpan { .. })
        ));
    }
}

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

#[test]
fn nan_rhs_gives_non_finite_promptly() {
    let calls = Cell::new(0usize);
    let f = |t: f64, y: &V2| {
        calls.set(calls.get() + 1);
        if t > 0.5 {
            V2::new(y[1], f64::NAN)
        } else {
            V2::new(y[1], -y[0])
        }
    };
    match dopri5(
        f,
        0.0,
        V2::new(1.0, 0.0),
        10.0,
        &[],
        &Options::default(),
        keep_going,
    ) {
        Err(IntegrateError::NonFinite { t, index, value }) => {
            assert!(t > 0.5 && t < 1.0, "t = {t}");
            assert_eq!(index, 1);
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(calls.get() < 200, "{} calls", calls.get());

    // Infinite at the very first evaluation, and backward.
    let g = |_t: f64, _y: &V2| V2::new(0.0, f64::INFINITY);
    assert_eq!(
        dopri5(
            g,
            1.0,
            V2::zeros(),
            -1.0,
            &[],
            &Options::default(),
            keep_going
        )
        .map(|s| s.t_end),
        Err(IntegrateError::NonFinite {
            t: 1.0,
            index: 1,
            value: f64::INFINITY
        })
    );
    // Same with fixed steps.
    let calls = Cell::new(0usize);
    let h = |t: f64, y: &V1| {
        calls.set(calls.get() + 1);
        if t < -0.3 {
            v1(f64::NAN)
        } else {
            -y
        }
    };
    assert!(matches!(
        dopri5(h, 0.0, v1(1.0), -1.0, &[], &Options::with_fixed_step(0.1), keep_going),
        Err(IntegrateError::NonFinite { t, index: 0, .. }) if (-0.4..-0.3).contains(&t)
    ));
    assert!(calls.get() <= 1 + 6 * 4);
}

#[test]
fn stiff_problem_hits_max_steps_promptly() {
    let calls = Cell::new(0usize);
    let f = |t: f64, y: &V1| {
        calls.set(calls.get() + 1);
        v1(-1e7 * (y[0] - t.cos()))
    };
    let opts = Options {
        max_steps: 50,
        ..Options::default()
    };
    match dopri5(f, 0.0, v1(0.0), 1.0, &[], &opts, keep_going) {
        Err(IntegrateError::TooManySteps { t, max_steps }) => {
            assert_eq!(max_steps, 50);
            assert!((0.0..1e-3).contains(&t), "t = {t}");
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
    assert!(calls.get() <= 2 + 6 * 50, "{} calls", calls.get());
    // Fixed steps count against max_steps too.
    let opts = Options {
        max_steps: 5,
        ..Options::with_fixed_step(0.01)
    };
    assert!(matches!(
        dopri5(|_t, y: &V1| -y, 0.0, v1(1.0), 1.0, &[], &opts, keep_going),
        Err(IntegrateError::TooManySteps { max_steps: 5, t }) if (t - 0.05).abs() < 1e-12
    ));
}

#[test]
fn step_size_too_small_near_blow_up() {
    // y' = y^2, y(0) = 1: y = 1 / (1 - t) blows up at t = 1.
    let f = |_t: f64, y: &V1| v1(y[0] * y[0]);
    match dopri5(f, 0.0, v1(1.0), 2.0, &[], &Options::default(), keep_going) {
        Err(IntegrateError::StepSizeTooSmall { t, h }) => {
            // The numerical blow-up time differs from 1 by the global error.
            assert!((t - 1.0).abs() < 1e-6, "t = {t}");
            assert!(h > 0.0 && h < 1e-12, "h = {h:e}");
        }
        other => panic!("expected StepSizeTooSmall, got {other:?}"),
    }
    // A large h_min trips early on a problem that needs small steps.
    let opts = Options {
        h_min: 0.5,
        ..Options::default()
    };
    let g = |t: f64, _y: &V1| v1((50.0 * t).cos());
    assert!(matches!(
        dopri5(g, 0.0, v1(0.0), -10.0, &[], &opts, keep_going),
        Err(IntegrateError::StepSizeTooSmall { h, .. }) if h < 0.0 && h > -0.5
    ));
}

#[test]
fn invalid_inputs_report_the_value() {
    let f = |_t: f64, y: &V2| -y;
    let y0 = V2::new(1.0, 2.0);
    let ok = Options::default();
    assert_eq!(
        dopri5(f, 1.0, y0, 1.0, &[], &ok, keep_going).err(),
        Some(IntegrateError::InvalidSpan { t0: 1.0, t1: 1.0 })
    );
    assert!(matches!(
        dopri5(f, 0.0, y0, f64::NAN, &[], &ok, keep_going),
        Err(IntegrateError::InvalidSpan { t0, t1 }) if t0 == 0.0 && t1.is_nan()
    ));
    assert_eq!(
        dopri5(f, f64::NEG_INFINITY, y0, 0.0, &[], &ok, keep_going).err(),
        Some(IntegrateError::InvalidSpan {
            t0: f64::NEG_INFINITY,
            t1: 0.0
        })
    );
    assert_eq!(
        dopri5(f, -f64::MAX, y0, f64::MAX, &[], &ok, keep_going).err(),
        Some(IntegrateError::InvalidSpan {
            t0: -f64::MAX,
            t1: f64::MAX
        })
    );
    assert_eq!(
        dopri5(
            f,
            0.0,
            V2::new(1.0, f64::INFINITY),
            1.0,
            &[],
            &ok,
            keep_going
        )
        .err(),
        Some(IntegrateError::InvalidInitialState {
            index: 1,
            value: f64::INFINITY
        })
    );
    let bad = |o: Options, name: &str, value: f64| {
        match dopri5(f, 0.0, y0, 1.0, &[], &o, keep_going) {
            Err(IntegrateError::InvalidTolerance { name: n, value: v }) => {
                assert_eq!(n, name);
                assert!(
                    v == value || (v.is_nan() && value.is_nan()),
                    "{name}: {v} vs {value}"
                );
            }
            other => panic!("expected InvalidTolerance({name}), got {other:?}"),
        }
        assert!(o.validate().is_err());
    };
    bad(Options { rtol: 0.0, ..ok }, "rtol", 0.0);
    bad(
        Options {
            rtol: f64::NAN,
            ..ok
        },
        "rtol",
        f64::NAN,
    );
    bad(Options { atol: -1e-9, ..ok }, "atol", -1e-9);
    bad(
        Options {
            atol: f64::INFINITY,
            ..ok
        },
        "atol",
        f64::INFINITY,
    );
    bad(Options { max_steps: 0, ..ok }, "max_steps", 0.0);
    bad(
        Options {
            fixed_step: Some(0.0),
            ..ok
        },
        "fixed_step",
        0.0,
    );
    bad(
        Options {
            fixed_step: Some(-0.1),
            ..ok
        },
        "fixed_step",
        -0.1,
    );
    bad(Options { h_min: -1.0, ..ok }, "h_min", -1.0);
    bad(
        Options {
            h_init: Some(f64::NAN),
            ..ok
        },
        "h_init",
        f64::NAN,
    );
    bad(
        Options {
            h_max: Some(0.0),
            ..ok
        },
        "h_max",
        0.0,
    );
    bad(
        Options {
            h_max: Some(1e-13),
            ..ok
        },
        "h_max",
        1e-13,
    );
    assert_eq!(ok.validate(), Ok(()));
    // Messages name the values.
    let msg = IntegrateError::StepSizeTooSmall { t: 0.5, h: 1e-13 }.to_string();
    assert!(msg.contains("1e-13") && msg.contains("0.5"), "{msg}");
    let msg = IntegrateError::InvalidTolerance {
        name: "rtol",
        value: -1.0,
    }
    .to_string();
    assert!(msg.contains("rtol") && msg.contains("-1e0"), "{msg}");
}

// ---------------------------------------------------------------------------------------
// Stop predicate, stats, options
// ---------------------------------------------------------------------------------------

#[test]
fn dopri5_until_stops_where_asked() {
    // y' = 1, stop once y >= 3 (forward) / y <= -3 (backward).
    let f = |_t: f64, _y: &V1| v1(1.0);
    for &dir in &[1.0, -1.0] {
        let opts = Options {
            h_max: Some(0.25),
            ..Options::default()
        };
        let seen = Cell::new(0usize);
        let sol = dopri5(
            f,
            0.0,
            v1(0.0),
            dir * 10.0,
            &[],
            &opts,
            until(|t, y| {
                seen.set(seen.get() + 1);
                assert!((y[0] - t).abs() < 1e-12);
                if dir * y[0] >= 3.0 {
                    Control::Stop
                } else {
                    Control::Continue
                }
            }),
        )
        .expect("ok");
        assert!(sol.stopped);
        assert!(
            dir * sol.t_end >= 3.0 && dir * sol.t_end <= 3.25 + 1e-12,
            "t_end {}",
            sol.t_end
        );
        assert!((sol.y_end[0] - sol.t_end).abs() < 1e-12);
        assert_eq!(
            seen.get(),
            sol.stats.accepted,
            "called after every accepted step"
        );
        let d = dense_of(&sol);
        assert_eq!(d.t_end(), sol.t_end);
        let last = d.steps().last().expect("steps");
        assert!(
            dir * last.t_old < 3.0,
            "the step before had not reached the threshold"
        );
        assert!(d.eval(dir * 2.5).is_ok() && d.eval(dir * 5.0).is_err());
    }
    // Never stopping: not stopped, ends on t1.
    let sol = dopri5(
        f,
        0.0,
        v1(0.0),
        2.0,
        &[],
        &Options::default(),
        until(|_, _| Control::Continue),
    )
    .expect("ok");
    assert!(!sol.stopped && sol.t_end == 2.0);
    // Stopping at the first step with fixed steps.
    let sol = dopri5(
        f,
        0.0,
        v1(0.0),
        2.0,
        &[],
        &Options::with_fixed_step(0.5),
        until(|_, _| Control::Stop),
    )
    .expect("ok");
    assert!(sol.stopped && sol.t_end == 0.5 && sol.stats.accepted == 1);
}

#[test]
fn stats_follow_the_documented_formula() {
    let calls = Cell::new(0usize);
    let f = |_t: f64, y: &V2| {
        calls.set(calls.get() + 1);
        van_der_pol(0.0, y)
    };
    // Automatic initial step: 2 + 6 (accepted + rejected).
    let sol = dopri5(
        f,
        0.0,
        V2::new(2.0, 0.0),
        20.0,
        &[],
        &Options::default(),
        keep_going,
    )
    .expect("ok");
    let s = sol.stats;
    assert_eq!(s.rhs_evals, calls.get());
    assert_eq!(s.rhs_evals, 2 + 6 * (s.accepted + s.rejected));
    assert_eq!(s.accepted, dense_of(&sol).len());
    // Given (too large) initial step: rejections happen; 1 + 6 (accepted + rejected).
    calls.set(0);
    let opts = Options {
        h_init: Some(5.0),
        ..Options::default()
    };
    let sol = dopri5(f, 0.0, V2::new(2.0, 0.0), 20.0, &[], &opts, keep_going).expect("ok");
    let s2 = sol.stats;
    assert!(s2.rejected > 0);
    assert_eq!(s2.rhs_evals, calls.get());
    assert_eq!(s2.rhs_evals, 1 + 6 * (s2.accepted + s2.rejected));
    // Fixed steps: 1 + 6 accepted.
    calls.set(0);
    let sol = dopri5(
        f,
        0.0,
        V2::new(2.0, 0.0),
        1.0,
        &[],
        &Options::with_fixed_step(0.3),
        keep_going,
    )
    .expect("ok");
    assert_eq!(
        sol.stats,
        Stats {
            rhs_evals: 1 + 6 * 4,
            accepted: 4,
            rejected: 0,
            jacobian_evals: 0,
            lu_decompositions: 0,
        }
    );
    assert_eq!(calls.get(), 25);
    let steps: Vec<f64> = dense_of(&sol).steps().iter().map(|s| s.h).collect();
    assert!((steps[3] - 0.1).abs() < 1e-15 && (steps[0] - 0.3).abs() < 1e-15);
    // AddAssign totals field-wise.
    let mut tot = s;
    tot += s2;
    assert_eq!(tot.rhs_evals, s.rhs_evals + s2.rhs_evals);
    assert_eq!(tot.accepted, s.accepted + s2.accepted);
    assert_eq!(tot.rejected, s.rejected + s2.rejected);
}

#[test]
fn no_overshoot_h_max_and_no_dense() {
    for &(t0, t1) in &[(0.0, 3.7), (1.0, -2.3)] {
        let lo = f64::min(t0, t1);
        let hi = f64::max(t0, t1);
        let out_of_span = Cell::new(0usize);
        let f = |t: f64, y: &V2| {
            if t < lo || t > hi {
                out_of_span.set(out_of_span.get() + 1);
            }
            van_der_pol(t, y)
        };
        let opts = Options {
            h_max: Some(0.05),
            ..Options::default()
        };
        let sol = dopri5(f, t0, V2::new(2.0, 0.0), t1, &[], &opts, keep_going).expect("ok");
        assert_eq!(out_of_span.get(), 0, "rhs evaluated outside the span");
        assert_eq!(sol.t_end, t1);
        let d = dense_of(&sol);
        assert!(d.steps().iter().all(|s| s.h.abs() <= 0.05 * (1.0 + 1e-12)));
        assert!(d.len() as f64 >= (t1 - t0).abs() / 0.05);
        // dense = false: same end state, no dense output.
        let nd = dopri5(
            f,
            t0,
            V2::new(2.0, 0.0),
            t1,
            &[],
            &Options {
                dense: false,
                ..opts
            },
            keep_going,
        )
        .expect("ok");
        assert!(nd.dense.is_none());
        assert_eq!(nd.y_end, sol.y_end);
        assert_eq!(nd.stats, sol.stats);
    }
}

#[test]
fn options_defaults_and_builders() {
    let o = Options::default();
    assert_eq!(o.rtol, 1e-8);
    assert_eq!(o.atol, 1e-10);
    assert_eq!(o.max_steps, 100_000);
    assert_eq!(o.h_init, None);
    assert_eq!(o.h_max, None);
    assert_eq!(o.h_min, 1e-12);
    assert_eq!(o.fixed_step, None);
    assert!(o.dense);
    let t = Options::with_tolerances(1e-6, 1e-9);
    assert_eq!((t.rtol, t.atol), (1e-6, 1e-9));
    assert_eq!(
        Options {
            rtol: 1e-8,
            atol: 1e-10,
            ..t
        },
        o
    );
    assert_eq!(Options::with_fixed_step(0.1).fixed_step, Some(0.1));
}

#[test]
fn raw_step_forward_and_backward() {
    let mut f = |_t: f64, y: &V1| *y;
    for &h in &[0.1, -0.1, 0.05] {
        let y = v1(1.0);
        let k1 = f(0.0, &y);
        let s = dopri5_step(&mut f, 0.0, &y, &k1, h);
        let local = (s.y_new[0] - h.exp()).abs();
        // Local error of a 5th-order method ~ C h^6.
        assert!(local < 2e-3 * h.powi(6).abs(), "h = {h}: {local:e}");
        assert_eq!(s.k_new, s.y_new, "k_new = f(t+h, y_new)");
        // The embedded 4th-order error estimate is of size ~ h^5 and dominates.
        assert!(s.err[0].abs() > local && s.err[0].abs() < 1e-2 * h.powi(5).abs());
    }
}

#[test]
fn step_callback_sees_every_accepted_step_and_matches_the_dense_output() {
    use stinv::integrate::DenseStep;
    let f = |_t: f64, y: &SVector<f64, 2>| SVector::<f64, 2>::new(y[1], -y[0]);
    let y0 = SVector::<f64, 2>::new(1.0, 0.0);
    let opts = Options::with_tolerances(1e-10, 1e-12);
    let full = dopri5(f, 0.0, y0, 7.0, &[], &opts, keep_going).unwrap();
    let dense = full.dense.unwrap();
    let mut records: Vec<DenseStep<Const<2>>> = Vec::new();
    let lean = Options {
        dense: false,
        ..opts
    };
    let sol = dopri5(f, 0.0, y0, 7.0, &[], &lean, |s: &DenseStep<Const<2>>| {
        records.push(s.clone());
        Control::Continue
    })
    .unwrap();
    assert!(sol.dense.is_none());
    assert_eq!(records.len(), sol.stats.accepted);
    assert_eq!(records.len(), dense.len());
    for (r, d) in records.iter().zip(dense.steps()) {
        assert_eq!(r.t_old, d.t_old);
        assert_eq!(r.h, d.h);
        let tm = r.t_old + 0.37 * r.h;
        assert_eq!(r.eval(tm), d.eval(tm));
        assert!((r.eval(tm)[0] - tm.cos()).abs() < 1e-8);
    }
    // Stopping from the callback.
    let mut n = 0;
    let sol = dopri5(f, 0.0, y0, 7.0, &[], &lean, |_s: &DenseStep<Const<2>>| {
        n += 1;
        if n == 5 {
            Control::Stop
        } else {
            Control::Continue
        }
    })
    .unwrap();
    assert!(sol.stopped && sol.stats.accepted == 5);
}
