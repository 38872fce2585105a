//! The type-erased system layer against the typed code it erases: a user's own plant reaches the
//! scenario layer as an `Arc<dyn DynSystem>`, and its inverse, report and closed loop are the
//! typed ones (same numbers), with the errors of a model/plant mismatch.

use std::sync::Arc;

use stinv::config::{ControllerConfig, SimulationSpec};
use stinv::prelude::*;
use stinv::scenario::Scenario;
use stinv::simulate::{run_closed_loop, ClosedLoop, SimulationError};

/// The cart-pole written by a user (as in the crate docs), not the shipped one.
#[derive(Debug, Clone)]
struct MyCartPole {
    pole_mass: f64,
}

impl Mechanical for MyCartPole {
    type Dof = U2;
    type Error = std::convert::Infallible;
    fn dof(&self) -> U2 {
        Const
    }
    fn mass<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OMatrix<T, U2, U2>, Self::Error> {
        let m = self.pole_mass;
        let off = q[1].cos() * (m * 0.5);
        Ok(OMatrix::<T, U2, U2>::new(
            T::from(1.0 + m),
            off,
            off,
            T::from(m * 0.25),
        ))
    }
    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, U2>,
        dq: &OVector<T, U2>,
    ) -> Result<OVector<T, U2>, Self::Error> {
        let m = self.pole_mass;
        let s = q[1].sin();
        Ok(OVector::<T, U2>::new(
            -(s * dq[1] * dq[1]) * (m * 0.5),
            -s * (m * 9.81 * 0.5),
        ))
    }
    fn input<T: Scalar>(&self, _q: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
        Ok(OVector::<T, U2>::new(T::from(1.0), T::from(0.0)))
    }
    fn output(&self) -> OVector<f64, U2> {
        OVector::<f64, U2>::new(1.0, 0.0)
    }
}

fn plant(pole_mass: f64) -> MechanicalPlant<MyCartPole> {
    MechanicalPlant::new(MyCartPole { pole_mass }).expect("a regular cart-pole")
}

#[test]
fn a_users_plant_erased_gives_the_typed_inverse() {
    let typed = plant(0.1);
    let reference = Trajectory::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let inv = stinv::invert(&typed, &reference).unwrap();

    let erased: Arc<dyn DynSystem> = Arc::new(typed.clone());
    assert_eq!(erased.kind(), "mechanical");
    assert_eq!(erased.state_dim(), 4);
    assert_eq!(erased.internal_dim(), 2);
    assert_eq!(erased.relative_degree(), 2);
    // The zero dynamics of the upright pole: theta'' = (g / l) theta, a saddle at +-sqrt(g / l)
    // with l = 0.5 (hand-derived).
    let zd = erased.zero_dynamics(0.0, 1e-8).unwrap();
    let expected = (9.81f64 / 0.5).sqrt();
    let mut re: Vec<f64> = zd.eigenvalues.iter().map(|e| e.re).collect();
    re.sort_by(f64::total_cmp);
    assert!(
        (re[0] + expected).abs() < 1e-9 && (re[1] - expected).abs() < 1e-9,
        "{re:?}"
    );

    let dyn_inv = erased
        .invert(&reference, &InversionOptions::default(), &mut NoObserver)
        .unwrap();
    let report = dyn_inv.report().unwrap();
    assert!(report.converged);
    assert_eq!(report.system, "mechanical");
    assert_eq!(report.iterations, inv.iterations);
    assert_eq!(report.u_max, Some(inv.u_max().unwrap()));
    assert_eq!(report.integrator, Some(inv.integrator));
    let times = [-1.0, 0.5, 1.7, 2.4, 6.0];
    let rows = dyn_inv.rows(&times).unwrap();
    for (row, &t) in rows.iter().zip(&times) {
        let p = inv.eval(t).unwrap();
        assert_eq!(row.u, p.u, "u at {t}");
        assert_eq!(row.x, p.x.iter().copied().collect::<Vec<_>>(), "x at {t}");
    }
    // The spectral method reports no integrator.
    let spectral = erased
        .invert(
            &reference,
            &InversionOptions {
                method: Method::Spectral,
                ..InversionOptions::default()
            },
            &mut NoObserver,
        )
        .unwrap();
    assert_eq!(spectral.summary().integrator, None);
    // The downcast gives the concrete inverse back.
    assert!(dyn_inv
        .downcast_ref::<StableInverse<MechanicalPlant<MyCartPole>, Trajectory>>()
        .is_some());
}

