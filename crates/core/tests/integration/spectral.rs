//! The spectral method (piecewise Chebyshev collocation) against solutions it shares no code
//! with: the exact method's DOP853 sweeps at tight tolerances (the robot of the paper, the
//! cart-pole), the plant's own open-loop replay, and its limits (a divergence error where the
//! linearised iteration cannot contract). The cart-pole's Numerov truth and the linear plants'
//! partial fractions check it too (`cartpole_truth.rs`, `linear_truth.rs`).

use stinv::inversion::{invert, InversionError, InversionOptions, Method, NoObserver, Termination};
use stinv::plants::robot::RobotPlant;
use stinv::plants::CartPole;
use stinv::reference::{RestToRest, Trajectory};
use stinv::system::NormalForm;
use stinv::StableInverse;

/// `max |u_d(a) - u_d(b)|` and the peak `|u_d(b)|` on `n + 1` times of `[lo, hi]`.
fn gap<S: NormalForm, R: stinv::reference::Reference>(
    a: &StableInverse<S, R>,
    b: &StableInverse<S, R>,
    lo: f64,
    hi: f64,
    n: usize,
) -> (f64, f64)
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<S::State>
        + nalgebra::allocator::Allocator<S::Internal>
        + nalgebra::allocator::Allocator<S::Internal, S::Internal>,
{
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for k in 0..=n {
        let t = lo + (hi - lo) * k as f64 / n as f64;
        let (ua, ub) = (a.eval(t).unwrap().u, b.eval(t).unwrap().u);
        worst = worst.max((ua - ub).abs());
        peak = peak.max(ub.abs());
    }
    (worst, peak)
}

fn tight(method: Method) -> InversionOptions {
    InversionOptions {
        rtol: 1e-13,
        atol: 1e-15,
        tol: 1e-12,
        ..InversionOptions::paper_window(method)
    }
}

#[test]
fn the_paper_case_matches_the_exact_sweeps_and_replays() {
    // The robot's eight internal states, complex modes, the paper's window [0, 3] s.
    let robot = RobotPlant::default();
    let traj = Trajectory::default();
    let truth = invert(&robot, &traj, &tight(Method::Exact), &mut NoObserver).unwrap();
    let opts = InversionOptions::paper_window(Method::Spectral);
    let spectral = invert(&robot, &traj, &opts, &mut NoObserver).unwrap();
    assert_eq!(spectral.method, Method::Spectral);
    assert_eq!(spectral.termination, Termination::Converged);
    assert_eq!(spectral.window(), truth.window());
    let (worst, peak) = gap(&spectral, &truth, -1.0, 4.0, 2000);
    eprintln!(
        "robot: spectral {} evaluations, {} nodes, |du_d| {worst:e} of {peak}; replay {:e}",
        spectral.rhs_evals,
        spectral.steps,
        spectral.replay_max_error.unwrap()
    );
    // rtol = 1e-10 of the solution's size (|z| reaches 18 here).
    assert!(worst < 1e-8 * peak, "max |du_d| = {worst:e} of {peak}");
    assert!(spectral.replay_max_error.unwrap() < 1e-9);
    assert!((spectral.u_max().unwrap() - 7.4387).abs() < 1e-4);
}

#[test]
fn the_error_follows_rtol_at_a_fraction_of_the_sweeps_work() {
    // The cart-pole's 0.5 m move: against the exact method at rtol 1e-13 (tails included).
    let plant = CartPole::default().plant().unwrap();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let truth_opts = InversionOptions {
        padding: None,
        tail_tol: 1e-9,
        ..tight(Method::Exact)
    };
    let truth = invert(&plant, &traj, &truth_opts, &mut NoObserver).unwrap();
    let mut last = f64::INFINITY;
    for rtol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let opts = InversionOptions {
            rtol,
            ..InversionOptions::with_method(Method::Spectral)
        };
        let inv = invert(&plant, &traj, &opts, &mut NoObserver).unwrap();
        let (worst, peak) = gap(&inv, &truth, -2.0, 5.5, 1500);
        eprintln!(
            "rtol {rtol:e}: |du_d| {worst:e} of {peak}, {} evaluations, {} nodes, {} iterations",
            inv.rhs_evals, inv.steps, inv.iterations
        );
        // The error is within rtol of the peak (down to the tails' own 1e-12 cut)...
        assert!(
            worst < (100.0 * rtol).max(1e-11) * peak,
            "rtol {rtol:e}: {worst:e}"
        );
        // ...and falls with rtol until it reaches that floor.
        assert!(
            worst < last.max(1e-11 * peak),
            "rtol {rtol:e}: {worst:e} after {last:e}"
        );
        last = worst;
        // A count of evaluations, not a timing: the exact method needs 8559 at rtol 1e-10.
        assert!(
            inv.rhs_evals < 2000,
            "rtol {rtol:e}: {} evaluations",
            inv.rhs_evals
        );
    }
}

