//! Closed loops of plants with several inputs and outputs (issue 23) against independent
//! truths: the LQR gains of two decoupled scalar plants by hand and the Riccati residual of a
//! coupled design computed here; the 2 x 2 linear plant tracked by its exact feedforward to the
//! integrator's tolerance with and without feedback, and its error from a perturbed start
//! against `expm((A - B K) t) e0`; the PVTOL under LQR from a perturbed start converging to
//! its reference; the refusals naming the bad shapes.

use nalgebra::{DMatrix, DVector};
use stinv::inversion::vector::invert_vector;
use stinv::linalg::lqr_matrix;
use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::mimo_mechanical::MimoMechanicalSpec;
use stinv::reference::RestToRest;
use stinv::simulate::{
    mimo_lqr_at_rest, simulate_mimo, MimoFeedforward, SimOptions, SimulationError, Weight,
};
use stinv::InversionOptions;

fn plant_2x2() -> MimoPlant {
    let ss = MimoStateSpace::from_rows(
        &[
            vec![-1.0, 0.0, 0.0],
            vec![0.0, -3.0, 0.0],
            vec![0.0, 0.0, -1.0],
        ],
        &[vec![1.0, 0.0], vec![0.0, 2.0], vec![0.0, 1.0]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .unwrap();
    MimoPlant::continuous(ss).unwrap()
}

fn refs_2x2() -> Vec<RestToRest> {
    vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 2.0, 0.0, 0.0).unwrap(),
    ]
}

fn pvtol() -> MimoMechanicalSpec {
    toml::from_str(
        r#"
        q = ["x", "z", "th"]
        mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        forces = [0, 1, 0]
        input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
        output = ["x", "z"]
        parameters = { eps = 0.1 }
        "#,
    )
    .unwrap()
}

#[test]
fn lqr_of_two_decoupled_scalar_plants_is_the_scalar_formula() {
    // x_i' = a_i x_i + b_i u_i, Q = diag(q), R = diag(r): K = diag(x_i b_i / r_i) with
    // x_i = r_i (a_i + sqrt(a_i^2 + b_i^2 q_i / r_i)) / b_i^2.
    let (a, b, q, r) = ([1.5, -2.0], [1.0, 3.0], [2.0, 0.5], [0.7, 4.0]);
    let (k, _) = lqr_matrix(
        &DMatrix::from_diagonal(&DVector::from_row_slice(&a)),
        &DMatrix::from_diagonal(&DVector::from_row_slice(&b)),
        &DMatrix::from_diagonal(&DVector::from_row_slice(&q)),
        &DMatrix::from_diagonal(&DVector::from_row_slice(&r)),
    )
    .unwrap();
    for i in 0..2 {
        let x = r[i] * (a[i] + (a[i] * a[i] + b[i] * b[i] * q[i] / r[i]).sqrt()) / (b[i] * b[i]);
        let want = x * b[i] / r[i];
        assert!((k[(i, i)] - want).abs() < 1e-12 * want.abs(), "{k}");
        assert!(k[(i, 1 - i)].abs() < 1e-12, "{k}");
    }
}

#[test]
fn lqr_of_a_coupled_plant_solves_the_riccati_equation() {
    // Unstable, coupled, with a full R: the residual and the gain formula checked here.
    let a = DMatrix::from_row_slice(3, 3, &[0.5, 1.0, 0.0, -1.0, 0.2, 2.0, 0.0, 0.3, -1.0]);
    let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.5, 1.0, 0.0, 2.0]);
    let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 3.0]);
    let r = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.3, 2.0]);
    let (k, x) = lqr_matrix(&a, &b, &q, &r).unwrap();
    let ri = r.clone().try_inverse().unwrap();
    let residual = a.transpose() * &x + &x * &a - &x * &b * &ri * b.transpose() * &x + &q;
    assert!(residual.amax() < 1e-10 * x.amax(), "{residual}");
    assert!((&k - &ri * b.transpose() * &x).amax() < 1e-12 * k.amax());
    // X symmetric positive definite, A - B K Hurwitz.
    assert!((&x - x.transpose()).amax() < 1e-12 * x.amax());
    assert!(x.clone().cholesky().is_some());
    let closed = &a - &b * &k;
    let eig = closed.complex_eigenvalues();
    assert!(eig.iter().all(|e| e.re < 0.0), "{eig}");
    // A non-symmetric or indefinite R is refused naming it.
    let bad = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let e = lqr_matrix(&a, &b, &q, &bad).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
}

