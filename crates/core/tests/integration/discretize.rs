//! `LinearPlant::discretize` (zero-order hold) against hand-derived transfer functions, the
//! sampling zeros of Astrom, Hagander and Sternby, and the stable inverse of a sampled plant
//! with a sampling zero outside the unit circle.

use nalgebra::{DMatrix, DVector};
use stinv::plants::linear::{
    poly, DiscreteOptions, DiscretePlant, Hold, LinearError, LinearPlant, StateSpace,
};
use stinv::reference::RestToRest;

/// `G(z) = C (z I - A)^{-1} B + D` at a real `z` away from the poles.
fn tf_at(p: &DiscretePlant, z: f64) -> f64 {
    let ss = p.state_space();
    let n = ss.n();
    let m = DMatrix::identity(n, n) * z - ss.a();
    let x: DVector<f64> = m.lu().solve(ss.b()).unwrap();
    ss.c().dot(&x) + ss.d()
}

/// Points where the transfer functions below are compared: inside, outside and on the
/// negative axis, none at a pole.
const POINTS: [f64; 5] = [-3.0, -0.5, 0.3, 2.0, 5.0];

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs().max(1e-300)
}

#[test]
fn first_order_lag_by_hand() {
    // a / (s + a) held and sampled: (1 - e^{-a dt}) / (z - e^{-a dt}).
    for (a, dt) in [(2.0, 0.1), (0.5, 1.0), (30.0, 0.01)] {
        let p = LinearPlant::from_tf(&[a], &[1.0, a])
            .unwrap()
            .discretize(dt, Hold::Zoh)
            .unwrap();
        assert_eq!(p.dt(), dt);
        let e = f64::exp(-a * dt);
        for z in POINTS {
            let want = (1.0 - e) / (z - e);
            assert!(close(tf_at(&p, z), want, 1e-12), "a {a} dt {dt} z {z}");
        }
        let pole = p.poles().unwrap()[0];
        assert!((pole.re - e).abs() < 1e-14 && pole.im == 0.0);
    }
}

#[test]
fn double_integrator_by_hand() {
    // 1/s^2: dt^2/2 (z + 1)/(z - 1)^2; its sampling zero is -1 exactly (on the circle).
    for dt in [0.01, 0.2, 3.0] {
        let p = LinearPlant::from_tf(&[1.0], &[1.0, 0.0, 0.0])
            .unwrap()
            .discretize(dt, Hold::Zoh)
            .unwrap();
        for z in POINTS {
            let want = dt * dt / 2.0 * (z + 1.0) / ((z - 1.0) * (z - 1.0));
            assert!(close(tf_at(&p, z), want, 1e-11), "dt {dt} z {z}");
        }
        assert_eq!(p.delay(), 1);
    }
}

#[test]
fn triple_integrator_has_the_sampling_zeros_of_astrom_hagander_sternby() {
    // 1/s^3: dt^3/6 (z^2 + 4 z + 1)/(z - 1)^3 for every dt, zeros -2 -+ sqrt 3.
    let r3 = 3f64.sqrt();
    for dt in [0.01, 0.5] {
        let p = LinearPlant::from_tf(&[1.0], &[1.0, 0.0, 0.0, 0.0])
            .unwrap()
            .discretize(dt, Hold::Zoh)
            .unwrap();
        for z in POINTS {
            let want = dt.powi(3) / 6.0 * (z * z + 4.0 * z + 1.0) / (z - 1.0).powi(3);
            assert!(close(tf_at(&p, z), want, 1e-9), "dt {dt} z {z}");
        }
        let zeros = p.zeros().unwrap();
        assert_eq!(zeros.len(), 2);
        assert!((zeros[0].re + 2.0 + r3).abs() < 1e-7, "{zeros:?}");
        assert!((zeros[1].re + 2.0 - r3).abs() < 1e-7, "{zeros:?}");
    }
}

