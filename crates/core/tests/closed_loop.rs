//! Closed-loop tracking (section 4, Figures 2 and 3) against independent facts.

use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::linalg::Split;
use stinv::model::{Parameters, NW, NX};
use stinv::simulate::{
    closed_loop_matrix, simulate, CausalInversion, IoLinearization, PdFeedback, PdGains,
    ReducedModel, SimOptions, SimResult, StableInversionControl,
};
use stinv::{Robot, StableInverse, Trajectory, Variant};

fn inverse(robot: &Robot, method: Method) -> StableInverse<Robot, NW, NX> {
    invert::<_, NW, NX>(
        robot,
        &Trajectory::default(),
        &InversionOptions::with_method(method),
        &mut NoObserver,
    )
    .unwrap()
}

fn run_si(plant: &Robot, model: &Robot, method: Method, opts: &SimOptions) -> SimResult {
    let traj = Trajectory::default();
    let mut c = StableInversionControl::new(inverse(model, method), PdGains::default());
    simulate(plant, &mut c, &traj.breakpoints(), opts).unwrap()
}

#[test]
fn figure2_stable_inversion_tracks_to_about_a_milliradian() {
    let robot = Robot::default();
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
    let robot = Robot::default();
    let inv = inverse(&robot, Method::Exact);
    let x0: [f64; NX] = inv.eval(0.0).unwrap().x.into();
    let mut c = StableInversionControl::feedforward_only(inv);
    let opts = SimOptions {
        t_start: 0.0,
        x0: Some(x0),
        rtol: 1e-12,
        atol: 1e-14,
        ..SimOptions::default()
    };
    let r = simulate(&robot, &mut c, &Trajectory::default().breakpoints(), &opts).unwrap();
    assert!(
        r.metrics.max_abs_error < 1e-8,
        "{:e}",
        r.metrics.max_abs_error
    );
}

#[test]
fn controllers_rank_as_in_the_paper() {
    let robot = Robot::default();
    let traj = Trajectory::default();
    let opts = SimOptions::default();
    let si = run_si(&robot, &robot, Method::Exact, &opts).metrics;
    let mut pd = PdFeedback::new(traj, PdGains::default());
    let pd = simulate(&robot, &mut pd, &traj.breakpoints(), &opts)
        .unwrap()
        .metrics;
    let mut io = IoLinearization::new(robot, traj, &[-5.0, -5.0, -5.0]).unwrap();
    let io = simulate(&robot, &mut io, &traj.breakpoints(), &opts)
        .unwrap()
        .metrics;
    let mut ci = CausalInversion::new(robot, traj, PdGains::default());
    let ci = simulate(&robot, &mut ci, &traj.breakpoints(), &opts)
        .unwrap()
        .metrics;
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
        let robot = Robot::new(Parameters::default(), variant).unwrap();
        for c in [0.0, 2.0] {
            let a = closed_loop_matrix(&robot, PdGains::default(), c).unwrap();
            let split = Split::new(&a, 1e-12).unwrap();
            assert_eq!(split.n_stable, NX, "eigenvalues {:?}", split.eigenvalues);
        }
    }
    // Without feedback the plant has a rigid-body mode at 0 (not hyperbolic).
    let a = closed_loop_matrix(&Robot::default(), PdGains { ap: 0.0, ad: 0.0 }, 0.0).unwrap();
    assert!(Split::new(&a, 1e-10).is_err());
}

#[test]
fn model_mismatch_degrades_smoothly() {
    let model = Robot::default();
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
        .unwrap();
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
    let robot = Robot::default();
    let traj = Trajectory::default();
    let mut pd = PdFeedback::new(traj, PdGains::default());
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
                rtol: -1.0,
                ..SimOptions::default()
            },
        ),
        (
            "x0",
            SimOptions {
                x0: Some([f64::NAN; NX]),
                ..SimOptions::default()
            },
        ),
    ] {
        let e = simulate(&robot, &mut pd, &traj.breakpoints(), &o).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
}

#[test]
fn io_linearization_with_slow_poles_stays_bounded_and_fast_poles_destabilise() {
    // The design neglects the platform rotation; on the full plant slow error poles keep the
    // loop stable over a long run, fast ones excite the neglected dynamics until divergence.
    let robot = Robot::default();
    let traj = Trajectory::default();
    let long = SimOptions {
        t_end: 10.0,
        ..SimOptions::default()
    };
    let mut slow = IoLinearization::new(robot, traj, &[-5.0; 3]).unwrap();
    let m = simulate(&robot, &mut slow, &traj.breakpoints(), &long)
        .unwrap()
        .metrics;
    assert!(
        !m.diverged && m.final_abs_error < 1e-6 && m.max_abs_error < 1e-2,
        "{m:?}"
    );
    let mut fast = IoLinearization::new(robot, traj, &[-40.0; 3]).unwrap();
    let m = simulate(&robot, &mut fast, &traj.breakpoints(), &long)
        .unwrap()
        .metrics;
    assert!(m.diverged, "{m:?}");
}
