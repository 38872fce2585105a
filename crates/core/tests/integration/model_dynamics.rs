//! The forward model (5)/(7) and the inverse map (15)-(16) against independent truths.

use nalgebra::{OMatrix, OVector, SVector, U4, U5};
use stinv::integrate::{dopri5, keep_going, Options};
use stinv::plants::robot::{from_normal, ModelError, Parameters, Robot, RobotPlant, Variant};
use stinv::plants::{Mechanical, MechanicalPlant};
use stinv::system::{Jet, NormalForm, Plant, Scalar};

/// The robot without its fast paths: the generic structured solve of every mechanical plant,
/// in the paper's coordinates (`paper = true`) or in the ones `MechanicalPlant` picks.
#[derive(Debug, Clone, Copy)]
struct Generic {
    robot: Robot,
    paper: bool,
}

impl Mechanical for Generic {
    type Dof = U5;
    type Error = ModelError;
    fn dof(&self) -> U5 {
        self.robot.dof()
    }
    fn mass<T: Scalar>(&self, q: &OVector<T, U5>) -> Result<OMatrix<T, U5, U5>, ModelError> {
        self.robot.mass(q)
    }
    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, U5>,
        dq: &OVector<T, U5>,
    ) -> Result<OVector<T, U5>, ModelError> {
        self.robot.forces(q, dq)
    }
    fn input<T: Scalar>(&self, q: &OVector<T, U5>) -> Result<OVector<T, U5>, ModelError> {
        self.robot.input(q)
    }
    fn output(&self) -> OVector<f64, U5> {
        self.robot.output()
    }
    fn complement(&self) -> Option<OMatrix<f64, U4, U5>> {
        if self.paper {
            self.robot.complement()
        } else {
            None
        }
    }
}

fn jet(y: f64, dy: f64, ddy: f64) -> Jet {
    Jet::new(&[y, dy, ddy], 2)
}

fn pseudo_random(seed: usize, n: usize, scale: f64) -> Vec<f64> {
    // A deterministic, irregular sequence (no RNG dependency).
    (0..n)
        .map(|i| scale * ((seed * 31 + i * 17) as f64 * 0.618_033_988_7).sin())
        .collect()
}

#[test]
fn inverse_map_fed_back_into_forward_dynamics_tracks_the_output() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        let robot = Robot::new(Parameters::default(), variant).unwrap().plant();
        for seed in 0..50 {
            let r = pseudo_random(seed, 11, 1.5);
            let w = SVector::<f64, 8>::from_fn(|i, _| r[i]);
            let yd = jet(r[8] * 2.0, r[9] * 3.0, r[10] * 10.0);
            let (dw, u) = robot.internal(&w, &yd).unwrap();
            let x = from_normal(yd.y(), yd.d(1), &w);
            assert_eq!(x, robot.full_state(&w, &yd));
            assert!((robot.internal_state(&x) - w).amax() < 1e-15);
            let dx = robot.rhs(&x, u).unwrap();
            // psi'' from the forward model with the inverse input:
            let acc = [dx[5], dx[6], dx[7], dx[8], dx[9]];
            let scale = 1.0 + acc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (acc[2] - acc[4] - yd.d(2)).abs() < 1e-12 * scale,
                "theta_l'' - theta_p'' != y_d''"
            );
            let eta_dd = [acc[0], acc[1], acc[2] - acc[3], acc[4]];
            for i in 0..4 {
                assert!(
                    (eta_dd[i] - dw[4 + i]).abs() < 1e-12 * scale,
                    "eta''[{i}] differs"
                );
            }
            // eta' part of the reference dynamics is the velocity part of w.
            for i in 0..4 {
                assert_eq!(dw[i], w[4 + i]);
            }
        }
    }
}