#[test]
fn a_users_plant_runs_in_a_scenario_as_the_typed_closed_loop() {
    let model = plant(0.1);
    let truth = plant(0.12); // a 20 % heavier pole: model mismatch
    let reference = Trajectory::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let scenario = Scenario {
        model: Arc::new(model.clone()),
        plant: Arc::new(truth.clone()),
        trajectory: reference.clone(),
        solver: InversionOptions::default(),
        controller: ControllerConfig::default(),
        simulation: SimulationSpec::default(),
    };
    let run = scenario
        .run_with(ControllerKind::StableInversion, &mut NoObserver)
        .unwrap();
    assert!(run.inverse.is_some());
    assert!(run.sim.metrics.max_abs_error > 1e-6, "a mismatch shows");

    // The same loop, typed: the same numbers.
    let opts = scenario.sim_options().unwrap();
    let feedback = FeedbackSpec::Lqr { q: vec![], r: 1.0 };
    let setup = ClosedLoop {
        controller: ControllerKind::StableInversion,
        reference: &reference,
        solver: &scenario.solver,
        feedback: &feedback,
        options: &opts,
        inverse: None,
        record: true,
        table: None,
    };
    let gains = feedback.build(&model, &reference).unwrap();
    let typed = run_closed_loop(&model, &truth, Box::new(gains), &setup, &mut NoObserver).unwrap();
    assert_eq!(typed.sim.y, run.sim.y);
    assert_eq!(typed.sim.u, run.sim.u);

    // Reusing the inverse of the first run gives the same run without inverting again.
    let reused = scenario
        .run_reusing(
            ControllerKind::StableInversion,
            run.inverse.as_ref(),
            &mut |_: &IterationInfo| panic!("inverted again"),
        )
        .unwrap();
    assert_eq!(reused.sim.y, run.sim.y);
    assert!(Arc::ptr_eq(
        reused.inverse.as_ref().unwrap(),
        run.inverse.as_ref().unwrap()
    ));
}

#[test]
fn a_plant_of_another_type_than_its_model_is_an_error() {
    let reference = Trajectory::septic(1.0, 2.5, 0.0, 0.5).unwrap();
    let scenario = Scenario {
        model: Arc::new(plant(0.1)),
        plant: Arc::new(stinv::plants::CartPole::default().plant().unwrap()),
        trajectory: reference,
        solver: InversionOptions::default(),
        controller: ControllerConfig::default(),
        simulation: SimulationSpec::default(),
    };
    let err = scenario
        .run_with(ControllerKind::Pd, &mut NoObserver)
        .unwrap_err();
    assert!(
        matches!(err, SimulationError::PlantMismatch { .. }),
        "{err:?}"
    );
    // io-linearization is the robot's.
    let err = scenario
        .run_with(ControllerKind::IoLinearization, &mut NoObserver)
        .unwrap_err();
    assert!(
        matches!(err, SimulationError::UnavailableController { .. }),
        "{err:?}"
    );
}

