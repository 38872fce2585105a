//! Closed-loop tracking (section 4, Figures 2 and 3) against independent facts.

use nalgebra::U10;
use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::linalg::Split;
use stinv::plants::robot::{
    IoLinearization, Parameters, PdGains, ReducedModel, Robot, RobotPlant, Variant,
};
use stinv::reference::Trajectory;
use stinv::simulate::{
    closed_loop_matrix, simulate, CausalInversion, Controller, FeedbackOnly, SimIntegrator,
    SimOptions, SimResult, StateFeedback, Tracking,
};
use stinv::StableInverse;

const NX: usize = 10;

fn inverse(robot: &RobotPlant, method: Method) -> StableInverse<RobotPlant, Trajectory> {
    invert(
        robot,
        &Trajectory::default(),
        &InversionOptions::paper_window(method),
        &mut NoObserver,
    )
    .unwrap()
}

fn run_si(
    plant: &RobotPlant,
    model: &RobotPlant,
    method: Method,
    opts: &SimOptions,
) -> SimResult<U10> {
    let mut c = Tracking::new(inverse(model, method), PdGains::default());
    simulate(plant, &mut c, opts).unwrap()
}

fn pd(model: &RobotPlant) -> FeedbackOnly<RobotPlant, Trajectory, PdGains> {
    FeedbackOnly::new(model.clone(), Trajectory::default(), PdGains::default()).unwrap()
}

fn io(poles: &[f64]) -> IoLinearization<Trajectory> {
    IoLinearization::new(Robot::default(), Trajectory::default(), poles).unwrap()
}

#[test]
fn figure2_stable_inversion_tracks_to_about_a_milliradian() {
    let robot = RobotPlant::default();
    let r = run_si(&robot, &robot, Method::Exact, &SimOptions::default());
    let m = r.metrics;
    assert!(!m.diverged);
    assert!(
        m.max_abs_error < 1e-2 && m.max_abs_error > 1e-6,
        "max error {:e}",
        m.max_abs_error
    );
    assert!(
        m.final_abs_error < 1e-3,
        "final error {:e}",
        m.final_abs_error
    );
    // Starting at t = 0 (before the pre-actuation has begun in earnest) is far better.
    let early = run_si(
        &robot,
        &robot,
        Method::Exact,
        &SimOptions {
            t_start: 0.0,
            ..SimOptions::default()
        },
    );
    assert!(
        early.metrics.max_abs_error < 0.1 * m.max_abs_error,
        "t0 = 0: {:e} vs t0 = 0.5: {:e}",
        early.metrics.max_abs_error,
        m.max_abs_error
    );
}

#[test]
fn feedforward_only_from_the_desired_state_is_the_replay() {
    let robot = RobotPlant::default();
    let inv = inverse(&robot, Method::Exact);
    let x0: Vec<f64> = inv.eval(0.0).unwrap().x.iter().copied().collect();
    let mut c = Tracking::new(inv, StateFeedback::none(nalgebra::Const::<10>));
    let opts = SimOptions {
        t_start: 0.0,
        x0: Some(x0),
        rtol: Some(1e-12),
        atol: Some(1e-14),
        ..SimOptions::default()
    };
    let r = simulate(&robot, &mut c, &opts).unwrap();
    assert!(
        r.metrics.max_abs_error < 1e-8,
        "{:e}",
        r.metrics.max_abs_error
    );
}

#[test]
fn controllers_rank_as_in_the_paper() {
    let robot = RobotPlant::default();
    let traj = Trajectory::default();
    let opts = SimOptions::default();
    let si = run_si(&robot, &robot, Method::Exact, &opts).metrics;
    let pd = simulate(&robot, &mut pd(&robot), &opts).unwrap().metrics;
    let io = simulate(&robot, &mut io(&[-5.0, -5.0, -5.0]), &opts)
        .unwrap()
        .metrics;
    let mut ci = CausalInversion::new(robot.clone(), traj, PdGains::default());
    let ci = simulate(&robot, &mut ci, &opts).unwrap().metrics;
    assert!(
        pd.max_abs_error > 10.0 * si.max_abs_error,
        "pd {:e} vs si {:e}",
        pd.max_abs_error,
        si.max_abs_error
    );
    assert!(
        io.max_abs_error > 0.0 && io.max_abs_error < pd.max_abs_error,
        "io {:e}",
        io.max_abs_error
    );
    assert!(!io.diverged && !si.diverged && !pd.diverged);
    assert!(ci.diverged, "causal inversion must diverge");
    let t = ci.diverged_at.unwrap();
    assert!(t > 0.5 && t < 3.0);
}

