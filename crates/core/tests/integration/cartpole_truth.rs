//! The cart-pole's exact inverse against an independent truth.
//!
//! With the cart held on `y_d`, the rod obeys the pendulum equation
//! `theta'' = (g sin(theta) - cos(theta) y_d'') / l` (no friction), and the bounded solution is
//! the one that decays at both ends. The truth solves that boundary-value problem directly, on
//! `[-5, 8.5]` with `theta = 0` at both ends (the neglected tails are below
//! `exp(-sqrt(g/l) 6) ~ 3e-12` of the peak), by Numerov's fourth-order scheme and Newton's method
//! on the tridiagonal system: no integrator, no dichotomy, no iteration of the library's. The
//! force then follows from the cart's equation
//! `F = (m_c + m_p) y_d'' + m_p l (cos(theta) theta'' - sin(theta) theta'^2)`, with `theta'` by
//! the five-point stencil. The truth's own error is estimated by halving the step.

use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::plants::CartPole;
use stinv::reference::{Reference, RestToRest};
use stinv::zero_dynamics::ZeroDynamics;

const A: f64 = -5.0;
const B: f64 = 8.5;

/// `y_d''` of the septic move at `t`.
fn accel(traj: &RestToRest, t: f64) -> f64 {
    traj.jet(t, 2).d(2)
}

