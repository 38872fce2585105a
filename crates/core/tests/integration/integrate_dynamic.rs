//! The integrators on states whose dimension is known only at run time (`DVector`): the same
//! arithmetic as on static vectors, so the same numbers, bit for bit, for DOPRI5, DOP853 and
//! RODAS4 (with breakpoints, dense output and step callbacks).

use stinv::integrate::{
    dop853, dopri5, fd_jacobian, keep_going, rodas4, Control, DVector, DenseStep, Options,
    RodasStep, SVector, StepRecord,
};

/// A forced, damped pendulum with a kink in its forcing at t = 1.
fn pendulum_s(t: f64, y: &SVector<f64, 2>) -> SVector<f64, 2> {
    SVector::<f64, 2>::new(y[1], -y[0].sin() - 0.3 * y[1] + (t - 1.0).abs())
}

fn pendulum_d(t: f64, y: &DVector<f64>) -> DVector<f64> {
    DVector::from_vec(vec![y[1], -y[0].sin() - 0.3 * y[1] + (t - 1.0).abs()])
}

#[test]
fn explicit_methods_give_the_same_numbers_on_static_and_dynamic_states() {
    let opts = Options::with_tolerances(1e-10, 1e-12);
    let ys = SVector::<f64, 2>::new(0.4, -0.1);
    let yd = DVector::from_vec(vec![0.4, -0.1]);
    for (t0, t1) in [(0.0, 3.0), (3.0, -0.5)] {
        let mut ends_s = Vec::new();
        let mut ends_d = Vec::new();
        let a = dopri5(
            pendulum_s,
            t0,
            ys,
            t1,
            &[1.0],
            &opts,
            |s: &DenseStep<_, 5>| {
                ends_s.push(s.eval(s.t_old + 0.3 * s.h));
                Control::Continue
            },
        )
        .expect("static");
        let b = dopri5(
            pendulum_d,
            t0,
            yd.clone(),
            t1,
            &[1.0],
            &opts,
            |s: &DenseStep<_, 5>| {
                ends_d.push(s.eval(s.t_old + 0.3 * s.h));
                Control::Continue
            },
        )
        .expect("dynamic");
        assert_eq!(a.stats, b.stats);
        assert_eq!(a.y_end.as_slice(), b.y_end.as_slice());
        assert_eq!(ends_s.len(), ends_d.len());
        for (x, y) in ends_s.iter().zip(&ends_d) {
            assert_eq!(x.as_slice(), y.as_slice());
        }
        let c = dop853(pendulum_s, t0, ys, t1, &[1.0], &opts, keep_going).expect("static");
        let d = dop853(pendulum_d, t0, yd.clone(), t1, &[1.0], &opts, keep_going).expect("dyn");
        assert_eq!(c.stats, d.stats);
        assert_eq!(c.y_end.as_slice(), d.y_end.as_slice());
        let (dc, dd) = (c.dense.expect("dense"), d.dense.expect("dense"));
        for k in 0..=50 {
            let t = t0 + (t1 - t0) * k as f64 / 50.0;
            assert_eq!(
                dc.eval(t).expect("inside").as_slice(),
                dd.eval(t).expect("inside").as_slice()
            );
        }
    }
}

#[test]
fn rodas4_gives_the_same_numbers_on_static_and_dynamic_states() {
    let opts = Options::with_tolerances(1e-7, 1e-9);
    let ys = SVector::<f64, 2>::new(0.4, -0.1);
    let yd = DVector::from_vec(vec![0.4, -0.1]);
    let js = |t: f64, y: &SVector<f64, 2>, fy: &SVector<f64, 2>| fd_jacobian(pendulum_s, t, y, fy);
    let jd = |t: f64, y: &DVector<f64>, fy: &DVector<f64>| fd_jacobian(pendulum_d, t, y, fy);
    let mut mid_s = Vec::new();
    let mut mid_d = Vec::new();
    let a = rodas4(
        pendulum_s,
        js,
        0.0,
        ys,
        3.0,
        &[1.0],
        &opts,
        |s: &RodasStep<_>| {
            mid_s.push(s.eval(s.t_old() + 0.5 * s.h()));
            Control::Continue
        },
    )
    .expect("static");
    let b = rodas4(
        pendulum_d,
        jd,
        0.0,
        yd,
        3.0,
        &[1.0],
        &opts,
        |s: &RodasStep<_>| {
            mid_d.push(s.eval(s.t_old() + 0.5 * s.h()));
            Control::Continue
        },
    )
    .expect("dynamic");
    assert_eq!(a.stats, b.stats);
    assert_eq!(a.y_end.as_slice(), b.y_end.as_slice());
    for (x, y) in mid_s.iter().zip(&mid_d) {
        assert_eq!(x.as_slice(), y.as_slice());
    }
    assert!(a.stats.accepted > 10);
}