#[test]
fn closed_loop_linearisation_with_the_papers_gains_is_stable() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        let robot = Robot::new(Parameters::default(), variant).unwrap().plant();
        for c in [0.0, 2.0] {
            let k = PdGains::default().state_feedback();
            let a = closed_loop_matrix(&robot, &k, c).unwrap();
            let split = Split::new(&a, 1e-12).unwrap();
            assert_eq!(split.n_stable, NX, "eigenvalues {:?}", split.eigenvalues);
        }
    }
    // Without feedback the plant has a rigid-body mode at 0 (not hyperbolic).
    let zero = PdGains { ap: 0.0, ad: 0.0 }.state_feedback();
    let a = closed_loop_matrix(&RobotPlant::default(), &zero, 0.0).unwrap();
    assert!(Split::new(&a, 1e-10).is_err());
}

#[test]
fn model_mismatch_degrades_smoothly() {
    let model = RobotPlant::default();
    let nominal = run_si(&model, &model, Method::Exact, &SimOptions::default())
        .metrics
        .max_abs_error;
    let mut last = nominal;
    for k3 in [8.0 * 1.01, 8.0 * 1.025, 8.0 * 1.05] {
        let plant = Robot::new(
            Parameters {
                k3,
                ..Parameters::default()
            },
            Variant::Printed,
        )
        .unwrap()
        .plant();
        let m = run_si(&plant, &model, Method::Exact, &SimOptions::default()).metrics;
        assert!(!m.diverged);
        assert!(
            m.max_abs_error >= 0.9 * last,
            "error should grow with the mismatch"
        );
        assert!(
            m.max_abs_error < 0.1,
            "5% mismatch must not be catastrophic: {:e}",
            m.max_abs_error
        );
        last = m.max_abs_error;
    }
}

#[test]
fn reduced_model_has_relative_degree_three_and_four_without_b3() {
    let r = ReducedModel::new(Robot::default());
    assert_eq!(r.relative_degree(), 3);
    let p = Parameters {
        b3: 0.0,
        ..Parameters::default()
    };
    let r0 = ReducedModel::new(Robot::new(p, Variant::Printed).unwrap());
    assert_eq!(r0.relative_degree(), 4);
    assert!(IoLinearization::new(
        Robot::new(p, Variant::Printed).unwrap(),
        Trajectory::default(),
        &[-1.0; 3]
    )
    .is_err());
    // L_g L_f^2 h by hand at rest: theta_l'' = (-b3 (theta_l' - theta_r') ...)/I_eff, with
    // I_eff = I_l - (m r)^2 / M; d/d(theta_r') = b3 / I_eff; theta_r'' = u / I_r.
    let p = Parameters::default();
    let i_eff = p.i_l - (p.mass_link * p.r).powi(2) / p.mass_total;
    let lie = r.lie(&[0.0; 8], 3);
    assert!((lie.beta - p.b3 / (i_eff * p.i_r)).abs() < 1e-12 * lie.beta.abs());
}