/// The options of a run over `[a, b]`, output every 0.01 s.
fn opts(a: f64, b: f64, x0: Option<Vec<f64>>) -> SimOptions {
    SimOptions {
        t_start: a,
        t_end: b,
        x0,
        dt: 0.01,
        ..SimOptions::default()
    }
}

#[test]
fn the_2x2_plant_tracks_its_exact_feedforward_with_and_without_feedback() {
    let plant = plant_2x2();
    let inverse = plant
        .invert(refs_2x2(), &InversionOptions::default())
        .unwrap();
    let lqr = mimo_lqr_at_rest(
        &plant,
        &[0.0, 0.0],
        &Weight::Diagonal(vec![]),
        &Weight::Diagonal(vec![1.0, 1.0]),
    )
    .unwrap();
    assert_eq!(lqr.shape(), (2, 3));
    for k in [DMatrix::zeros(2, 3), lqr] {
        let run = simulate_mimo(&plant, &inverse, &k, &opts(-2.0, 6.0, None)).unwrap();
        let m = &run.metrics;
        assert!(!m.diverged);
        for i in 0..2 {
            // The integrator's tolerance (rtol 1e-8, atol 1e-10) on outputs of size 1: the
            // global error, measured 2.0e-7 without feedback.
            assert!(m.max_abs_error[i] < 1e-6, "{:?}", m.max_abs_error);
            assert!(m.rms_error[i] <= m.max_abs_error[i]);
        }
        // The inputs reach G(0)^{-1} (1, 0) = (3, -3) at the end, exactly the feedforward's.
        let last = run.t.len() - 1;
        assert!((run.u[(last, 0)] - 3.0).abs() < 1e-5 && (run.u[(last, 1)] + 3.0).abs() < 1e-5);
        assert!(m.u_max[0] >= 3.0 - 1e-9 && m.u_max[1] >= 3.0 - 1e-9);
        assert_eq!(run.y.shape(), (run.t.len(), 2));
    }
}

#[test]
fn the_2x2_error_from_a_perturbed_start_is_the_closed_loop_exponential() {
    // x_d' = A x_d + B u_d exactly, so e = x - x_d obeys e' = (A - B K) e: e(t) =
    // expm((A - B K)(t - t0)) e0, computed here by nalgebra's Pade exponential.
    let plant = plant_2x2();
    let inverse = plant
        .invert(refs_2x2(), &InversionOptions::default())
        .unwrap();
    let k = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, -0.2, 0.3, 2.0, 1.0]);
    let t0 = -1.0;
    let xd0 = inverse.desired(t0).unwrap().x;
    let e0 = DVector::from_row_slice(&[0.3, -0.2, 0.5]);
    let x0 = &xd0 + &e0;
    let mut o = opts(t0, 5.0, Some(x0.iter().copied().collect()));
    o.rtol = Some(1e-11);
    o.atol = Some(1e-13);
    for kk in [DMatrix::zeros(2, 3), k] {
        let run = simulate_mimo(&plant, &inverse, &kk, &o).unwrap();
        let ss = plant.state_space();
        let acl = ss.a() - ss.b() * &kk;
        let mut worst = 0.0f64;
        for (row, &t) in run.t.iter().enumerate() {
            let want = (&acl * (t - t0)).exp() * &e0;
            let got = run.x.row(row).transpose() - run.xd.row(row).transpose();
            worst = worst.max((got - want).amax());
        }
        assert!(worst < 1e-9, "worst |e - expm((A - BK) t) e0| = {worst:e}");
    }
}

