//! Stable inversion against independent truths: the replay through the plant, and for the
//! linear system the convolution with the dichotomy kernel.

use nalgebra::{SMatrix, SVector};
use stinv::inversion::{
    invert, Integrator, InversionError, InversionOptions, IterationInfo, Method, NoObserver,
};
use stinv::linalg::SplitError;
use stinv::plants::robot::RobotPlant;
use stinv::plants::LinearNmp;
use stinv::reference::{Reference, Trajectory};

fn robot() -> RobotPlant {
    RobotPlant::default()
}

/// The paper's window, `[t0 - 1, tf + 1]`.
fn paper_window() -> InversionOptions {
    InversionOptions::paper_window(Method::Exact)
}

fn robot_inverse(method: Method) -> stinv::StableInverse<RobotPlant, Trajectory> {
    let opts = InversionOptions::paper_window(method);
    invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap()
}

#[test]
fn exact_inverse_of_the_paper_case_replays_to_1e9() {
    let mut changes = Vec::new();
    let mut obs = |i: &IterationInfo| changes.push(i.change);
    let opts = paper_window();
    let inv = invert(&robot(), &Trajectory::default(), &opts, &mut obs).unwrap();
    assert!(inv.converged());
    assert_eq!(changes.len(), inv.iterations);
    assert_eq!((inv.t_start, inv.t_end), (0.0, 3.0));
    let replay = inv.replay_max_error.unwrap();
    assert!(replay <= 1e-9, "replay error {replay:e}");
    // The Picard iteration contracts: each change well below the previous.
    for w in changes.windows(2) {
        assert!(w[1] < 0.5 * w[0], "{changes:?}");
    }
    // Bounded and at rest at both ends of the window (stable inverse).
    let a = inv.eval(0.0).unwrap();
    let mid = inv.eval(1.5).unwrap();
    let b = inv.eval(3.0).unwrap();
    assert!(a.w.amax() < 1e-2 * mid.w.amax());
    assert!(b.w.amax() < 0.5 * mid.w.amax());
    assert!(a.u.abs() < 1e-2 * inv.u_max().unwrap());
    // The desired output is y_d: theta_l - theta_p of the desired state.
    for t in [0.3, 1.2, 1.7, 2.5] {
        let p = inv.eval(t).unwrap();
        assert!((p.x[2] - p.x[4] - p.jet.y()).abs() < 1e-14);
    }
    // Outside the window the tails continue it: continuous at both ends, decaying away.
    let (a_in, a_out) = (inv.eval(0.0).unwrap(), inv.eval(-1e-9).unwrap());
    assert!((a_in.w - a_out.w).amax() < 1e-9 * mid.w.amax());
    let (b_in, b_out) = (inv.eval(3.0).unwrap(), inv.eval(3.0 + 1e-9).unwrap());
    assert!((b_in.w - b_out.w).amax() < 1e-9 * mid.w.amax());
    assert!(inv.eval(-2.0).unwrap().w.amax() < 1e-4 * a.w.amax().max(1e-300));
    assert!(inv.eval(15.0).unwrap().w.amax() < 1e-4 * b.w.amax());
    assert!(matches!(
        inv.eval(f64::NAN),
        Err(InversionError::InvalidTime { .. })
    ));
}