#[test]
fn a_minimum_phase_plant_of_relative_degree_three_sampled_fast_has_a_zero_outside_the_circle() {
    // 6/((s+1)(s+2)(s+3)) has no finite zero; sampled, it gets two, which tend to the roots of
    // the Euler-Frobenius polynomial z^2 + 4 z + 1 as dt -> 0. The deviation is O(dt) (the
    // leading correction of the sampling zeros is proportional to dt times the pole sum,
    // here 6 dt): with dt = 1e-3 scipy's cont2discrete gives -3.7264 and -0.2675, within
    // 6e-3 of the limits; the bound 0.05 fails at once if the
    // zeros were those of another relative degree (-1 for r = 2) or of no hold at all.
    let g = LinearPlant::from_tf(&[6.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
    let p = g.discretize(1e-3, Hold::Zoh).unwrap();
    let zeros = p.zeros().unwrap();
    assert_eq!(zeros.len(), 2, "{zeros:?}");
    assert!((zeros[0].re + 3.732).abs() < 0.05, "{zeros:?}");
    assert!((zeros[1].re + 0.268).abs() < 0.05, "{zeros:?}");
    assert!(zeros[0].re.abs() > 1.0 && zeros[1].re.abs() < 1.0);
    // The static gain is kept by the hold: G(1) = G(0) = 1.
    assert!((p.dc_gain().unwrap() - 1.0).abs() < 1e-10);
}

#[test]
fn the_stable_inverse_handles_the_sampling_zero_outside_the_circle() {
    // 6/((s+1)(s+2)(s+3)) sampled at 50 ms: one zero near -3.46 (scipy: -3.4636; |z| > 1, a
    // causal inverse grows like 3.46^k). The stable inverse is bounded, pre-actuates (the anti-causal part of
    // that zero), and reproduces y_d at every sample on the discrete plant.
    let dt = 0.05;
    let p = LinearPlant::from_tf(&[6.0], &[1.0, 6.0, 11.0, 6.0])
        .unwrap()
        .discretize(dt, Hold::Zoh)
        .unwrap();
    assert!(p.zeros().unwrap()[0].re < -1.0);
    let yd = RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = p.invert(&yd, &DiscreteOptions::default()).unwrap();
    let [first, last] = inv.range();
    let first = first.min(0);
    let last = last.max(60);
    let u = inv.inputs(first, last).unwrap();
    let peak = u.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(peak.is_finite() && peak < 1e3, "peak {peak}");
    // Pre-actuation: the input moves before the output does (k dt < 1 s).
    let k_move = (1.0 / dt) as i64;
    let before = (first..k_move)
        .map(|k| u[(k - first) as usize].abs())
        .fold(0.0, f64::max);
    assert!(before > 1e-3 * peak, "no pre-actuation: {before:e}");
    // Fed through the plant from rest at y = 0, the output is y_d at every sample.
    let r = p.response(&DVector::zeros(3), &u);
    for (i, y) in r.y.iter().enumerate() {
        let k = first + i as i64;
        assert!((y - inv.y(k)).abs() < 1e-8, "k {k}: {y} vs {}", inv.y(k));
    }
    assert!((inv.y(last) - 1.0).abs() < 1e-12);
}

#[test]
fn bad_sample_times_are_errors_naming_dt() {
    let g = LinearPlant::from_tf(&[1.0], &[1.0, 1.0]).unwrap();
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        match g.discretize(dt, Hold::Zoh) {
            Err(LinearError::InvalidDt { value }) => {
                assert!(value.to_bits() == dt.to_bits());
            }
            other => panic!("dt {dt}: {other:?}"),
        }
    }
    let e = g.discretize(-0.1, Hold::Zoh).unwrap_err().to_string();
    assert!(e.contains("dt = -0.1"), "{e}");
    // An unstable pole s = 1 held for 1e4 s: e^{1e4} overflows.
    let unstable = LinearPlant::from_tf(&[1.0], &[1.0, -1.0]).unwrap();
    let e = unstable.discretize(1e4, Hold::Zoh).unwrap_err();
    assert_eq!(e, LinearError::DiscretizationOverflow { dt: 1e4 });
    assert!(e.to_string().contains("dt = 10000"), "{e}");
}

/// Issue 22's plants sampled fast from their raw SI coefficients: the 27 kg / 700 Hz double
/// mass with a first-order Pade delay of 0.2 ms, and the 20 kg rigid body with its
/// non-collocated 700 Hz mode, each through `discretize` at 5 and 10 kHz (a sampled relative
/// degree 4 or 2: `g = C B` about `1e-12`, zeros down to `-5.65` and up to `+2.7`). The truth is
/// the definition of the inverse: its inputs fed through the same sampled model from rest give
/// `y_d` at every sample, here out to 0.2 s (twice the move's span after it: an integrating
/// plant turns a rest-input offset into a drift), and the rest input is that of a double
/// integrator, 0. Before the internal coordinates were balanced and anchored at rest, the
/// double mass at 10 kHz missed `y_d` by 6.8e-8 of a 1 mm move at its end and drifted (a rest
/// input of 2.98e-8 N at 5 kHz).
#[test]
fn sampled_stages_track_their_own_model_and_rest_at_zero() {
    let stage = |m1: f64, m2: f64, delay: Option<f64>| {
        let k = (2.0 * std::f64::consts::PI * 700.0).powi(2) * m1 * m2 / (m1 + m2);
        let c = 2.0 * 0.01 * (k * m1 * m2 / (m1 + m2)).sqrt();
        let (mut num, mut den) = (
            vec![c, k],
            vec![m1 * m2, (m1 + m2) * c, (m1 + m2) * k, 0.0, 0.0],
        );
        if let Some(t) = delay {
            num = poly::mul(&num, &[-t / 2.0, 1.0]);
            den = poly::mul(&den, &[t / 2.0, 1.0]);
        }
        LinearPlant::from_tf(&num, &den).unwrap()
    };
    let height = 1e-3;
    let yd = RestToRest::septic(0.01, 0.06, 0.0, height).unwrap();
    for (name, plant) in [
        ("double mass with delay", stage(13.5, 13.5, Some(2e-4))),
        ("rigid body", stage(10.0, 10.0, None)),
    ] {
        for dt in [2e-4, 1e-4] {
            let p = plant.discretize(dt, Hold::Zoh).unwrap();
            let inv = p.invert(&yd, &DiscreteOptions::default()).unwrap();
            let first = (-0.01 / dt).round() as i64;
            let last = (0.2 / dt).round() as i64;
            let u = inv.inputs(first, last).unwrap();
            let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let r = p.response(&DVector::zeros(p.state_space().n()), &u);
            let worst =
                r.y.iter()
                    .enumerate()
                    .map(|(i, y)| (y - inv.y(first + i as i64)).abs())
                    .fold(0.0f64, f64::max);
            assert!(
                worst <= 1e-9 * height,
                "{name} at {dt} s: y misses y_d by {worst:e}"
            );
            // Long after the move: the rest input of a double integrator.
            let late = inv.inputs(1_000_000, 1_000_000).unwrap()[0];
            assert!(
                late.abs() <= 1e-12 * peak,
                "{name} at {dt} s: rest input {late:e} (peak {peak:e})"
            );
        }
    }
}

/// Issue 22's scaling invariance in discrete time: the sampled double mass (10 kHz, through
/// `discretize`) with its input's and output's units scaled by `1e+-6` (each alone, together
/// and against each other: `B` times the input's unit, `C` and `y_d` times the output's) gives
/// the same `u_d` over the input's unit: exactly for powers of two, to 2e-11 .. 6e-11 of the
/// peak for the input's unit and 1.0e-9 .. 1.6e-9 for the output's (measured). That is the
/// conditioning of this model's inverse, not of the scaling: its `u_d` is determined by the
/// stored matrices to about 2e-9 of the peak (against their 40-digit partial fractions), while
/// its output, fed through them, is `y_d` to 1e-14.
#[test]
fn a_sampled_stage_in_other_units_gives_the_same_inverse() {
    let k = (2.0 * std::f64::consts::PI * 700.0).powi(2) * 13.5 * 13.5 / 27.0;
    let c = 2.0 * 0.01 * (k * 13.5 * 13.5 / 27.0).sqrt();
    let num = poly::mul(&[c, k], &[-1e-4, 1.0]);
    let den = poly::mul(&[13.5 * 13.5, 27.0 * c, 27.0 * k, 0.0, 0.0], &[1e-4, 1.0]);
    let p = LinearPlant::from_tf(&num, &den)
        .unwrap()
        .discretize(1e-4, Hold::Zoh)
        .unwrap();
    let ss = p.state_space();
    let inputs_of = |input: f64, output: f64| {
        let scaled = StateSpace::new(
            ss.a().clone(),
            ss.b() * input,
            ss.c() * output,
            ss.d() * input * output,
        )
        .unwrap();
        let plant = DiscretePlant::new(scaled, 1e-4).unwrap();
        let yd = RestToRest::septic(0.01, 0.06, 0.0, 1e-3 * output).unwrap();
        let inv = plant.invert(&yd, &DiscreteOptions::default()).unwrap();
        inv.inputs(-100, 1200)
            .unwrap()
            .into_iter()
            .map(|u| u * input)
            .collect::<Vec<f64>>()
    };
    let base = inputs_of(1.0, 1.0);
    let peak = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1.0, "peak {peak}");
    for (input, output) in [
        (1e6, 1.0),
        (1e-6, 1.0),
        (1048576.0, 1.0 / 1048576.0),
        (1.0, 1e6),
        (1.0, 1e-6),
        (1e6, 1e6),
        (1e-6, 1e6),
    ] {
        let worst = inputs_of(input, output)
            .iter()
            .zip(&base)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst <= 2e-9 * peak,
            "input {input}, output {output}: {:e} of the peak",
            worst / peak
        );
    }
}
