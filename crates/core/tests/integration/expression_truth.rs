//! Mechanical plants given as text against independent truths: the built-in models they
//! describe (the paper's robot, the cart-pole), the paper's Table 2, finite differences of the
//! compiled tapes, a closed-form inverse, and the errors a user's typo must produce.

use nalgebra::{OVector, U10, U2, U5};
use num_dual::Dual64;
use stinv::config::Config;
use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::expression::{Entry, ExpressionError, ExpressionPlant, MechanicalSpec};
use stinv::plants::{CartPole, MechanicalError, Robot};
use stinv::reference::{Reference, RestToRest, Trajectory};
use stinv::system::{NormalForm, Plant};
use stinv::zero_dynamics::ZeroDynamics;

fn example(name: &str) -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Config::from_file(&path).unwrap()
}

fn robot_spec() -> MechanicalSpec {
    example("robot_text.toml")
        .mechanical_spec(stinv::config::Role::Model)
        .unwrap()
}

fn cart_pole_spec() -> MechanicalSpec {
    example("cartpole_text.toml")
        .mechanical_spec(stinv::config::Role::Model)
        .unwrap()
}

fn text(s: &str) -> Entry {
    Entry::from(s)
}

/// The largest `|u_a - u_b|` and `|x_a - x_b|` of two inverses on a grid over `[a, b]`.
fn gap<S1, S2>(
    x: &stinv::inversion::StableInverse<S1, Trajectory>,
    y: &stinv::inversion::StableInverse<S2, Trajectory>,
    a: f64,
    b: f64,
) -> (f64, f64)
where
    S1: NormalForm,
    S2: NormalForm,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<S1::State>
        + nalgebra::allocator::Allocator<S1::Internal>
        + nalgebra::allocator::Allocator<S2::State>
        + nalgebra::allocator::Allocator<S2::Internal>
        + nalgebra::allocator::Allocator<S1::Internal, S1::Internal>
        + nalgebra::allocator::Allocator<S2::Internal, S2::Internal>
        + nalgebra::allocator::Allocator<S1::State, S1::State>
        + nalgebra::allocator::Allocator<S2::State, S2::State>,
{
    let (mut du, mut dx) = (0.0f64, 0.0f64);
    for k in 0..=2000 {
        let t = a + (b - a) * k as f64 / 2000.0;
        let (p, q) = (x.eval(t).unwrap(), y.eval(t).unwrap());
        du = du.max((p.u - q.u).abs());
        for i in 0..p.x.len() {
            dx = dx.max((p.x[i] - q.x[i]).abs());
        }
    }
    (du, dx)
}

#[test]
fn the_robot_from_text_has_table_2_and_the_built_in_inverse() {
    let spec = robot_spec();
    let text: ExpressionPlant<U5> = spec.plant_sized().unwrap();
    let robot = Robot::default().plant();
    // Table 2, and the built-in zero dynamics (other coordinates, same eigenvalues to the
    // eigenvalue sensitivity of the non-normal linearisation, ~1e-10 relative).
    let zt = ZeroDynamics::new(&text, 0.0, 1e-8).unwrap();
    let zr = ZeroDynamics::new(&robot, 0.0, 1e-8).unwrap();
    let mut et: Vec<_> = zt.split.eigenvalues.iter().map(|e| (e.re, e.im)).collect();
    let mut er: Vec<_> = zr.split.eigenvalues.iter().map(|e| (e.re, e.im)).collect();
    et.sort_by(|a, b| a.partial_cmp(b).unwrap());
    er.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for ((a, b), (c, d)) in et.iter().zip(&er) {
        assert!(
            (a - c).abs() < 1e-7 && (b - d).abs() < 1e-7,
            "{a}+{b}j vs {c}+{d}j"
        );
    }
    for (re, im) in [
        (-1.40, 22.76),
        (-1.41, 22.82),
        (6.12, 29.84),
        (-9.91, 27.47),
    ] {
        assert!(et
            .iter()
            .any(|e| (e.0 - re).abs() < 0.006 && (e.1 - im).abs() < 0.006));
    }
    // The coordinates chosen from the rest configurations are the paper's (up to sign).
    let rows = text.complement_rows();
    assert_eq!(
        rows.row(2).iter().copied().collect::<Vec<_>>(),
        [0.0, 0.0, -1.0, 1.0, 0.0]
    );
    // The same inverse as the built-in robot: u_d and the desired state to 1e-8.
    let traj = Trajectory::default();
    let opts = InversionOptions::default();
    let it = invert(&text, &traj, &opts, &mut NoObserver).unwrap();
    let ir = invert(&robot, &traj, &opts, &mut NoObserver).unwrap();
    assert!(it.converged() && ir.converged());
    let (du, dx) = gap(&it, &ir, it.t_start, it.t_end);
    assert!(du < 1e-8, "u_d differs by {du:e}");
    assert!(dx < 1e-8, "x_d differs by {dx:e}");
    assert!(it.replay_max_error.unwrap() < 1e-9);
}