#[test]
fn the_robot_capability_is_found_through_the_erased_system() {
    let robot: Arc<dyn DynSystem> = Arc::new(stinv::plants::robot::Robot::default().plant());
    assert_eq!(robot.kind(), "robot");
    assert_eq!(robot.variant(), Some("printed"));
    assert!(robot.robot().is_some());
    let cart: Arc<dyn DynSystem> = Arc::new(stinv::plants::CartPole::default().plant().unwrap());
    assert_eq!(cart.kind(), "cart-pole");
    assert!(cart.robot().is_none());
    // Table 2 through the erased system: 6 stable, 2 unstable at 6.12 +- 29.84j.
    let zd = robot.zero_dynamics(0.0, 1e-8).unwrap();
    assert_eq!((zd.stable, zd.unstable), (6, 2));
    assert!(zd
        .eigenvalues
        .iter()
        .any(|e| (e.re - 6.12).abs() < 5e-3 && (e.im.abs() - 29.84).abs() < 5e-3));
    // The rhs of an erased plant checks the state's length.
    assert!(robot.rhs(&[0.0; 3], 0.0).is_err());
    assert_eq!(robot.rhs(&[0.0; 10], 0.0).unwrap(), vec![0.0; 10]);
}

/// A user's own model error, with its own diagnosis: the cart leaves its rail.
#[derive(Debug, Clone, thiserror::Error)]
#[error("the cart left its rail: x = {x} beyond +-{limit}")]
struct Rail {
    x: f64,
    limit: f64,
}

impl stinv::diagnostic::Diagnose for Rail {
    fn diagnose(&self) -> stinv::diagnostic::Diagnosis {
        use stinv::diagnostic::{Category, Diagnosis, Field};
        Diagnosis::new(Category::Trajectory, self).named("x", Field::Float(self.x))
    }
}

/// The user's cart-pole on a rail of half-length `limit`.
#[derive(Debug, Clone)]
struct OnRail {
    cart_pole: MyCartPole,
    limit: f64,
}

impl Mechanical for OnRail {
    type Dof = U2;
    type Error = Rail;
    fn dof(&self) -> U2 {
        Const
    }
    fn mass<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OMatrix<T, U2, U2>, Self::Error> {
        let x = q[0].re();
        if x.abs() > self.limit {
            return Err(Rail {
                x,
                limit: self.limit,
            });
        }
        let Ok(m) = self.cart_pole.mass(q);
        Ok(m)
    }
    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, U2>,
        dq: &OVector<T, U2>,
    ) -> Result<OVector<T, U2>, Self::Error> {
        let Ok(f) = self.cart_pole.forces(q, dq);
        Ok(f)
    }
    fn input<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
        let Ok(b) = self.cart_pole.input(q);
        Ok(b)
    }
    fn output(&self) -> OVector<f64, U2> {
        self.cart_pole.output()
    }
}

#[test]
fn a_users_own_model_error_keeps_its_category_through_the_layers() {
    use stinv::diagnostic::{Category, Diagnose, Field};
    let on_rail = MechanicalPlant::new(OnRail {
        cart_pole: MyCartPole { pole_mass: 0.1 },
        limit: 0.4,
    })
    .expect("a regular cart-pole");
    // Within the rail: the inverse of the free cart-pole.
    let short = Trajectory::septic(1.0, 2.5, 0.0, 0.3).unwrap();
    let inside = stinv::invert(&on_rail, &short).unwrap();
    let free = stinv::invert(&plant(0.1), &short).unwrap();
    assert_eq!(inside.eval(1.7).unwrap().u, free.eval(1.7).unwrap().u);
    // A move of 1 m leaves the rail: the user's error, boxed inside the inversion's error (a
    // MechanicalError<Rail> in a SystemError), is the user's category with the user's field,
    // not the "numerical" of an unknown type. Through the erased system as well.
    let long = Trajectory::septic(1.0, 2.5, 0.0, 1.0).unwrap();
    let e = stinv::invert(&on_rail, &long).unwrap_err();
    let d = e.diagnose();
    assert_eq!(d.category, Category::Trajectory, "{e}");
    assert!(
        matches!(d.field("value"), Some(Field::Float(x)) if x.abs() > 0.4),
        "{d:?}"
    );
    assert!(e.to_string().contains("left its rail"), "{e}");
    let erased: Arc<dyn DynSystem> = Arc::new(on_rail);
    let e = erased
        .invert(&long, &InversionOptions::default(), &mut NoObserver)
        .unwrap_err();
    assert_eq!(e.diagnose().category, Category::Trajectory, "{e}");
}