#[test]
fn relative_degree_is_two_with_one_over_ip() {
    let p = Parameters {
        i_p: 3.7,
        ..Parameters::default()
    };
    let robot = Robot::new(p, Variant::Printed).unwrap();
    let rd = robot.relative_degree().unwrap();
    assert_eq!(rd.order, 2);
    assert!((rd.decoupling - 1.0 / 3.7).abs() < 1e-14);
    assert!(rd.spread < 1e-12);
    // The same from the normal form (the input is affine in y''), and from c M^-1 B.
    let plant = robot.plant();
    assert!((plant.decoupling(0.7).unwrap() - 1.0 / 3.7).abs() < 1e-14);
    assert!((plant.check_relative_degree(0.7).unwrap() - 1.0 / 3.7).abs() < 1e-14);
}

fn energy_drift(robot: &Robot, t_end: f64) -> (f64, f64, Vec<f64>) {
    let plant = robot.plant();
    let x0 = SVector::<f64, 10>::from([0.01, -0.02, 0.3, 0.1, 0.005, 0.1, 0.0, 2.0, -1.0, 0.3]);
    let opts = Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..Options::default()
    };
    let sol = dopri5(
        |_, x: &SVector<f64, 10>| plant.rhs(x, 0.0).unwrap(),
        0.0,
        x0,
        t_end,
        &[],
        &opts,
        keep_going,
    )
    .unwrap();
    let dense = sol.dense.unwrap();
    let e0 = robot.energy(&x0);
    let samples: Vec<f64> = (0..=100)
        .map(|k| robot.energy(&dense.eval(t_end * k as f64 / 100.0).unwrap()))
        .collect();
    (e0, robot.energy(&sol.y_end), samples)
}

#[test]
fn lagrangian_model_conserves_energy_without_friction() {
    let p = Parameters {
        b1: 0.0,
        b2: 0.0,
        b3: 0.0,
        b4: 0.0,
        ..Parameters::default()
    };
    let robot = Robot::new(p, Variant::Lagrangian).unwrap();
    let (e0, _, samples) = energy_drift(&robot, 5.0);
    for e in samples {
        assert!((e - e0).abs() < 1e-9 * e0, "energy {e} vs {e0}");
    }
    // The printed model's extra term does work: its energy is not conserved.
    let printed = Robot::new(p, Variant::Printed).unwrap();
    let (e0p, _, samples_p) = energy_drift(&printed, 5.0);
    let worst = samples_p.iter().fold(0.0f64, |m, e| m.max((e - e0p).abs()));
    assert!(
        worst > 1e-6 * e0p,
        "printed model unexpectedly conservative: {worst}"
    );
}

#[test]
fn friction_dissipates_energy_monotonically() {
    let robot = Robot::new(Parameters::default(), Variant::Lagrangian).unwrap();
    let (e0, e_end, samples) = energy_drift(&robot, 3.0);
    assert!(e_end < 0.9 * e0);
    for pair in samples.windows(2) {
        assert!(
            pair[1] <= pair[0] * (1.0 + 1e-10),
            "energy rose: {} -> {}",
            pair[0],
            pair[1]
        );
    }
}

#[test]
fn every_validation_error_names_the_parameter() {
    let names = stinv::plants::robot::PARAMETER_NAMES;
    for (i, name) in names.iter().enumerate() {
        let mut p = Parameters::default();
        p.set(name, f64::NAN).unwrap();
        match p.validate() {
            Err(ModelError::InvalidParameter { name: n, value, .. }) => {
                assert_eq!(n, *name);
                assert!(value.is_nan());
            }
            other => panic!("{name}: {other:?}"),
        }
        let mut p = Parameters::default();
        p.set(name, -1.0).unwrap();
        let e = p.validate().unwrap_err();
        assert!(
            e.to_string().contains(name) && e.to_string().contains("-1"),
            "{e}"
        );
        if i < 6 {
            let mut p = Parameters::default();
            p.set(name, 0.0).unwrap();
            assert!(p.validate().is_err(), "{name} = 0 must be refused");
        } else {
            let mut p = Parameters::default();
            p.set(name, 0.0).unwrap();
            assert!(p.validate().is_ok(), "{name} = 0 is allowed");
        }
    }
    let p = Parameters {
        mass_link: 6.0,
        ..Parameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ModelError::InvalidParameter { name: "M", .. })
    ));
    // M I_l = 5 * 0.01 < (m r)^2 = 0.0225 * ... choose r large: (0.5 * 1.0)^2 = 0.25 > 5 * 0.04.
    let p = Parameters {
        r: 1.0,
        i_l: 0.04,
        ..Parameters::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ModelError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        Parameters::default().set("k9", 1.0),
        Err(ModelError::UnknownParameter { .. })
    ));
    assert!("exotic".parse::<Variant>().is_err());
    assert!(Robot::new(
        Parameters {
            k1: -3.0,
            ..Parameters::default()
        },
        Variant::Printed
    )
    .is_err());
}