#[test]
fn the_dynamically_sized_robot_equals_the_fixed_size_one() {
    let spec = robot_spec();
    let fixed: ExpressionPlant<U5> = spec.plant_sized().unwrap();
    let dynamic = spec.plant().unwrap();
    let traj = Trajectory::paper(1.0, 2.0, 0.5).unwrap();
    let opts = InversionOptions::default();
    let a = invert(&fixed, &traj, &opts, &mut NoObserver).unwrap();
    let b = invert(&dynamic, &traj, &opts, &mut NoObserver).unwrap();
    let (du, dx) = gap(&a, &b, a.t_start, a.t_end);
    assert!(du < 1e-12 && dx < 1e-12, "{du:e} {dx:e}");
}

#[test]
fn the_cart_pole_from_text_equals_the_built_in_one_to_1e_10() {
    let text: ExpressionPlant<U2> = cart_pole_spec().plant_sized().unwrap();
    let built_in = CartPole {
        b_c: 0.1,
        b_p: 0.002,
        ..CartPole::default()
    }
    .plant()
    .unwrap();
    let traj = Trajectory::Polynomial(RestToRest::septic(1.0, 2.5, 0.0, 0.5).unwrap());
    let opts = InversionOptions::default();
    let a = invert(&text, &traj, &opts, &mut NoObserver).unwrap();
    let b = invert(&built_in, &traj, &opts, &mut NoObserver).unwrap();
    let (du, dx) = gap(&a, &b, a.t_start, a.t_end);
    assert!(du < 1e-10 && dx < 1e-10, "{du:e} {dx:e}");
    assert!(a.u_max().unwrap() > 1.0);
}

#[test]
fn tape_jacobians_equal_finite_differences_and_the_built_in_robot() {
    let text: ExpressionPlant<U5> = robot_spec().plant_sized().unwrap();
    let robot = Robot::default().plant();
    for k in 0..4 {
        let x0: Vec<f64> = (0..10)
            .map(|i| 0.4 * ((k * 10 + i) as f64 * 1.3).sin())
            .collect();
        let u = 0.3 * k as f64;
        let f = |x: &[f64]| {
            text.rhs(&OVector::<f64, U10>::from_column_slice(x), u)
                .unwrap()
        };
        let fr = robot
            .rhs(&OVector::<f64, U10>::from_column_slice(&x0), u)
            .unwrap();
        assert!((f(&x0) - fr).amax() < 1e-12);
        for j in 0..10 {
            // The dual-number column through the tapes ...
            let xd = OVector::<Dual64, U10>::from_fn(|i, _| {
                let d = Dual64::from(x0[i]);
                if i == j {
                    d.derivative()
                } else {
                    d
                }
            });
            let col = text.rhs(&xd, Dual64::from(u)).unwrap();
            // ... against a central difference (h = 1e-6: error ~1e-9 of the entries).
            let h = 1e-6;
            let (mut xp, mut xm) = (x0.clone(), x0.clone());
            xp[j] += h;
            xm[j] -= h;
            let fd = (f(&xp) - f(&xm)) / (2.0 * h);
            for i in 0..10 {
                let scale = 1.0 + fd[i].abs();
                assert!(
                    (col[i].eps - fd[i]).abs() < 1e-6 * scale,
                    "d f{i}/d x{j}: {} vs {}",
                    col[i].eps,
                    fd[i]
                );
            }
        }
    }
}