#[test]
fn the_automatic_window_makes_the_tails_negligible() {
    let inv = invert(
        &robot(),
        &Trajectory::default(),
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .unwrap();
    // Slowest unstable Re 6.12 at the start, slowest stable Re -1.40 at the end, tail_tol 1e-6.
    let (before, after) = (1.0 - inv.t_start, inv.t_end - 2.0);
    assert!((before - 1e6f64.ln() / 6.12).abs() < 0.01, "{before}");
    assert!((after - 1e6f64.ln() / 1.40).abs() < 0.05, "{after}");
    assert!(inv.note.is_none());
    assert!(
        inv.tail_start < 1e-5 && inv.tail_end < 1e-5,
        "{} {}",
        inv.tail_start,
        inv.tail_end
    );
    assert!(inv.replay_max_error.unwrap() <= 1e-9);
    // Inside the paper's window it agrees with the paper-window inverse to its truncation.
    let paper = robot_inverse(Method::Exact);
    let mut worst = 0.0f64;
    for k in 0..=100 {
        let t = 1.0 + k as f64 / 100.0;
        worst = worst.max((inv.eval(t).unwrap().u - paper.eval(t).unwrap().u).abs());
    }
    assert!(worst < 1e-7, "{worst:e}");
    // A cap cuts: said so, naming the option.
    let capped = invert(
        &robot(),
        &Trajectory::default(),
        &InversionOptions {
            max_padding: 2.0,
            replay: false,
            ..InversionOptions::default()
        },
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(capped.t_end, 4.0);
    let note = capped.note.clone().unwrap();
    assert!(
        note.contains("max_padding") && note.contains("end"),
        "{note}"
    );
}

#[test]
fn paper_method_converges_and_is_an_approximation() {
    let paper = robot_inverse(Method::Paper);
    let exact = robot_inverse(Method::Exact);
    assert!(paper.converged());
    let e = paper.replay_max_error.unwrap();
    // An approximation: far from exact, but it tracks to a few milliradians.
    assert!(e > 1e-6 && e < 5e-2, "paper replay error {e:e}");
    // Both agree during the transition to the size of that error.
    let dp = paper.eval(1.5).unwrap();
    let de = exact.eval(1.5).unwrap();
    assert!((dp.u - de.u).abs() < 0.05 * exact.u_max().unwrap());
}

#[test]
fn septic_trajectory_inverts_exactly_too() {
    let traj = Trajectory::septic(1.0, 1.8, 0.3, 1.2).unwrap();
    let inv = invert(&robot(), &traj, &paper_window(), &mut NoObserver).unwrap();
    assert!(inv.replay_max_error.unwrap() <= 1e-9);
}

#[test]
fn too_aggressive_trajectory_is_a_prompt_error() {
    let traj = Trajectory::paper(1.0, 1.05, 200.0).unwrap();
    for method in [Method::Exact, Method::Paper] {
        let err = invert(
            &robot(),
            &traj,
            &InversionOptions::paper_window(method),
            &mut NoObserver,
        )
        .unwrap_err();
        match err {
            InversionError::Diverged { iteration, .. } => assert!(iteration >= 1),
            InversionError::Sweep { iteration, .. } => assert!(iteration >= 1),
            InversionError::IterationCap { .. } => {}
            other => panic!("expected divergence, got {other}"),
        }
    }
}

#[test]
fn iteration_cap_is_reported_or_accepted() {
    let opts = InversionOptions {
        max_iterations: 2,
        ..paper_window()
    };
    let err = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap_err();
    match err {
        InversionError::IterationCap {
            iterations, change, ..
        } => {
            assert_eq!(iterations, 2);
            assert!(change > 1e-10);
        }
        other => panic!("{other}"),
    }
    let opts = InversionOptions {
        accept_unconverged: true,
        replay: false,
        ..opts
    };
    let inv = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap();
    assert_eq!(inv.termination, stinv::inversion::Termination::IterationCap);
    assert!(inv.replay_max_error.is_none());
}

#[test]
fn an_observer_can_cancel_and_integration_failures_are_not_divergence() {
    use std::ops::ControlFlow;
    use stinv::inversion::Cancellable;
    let mut obs = Cancellable(|i: &IterationInfo| {
        if i.iteration >= 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    let err = invert(&robot(), &Trajectory::default(), &paper_window(), &mut obs).unwrap_err();
    assert_eq!(err, InversionError::Cancelled { iteration: 2 });
    let opts = InversionOptions {
        max_steps: 3,
        ..paper_window()
    };
    match invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver) {
        Err(InversionError::Sweep {
            iteration: 1,
            sweep: "backward",
            error: stinv::integrate::IntegrateError::TooManySteps { .. },
        }) => {}
        other => panic!("{other:?}"),
    }
    let opts = InversionOptions {
        padding: Some(1e9),
        ..InversionOptions::default()
    };
    match invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver) {
        Err(
            e @ InversionError::GridTooLarge {
                name: "check_dt", ..
            },
        ) => {
            assert!(e.to_string().contains("window"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_window_and_options_are_named() {
    let traj = Trajectory::default();
    let opts = InversionOptions {
        window: Some([1.2, 3.0]),
        ..InversionOptions::default()
    };
    assert!(matches!(
        invert(&robot(), &traj, &opts, &mut NoObserver),
        Err(InversionError::InvalidWindow { t_start, .. }) if t_start == 1.2
    ));
    for (name, opts) in [
        (
            "rtol",
            InversionOptions {
                rtol: 0.0,
                ..InversionOptions::default()
            },
        ),
        (
            "tol",
            InversionOptions {
                tol: f64::NAN,
                ..InversionOptions::default()
            },
        ),
        (
            "padding",
            InversionOptions {
                padding: Some(-1.0),
                ..InversionOptions::default()
            },
        ),
        (
            "max_iterations",
            InversionOptions {
                max_iterations: 0,
                ..InversionOptions::default()
            },
        ),
    ] {
        match invert(&robot(), &traj, &opts, &mut NoObserver) {
            Err(InversionError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let e = "newton".parse::<Method>().unwrap_err();
    assert!(e.to_string().contains("'newton'"), "{e}");
}

#[test]
fn non_hyperbolic_zero_dynamics_are_refused() {
    let sys = LinearNmp {
        q: SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, -1.0), // eigenvalues 0 and -1
        ..LinearNmp::default()
    };
    let err = invert(
        &sys,
        &Trajectory::default(),
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .unwrap_err();
    match err {
        InversionError::Split {
            error: SplitError::NotHyperbolic { re, .. },
            ..
        } => assert!(re.abs() < 1e-12),
        other => panic!("{other}"),
    }
}

/// The bounded solution of `eta' = Q eta + p y_d` by convolution with the dichotomy kernel, for
/// the default `Q = [[0, 1], [6, -1]]` (eigenvalues 2 with eigenvector (1, 2), -3 with (1, -3))
/// and `p = (0, 1)`: `P_s p = (-0.2, 0.6)`, `P_u p = (0.2, 0.4)`, so
/// `eta(t) = int_{-inf}^t e^{-3(t-s)} (-0.2, 0.6) y_d(s) ds - int_t^inf e^{2(t-s)} (0.2, 0.4) y_d(s) ds`.
fn convolution_truth(traj: &Trajectory, t: f64) -> SVector<f64, 2> {
    let (t0, tf) = traj.transition();
    let (y0, y1) = traj.rest();
    // Tails where y_d is constant, analytically.
    let b = t.min(t0);
    let mut stable = y0 * (-3.0 * (t - b)).exp() / 3.0; // int_{-inf}^{b}
    let a = t.max(tf);
    let mut unstable = y1 * (2.0 * (t - a)).exp() / 2.0; // int_{a}^{inf}
                                                         // Middle parts by composite Gauss-Legendre (5 points, 400 panels).
    let gl = |f: &dyn Fn(f64) -> f64, lo: f64, hi: f64| -> f64 {
        if hi <= lo {
            return 0.0;
        }
        let x = [
            0.0,
            0.538_469_310_105_683,
            -0.538_469_310_105_683,
            0.906_179_845_938_664,
            -0.906_179_845_938_664,
        ];
        let w = [
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
            0.236_926_885_056_189,
        ];
        let n = 400;
        let h = (hi - lo) / n as f64;
        let mut s = 0.0;
        for k in 0..n {
            let c = lo + (k as f64 + 0.5) * h;
            for j in 0..5 {
                s += w[j] * f(c + 0.5 * h * x[j]) * 0.5 * h;
            }
        }
        s
    };
    stable += gl(&|s| (-3.0 * (t - s)).exp() * traj.y(s), b, t.min(tf));
    // For t > tf the stable integral also covers [tf, t] with y_d = y1.
    if t > tf {
        stable += y1 * (1.0 - (-3.0 * (t - tf)).exp()) / 3.0;
    }
    unstable += gl(&|s| (2.0 * (t - s)).exp() * traj.y(s), t.max(t0), a);
    if t < t0 {
        unstable += y0 * (1.0 - (2.0 * (t - t0)).exp()) / 2.0;
    }
    SVector::<f64, 2>::new(
        -0.2 * stable - 0.2 * unstable,
        0.6 * stable - 0.4 * unstable,
    )
}

#[test]
fn linear_system_matches_its_convolution_solution() {
    let sys = LinearNmp::default();
    for traj in [
        Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        Trajectory::septic(0.5, 1.5, 0.4, -1.3).unwrap(),
        Trajectory::paper(1.0, 2.0, 2.0).unwrap(),
    ] {
        // Without tolerance continuation every sweep is at full accuracy, so the iteration count
        // shows the coupling alone: a linear system decouples exactly in the split coordinates.
        let opts = InversionOptions {
            padding: Some(6.0),
            continuation: false,
            ..InversionOptions::default()
        };
        let inv = invert(&sys, &traj, &opts, &mut NoObserver).unwrap();
        assert!(inv.converged());
        // Two iterations, plus at most two more for the noise-floor test where the change of the
        // second is already at the sweeps' integration error.
        assert!(
            inv.iterations <= 4,
            "a linear system needs no real iteration: {}",
            inv.iterations
        );
        assert!(
            inv.replay_max_error.unwrap() <= 1e-9,
            "{:?}",
            inv.replay_max_error
        );
        let mut worst = 0.0f64;
        for k in 0..=100 {
            let t = inv.t_start + (inv.t_end - inv.t_start) * k as f64 / 100.0;
            let got = inv.eval(t).unwrap().w;
            let want = convolution_truth(&traj, t);
            worst = worst.max((got - want).amax());
        }
        assert!(worst < 1e-8, "{traj:?}: max |w - convolution| = {worst:e}");
        // For a linear system the tails are exact: far outside the window too.
        for t in [
            inv.t_start - 3.0,
            inv.t_start - 0.5,
            inv.t_end + 0.5,
            inv.t_end + 4.0,
        ] {
            let d = (inv.eval(t).unwrap().w - convolution_truth(&traj, t)).amax();
            assert!(d < 1e-8, "{traj:?}: tail at t = {t}: {d:e}");
        }
        // The automatic window sizes from the zeros 2 and -3; its tails are as exact.
        let auto = invert(&sys, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
        let (t0, tf) = traj.transition();
        assert!((t0 - auto.t_start - 1e6f64.ln() / 2.0).abs() < 1e-9);
        assert!((auto.t_end - tf - 1e6f64.ln() / 3.0).abs() < 1e-9);
        for t in [t0 - 10.0, t0 - 1.0, 0.5 * (t0 + tf), tf + 1.0, tf + 10.0] {
            let d = (auto.eval(t).unwrap().w - convolution_truth(&traj, t)).amax();
            assert!(d < 1e-8, "{traj:?}: automatic window at t = {t}: {d:e}");
        }
    }
}

#[test]
fn convolution_truth_solves_the_ode() {
    // Check the test's own truth: finite-difference derivative equals Q eta + p y_d.
    let traj = Trajectory::septic(1.0, 2.0, 0.2, 1.0).unwrap();
    let sys = LinearNmp::default();
    for t in [0.2, 1.3, 1.77, 2.6] {
        let h = 1e-5;
        let d = (convolution_truth(&traj, t + h) - convolution_truth(&traj, t - h)) / (2.0 * h);
        let want = sys.q * convolution_truth(&traj, t) + sys.p * traj.y(t);
        assert!((d - want).amax() < 1e-6, "t = {t}: {d} vs {want}");
    }
}

#[test]
fn tiny_and_fast_moves_converge_and_small_ones_scale_linearly() {
    let robot = robot();
    let reference = robot_inverse(Method::Exact);
    for h in [1e-6, 1e-10] {
        let traj = Trajectory::paper(1.0, 2.0, h).unwrap();
        let inv = invert(&robot, &traj, &paper_window(), &mut NoObserver).unwrap();
        assert!(inv.converged());
        // For a tiny move the dynamics are linear: u_d / h is the same for every small h, and
        // the paper's move (h = 2) differs from 2x that only through the nonlinearity.
        let per_rad = inv.eval(1.5).unwrap().u / h;
        let paper_per_rad = reference.eval(1.5).unwrap().u / 2.0;
        assert!(
            (per_rad - paper_per_rad).abs() < 0.2 * paper_per_rad.abs(),
            "{per_rad} vs {paper_per_rad}"
        );
        assert!(inv.replay_max_error.unwrap() <= 1e-9 * h);
        if h == 1e-6 {
            let other = invert(
                &robot,
                &Trajectory::paper(1.0, 2.0, 1e-10).unwrap(),
                &paper_window(),
                &mut NoObserver,
            )
            .unwrap();
            let a = inv.eval(1.3).unwrap().u / 1e-6;
            let b = other.eval(1.3).unwrap().u / 1e-10;
            assert!((a - b).abs() < 1e-5 * a.abs(), "linear scaling: {a} vs {b}");
        }
    }
    // A feasible but fast move (2 rad in 0.2 s, u up to 1.3 kN m) is not "divergence".
    let fast = Trajectory::paper(1.0, 1.2, 2.0).unwrap();
    let inv = invert(&robot, &fast, &paper_window(), &mut NoObserver).unwrap();
    assert!(inv.converged() && inv.replay_max_error.unwrap() < 1e-8 && inv.u_max().unwrap() > 1e3);
}

#[test]
fn padding_converges_the_truncated_boundary_conditions() {
    // The replay checks the ODE, not the boundary conditions: compare windows instead. The exact
    // inverse on [t0 - p, tf + p] must settle as p grows (the linearised manifolds become exact).
    let robot = robot();
    let traj = Trajectory::default();
    let run = |padding: f64| {
        let opts = InversionOptions {
            padding: Some(padding),
            replay: false,
            ..InversionOptions::default()
        };
        invert(&robot, &traj, &opts, &mut NoObserver).unwrap()
    };
    let (p05, p1, p2) = (run(0.5), run(1.0), run(2.0));
    let mut d05: f64 = 0.0;
    let mut d1: f64 = 0.0;
    for k in 0..=100 {
        let t = 1.0 + k as f64 / 100.0;
        let u2 = p2.eval(t).unwrap().u;
        d05 = d05.max((p05.eval(t).unwrap().u - u2).abs());
        d1 = d1.max((p1.eval(t).unwrap().u - u2).abs());
    }
    eprintln!("u_d on [t0, tf]: padding 0.5 vs 2: {d05:e}, padding 1 vs 2: {d1:e}");
    assert!(d1 < 5e-9, "padding 1 vs 2: {d1:e}");
    assert!(
        d05 > 2.0 * d1,
        "padding 0.5 must be visibly worse: {d05:e} vs {d1:e}"
    );
}

#[test]
fn an_unreachable_threshold_is_a_cap_not_a_divergence() {
    // At the sweeps' noise floor the change wobbles up and down; that is not divergence.
    let opts = InversionOptions {
        tol: 1e-300,
        max_iterations: 25,
        accept_unconverged: true,
        replay: false,
        ..paper_window()
    };
    let inv = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap();
    assert_eq!(inv.termination, stinv::inversion::Termination::IterationCap);
    assert_eq!(inv.iterations, 25);
}

#[test]
fn anderson_mixing_reaches_the_same_inverse_with_less_work() {
    let robot = robot();
    let run = |traj: &Trajectory, anderson: usize| {
        let opts = InversionOptions {
            anderson,
            ..paper_window()
        };
        invert(&robot, traj, &opts, &mut NoObserver).unwrap()
    };
    for traj in [
        Trajectory::default(),
        Trajectory::septic(1.0, 1.5, 0.0, 3.0).unwrap(),
    ] {
        let plain = run(&traj, 0);
        let mixed = run(&traj, 2);
        assert!(
            mixed.rhs_evals < plain.rhs_evals,
            "{} vs {}",
            mixed.rhs_evals,
            plain.rhs_evals
        );
        assert!(mixed.replay_max_error.unwrap() <= 1e-9);
        for k in 0..=30 {
            let t = plain.t_start + (plain.t_end - plain.t_start) * k as f64 / 30.0;
            let (a, b) = (plain.eval(t).unwrap().u, mixed.eval(t).unwrap().u);
            assert!(
                (a - b).abs() < 1e-7 * plain.u_max().unwrap(),
                "t = {t}: {a} vs {b}"
            );
        }
    }
    // The paper's method is never mixed: it runs as printed.
    let paper = |anderson| {
        let opts = InversionOptions {
            anderson,
            ..InversionOptions::paper_window(Method::Paper)
        };
        invert(&robot, &Trajectory::default(), &opts, &mut NoObserver)
            .unwrap()
            .changes
    };
    assert_eq!(paper(0), paper(3));
}

/// The two sweep integrators are different methods on the same problem: their exact inverses
/// agree to the sweeps' accuracy, both replay, DOP853 needs fewer evaluations; `auto` is RK45
/// for the paper's method (as printed) and DOP853 for the exact one.
#[test]
fn rk45_and_dop853_sweeps_give_the_same_inverse() {
    let robot = robot();
    let run = |method: Method, integrator: Integrator| {
        let opts = InversionOptions {
            integrator,
            ..InversionOptions::paper_window(method)
        };
        invert(&robot, &Trajectory::default(), &opts, &mut NoObserver).unwrap()
    };
    for method in [Method::Exact, Method::Paper] {
        let rk = run(method, Integrator::Rk45);
        let dp = run(method, Integrator::Dop853);
        assert_eq!(
            (rk.integrator, dp.integrator),
            (Integrator::Rk45, Integrator::Dop853)
        );
        assert!(
            dp.rhs_evals < rk.rhs_evals,
            "{method}: {} vs {}",
            dp.rhs_evals,
            rk.rhs_evals
        );
        let mut worst = 0.0f64;
        for k in 0..=300 {
            let t = rk.t_start + (rk.t_end - rk.t_start) * k as f64 / 300.0;
            worst = worst.max((rk.eval(t).unwrap().u - dp.eval(t).unwrap().u).abs());
        }
        assert!(worst < 1e-7, "{method}: max |du_d| = {worst:e}");
        let (e_rk, e_dp) = (rk.replay_max_error.unwrap(), dp.replay_max_error.unwrap());
        match method {
            Method::Auto | Method::Exact | Method::Spectral | Method::Modal => {
                assert!(e_rk < 1e-9 && e_dp < 1e-9, "{e_rk:e} {e_dp:e}")
            }
            // The paper's approximation error is the method's, not the integrator's.
            Method::Paper => assert!((e_rk - e_dp).abs() < 1e-6 * e_rk, "{e_rk:e} {e_dp:e}"),
        }
    }
    assert_eq!(
        run(Method::Paper, Integrator::Auto).integrator,
        Integrator::Rk45
    );
    assert_eq!(
        run(Method::Exact, Integrator::Auto).integrator,
        Integrator::Dop853
    );
    assert!(matches!(
        "rk4".parse::<Integrator>(),
        Err(stinv::names::UnknownName { name, .. }) if name == "rk4"
    ));
}

/// `u_max` is computed on first use, on the check grid; sampling on that grid fills it from the
/// samples (the same grid, so the same value), another grid leaves it to be computed.
#[test]
fn u_max_is_the_same_however_it_is_reached() {
    let inv = robot_inverse(Method::Exact);
    let fresh = || inv.clone();
    let direct = fresh().u_max().unwrap();
    let from_samples = {
        let i = fresh();
        let s = i.sample(i.check_dt()).unwrap();
        let m = s.u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
        assert_eq!(i.u_max().unwrap(), m);
        m
    };
    assert_eq!(direct, from_samples);
    let other = fresh();
    let _ = other.sample(0.01).unwrap();
    assert_eq!(other.u_max().unwrap(), direct);
    // The paper's peak input, |u_d| = 7.44 N m.
    assert!((direct - 7.4387).abs() < 1e-3, "{direct}");
}

#[test]
fn tolerances_at_the_limit_of_double_precision_converge_and_below_it_are_refused() {
    // rtol = 1e-14 with the default atol once loosened atol to 1e-4 at the continuation's start
    // and reported a false divergence; 3e-15 never reached "full accuracy".
    for rtol in [1e-14, 3e-15] {
        let opts = InversionOptions {
            rtol,
            ..paper_window()
        };
        let inv = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap();
        assert!(inv.converged(), "rtol {rtol:e}");
        let replay = inv.replay_max_error.unwrap();
        assert!(replay < 1e-11, "rtol {rtol:e}: replay {replay:e}");
    }
    for (rtol, replay_rtol) in [(1e-30, 1e-10), (1e-18, 1e-10), (1e-10, 1e-16)] {
        let opts = InversionOptions {
            rtol,
            replay_rtol,
            ..paper_window()
        };
        let e = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap_err();
        let bad = if rtol < 1e-15 { "rtol" } else { "replay_rtol" };
        assert!(
            matches!(e, InversionError::InvalidOption { name, .. } if name == bad),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.contains("double precision") && msg.len() < 200, "{msg}");
    }
}

#[test]
fn tolerances_too_loose_or_too_tight_and_window_with_padding_are_option_errors() {
    // rtol 0.99 or 10 was accepted (dq errors of the size of dq), atol 1e-300 ended in a
    // step-size underflow and atol 1e6 in a divergence, and window with padding silently
    // dropped padding: each is an InvalidOption naming the option and its value.
    let cases: [(&str, f64, InversionOptions); 7] = [
        (
            "rtol",
            0.99,
            InversionOptions {
                rtol: 0.99,
                ..paper_window()
            },
        ),
        (
            "rtol",
            10.0,
            InversionOptions {
                rtol: 10.0,
                ..paper_window()
            },
        ),
        (
            "replay_rtol",
            0.5,
            InversionOptions {
                replay_rtol: 0.5,
                ..paper_window()
            },
        ),
        (
            "atol",
            1e-300,
            InversionOptions {
                atol: 1e-300,
                ..paper_window()
            },
        ),
        (
            "atol",
            1e6,
            InversionOptions {
                atol: 1e6,
                ..paper_window()
            },
        ),
        (
            "replay_atol",
            1e-31,
            InversionOptions {
                replay_atol: 1e-31,
                ..paper_window()
            },
        ),
        (
            "padding",
            1.0,
            InversionOptions {
                window: Some([0.0, 3.0]),
                padding: Some(1.0),
                ..InversionOptions::default()
            },
        ),
    ];
    for (name, value, opts) in cases {
        let e = invert(&robot(), &Trajectory::default(), &opts, &mut NoObserver).unwrap_err();
        match &e {
            InversionError::InvalidOption {
                name: n, value: v, ..
            } => {
                assert_eq!((*n, *v), (name, value), "{e}");
            }
            other => panic!("{name} = {value}: {other:?}"),
        }
        use stinv::diagnostic::Diagnose;
        assert_eq!(e.diagnose().category.exit_status(), 2, "{e}");
    }
    // The bounds themselves are accepted.
    for opts in [
        InversionOptions {
            rtol: 1e-2,
            atol: 1e-2,
            ..paper_window()
        },
        InversionOptions {
            atol: 1e-30,
            replay_atol: 1e-30,
            ..paper_window()
        },
        InversionOptions {
            window: Some([0.0, 3.0]),
            ..InversionOptions::default()
        },
    ] {
        assert!(opts.validate().is_ok(), "{opts:?}");
    }
}
