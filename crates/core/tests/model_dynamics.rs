//! The forward model (5)/(7) and the inverse map (15)-(16) against independent truths.

use nalgebra::SVector;
use stinv::integrate::{dopri5, keep_going, Options};
use stinv::model::{from_normal, ModelError, OutputDerivatives, Parameters, Robot, Variant};

fn pseudo_random(seed: usize, n: usize, scale: f64) -> Vec<f64> {
    // A deterministic, irregular sequence (no RNG dependency).
    (0..n)
        .map(|i| scale * ((seed * 31 + i * 17) as f64 * 0.618_033_988_7).sin())
        .collect()
}

#[test]
fn inverse_map_fed_back_into_forward_dynamics_tracks_the_output() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        let robot = Robot::new(Parameters::default(), variant).unwrap();
        for seed in 0..50 {
            let r = pseudo_random(seed, 11, 1.5);
            let w = SVector::<f64, 8>::from_fn(|i, _| r[i]);
            let yd = OutputDerivatives {
                y: r[8] * 2.0,
                dy: r[9] * 3.0,
                ddy: r[10] * 10.0,
            };
            let (dw, u) = robot.reference_rhs(&w, &yd).unwrap();
            let x = from_normal(yd.y, yd.dy, &w);
            let dx = robot.rhs(&x, u).unwrap();
            // psi'' from the forward model with the inverse input:
            let acc = [dx[5], dx[6], dx[7], dx[8], dx[9]];
            let scale = 1.0 + acc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (acc[2] - acc[4] - yd.ddy).abs() < 1e-12 * scale,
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
    let rd = Robot::new(p, Variant::Printed)
        .unwrap()
        .relative_degree()
        .unwrap();
    assert_eq!(rd.order, 2);
    assert!((rd.decoupling - 1.0 / 3.7).abs() < 1e-14);
    assert!(rd.spread < 1e-12);
}

fn energy_drift(robot: &Robot, t_end: f64) -> (f64, f64, Vec<f64>) {
    let x0 = SVector::<f64, 10>::from([0.01, -0.02, 0.3, 0.1, 0.005, 0.1, 0.0, 2.0, -1.0, 0.3]);
    let opts = Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..Options::default()
    };
    let sol = dopri5(
        |_, x: &SVector<f64, 10>| robot.rhs(x, 0.0).unwrap(),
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
    let names = stinv::model::PARAMETER_NAMES;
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
    for name in stinv::model::PARAMETER_NAMES {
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
fn structured_solves_equal_the_general_5x5_elimination() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        let robot = Robot::new(Parameters::default(), variant).unwrap();
        for seed in 0..50 {
            let r = pseudo_random(seed + 100, 16, 2.0);
            let w: [f64; 8] = std::array::from_fn(|i| r[i]);
            let yd = OutputDerivatives {
                y: r[8],
                dy: r[9],
                ddy: 5.0 * r[10],
            };
            let (a, u) = robot.inverse(&w, &yd).unwrap();
            let (ad, ud) = robot.inverse_dense(&w, &yd).unwrap();
            assert!((u - ud).abs() < 1e-12 * (1.0 + u.abs()));
            for i in 0..4 {
                assert!((a[i] - ad[i]).abs() < 1e-12 * (1.0 + a[i].abs()));
            }
            let psi: [f64; 5] = std::array::from_fn(|i| r[i]);
            let dpsi: [f64; 5] = std::array::from_fn(|i| r[5 + i]);
            let acc = robot.accelerations(&psi, &dpsi, r[11] * 10.0).unwrap();
            let accd = robot
                .accelerations_dense(&psi, &dpsi, r[11] * 10.0)
                .unwrap();
            for i in 0..5 {
                assert!((acc[i] - accd[i]).abs() < 1e-12 * (1.0 + acc[i].abs()));
            }
        }
    }
}