/// `m x'' + b x' + k x + c x^3 = u`, `y = x`: no zero dynamics, `u_d = m y'' + b y' + k y + c y^3`.
#[test]
fn a_one_coordinate_plant_is_inverted_in_closed_form() {
    let spec = MechanicalSpec {
        q: vec!["x".into()],
        dq: vec![],
        mass: vec![vec![text("m")]],
        forces: vec![text("b*dx + k*x + c*x^3")],
        input: vec![Entry::Number(1.0)],
        output: text("x"),
        parameters: [("m", 2.0), ("b", 0.5), ("k", 3.0), ("c", 0.25)]
            .map(|(k, v)| (k.to_string(), v))
            .into(),
        internal: None,
    };
    let plant = spec.plant().unwrap();
    assert_eq!(plant.state_names(), ["x", "dx"]);
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
    for k in 0..=100 {
        let t = 0.5 + 2.0 * k as f64 / 100.0;
        let j = traj.jet(t, 2);
        let want = 2.0 * j.d(2) + 0.5 * j.d(1) + 3.0 * j.y() + 0.25 * j.y().powi(3);
        let got = inv.eval(t).unwrap().u;
        assert!((got - want).abs() < 1e-10, "t = {t}: {got} vs {want}");
    }
}

fn cart_pole_with(
    edit: impl FnOnce(&mut MechanicalSpec),
) -> Result<ExpressionPlant, ExpressionError> {
    let mut spec = cart_pole_spec();
    edit(&mut spec);
    spec.plant()
}

#[test]
fn errors_name_the_entry_the_expression_and_the_position() {
    let e = cart_pole_with(|s| s.mass[0][1] = text("m_p*L*cos(theta)")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("mass[0][1]: unknown symbol 'L'") && msg.contains("position 4"),
        "{msg}"
    );
    // A rate in the mass matrix is an unknown symbol there.
    let e = cart_pole_with(|s| s.mass[1][1] = text("m_p*l^2 + dtheta")).unwrap_err();
    assert!(e.to_string().contains("unknown symbol 'dtheta'"), "{e}");
    let e = cart_pole_with(|s| s.forces[1] = text("-m_p*g*l*sin(theta) +")).unwrap_err();
    assert!(
        matches!(&e, ExpressionError::Expr { field, source: stinv::expr::ExprError::Syntax { position: 21, .. } } if field == "forces[1]"),
        "{e}"
    );
    let e = cart_pole_with(|s| s.output = text("x + l*sin(theta)")).unwrap_err();
    assert!(matches!(e, ExpressionError::OutputNotLinear { .. }), "{e}");
    assert!(e.to_string().contains("not linear in q"));
    let e = cart_pole_with(|s| s.output = text("x*theta")).unwrap_err();
    assert!(matches!(e, ExpressionError::OutputNotLinear { .. }), "{e}");
    // A residual that turns NaN on the way is no equilibrium (not a converged one).
    let e =
        cart_pole_with(|s| s.forces[1] = text("theta - 2 + 0.001*sqrt(1.5 - theta)")).unwrap_err();
    assert!(
        matches!(
            e,
            ExpressionError::Plant(MechanicalError::NoEquilibrium { .. })
        ),
        "{e}"
    );
    let e = cart_pole_with(|s| s.output = text("x + 1")).unwrap_err();
    assert!(e.to_string().contains("it is 1 at q = 0"), "{e}");
    let e = cart_pole_with(|s| s.output = text("x + dx")).unwrap_err();
    assert!(e.to_string().contains("unknown symbol 'dx'"), "{e}");
    let e = cart_pole_with(|s| s.input.pop().map(|_| ()).unwrap()).unwrap_err();
    assert!(
        e.to_string().contains("input has 1 entries, q has 2"),
        "{e}"
    );
    let e = cart_pole_with(|s| s.dq = vec!["dx".into(), "x".into()]).unwrap_err();
    assert!(e.to_string().contains("used twice"), "{e}");
    let e = cart_pole_with(|s| {
        s.parameters.insert("l".into(), f64::NAN);
    })
    .unwrap_err();
    assert!(e.to_string().contains("parameter l = NaN"), "{e}");
    // A mass matrix singular at the equilibrium (the pole's inertia vanishes at theta = 0).
    let e = cart_pole_with(|s| {
        s.mass[0][1] = Entry::Number(0.0);
        s.mass[1][0] = Entry::Number(0.0);
        s.mass[1][1] = text("m_p*l^2*sin(theta)^2");
    })
    .unwrap_err();
    assert!(matches!(e, ExpressionError::SingularMass { .. }), "{e}");
    // The force does not reach the cart: no relative degree 2.
    let e = cart_pole_with(|s| {
        s.mass[0][1] = Entry::Number(0.0);
        s.mass[1][0] = Entry::Number(0.0);
        s.input = vec![Entry::Number(0.0), Entry::Number(1.0)];
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            ExpressionError::Plant(MechanicalError::NoRelativeDegree { .. })
        ),
        "{e}"
    );
    // Internal coordinates that do not complete the output.
    let e = cart_pole_with(|s| s.internal = Some(vec![text("2*x")])).unwrap_err();
    assert!(
        matches!(
            e,
            ExpressionError::Plant(MechanicalError::InvalidComplement { .. })
        ),
        "{e}"
    );
}