#[test]
fn bad_simulation_options_are_named() {
    let robot = RobotPlant::default();
    let mut pd = pd(&robot);
    for (name, o) in [
        (
            "t_end",
            SimOptions {
                t_end: 0.1,
                ..SimOptions::default()
            },
        ),
        (
            "rtol",
            SimOptions {
                rtol: Some(-1.0),
                ..SimOptions::default()
            },
        ),
        (
            "x0",
            SimOptions {
                x0: Some(vec![f64::NAN; NX]),
                ..SimOptions::default()
            },
        ),
    ] {
        let e = simulate(&robot, &mut pd, &o).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
    // An x0 of the wrong length is named with both lengths.
    let o = SimOptions {
        x0: Some(vec![0.0; 11]),
        ..SimOptions::default()
    };
    let e = simulate(&robot, &mut pd, &o).unwrap_err().to_string();
    assert!(
        e.contains("x0") && e.contains("11") && e.contains("10"),
        "{e}"
    );
}

#[test]
fn io_linearization_with_slow_poles_stays_bounded_and_fast_poles_destabilise() {
    // The design neglects the platform rotation; on the full plant slow error poles keep the
    // loop stable over a long run, fast ones excite the neglected dynamics until divergence.
    let robot = RobotPlant::default();
    let long = SimOptions {
        t_end: 10.0,
        ..SimOptions::default()
    };
    let m = simulate(&robot, &mut io(&[-5.0; 3]), &long)
        .unwrap()
        .metrics;
    assert!(
        !m.diverged && m.final_abs_error < 1e-6 && m.max_abs_error < 1e-2,
        "{m:?}"
    );
    let m = simulate(&robot, &mut io(&[-40.0; 3]), &long)
        .unwrap()
        .metrics;
    assert!(m.diverged, "{m:?}");
}

// ---------------------------------------------------------------------------------------
// RODAS4 against the default DOPRI5
// ---------------------------------------------------------------------------------------

fn rodas(rtol: f64, atol: f64) -> SimOptions {
    #[allow(clippy::needless_update)]
    SimOptions {
        integrator: SimIntegrator::Rodas4,
        rtol: Some(rtol),
        atol: Some(atol),
        ..SimOptions::default()
    }
}

/// `max |y_a - y_b|` over the common output grid (which must coincide) and the largest
/// difference of the error metrics.
fn agreement(a: &SimResult<U10>, b: &SimResult<U10>) -> (f64, f64) {
    let n = a.t.len().min(b.t.len());
    let mut dy = 0.0f64;
    for i in 0..n {
        assert_eq!(a.t[i], b.t[i], "same output grid");
        dy = dy.max((a.y[i] - b.y[i]).abs());
    }
    let (ma, mb) = (&a.metrics, &b.metrics);
    let dm = [
        (ma.max_abs_error - mb.max_abs_error).abs(),
        (ma.rms_error - mb.rms_error).abs(),
        (ma.final_abs_error - mb.final_abs_error).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    (dy, dm)
}

#[test]
fn rodas4_reproduces_the_dopri5_runs_of_the_tracking_controllers() {
    // RODAS4 at rtol 1e-6 against DOPRI5 at the default rtol 1e-8: the outputs agree to a
    // few 1e-9 rad (measured 8e-9, 9e-9, 5e-9), the metrics better, with far fewer steps.
    let robot = RobotPlant::default();
    let loose = rodas(1e-6, 1e-8);
    fn compare<C: Controller<U10, State = nalgebra::U0>>(
        robot: &RobotPlant,
        c: &mut C,
        loose: &SimOptions,
    ) {
        let name = c.name();
        let rk = simulate(robot, c, &SimOptions::default()).unwrap();
        let ro = simulate(robot, c, loose).unwrap();
        assert_eq!(rk.t.len(), ro.t.len(), "{name}");
        let (dy, dm) = agreement(&rk, &ro);
        assert!(dy < 3e-8, "{name}: max |y_rodas - y_rk45| = {dy:e}");
        // The metrics come from each integrator's own continuous extension (RODAS4's is of
        // order 3 inside its long steps): they agree as well as the outputs do.
        let scale = 1.0 + rk.metrics.max_abs_error;
        assert!(
            dm < 3e-8 * scale,
            "{name}: metrics differ by {dm:e} ({:?} vs {:?})",
            rk.metrics,
            ro.metrics
        );
        assert!(
            (rk.metrics.u_max - ro.metrics.u_max).abs() < 1e-4 * rk.metrics.u_max,
            "{name}: u_max {} vs {}",
            rk.metrics.u_max,
            ro.metrics.u_max
        );
        assert!(!ro.metrics.diverged, "{name}");
        assert!(ro.stats.jacobian_evals > 0 && ro.stats.lu_decompositions > 0);
        if name != "io-linearization" {
            // The stiff PD loops: DOPRI5 is stability-limited.
            assert!(
                10 * ro.stats.accepted < rk.stats.accepted,
                "{name}: {} vs {} steps",
                ro.stats.accepted,
                rk.stats.accepted
            );
        }
    }
    compare(
        &robot,
        &mut Tracking::new(inverse(&robot, Method::Exact), PdGains::default()),
        &loose,
    );
    compare(&robot, &mut pd(&robot), &loose);
    compare(&robot, &mut io(&[-5.0; 3]), &loose);
}

#[test]
fn rodas4_reproduces_figure2_and_the_pd_baseline() {
    let robot = RobotPlant::default();
    let fast = rodas(1e-5, 1e-7);
    let si = run_si(&robot, &robot, Method::Exact, &fast);
    assert!(!si.metrics.diverged);
    assert!(
        (si.metrics.max_abs_error - 1.805e-3).abs() < 1e-6,
        "{:e}",
        si.metrics.max_abs_error
    );
    assert!(si.stats.accepted < 2000, "{:?}", si.stats);
    // rhs_evals includes the finite-difference Jacobians: NX + 1 per Jacobian for the static
    // law (25), plus at least 5 stage evaluations per step attempt.
    assert!(
        si.stats.rhs_evals >= (NX + 1) * si.stats.jacobian_evals + 5 * si.stats.accepted,
        "{:?}",
        si.stats
    );
    let pd = simulate(&robot, &mut pd(&robot), &fast).unwrap();
    assert!(!pd.metrics.diverged);
    assert!(
        (pd.metrics.max_abs_error - 1.5525).abs() < 1e-3,
        "{:e}",
        pd.metrics.max_abs_error
    );
    assert!(pd.metrics.max_abs_error > 100.0 * si.metrics.max_abs_error);
}

#[test]
fn rodas4_reproduces_the_divergence_of_causal_inversion() {
    let robot = RobotPlant::default();
    let mut ci = CausalInversion::new(robot.clone(), Trajectory::default(), PdGains::default());
    let rk = simulate(&robot, &mut ci, &SimOptions::default()).unwrap();
    let ro = simulate(&robot, &mut ci, &rodas(1e-6, 1e-8)).unwrap();
    let (t_rk, t_ro) = (
        rk.metrics.diverged_at.unwrap(),
        ro.metrics.diverged_at.unwrap(),
    );
    assert!((t_rk - 1.90).abs() < 0.01, "dopri5 diverges at {t_rk}");
    // The run stops at the end of the first step beyond the bound: the larger RODAS4 steps
    // detect it a little later.
    assert!((t_ro - t_rk).abs() < 5e-3, "{t_ro} vs {t_rk}");
    // Up to shortly before the blow-up both runs agree (causal inversion controller states
    // included: this controller is not static, its Jacobian has all 18 columns).
    let mut dy = 0.0f64;
    for i in 0..rk.t.len().min(ro.t.len()) {
        if rk.t[i] < 1.8 {
            dy = dy.max((rk.y[i] - ro.y[i]).abs());
        }
    }
    assert!(dy < 1e-7, "max |dy| before the blow-up {dy:e}");
    assert!(
        ro.stats.rhs_evals >= (NX + 8 + 1) * ro.stats.jacobian_evals,
        "{:?}",
        ro.stats
    );
}

#[test]
fn an_observer_stops_a_run_between_steps() {
    use std::ops::ControlFlow;
    use stinv::inversion::{IterationInfo, Observer};
    use stinv::simulate::{simulate_observed, SimulationError};

    /// Stops at the first accepted step past `at`, counting the ticks before.
    struct StopAt {
        at: f64,
        ticks: usize,
    }
    impl Observer for StopAt {
        fn observe(&mut self, _: &IterationInfo) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn tick(&mut self, t: f64) -> ControlFlow<()> {
            self.ticks += 1;
            if t > self.at {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let robot = RobotPlant::default();
    let mut c = pd(&robot);
    let mut obs = StopAt { at: 1.0, ticks: 0 };
    let e = simulate_observed(&robot, &mut c, &SimOptions::default(), &mut obs).unwrap_err();
    let SimulationError::Cancelled { t } = e else {
        panic!("{e}")
    };
    // Stopped at the first accepted step past 1.0 s.
    assert!(t > 1.0 && t < 1.1, "t = {t}");
    assert!(obs.ticks >= 2, "{} ticks", obs.ticks);
    assert!(e.to_string().contains("cancelled"), "{e}");
    // Without a stop the same run completes: ticks are only a chance to stop.
    let mut c = pd(&robot);
    let mut never = StopAt {
        at: f64::INFINITY,
        ticks: 0,
    };
    let run = simulate_observed(&robot, &mut c, &SimOptions::default(), &mut never).unwrap();
    let plain = simulate(&robot, &mut pd(&robot), &SimOptions::default()).unwrap();
    assert_eq!(run.y, plain.y);
    assert_eq!(never.ticks, run.stats.accepted);
}