#[test]
fn the_pvtol_under_lqr_converges_from_a_perturbed_start_and_tracks() {
    let plant = pvtol().plant().unwrap();
    let refs = vec![
        RestToRest::septic(1.0, 3.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 3.0, 0.0, 0.0).unwrap(),
    ];
    let inverse = invert_vector(&plant, refs, &InversionOptions::default()).unwrap();
    let k = mimo_lqr_at_rest(
        &plant,
        &[0.0, 0.0],
        &Weight::Diagonal(vec![10.0, 10.0, 1.0, 1.0, 1.0, 1.0]),
        &Weight::Matrix(vec![vec![1.0, 0.0], vec![0.0, 1.0]]),
    )
    .unwrap();
    let t0 = -2.0;
    let xd0 = inverse.desired(t0).unwrap().x;
    let e0 = [0.1, -0.05, 0.05, 0.0, 0.0, 0.0];
    let x0: Vec<f64> = xd0.iter().zip(e0).map(|(a, b)| a + b).collect();
    let run = simulate_mimo(&plant, &inverse, &k, &opts(t0, 8.0, Some(x0))).unwrap();
    let m = &run.metrics;
    assert!(!m.diverged);
    // Starts with the perturbation and stays bounded by it.
    let err = |row: usize| (run.y.row(row) - run.yd.row(row)).amax();
    assert!((err(0) - 0.1).abs() < 1e-12);
    assert!(
        m.max_abs_error.iter().all(|&e| e < 0.2),
        "{:?}",
        m.max_abs_error
    );
    // Decays: the largest error over each 2 s of [-2, 8] falls by a factor of 2 or more
    // every 4 s (the slowest closed-loop pole of the design at hover is -0.66; measured
    // 0.1, 4.8e-3, 1.6e-3: the move at [1, 3] s excites the loop once more).
    let over = |a: f64, b: f64| {
        run.t
            .iter()
            .enumerate()
            .filter(|(_, &s)| s >= a && s <= b)
            .map(|(row, _)| err(row))
            .fold(0.0f64, f64::max)
    };
    let windows = [over(-2.0, 0.0), over(2.0, 4.0), over(6.0, 8.0)];
    println!(
        "PVTOL closed loop: window maxima {windows:?}, final {:?}",
        m.final_abs_error
    );
    assert!(
        windows[1] < windows[0] / 3.0 && windows[2] < windows[1] / 3.0,
        "{windows:?}"
    );
    assert!(
        m.final_abs_error.iter().all(|&e| e < 1e-3),
        "{:?}",
        m.final_abs_error
    );
    // Without the perturbation the exact feedforward alone tracks through the saddle.
    let run = simulate_mimo(&plant, &inverse, &k, &opts(t0, 6.0, None)).unwrap();
    assert!(run.metrics.max_abs_error.iter().all(|&e| e < 1e-6));
}

#[test]
fn bad_shapes_are_refused_naming_rows_and_columns() {
    let plant = plant_2x2();
    let inverse = plant
        .invert(refs_2x2(), &InversionOptions::default())
        .unwrap();
    let e = simulate_mimo(
        &plant,
        &inverse,
        &DMatrix::zeros(3, 3),
        &opts(0.0, 1.0, None),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        SimulationError::MatrixShape {
            what: "K",
            rows: 3,
            columns: 3,
            want_rows: 2,
            want_columns: 3,
            ..
        }
    ));
    assert!(
        e.to_string()
            .contains("K is 3 x 3, but the plant needs 2 x 3"),
        "{e}"
    );
    let e = simulate_mimo(
        &plant,
        &inverse,
        &DMatrix::zeros(2, 2),
        &opts(0.0, 1.0, None),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("K is 2 x 2, but the plant needs 2 x 3"), "{e}");
    let e = mimo_lqr_at_rest(
        &plant,
        &[0.0, 0.0],
        &Weight::Diagonal(vec![]),
        &Weight::Diagonal(vec![1.0, 1.0, 1.0]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("R is 1 x 3, but the plant needs 2 x 2"), "{e}");
    let e = mimo_lqr_at_rest(
        &plant,
        &[0.0, 0.0],
        &Weight::Matrix(vec![vec![1.0; 3], vec![1.0; 2], vec![1.0; 3]]),
        &Weight::Diagonal(vec![]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("Q is 3 x 2, but the plant needs 3 x 3"), "{e}");
    let e = simulate_mimo(
        &plant,
        &inverse,
        &DMatrix::zeros(2, 3),
        &opts(0.0, 1.0, Some(vec![0.0; 2])),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("x0 has 2 values, but the plant has 3 states"),
        "{e}"
    );
}
