//! Nonlinear plants with several inputs and outputs against truths that share no code with the
//! collocation solver: the exponential-convolution solver of linear plants on a linear
//! mechanical plant, a forward simulation of the plant (its own `M^{-1} (B u - f)`) fed the
//! inverse, the hover equilibrium and the roll saddle of the PVTOL by hand, the input of a
//! fully actuated plant by hand, and the refusals by message.

use nalgebra::DVector;
use stinv::inversion::vector::invert_vector;
use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::mimo_mechanical::{MimoMechanicalError, MimoMechanicalSpec};
use stinv::reference::RestToRest;
use stinv::system::{vector_linearisation, VectorNormalForm};
use stinv::InversionOptions;

fn pvtol(eps: f64) -> MimoMechanicalSpec {
    toml::from_str(&format!(
        r#"
        q = ["x", "z", "th"]
        mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        forces = [0, 1, 0]
        input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
        output = ["x", "z"]
        inputs = ["thrust", "moment"]
        parameters = {{ eps = {eps} }}
        "#
    ))
    .unwrap()
}

/// RK4 of the plant's own dynamics fed `u(t)`, from `x0` over `[a, b]` in `steps` steps; the
/// largest output error against `y(t)`.
fn replay<S: VectorNormalForm>(
    plant: &S,
    x0: DVector<f64>,
    [a, b]: [f64; 2],
    steps: usize,
    u: impl Fn(f64) -> DVector<f64>,
    y: impl Fn(f64) -> DVector<f64>,
) -> f64 {
    let h = (b - a) / steps as f64;
    let mut x = x0;
    let mut worst = 0.0f64;
    let f = |t: f64, x: &DVector<f64>| plant.rhs(x, &u(t)).unwrap();
    for k in 0..steps {
        let t = a + k as f64 * h;
        let k1 = f(t, &x);
        let k2 = f(t + h / 2.0, &(&x + &k1 * (h / 2.0)));
        let k3 = f(t + h / 2.0, &(&x + &k2 * (h / 2.0)));
        let k4 = f(t + h, &(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        worst = worst.max((plant.output(&x) - y(t + h)).amax());
    }
    worst
}

#[test]
fn pvtol_hovers_at_rest_and_its_roll_is_a_saddle() {
    let eps = 0.1;
    let plant = pvtol(eps).plant().unwrap();
    assert_eq!(plant.relative_degrees(), [2, 2]);
    assert_eq!(plant.internal_names(), ["th", "dth"]);
    assert_eq!(plant.input_names(), ["thrust", "moment"]);
    // eps th'' = cos th x'' + sin th (z'' + 1): at hover th'' = th / eps.
    let (w, a) = vector_linearisation(&plant, &[0.3, -2.0]).unwrap();
    assert!(w.amax() < 1e-14);
    let expected = [[0.0, 1.0], [1.0 / eps, 0.0]];
    for i in 0..2 {
        for j in 0..2 {
            assert!((a[(i, j)] - expected[i][j]).abs() < 1e-12, "{a}");
        }
    }
}

#[test]
fn pvtol_is_tracked_by_its_own_dynamics_and_leans_before_the_move() {
    let eps = 0.1;
    let plant = pvtol(eps).plant().unwrap();
    let refs = vec![
        RestToRest::septic(1.0, 3.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 3.0, 0.0, 0.0).unwrap(),
    ];
    let inverse = invert_vector(&plant, refs.clone(), &InversionOptions::default()).unwrap();
    let s = inverse.sample_at(&[-30.0, 0.5, 2.0, 3.5, 40.0]).unwrap();
    // Hover far from the move: thrust 1 against gravity, no moment, level.
    for k in [0, 4] {
        assert!((s.u[(k, 0)] - 1.0).abs() < 1e-12 && s.u[(k, 1)].abs() < 1e-12);
        assert!(s.x[(k, 2)].abs() < 1e-12);
    }
    // Before the move the aircraft already banks (the unstable roll, solved backward).
    assert!(s.x[(1, 2)].abs() > 1e-3, "th(0.5) = {}", s.x[(1, 2)]);
    // After the move it still rolls back to level (the stable roll, forward).
    assert!(s.x[(3, 2)].abs() > 1e-4);
    // The input, fed to the plant's own dynamics from the inverse's state, tracks (x, z)
    // through the move: the roll's saddle amplifies errors by e^{3.16 * 3} ~ 1e4.
    let (a, b) = (0.5, 3.5);
    let x0 = DVector::from_row_slice(
        inverse
            .sample_at(&[a])
            .unwrap()
            .x
            .row(0)
            .transpose()
            .as_slice(),
    );
    let u = |t: f64| inverse.sample_at(&[t]).unwrap().u.row(0).transpose();
    let y = |t: f64| {
        DVector::from_vec(
            refs.iter()
                .map(|r| stinv::reference::Reference::y(r, t))
                .collect(),
        )
    };
    let err = replay(&plant, x0, [a, b], 3000, u, y);
    assert!(err < 1e-6, "replay error {err:e}");
    // The plant's outputs at the inverse's states are the references.
    let s = inverse.sample(0.01).unwrap();
    for (k, &t) in s.t.iter().enumerate() {
        let y = plant.output(&s.x.row(k).transpose());
        for (i, r) in refs.iter().enumerate() {
            assert!((y[i] - stinv::reference::Reference::y(r, t)).abs() < 1e-14);
        }
    }
}

/// Three masses on springs and dampers: the first two driven, the third free, outputs
/// `x1 - 2 x3` and `x2`; linear, so the exponential convolution of linear plants is a second,
/// independent solver of the same problem.
fn three_masses() -> (MimoMechanicalSpec, MimoStateSpace) {
    let (m1, m2, m3) = (1.0, 2.0, 0.5);
    let (k1, k2, k0) = (2.0, 1.0, 3.0);
    let (c1, c2, c0) = (0.1, 0.05, 0.2);
    let spec: MimoMechanicalSpec = toml::from_str(&format!(
        r#"
        q = ["x1", "x2", "x3"]
        mass = [[{m1}, 0, 0], [0, {m2}, 0], [0, 0, {m3}]]
        forces = [
            "{k0}*x1 + {c0}*dx1 + {k1}*(x1 - x3) + {c1}*(dx1 - dx3)",
            "{k0}*x2 + {c0}*dx2 + {k2}*(x2 - x3) + {c2}*(dx2 - dx3)",
            "{k1}*(x3 - x1) + {c1}*(dx3 - dx1) + {k2}*(x3 - x2) + {c2}*(dx3 - dx2)",
        ]
        input = [[1, 0], [0, 1], [0, 0]]
        output = ["x1 - 2*x3", "x2"]
        "#
    ))
    .unwrap();
    let kmat = [
        [k0 + k1, 0.0, -k1],
        [0.0, k0 + k2, -k2],
        [-k1, -k2, k1 + k2],
    ];
    let cmat = [
        [c0 + c1, 0.0, -c1],
        [0.0, c0 + c2, -c2],
        [-c1, -c2, c1 + c2],
    ];
    let mass = [m1, m2, m3];
    let mut a = vec![vec![0.0; 6]; 6];
    for i in 0..3 {
        a[i][3 + i] = 1.0;
        for j in 0..3 {
            a[3 + i][j] = -kmat[i][j] / mass[i];
            a[3 + i][3 + j] = -cmat[i][j] / mass[i];
        }
    }
    let b = vec![
        vec![0.0, 0.0],
        vec![0.0, 0.0],
        vec![0.0, 0.0],
        vec![1.0 / m1, 0.0],
        vec![0.0, 1.0 / m2],
        vec![0.0, 0.0],
    ];
    let c = vec![
        vec![1.0, 0.0, -2.0, 0.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    ];
    (spec, MimoStateSpace::from_rows(&a, &b, &c, &[]).unwrap())
}

#[test]
fn a_linear_mechanical_plant_agrees_with_the_exponential_convolution() {
    let (spec, ss) = three_masses();
    let plant = spec.plant().unwrap();
    // The zero dynamics of x3 with y held: m3 x3'' = -(k2 - k1) x3 - (c2 - c1) x3' .. : a saddle.
    let (_, a) = vector_linearisation(&plant, &[0.0, 0.0]).unwrap();
    let eig = a.complex_eigenvalues();
    assert!(
        eig.iter().any(|e| e.re > 0.5) && eig.iter().any(|e| e.re < -0.5),
        "{eig}"
    );
    let refs = vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.5, 2.5, 0.0, -0.4).unwrap(),
    ];
    let opts = InversionOptions::default();
    let nonlinear = invert_vector(&plant, refs.clone(), &opts).unwrap();
    let linear = MimoPlant::continuous(ss)
        .unwrap()
        .invert(refs, &opts)
        .unwrap();
    let times: Vec<f64> = (0..=80).map(|k| -2.0 + 0.1 * k as f64).collect();
    let a = nonlinear.sample_at(&times).unwrap();
    let b = linear.sample_at(&times).unwrap();
    let peak = b.u.amax();
    let gap = (&a.u - &b.u).amax();
    assert!(gap < 1e-8 * peak, "input gap {gap:e} of peak {peak}");
    let gap = (&a.x - &b.x).amax();
    assert!(gap < 1e-8 * b.x.amax(), "state gap {gap:e}");
}

#[test]
fn a_fully_actuated_plant_needs_no_zero_dynamics() {
    // u = M q'' + f along q = (y0, y1 - y0), by hand.
    let spec: MimoMechanicalSpec = toml::from_str(
        r#"
        q = ["a", "b"]
        mass = [[2, 0.5], [0.5, 3]]
        forces = ["sin(a) + 0.1*da", "b^3"]
        input = [[1, 0], [0, 1]]
        output = ["a", "a + b"]
        "#,
    )
    .unwrap();
    let plant = spec.plant().unwrap();
    assert_eq!(plant.internal_dim(), 0);
    let refs = vec![
        RestToRest::septic(0.0, 1.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(0.2, 0.8, 0.5, 1.0).unwrap(),
    ];
    let inverse = invert_vector(&plant, refs.clone(), &InversionOptions::default()).unwrap();
    assert_eq!(inverse.window(), [0.0, 1.0]);
    for t in [-1.0, 0.1, 0.37, 0.6, 0.95, 2.0] {
        let s = inverse.sample_at(&[t]).unwrap();
        let j0 = stinv::reference::Reference::jet(&refs[0], t, 2);
        let j1 = stinv::reference::Reference::jet(&refs[1], t, 2);
        let (a, da, dda) = (j0.d(0), j0.d(1), j0.d(2));
        let (b, ddb) = (j1.d(0) - a, j1.d(2) - dda);
        let u0 = 2.0 * dda + 0.5 * ddb + a.sin() + 0.1 * da;
        let u1 = 0.5 * dda + 3.0 * ddb + b.powi(3);
        assert!(
            (s.u[(0, 0)] - u0).abs() < 1e-12 && (s.u[(0, 1)] - u1).abs() < 1e-12,
            "t = {t}"
        );
    }
}

#[test]
fn refusals_name_what_is_wrong() {
    let plant = pvtol(0.1).plant().unwrap();
    let one = vec![RestToRest::septic(1.0, 3.0, 0.0, 1.0).unwrap()];
    let err = invert_vector(&plant, one, &InversionOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .contains("1 references for a plant with 2 outputs"),
        "{err}"
    );
    // No input reaches z'' independently: the decoupling matrix is singular.
    let mut spec = pvtol(0.1);
    spec.forces = vec!["0".into(), "0".into(), "0".into()];
    spec.input = vec![
        vec!["1".into(), "2".into()],
        vec!["0".into(), "0".into()],
        vec!["0".into(), "1".into()],
    ];
    let err = spec.plant().unwrap_err();
    assert!(
        matches!(err, MimoMechanicalError::SingularDecoupling { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("condition number"), "{err}");
    // Dependent outputs.
    let mut spec = pvtol(0.1);
    spec.output = vec!["x".into(), "2*x".into()];
    let err = spec.plant().unwrap_err();
    assert!(err.to_string().contains("linearly dependent"), "{err}");
    // An input matrix of the wrong width.
    let mut spec = pvtol(0.1);
    spec.input[1].pop();
    let err = spec.plant().unwrap_err();
    assert!(err.to_string().contains("rows of 2 entries"), "{err}");
    // A nonlinear output.
    let mut spec = pvtol(0.1);
    spec.output[1] = "z*x".into();
    assert!(spec.plant().unwrap_err().to_string().contains("not linear"));
}

#[test]
fn far_times_long_windows_and_other_coordinates_are_handled() {
    let plant = pvtol(0.1).plant().unwrap();
    let opts = InversionOptions::default();
    // A move at t = 1e14 s: the times' round-off leaves no room for a mesh; refused by name.
    let far = vec![
        RestToRest::septic(1e14, 1e14 + 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1e14, 1e14 + 2.0, 0.0, 0.0).unwrap(),
    ];
    let err = invert_vector(&plant, far, &opts).unwrap_err();
    assert!(err.to_string().contains("window"), "{err}");
    // A window of 2e8 s is refused before anything is allocated.
    let refs = vec![
        RestToRest::septic(1.0, 3.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 3.0, 0.0, 0.0).unwrap(),
    ];
    let long = InversionOptions {
        window: Some([-1e8, 1e8]),
        ..InversionOptions::default()
    };
    let err = invert_vector(&plant, refs.clone(), &long).unwrap_err();
    assert!(err.to_string().contains("pieces"), "{err}");
    // Internal coordinates that mix in an output: the same hover (not upside down), the same
    // input.
    let mut spec = pvtol(0.1);
    spec.internal = Some(vec!["th + 3*z".into()]);
    let mixed = spec.plant().unwrap();
    let w = mixed.equilibrium(&[0.0, 2.0]).unwrap();
    assert!((w[0] - 6.0).abs() < 1e-12, "eta = th + 3 z = {}", w[0]);
    let a = invert_vector(&plant, refs.clone(), &opts).unwrap();
    let z_moves = vec![
        RestToRest::septic(1.0, 3.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 3.0, 0.0, 0.0).unwrap(),
    ];
    let b = invert_vector(&mixed, z_moves, &opts).unwrap();
    let t = [0.5, 1.5, 2.5, 4.0];
    let gap = (a.sample_at(&t).unwrap().u - b.sample_at(&t).unwrap().u).amax();
    assert!(gap < 1e-9, "{gap:e}");
    // Non-finite outputs at rest are an error, not a panic.
    assert!(plant.equilibrium(&[f64::NAN, 0.0]).is_err());
}