/// `theta` on the grid `A + i h`, `i = 0..=n`, by Numerov and Newton.
fn pendulum(p: &CartPole, traj: &RestToRest, n: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let h = (B - A) / n as f64;
    let t: Vec<f64> = (0..=n).map(|i| A + i as f64 * h).collect();
    let acc: Vec<f64> = t.iter().map(|&t| accel(traj, t)).collect();
    let f = |i: usize, th: f64| (p.g * th.sin() - th.cos() * acc[i]) / p.l;
    let df = |i: usize, th: f64| (p.g * th.cos() + th.sin() * acc[i]) / p.l;
    let mut th = vec![0.0; n + 1];
    let c = h * h / 12.0;
    let mut polished = false;
    for _newton in 0..50 {
        // Residual of th[i+1] - 2 th[i] + th[i-1] - c (f[i+1] + 10 f[i] + f[i-1]), i = 1..n-1.
        let m = n - 1;
        let (mut sub, mut diag, mut sup, mut rhs) =
            (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        for k in 0..m {
            let i = k + 1;
            rhs[k] = -(th[i + 1] - 2.0 * th[i] + th[i - 1]
                - c * (f(i + 1, th[i + 1]) + 10.0 * f(i, th[i]) + f(i - 1, th[i - 1])));
            sub[k] = 1.0 - c * df(i - 1, th[i - 1]);
            diag[k] = -2.0 - 10.0 * c * df(i, th[i]);
            sup[k] = 1.0 - c * df(i + 1, th[i + 1]);
        }
        // Thomas algorithm.
        for k in 1..m {
            let w = sub[k] / diag[k - 1];
            diag[k] -= w * sup[k - 1];
            rhs[k] -= w * rhs[k - 1];
        }
        let mut delta = vec![0.0; m];
        delta[m - 1] = rhs[m - 1] / diag[m - 1];
        for k in (0..m - 1).rev() {
            delta[k] = (rhs[k] - sup[k] * delta[k + 1]) / diag[k];
        }
        let step = delta.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        for k in 0..m {
            th[k + 1] += delta[k];
        }
        // Quadratic convergence: after a step below 1e-11 the next is at rounding level.
        if polished {
            return (h, t, th);
        }
        polished = step < 1e-11;
    }
    panic!("Newton did not converge");
}

/// The truth at grid node `i`: `(theta, theta', F)`.
fn truth_at(p: &CartPole, traj: &RestToRest, h: f64, t: &[f64], th: &[f64], i: usize) -> [f64; 3] {
    let dth = (-th[i + 2] + 8.0 * th[i + 1] - 8.0 * th[i - 1] + th[i - 2]) / (12.0 * h);
    let a = accel(traj, t[i]);
    let ddth = (p.g * th[i].sin() - th[i].cos() * a) / p.l;
    let force = (p.m_c + p.m_p) * a + p.m_p * p.l * (th[i].cos() * ddth - th[i].sin() * dth * dth);
    [th[i], dth, force]
}

#[test]
fn septic_move_matches_the_boundary_value_truth_tails_included() {
    septic_move_against_the_truth(Method::Exact);
}

#[test]
fn spectral_septic_move_matches_the_boundary_value_truth_tails_included() {
    septic_move_against_the_truth(Method::Spectral);
}

fn septic_move_against_the_truth(method: Method) {
    let p = CartPole::default();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let inv = invert(
        &p.plant().unwrap(),
        &traj,
        &InversionOptions::with_method(method),
        &mut NoObserver,
    )
    .unwrap();
    assert!(inv.converged());
    let [w0, w1] = inv.window();
    // The comparison reaches well past the window on both sides: the tails are tested too.
    let (lo, hi) = (-4.0, 7.5);
    assert!(lo < w0 - 1.0 && hi > w1 + 1.0, "window [{w0}, {w1}]");

    // Two resolutions: steps of 1/1000 and 1/2000 s (the nodes hit 1 and 2.5 s exactly).
    let n = 13_500;
    let (h, t, th) = pendulum(&p, &traj, n);
    let (h2, _, th2) = pendulum(&p, &traj, 2 * n);
    let nodes: Vec<usize> = (0..=n)
        .step_by(5)
        .filter(|&i| t[i] >= lo && t[i] <= hi)
        .collect();
    let times: Vec<f64> = nodes.iter().map(|&i| t[i]).collect();
    let points = inv.points_at(&times).unwrap();
    let t2: Vec<f64> = (0..=2 * n).map(|i| A + i as f64 * h2).collect();

    let mut peak = [0.0f64; 3];
    let mut err = [0.0f64; 3];
    let mut truth_err = [0.0f64; 3];
    for (&i, pt) in nodes.iter().zip(&points) {
        let truth = truth_at(&p, &traj, h, &t, &th, i);
        let fine = truth_at(&p, &traj, h2, &t2, &th2, 2 * i);
        let got = [pt.x[1], pt.x[3], pt.u];
        for k in 0..3 {
            peak[k] = peak[k].max(fine[k].abs());
            err[k] = err[k].max((got[k] - fine[k]).abs());
            truth_err[k] = truth_err[k].max((truth[k] - fine[k]).abs());
        }
        // The cart itself is on y_d, and its velocity on y_d'.
        let jet = traj.jet(pt.t, 2);
        assert!((pt.x[0] - jet.d(0)).abs() < 1e-14 && (pt.x[2] - jet.d(1)).abs() < 1e-14);
    }
    for (k, name) in ["theta", "theta'", "u_d"].iter().enumerate() {
        let (rel, truth_rel) = (err[k] / peak[k], truth_err[k] / peak[k]);
        eprintln!(
            "{method} {name}: inverse {rel:.2e}, truth {truth_rel:.2e} of the peak {:.4e}",
            peak[k]
        );
        // The truth is good to ten times better than the claim it checks...
        assert!(truth_rel < 1e-7, "{name}: truth's own error {truth_rel:e}");
        // ...and the inverse matches it to 1e-6 of the peak, tails included.
        assert!(rel < 1e-6, "{name}: {rel:e} of the peak {}", peak[k]);
    }
    // The force acts half a second before the move starts: the non-causal pre-action.
    let before = inv.eval(0.5).unwrap();
    assert!(before.u.abs() > 1e-3 * peak[2], "pre-action {}", before.u);
}

#[test]
fn zero_dynamics_are_the_inverted_pendulum() {
    let p = CartPole::default();
    let zd = ZeroDynamics::new(&p.plant().unwrap(), 0.0, 1e-9)
        .unwrap()
        .summary("cart-pole", None, vec![]);
    let lambda = (p.g / p.l).sqrt();
    assert_eq!((zd.stable, zd.unstable), (1, 1));
    let re: Vec<f64> = zd.eigenvalues.iter().map(|e| e.re).collect();
    assert!(
        (re[0] + lambda).abs() < 1e-12 && (re[1] - lambda).abs() < 1e-12,
        "{re:?}"
    );
    assert!(zd.eigenvalues.iter().all(|e| e.im == 0.0));
    // c M^-1 B at rest: 1 / (m_c + m_p sin^2 0) = 1 / m_c.
    assert!(
        (zd.decoupling - 1.0 / p.m_c).abs() < 1e-14,
        "{}",
        zd.decoupling
    );
}

#[test]
fn samples_of_the_septic_give_the_septics_inverse() {
    // The degree-7 spline through samples of the septic move is the septic itself (same end
    // conditions, unique interpolant): the inverse from 16 uneven samples must be the same.
    use stinv::reference::SampledReference;
    let p = CartPole::default();
    let plant = p.plant().unwrap();
    let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let times: Vec<f64> = (0..=15)
        .map(|i| {
            let x = i as f64 / 15.0;
            1.0 + 1.5 * (x + 0.04 * (6.0 * x).sin() * x * (1.0 - x))
        })
        .collect();
    let values: Vec<f64> = times.iter().map(|&t| septic.y(t)).collect();
    let samples = SampledReference::new(times, values, 7).unwrap();
    // The exact method on the septic against either method on the samples (the spectral
    // method cuts the window at each of the spline's 14 inner knots).
    let opts = InversionOptions::with_method(Method::Exact);
    let a = invert(&plant, &septic, &opts, &mut NoObserver).unwrap();
    for method in [Method::Exact, Method::Spectral] {
        let b = invert(
            &plant,
            &samples,
            &InversionOptions::with_method(method),
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(a.window(), b.window());
        let times: Vec<f64> = (0..=1000)
            .map(|i| -3.0 + 10.0 * i as f64 / 1000.0)
            .collect();
        let (pa, pb) = (a.points_at(&times).unwrap(), b.points_at(&times).unwrap());
        let peak = pa.iter().fold(0.0f64, |m, p| m.max(p.u.abs()));
        let worst = pa
            .iter()
            .zip(&pb)
            .fold(0.0f64, |m, (x, y)| m.max((x.u - y.u).abs()));
        assert!(worst < 1e-8 * peak, "{method}: {worst:e} of {peak}");
    }
}

/// `Method::Auto` on stiff zero dynamics (a 0.1 mm pendulum: `lambda = +-313 1/s` over a 1.5 s
/// move, stiffness 470): the spectral method, which agrees with the exact sweeps run at a
/// tolerance where they are accuracy-limited; where the collocation's linearised iteration
/// does not contract (a 20 m move tilts the pendulum far off the linearisation), the exact
/// sweeps with a note that says so.
#[test]
fn auto_takes_collocation_on_stiff_zero_dynamics_and_falls_back_to_the_sweeps() {
    let p = CartPole {
        l: 1e-4,
        ..CartPole::default()
    };
    let plant = p.plant().unwrap();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let auto = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(auto.method, Method::Spectral);
    assert!(auto.note.is_none(), "{:?}", auto.note);
    let tight = InversionOptions {
        rtol: 1e-13,
        ..InversionOptions::with_method(Method::Exact)
    };
    let sweeps = invert(&plant, &traj, &tight, &mut NoObserver).unwrap();
    assert!(sweeps.note.as_deref().unwrap_or("").contains("stiff"));
    let times: Vec<f64> = (0..=300).map(|i| 0.5 + i as f64 * 0.01).collect();
    let (a, b) = (
        auto.points_at(&times).unwrap(),
        sweeps.points_at(&times).unwrap(),
    );
    let peak = b.iter().fold(0.0f64, |m, q| m.max(q.u.abs()));
    let worst = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x.u - y.u).abs()));
    assert!(
        worst < 1e-7 * peak,
        "auto vs tight sweeps: {worst:e} of {peak:e}"
    );

    let far = RestToRest::septic(1.0, 2.5, 0.0, 20.0).unwrap();
    let inv = invert(&plant, &far, &InversionOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(inv.method, Method::Exact);
    let note = inv.note.clone().unwrap_or_default();
    assert!(
        note.contains("did not converge") && note.contains("stiff"),
        "{note}"
    );
}

/// A pendulum so slow (g = 1e-6: `lambda = +-1.4e-3 1/s`) that its tails decay by 13 % over
/// the largest padding of 100 s: refused up front, naming the eigenvalue, instead of an
/// iteration that ran to its cap (the misleading "backward sweep" errors); a window
/// long enough for the tails (given explicitly) is the user's choice and runs.
#[test]
fn zero_dynamics_too_slow_for_the_padding_are_refused_naming_the_eigenvalue() {
    let p = CartPole {
        g: 1e-6,
        ..CartPole::default()
    };
    let plant = p.plant().unwrap();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let lambda = (p.g / p.l).sqrt();
    match invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver) {
        Err(e @ stinv::inversion::InversionError::SlowZeroDynamics { re, .. }) => {
            assert!(
                (re.abs() - lambda).abs() < 1e-9 * lambda,
                "{re} vs {lambda}"
            );
            let text = e.to_string();
            assert!(
                text.contains("max_padding = 100") && text.contains("1.4142e-3"),
                "{text}"
            );
        }
        other => panic!("expected SlowZeroDynamics, got {other:?}"),
    }
}
