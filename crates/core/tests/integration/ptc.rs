//! Multirate perfect tracking control (Fujimoto et al. 2001) against truths of its own: the
//! first-order plant's input by hand, and for a third-order non-minimum-phase plant the
//! continuous plant simulated here, sample by sample, by the exact exponential of the
//! augmented matrix `[[A, b], [0, 0]] T_u`, whose state must meet the continuous stable
//! inverse's `x_d` at every frame instant.

use nalgebra::{DMatrix, DVector};
use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::linear::{
    DiscreteOptions, DiscretePlant, Hold, LinearError, LinearPlant, StateSpace,
};
use stinv::reference::Trajectory;

/// The septic rest-to-rest move `0 -> 1` over `[1, 2]`, written out (not the crate's).
fn septic(t: f64) -> f64 {
    let s = (t - 1.0).clamp(0.0, 1.0);
    s.powi(4) * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s.powi(3))
}

fn reference() -> Trajectory {
    Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap()
}

/// `b / (s + a)`: `u[i] = (y_d((i+1) T) - e^(-a T) y_d(i T)) a / (b (1 - e^(-a T)))`, and
/// with one sample a frame the output is exact at every sample.
#[test]
fn first_order_input_matches_the_hand_formula() {
    let (a, b, dt) = (3.0, 2.0, 0.05);
    let plant = LinearPlant::from_tf(&[b], &[1.0, a]).unwrap();
    let inv = plant
        .discretize(dt, Hold::Zoh)
        .unwrap()
        .invert(&reference(), &DiscreteOptions::default())
        .unwrap();
    let [k0, k1] = inv.range();
    let r = inv.ptc(k0, k1, &InversionOptions::default()).unwrap();
    assert_eq!(r.name, "ptc");
    assert_eq!(r.u.len() as i64, k1 - k0 + 1);
    let e = (-a * dt).exp();
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    for (i, u) in r.u.iter().enumerate() {
        let t = (k0 + i as i64) as f64 * dt;
        let want = (septic(t + dt) - e * septic(t)) * a / (b * (1.0 - e));
        worst = worst.max((u - want).abs());
        peak = peak.max(want.abs());
    }
    eprintln!("first order: max |u - hand| = {worst:e} (peak {peak})");
    assert!(worst < 1e-10 * peak, "{worst:e}");
    assert!(r.max_error < 1e-11, "{:e}", r.max_error);
    assert!((r.u_max - peak).abs() < 1e-10 * peak);
    let note = r.note.expect("a note");
    assert!(note.contains("every n = 1 samples"), "{note}");
}

/// `(1 - s) / ((s + 1)(s + 2)(s + 3))`: the state reached through the held inputs, simulated
/// here, equals the stable inverse's `x_d` at every third sample; between them the output's
/// error falls as `T_u^3` (halving `T_u` divides it by 8).
#[test]
fn third_order_nmp_meets_the_stable_inverse_at_every_frame() {
    let plant = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
    let ss = plant.state_space();
    let n = ss.n();
    let cont = invert(
        &plant,
        &reference(),
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .unwrap();
    let mut errors = Vec::new();
    for dt in [0.02, 0.01, 0.005] {
        let dinv = plant
            .discretize(dt, Hold::Zoh)
            .unwrap()
            .invert(&reference(), &DiscreteOptions::default())
            .unwrap();
        // From t = 0 (pre-actuation under way: the state is not at rest) to t = 4.
        let (k0, k1) = (0i64, (4.0 / dt).round() as i64);
        let r = dinv.ptc(k0, k1, &InversionOptions::default()).unwrap();
        assert_eq!(r.u.len() as i64, k1 - k0 + 1);
        // The exact step of the held input.
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(ss.a() * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(ss.b() * dt));
        let e = m.exp();
        let (a_s, b_s) = (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, 1)).into_owned(),
        );
        let xd = |k: i64| -> DVector<f64> {
            DVector::from_iterator(n, cont.eval(k as f64 * dt).unwrap().x.iter().copied())
        };
        let scale = (k0..=k1)
            .step_by(n)
            .map(|k| xd(k).amax())
            .fold(0.0, f64::max);
        let mut x = xd(k0);
        let (mut state_err, mut y_err) = (0.0f64, 0.0f64);
        for (i, u) in r.u.iter().enumerate() {
            let k = k0 + i as i64;
            if i % n == 0 {
                state_err = state_err.max((&x - xd(k)).amax());
            }
            let y = ss.c().dot(&x) + ss.d() * u;
            y_err = y_err.max((y - septic(k as f64 * dt)).abs());
            x = &a_s * &x + &b_s * *u;
        }
        eprintln!(
            "dt = {dt}: frame state error {:.3e} (relative to {scale:.3}), max |y - y_d| {y_err:.3e} (ptc says {:.3e}), u_max {:.4}",
            state_err / scale,
            r.max_error,
            r.u_max
        );
        assert!(state_err < 1e-9 * scale, "dt = {dt}: {state_err:e}");
        assert!(
            (y_err - r.max_error).abs() < 1e-9 * y_err.max(1e-300),
            "dt = {dt}: {y_err:e} against {:e}",
            r.max_error
        );
        errors.push((dt, y_err));
    }
    // Measured: 1.07e-5, 1.37e-6, 1.71e-7, a factor 1/8 per halving (order T_u^3 for this
    // plant of order 3 and relative degree 2).
    for w in errors.windows(2) {
        let ratio = w[1].1 / w[0].1;
        assert!(
            (0.1..0.16).contains(&ratio),
            "halving T_u scales the intersample error by {ratio} (order T_u^3: 1/8)"
        );
    }
    for (dt, err) in errors {
        assert!(err > 0.0 && err < 2.0 * dt.powi(3), "dt = {dt}: {err:e}");
    }
}