#[test]
fn a_nonlinearity_beyond_the_linearised_iteration_is_a_divergence() {
    let plant = CartPole::default().plant().unwrap();
    // 20 m in 1.5 s: the rod swings far from upright.
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 20.0).unwrap();
    let no_replay = |method| InversionOptions {
        replay: false,
        ..InversionOptions::with_method(method)
    };
    assert!(
        invert(&plant, &traj, &no_replay(Method::Exact), &mut NoObserver)
            .unwrap()
            .converged()
    );
    match invert(&plant, &traj, &no_replay(Method::Spectral), &mut NoObserver) {
        Err(InversionError::Diverged { reason, .. }) => {
            assert!(reason.contains("exact method"), "{reason}")
        }
        other => panic!(
            "expected a divergence, got {:?}",
            other.map(|i| i.iterations)
        ),
    }
}

#[test]
fn a_mesh_beyond_the_limit_is_refused_before_it_is_built() {
    use stinv::plants::linear::LinearPlant;
    // (1 - 1e-6 s) / ((s + 1)(s + 2)): an unstable zero at 1e6 over the 1 s transition needs
    // about 1.7e5 pieces of 6e-6 s.
    let plant = LinearPlant::from_tf(&[-1e-6, 1.0], &[1.0, 3.0, 2.0]).unwrap();
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let opts = InversionOptions::with_method(Method::Spectral);
    match invert(&plant, &traj, &opts, &mut NoObserver) {
        Err(e @ InversionError::TooManyPieces { pieces, max, .. }) => {
            assert!(pieces > 1.5e5 && max == stinv::inversion::MAX_PIECES, "{e}");
            assert!(e.to_string().contains("exact"), "{e}");
        }
        other => panic!("expected TooManyPieces, got {:?}", other.map(|i| i.steps)),
    }
}

#[test]
fn a_model_that_is_not_finite_is_an_error_not_a_result() {
    use stinv::config::Config;
    use stinv::plants::expression::ExpressionPlant;
    // The cart-pole with a force that is NaN while the cart is between 0.2 and 0.3 m
    // (0 * sqrt(< 0)), finite at both rests.
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/cartpole_text.toml"),
    )
    .unwrap()
    .replace("b_p*dtheta\"", "b_p*dtheta + 0*sqrt((x - 0.2)*(x - 0.3))\"");
    assert!(text.contains("sqrt((x - 0.2)"));
    let plant: ExpressionPlant<nalgebra::U2> = Config::from_toml_str(&text)
        .unwrap()
        .mechanical_spec(stinv::config::Role::Model)
        .unwrap()
        .plant_sized()
        .unwrap();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let opts = InversionOptions::with_method(Method::Spectral);
    match invert(&plant, &traj, &opts, &mut NoObserver) {
        Err(e @ InversionError::Sweep { .. }) => {
            assert!(e.to_string().contains("collocation"), "{e}");
            assert!(e.to_string().contains("NaN"), "{e}");
        }
        other => panic!(
            "expected a non-finite error, got {:?}",
            other.map(|i| i.steps)
        ),
    }
}

#[test]
fn a_slow_contraction_is_not_a_noise_floor() {
    // 6 m in 1.5 s without Anderson mixing contracts slowly; it must end converged (to rtol) or
    // at the cap, never accepted early.
    let plant = CartPole::default().plant().unwrap();
    let traj = RestToRest::septic(1.0, 2.5, 0.0, 6.0).unwrap();
    let opts = InversionOptions {
        anderson: 0,
        max_iterations: 200,
        replay: false,
        ..InversionOptions::with_method(Method::Spectral)
    };
    let spectral = invert(&plant, &traj, &opts, &mut NoObserver).unwrap();
    assert_eq!(spectral.termination, Termination::Converged);
    let truth_opts = InversionOptions {
        padding: None,
        replay: false,
        ..tight(Method::Exact)
    };
    let truth = invert(&plant, &traj, &truth_opts, &mut NoObserver).unwrap();
    let (worst, peak) = gap(&spectral, &truth, -1.0, 4.5, 1100);
    assert!(worst < 1e-8 * peak, "{worst:e} of {peak}");
}