#[test]
fn given_internal_coordinates_change_the_coordinates_not_the_inverse() {
    let spec = cart_pole_spec();
    let mut other = spec.clone();
    other.internal = Some(vec![text("theta + 0.5*x")]);
    let (a, b) = (spec.plant().unwrap(), other.plant().unwrap());
    assert_eq!(b.internal_names(), ["theta+0.5*x", "d(theta+0.5*x)"]);
    let robot: ExpressionPlant = robot_spec().plant().unwrap();
    assert_eq!(robot.internal_names()[2], "theta_r-theta_l");
    assert_eq!(robot.internal_names()[6], "d(theta_r-theta_l)");
    let traj = Trajectory::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let opts = InversionOptions::default();
    let ia = invert(&a, &traj, &opts, &mut NoObserver).unwrap();
    let ib = invert(&b, &traj, &opts, &mut NoObserver).unwrap();
    let (du, dx) = gap(&ia, &ib, ia.t_start.max(ib.t_start), ia.t_end.min(ib.t_end));
    assert!(du < 1e-9 && dx < 1e-9, "{du:e} {dx:e}");
}

/// The function name and position of a [`stinv::expr::ExprError::NonSmooth`] in `field`.
fn non_smooth(e: &ExpressionError) -> Option<(String, String, usize)> {
    match e {
        ExpressionError::Expr {
            field,
            source: stinv::expr::ExprError::NonSmooth { name, position, .. },
        } => Some((field.clone(), name.clone(), *position)),
        _ => None,
    }
}