#[test]
fn serde_uses_the_papers_names() {
    let p = Parameters::default();
    let json = serde_json::to_string(&p).unwrap();
    for name in stinv::plants::robot::PARAMETER_NAMES {
        assert!(json.contains(&format!("\"{name}\"")), "{json}");
    }
    let back: Parameters = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    let t: Parameters = toml::from_str("I_l = 0.7\nk3 = 9.0\n").unwrap();
    assert_eq!(t.i_l, 0.7);
    assert_eq!(t.k3, 9.0);
    assert_eq!(t.k1, 2600.0);
}

#[test]
fn structured_solves_equal_the_generic_mechanical_solves() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        let robot = Robot::new(Parameters::default(), variant).unwrap();
        let fast: RobotPlant = robot.plant();
        let generic = MechanicalPlant::new(Generic { robot, paper: true }).unwrap();
        let other = MechanicalPlant::new(Generic {
            robot,
            paper: false,
        })
        .unwrap();
        for seed in 0..50 {
            let r = pseudo_random(seed + 100, 16, 2.0);
            let w = SVector::<f64, 8>::from_fn(|i, _| r[i]);
            let yd = jet(r[8], r[9], 5.0 * r[10]);
            let (a, u) = fast.internal(&w, &yd).unwrap();
            let (ad, ud) = generic.internal(&w, &yd).unwrap();
            assert!((u - ud).abs() < 1e-12 * (1.0 + u.abs()), "{u} vs {ud}");
            for i in 0..8 {
                assert!((a[i] - ad[i]).abs() < 1e-12 * (1.0 + a[i].abs()));
            }
            // The same state in other internal coordinates needs the same input.
            let x = fast.full_state(&w, &yd);
            let wo = other.internal_state(&x);
            assert!((other.full_state(&wo, &yd) - x).amax() < 1e-14);
            let (_, uo) = other.internal(&wo, &yd).unwrap();
            assert!((u - uo).abs() < 1e-11 * (1.0 + u.abs()), "{u} vs {uo}");
            // The forward dynamics (7): structured and generic.
            let xs = SVector::<f64, 10>::from_fn(|i, _| r[i]);
            let dx = fast.rhs(&xs, r[11] * 10.0).unwrap();
            let dxd = generic.rhs(&xs, r[11] * 10.0).unwrap();
            assert!((dx - dxd).amax() < 1e-12 * (1.0 + dx.amax()));
        }
        // Both give Table 2 by their own AD linearisations.
        let a = fast.linearisation(0.0).unwrap();
        let b = other.linearisation(0.0).unwrap();
        let ev = |m: &nalgebra::SMatrix<f64, 8, 8>| {
            let mut e: Vec<(f64, f64)> = m
                .complex_eigenvalues()
                .iter()
                .map(|c| (c.re, c.im))
                .collect();
            e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
            e
        };
        for (x, y) in ev(&a).iter().zip(ev(&b)) {
            assert!(
                (x.0 - y.0).abs() < 1e-9 && (x.1 - y.1).abs() < 1e-9,
                "{x:?} vs {y:?}"
            );
        }
    }
}