/// Refusals name what is wrong: a plant given in discrete time has no continuous model; an
/// uncontrollable pair has a singular `B_bar` (its condition number named).
#[test]
fn ptc_refuses_discrete_only_and_uncontrollable_plants() {
    let d = DiscretePlant::from_tf(&[1.0, -0.5], &[1.0, -1.2, 0.35], 0.01).unwrap();
    let inv = d.invert(&reference(), &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let err = inv.ptc(k0, k1, &InversionOptions::default()).unwrap_err();
    assert!(
        matches!(err, LinearError::NotSampled { dt } if dt == 0.01),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains("discrete only") && text.contains("discretize = 0.01"),
        "{text}"
    );

    // x1' = -x1 + u, x2' = -2 x2 (no input): y = x1 + x2 is 1/(s + 1), the pair uncontrollable.
    let ss = StateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[1.0, 0.0],
        &[1.0, 1.0],
        0.0,
    )
    .unwrap();
    match LinearPlant::new(ss) {
        Ok(plant) => {
            let err = plant.ptc(0.01).unwrap_err();
            let LinearError::Uncontrollable { condition, n, .. } = &err else {
                panic!("{err}");
            };
            assert_eq!(*n, 2);
            assert!(*condition > 1e12, "{condition:e}");
            let text = err.to_string();
            assert!(
                text.contains("condition number") && text.contains("not controllable"),
                "{text}"
            );
        }
        Err(e) => eprintln!("the uncontrollable pair is refused before ptc: {e}"),
    }
    // A tiny input gain is only a scaling of the state (the rows equilibrated): served.
    let ss = StateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[1.0, 1e-14],
        &[1.0, 1.0],
        0.0,
    )
    .unwrap();
    let cond = LinearPlant::new(ss).unwrap().ptc(0.01).unwrap().condition();
    assert!(cond < 1e3, "{cond:e}");
    // Two modes 1e-13 apart, both driven alike: nearly uncontrollable, refused.
    let ss = StateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -1.0 - 1e-13]],
        &[1.0, 1.0],
        &[1.0, 2.0],
        0.0,
    )
    .unwrap();
    if let Ok(plant) = LinearPlant::new(ss) {
        let err = plant.ptc(0.01).unwrap_err();
        assert!(matches!(err, LinearError::Uncontrollable { .. }), "{err}");
    }
    // A hold period that is no period.
    let g = LinearPlant::from_tf(&[1.0], &[1.0, 1.0]).unwrap();
    for t_u in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            g.ptc(t_u).unwrap_err(),
            LinearError::InvalidDt { .. }
        ));
    }
}

/// The configuration of a sampled continuous plant shows the ptc row; a discrete-only one
/// names why it is not there.
#[test]
fn the_discrete_scenario_carries_ptc_or_says_why_not() {
    let base = "[trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n";
    let sampled = format!(
        "[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\ndiscretize = 0.01\n{base}"
    );
    let cfg = stinv::config::Config::from_toml_str(&sampled).unwrap();
    let sc = stinv::scenario::DiscreteScenario::from_config(&cfg)
        .unwrap()
        .unwrap();
    let report = sc.invert().unwrap();
    let last = report.results.last().unwrap();
    assert_eq!(last.name, "ptc");
    assert!(report.unavailable.is_empty());
    assert!(
        last.max_error.is_finite() && last.max_error < 0.05,
        "{:e}",
        last.max_error
    );
    let plain = format!(
        "[system]\nkind = \"linear\"\nnum = [1.0, -0.5]\nden = [1.0, -1.2, 0.35]\ndt = 0.01\n{base}"
    );
    let cfg = stinv::config::Config::from_toml_str(&plain).unwrap();
    let sc = stinv::scenario::DiscreteScenario::from_config(&cfg)
        .unwrap()
        .unwrap();
    let report = sc.invert().unwrap();
    assert!(report.results.iter().all(|r| r.name != "ptc"));
    assert_eq!(report.unavailable.len(), 1);
    assert_eq!(report.unavailable[0].name, "ptc");
    assert!(report.unavailable[0].reason.contains("discrete only"));
}