#[test]
fn non_smooth_functions_of_the_state_are_refused_naming_the_entry() {
    // An output linear at rest but not along the move: x for x < 10, 3 x - 20 above. With a
    // move to 20 it was accepted and gave y != y_d; sign(theta) in a force gave a "converged"
    // inverse with a residual of 7e-3.
    let e = cart_pole_with(|s| s.output = text("x + (abs(x - 10) + (x - 10))")).unwrap_err();
    assert_eq!(
        non_smooth(&e),
        Some(("output".into(), "abs".into(), 5)),
        "{e}"
    );
    let e = cart_pole_with(|s| s.forces[1] = text("-m_p*g*l*sin(theta) + 0.01*sign(theta)"))
        .unwrap_err();
    assert_eq!(
        non_smooth(&e),
        Some(("forces[1]".into(), "sign".into(), 27)),
        "{e}"
    );
    assert!(e.to_string().contains("tanh(v/eps)"), "{e}");
    for (field, edit) in [
        (
            "mass[1][1]",
            (|s: &mut MechanicalSpec| s.mass[1][1] = text("m_p*l^2 + 0*Abs(theta)"))
                as fn(&mut MechanicalSpec),
        ),
        ("input[0]", |s| s.input[0] = text("1 + 0.1*abs(x)")),
        ("output", |s| s.output = text("abs(x)")),
        ("output", |s| s.output = text("x + 0.5*abs(x)")),
    ] {
        let e = cart_pole_with(edit).unwrap_err();
        assert_eq!(non_smooth(&e).map(|v| v.0), Some(field.to_string()), "{e}");
    }
    // Of a constant (folded at compile time) they are harmless.
    let plant =
        cart_pole_with(|s| s.forces[1] = text("-abs(-m_p)*g*l*sin(theta)*sign(l) + b_p*dtheta"))
            .unwrap();
    let reference = cart_pole_spec().plant().unwrap();
    let x = nalgebra::DVector::from_column_slice(&[0.1, 0.2, -0.3, 0.4]);
    let (a, b) = (plant.rhs(&x, 0.5).unwrap(), reference.rhs(&x, 0.5).unwrap());
    assert!((&a - &b).amax() < 1e-15, "{a} {b}");
}

#[test]
fn parameters_named_like_a_coordinate_or_a_rate_are_refused() {
    for (name, what) in [("x", "coordinate"), ("dtheta", "rate")] {
        let e = cart_pole_with(|s| {
            s.parameters.insert(name.into(), 3.0);
        })
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, ExpressionError::Shape { .. })
                && msg.contains(&format!("parameter '{name}' = 3"))
                && msg.contains(what),
            "{msg}"
        );
    }
}

#[test]
fn an_entry_not_finite_at_rest_is_named_with_its_value() {
    // Was "no equilibrium found: residual inf after 50 Newton iterations".
    for (field, edit, value) in [
        (
            "forces[0]",
            (|s: &mut MechanicalSpec| s.forces[0] = text("1/x")) as fn(&mut MechanicalSpec),
            f64::INFINITY,
        ),
        (
            "forces[1]",
            |s| s.forces[1] = text("log(theta)"),
            f64::NEG_INFINITY,
        ),
        (
            "mass[0][0]",
            |s| s.mass[0][0] = text("sqrt(-1 - x^2)"),
            f64::NAN,
        ),
    ] {
        let e = cart_pole_with(edit).unwrap_err();
        match &e {
            ExpressionError::NonFiniteAtRest {
                field: f, value: v, ..
            } => {
                assert_eq!(f, field, "{e}");
                assert!(
                    v.to_bits() == value.to_bits() || (v.is_nan() && value.is_nan()),
                    "{e}"
                );
            }
            other => panic!("{field}: {other:?}"),
        }
        assert!(e.to_string().starts_with(&format!("{field} = '")), "{e}");
    }
}

#[test]
fn messages_about_huge_expressions_show_an_excerpt() {
    // A 900,000-character expression was echoed whole.
    let long = format!("{}+ )", "x + ".repeat(225_000));
    let e = cart_pole_with(|s| s.output = text(&long)).unwrap_err();
    let msg = e.to_string();
    assert!(msg.len() < 400, "{} characters", msg.len());
    assert!(
        msg.contains("(900003 characters)") && msg.contains("+ )"),
        "{msg}"
    );
    match e {
        ExpressionError::Expr {
            source: stinv::expr::ExprError::Syntax { expr, position, .. },
            ..
        } => assert_eq!((expr.len(), position), (900_003, 900_002)),
        other => panic!("{other:?}"),
    }
}
