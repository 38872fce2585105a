//! The streaming preview inverse of square MIMO discrete plants against independent truths: the
//! exact offline discrete inverse (`MimoInverse`, backward recursions over the whole
//! reference), a transmission zero derived by hand, the plant's own difference equation
//! written here, and the SISO streaming inverse.

use nalgebra::{DMatrix, DVector};
use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::linear::DiscretePlant;
use stinv::preview::{
    mimo_preview_for_tolerance, MimoPreviewInverse, PreviewError, PreviewInverse,
};
use stinv::reference::{Reference, RestToRest};
use stinv::InversionOptions;

const DT: f64 = 0.01;

/// `e^(-lambda dt)` and the ZOH gain `(1 - e^(-lambda dt)) / lambda` of `1 / (s + lambda)`.
fn zoh(lambda: f64) -> (f64, f64) {
    let p = (-lambda * DT).exp();
    (p, (1.0 - p) / lambda)
}

/// The zero-order hold of the issue-23 plant `A = diag(-1, -3, -1)`, `B = [[1, 0], [0, 2],
/// [0, 1]]`, `C = [[1, 1, 0], [1, 0, 1]]`: `A` diagonal, so each state samples on its own
/// (`e^(a dt)`, `(1 - e^(a dt)) / -a` times `B`'s row).
fn zoh_plant() -> MimoPlant {
    let (p1, b1) = zoh(1.0);
    let (p3, b3) = zoh(3.0);
    let ss = MimoStateSpace::from_rows(
        &[vec![p1, 0.0, 0.0], vec![0.0, p3, 0.0], vec![0.0, 0.0, p1]],
        &[vec![b1, 0.0], vec![0.0, 2.0 * b3], vec![0.0, b1]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .unwrap();
    MimoPlant::discrete(ss, DT).unwrap()
}

/// By hand: `G = [[g1, 2 g3], [g1, g1]]` with `g_l = beta_l / (z - p_l)`, so
/// `det G = g1 (g1 - 2 g3)` vanishes where `beta1 (z - p3) = 2 beta3 (z - p1)`.
fn zoh_zero() -> f64 {
    let (p1, b1) = zoh(1.0);
    let (p3, b3) = zoh(3.0);
    (b1 * p3 - 2.0 * b3 * p1) / (b1 - 2.0 * b3)
}

fn delay_matrices() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_row_slice(
        5,
        5,
        &[
            0.5, 0.1, 0.0, 0.0, 0.2, //
            0.0, 0.3, 1.0, 0.0, 0.0, //
            0.0, 0.0, 0.6, 0.2, 0.0, //
            0.1, 0.0, 0.0, 0.7, 0.0, //
            0.0, 0.0, 0.3, 0.0, -0.4,
        ],
    );
    let b = DMatrix::from_row_slice(5, 2, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, 0.3]);
    let c = DMatrix::from_row_slice(2, 5, &[1.0, 0.0, 0.0, -1.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    (a, b, c)
}

/// A hand-made discrete plant with delays `(1, 2)` (`c_2 B = 0`, `c_2 A B = (0, 1)`) and the
/// transmission zeros `1.91038787` and `-0.41038787` (the finite generalised eigenvalues of
/// its Rosenbrock pencil, by scipy).
fn delay_plant() -> MimoPlant {
    let (a, b, c) = delay_matrices();
    MimoPlant::discrete(
        MimoStateSpace::new(a, b, c, DMatrix::zeros(0, 0)).unwrap(),
        DT,
    )
    .unwrap()
}
const DELAY_ZERO: f64 = 1.910_387_87;

/// `y_1` moves by 1 over `[1, 2]` s, `y_2` by -0.5 over `[1.5, 3]` s.
fn references() -> Vec<RestToRest> {
    vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.5, 3.0, 0.0, -0.5).unwrap(),
    ]
}

/// The samples `k0..=k1` of the references, row-major `K x 2`.
fn samples(k0: i64, k1: i64) -> Vec<f64> {
    let refs = references();
    (k0..=k1)
        .flat_map(|k| {
            refs.iter()
                .map(move |r| r.y(k as f64 * DT))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The exact stable inverse at the samples `k0..=k1`, row-major `K x 2`.
fn exact(plant: &MimoPlant, k0: i64, k1: i64) -> Vec<f64> {
    let inv = plant
        .invert(references(), &InversionOptions::default())
        .unwrap();
    let t: Vec<f64> = (k0..=k1).map(|k| k as f64 * DT).collect();
    let s = inv.sample_at(&t).unwrap();
    (0..s.u.nrows())
        .flat_map(|i| (0..s.u.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| s.u[(i, j)])
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn peak(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// Both inputs move (not just one).
fn both_move(u: &[f64]) {
    for j in 0..2 {
        let p = u
            .iter()
            .skip(j)
            .step_by(2)
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(p > 0.1, "input {j} peak {p}");
    }
}

#[test]
fn the_zoh_plant_has_the_hand_derived_zero() {
    let plant = zoh_plant();
    assert_eq!(plant.relative_degrees(), &[1, 1]);
    let z = plant.zeros().unwrap();
    assert_eq!(z.len(), 1);
    assert!(
        (z[0].re - zoh_zero()).abs() < 1e-9 && z[0].im == 0.0,
        "{z:?}"
    );
    // About e^dt: the sampled zero of s = +1.
    assert!((zoh_zero() - DT.exp()).abs() < 1e-4);
}

#[test]
fn a_long_preview_equals_the_exact_inverse_of_the_zoh_plant() {
    let plant = zoh_plant();
    let (k0, k1) = (-300, 600);
    let y = samples(k0, k1);
    let u = exact(&plant, k0, k1);
    // |z_u|^-2600 = e^-26.
    let mut inv = MimoPreviewInverse::new(&plant, 2600).unwrap();
    assert_eq!(inv.delays(), &[1, 1]);
    let got = inv.run(&y).unwrap();
    let err = max_diff(&got, &u);
    assert!(err <= 1e-9 * peak(&u), "error {err:e} of peak {}", peak(&u));
    both_move(&u);
    // The final input is G(1)^-1 (1, -0.5): checked on the plant's static gain.
    let g = plant.dc_gain().unwrap();
    let end = DVector::from_row_slice(&got[got.len() - 2..]);
    let y_end = &g * end;
    assert!((y_end[0] - 1.0).abs() < 1e-9 && (y_end[1] + 0.5).abs() < 1e-9);
}

/// The error is `|z_u|^-N G(k + N)` for a real unstable zero (`G` independent of `N`), so the
/// ratio of the largest errors of two previews is `|z_u|^-(N2 - N1)` to round-off.
fn check_ratio(plant: &MimoPlant, zero: f64, n1: usize, n2: usize) {
    let (k0, k1) = (-500, 600);
    let y = samples(k0, k1);
    let u = exact(plant, k0, k1);
    let err = |n| {
        max_diff(
            &MimoPreviewInverse::new(plant, n).unwrap().run(&y).unwrap(),
            &u,
        )
    };
    let (e1, e2) = (err(n1), err(n2));
    let expected = zero.powi(-((n2 - n1) as i32));
    assert!(e1 > 1e-6 * peak(&u), "{e1:e}");
    assert!(
        (e2 / e1 / expected - 1.0).abs() < 1e-6,
        "ratio {} expected {expected}",
        e2 / e1
    );
}

#[test]
fn the_error_falls_like_the_zero_modulus_to_the_minus_preview() {
    check_ratio(&zoh_plant(), zoh_zero(), 100, 300);
    check_ratio(&delay_plant(), DELAY_ZERO, 4, 9);
}

#[test]
fn different_delays_per_output() {
    let plant = delay_plant();
    assert_eq!(plant.relative_degrees(), &[1, 2]);
    let z = plant.zeros().unwrap();
    assert_eq!(z.len(), 2);
    assert!((z[1].re - DELAY_ZERO).abs() < 1e-7 && (z[0].re + 0.410_387_87).abs() < 1e-7);
    let err = MimoPreviewInverse::new(&plant, 1).unwrap_err();
    assert_eq!(
        err,
        PreviewError::TooShort {
            preview: 1,
            delay: 2
        }
    );
    let mut inv = MimoPreviewInverse::new(&plant, 2).unwrap();
    assert_eq!(inv.delays(), &[1, 2]);
    let (k0, k1) = (-100, 500);
    let y = samples(k0, k1);
    let u = exact(&plant, k0, k1);
    both_move(&u);
    // 1.91^-60 = 1.5e-17.
    let got = MimoPreviewInverse::new(&plant, 60)
        .unwrap()
        .run(&y)
        .unwrap();
    assert!(
        max_diff(&got, &u) <= 1e-9 * peak(&u),
        "{:e}",
        max_diff(&got, &u)
    );
    // The shortest preview runs, and is visibly truncated.
    let short = inv.run(&y).unwrap();
    assert!(max_diff(&short, &u) > 1e-3 * peak(&u));
}

#[test]
fn push_gives_the_inputs_of_run_preview_samples_later() {
    let plant = delay_plant();
    let y = samples(-50, 400);
    let n = 20;
    let mut inv = MimoPreviewInverse::new(&plant, n).unwrap();
    assert_eq!((inv.latency(), inv.preview(), inv.m()), (n, n, 2));
    let by_run = inv.run(&y).unwrap();
    assert_eq!(by_run.len(), y.len());
    let last = &y[y.len() - 2..];
    let held = (0..n).map(|_| last);
    let mut by_push = Vec::new();
    for (i, s) in y.chunks_exact(2).chain(held).enumerate() {
        match inv.push(s).unwrap() {
            None => assert!(i < n, "no input at sample {i}"),
            Some(u) => {
                assert!(i >= n, "an input at sample {i}");
                by_push.extend_from_slice(u);
            }
        }
    }
    assert_eq!(by_push, by_run);
    // reset starts a new stream: the same inputs again.
    inv.reset();
    assert_eq!(inv.pushed(), 0);
    let mut again = Vec::new();
    for s in y.chunks_exact(2) {
        if let Some(u) = inv.push(s).unwrap() {
            again.extend_from_slice(u);
        }
    }
    assert_eq!(again[..], by_run[..y.len() - 2 * n]);
}

#[test]
fn the_plant_driven_by_the_stream_tracks_the_reference() {
    // x[k+1] = A x[k] + B u[k], y[k] = C x[k] (D = 0), from rest at k0 (the references rest
    // at 0 long before they move, the pre-actuation is 1.91^-200 there).
    let (a, b, c) = delay_matrices();
    let plant = delay_plant();
    let (k0, k1) = (-100, 500);
    let y = samples(k0, k1);
    let u = MimoPreviewInverse::new(&plant, 80)
        .unwrap()
        .run(&y)
        .unwrap();
    let mut x = DVector::<f64>::zeros(5);
    let mut worst: f64 = 0.0;
    for (yk, uk) in y.chunks_exact(2).zip(u.chunks_exact(2)) {
        let uk = DVector::from_row_slice(uk);
        let out = &c * &x;
        worst = worst
            .max((out[0] - yk[0]).abs())
            .max((out[1] - yk[1]).abs());
        x = &a * &x + &b * uk;
    }
    assert!(worst < 1e-12, "tracking error {worst:e}");
    both_move(&u);
}

#[test]
fn the_zoh_plant_driven_by_the_stream_tracks_the_reference() {
    // Started at the exact inverse's own state x_d[k0] (the zero at 1.01 pre-actuates for
    // seconds); x from the exact inverse, the inputs from the stream.
    let plant = zoh_plant();
    let (k0, k1) = (-300, 600);
    let y = samples(k0, k1);
    let inv = plant
        .invert(references(), &InversionOptions::default())
        .unwrap();
    let first = inv.sample_at(&[k0 as f64 * DT]).unwrap();
    let mut x = first.x.row(0).transpose();
    let ss = plant.state_space();
    let u = MimoPreviewInverse::new(&plant, 2600)
        .unwrap()
        .run(&y)
        .unwrap();
    let mut worst: f64 = 0.0;
    for (yk, uk) in y.chunks_exact(2).zip(u.chunks_exact(2)) {
        let uk = DVector::from_row_slice(uk);
        let out = ss.c() * &x;
        worst = worst
            .max((out[0] - yk[0]).abs())
            .max((out[1] - yk[1]).abs());
        x = ss.a() * &x + ss.b() * uk;
    }
    assert!(worst < 1e-9, "tracking error {worst:e}");
}

#[test]
fn one_output_through_the_mimo_struct_equals_the_siso_struct() {
    // (z - 2)/(z^2 - 1.3 z + 0.4) and a plant with stable and complex unstable zeros, delay 2.
    let plants = [
        DiscretePlant::from_tf(&[1.0, -2.0], &[1.0, -1.3, 0.4], DT).unwrap(),
        DiscretePlant::from_tf(
            &[1.0, -3.3, 3.4, -0.75],
            &[1.0, -1.9, 1.48, -0.47, -0.02, 0.03],
            DT,
        )
        .unwrap(),
    ];
    let y: Vec<f64> = (0..=300)
        .map(|k| {
            RestToRest::septic(1.0, 2.0, 0.0, 1.0)
                .unwrap()
                .y(k as f64 * DT)
        })
        .collect();
    for siso in plants {
        let ss = siso.state_space();
        let mimo = MimoPlant::discrete(
            MimoStateSpace::new(
                ss.a().clone(),
                DMatrix::from_column_slice(ss.b().len(), 1, ss.b().as_slice()),
                DMatrix::from_row_slice(1, ss.c().len(), ss.c().as_slice()),
                DMatrix::from_element(1, 1, ss.d()),
            )
            .unwrap(),
            DT,
        )
        .unwrap();
        for n in [siso.delay(), 5, 40] {
            let a = PreviewInverse::new(&siso, n).unwrap().run(&y).unwrap();
            let b = MimoPreviewInverse::new(&mimo, n).unwrap().run(&y).unwrap();
            assert!(
                max_diff(&a, &b) < 1e-10 * peak(&a),
                "preview {n}: {:e}",
                max_diff(&a, &b)
            );
        }
    }
}

#[test]
fn bad_plants_and_samples_are_errors_naming_the_value() {
    let plant = delay_plant();
    let continuous = MimoPlant::continuous(plant.state_space().clone()).unwrap();
    let err = MimoPreviewInverse::new(&continuous, 10).unwrap_err();
    assert_eq!(
        err,
        PreviewError::ContinuousPlant {
            states: 5,
            outputs: 2
        }
    );
    assert!(err.to_string().contains("continuous"), "{err}");
    assert!(matches!(
        mimo_preview_for_tolerance(&continuous, 1e-6),
        Err(PreviewError::ContinuousPlant { .. })
    ));
    let mut inv = MimoPreviewInverse::new(&plant, 3).unwrap();
    inv.push(&[0.0, 0.0]).unwrap();
    let err = inv.push(&[0.0, 1.0, 2.0]).unwrap_err();
    assert_eq!(
        err,
        PreviewError::SampleLength {
            index: 1,
            len: 3,
            expected: 2
        }
    );
    let err = inv.push(&[0.0, f64::INFINITY]).unwrap_err();
    assert_eq!(
        err,
        PreviewError::NonFiniteOutput {
            index: 1,
            output: 1,
            value: f64::INFINITY
        }
    );
    assert!(err.to_string().contains("output 1 = inf"), "{err}");
    // The state is unchanged: the stream goes on.
    assert_eq!(inv.pushed(), 1);
    assert!(matches!(
        inv.run(&[0.0, 1.0, 2.0]),
        Err(PreviewError::RunLength { len: 3, outputs: 2 })
    ));
    assert!(matches!(
        inv.run(&[0.0, 1.0, f64::NAN, 2.0]),
        Err(PreviewError::NonFiniteOutput {
            index: 1,
            output: 0,
            ..
        })
    ));
    assert_eq!(inv.run(&[]).unwrap(), Vec::<f64>::new());
    assert!(matches!(
        MimoPreviewInverse::new(&plant, 600_000),
        Err(PreviewError::TooLong { .. })
    ));
}

#[test]
fn the_preview_for_a_tolerance_from_the_unstable_zero() {
    // Hand: r_max + ceil(ln(1 / tol) / ln |z_u|).
    for (plant, zero, rmax) in [
        (delay_plant(), DELAY_ZERO, 2.0),
        (zoh_plant(), zoh_zero(), 1.0),
    ] {
        for tol in [1e-3f64, 1e-9] {
            let want = rmax + ((1.0 / tol).ln() / f64::ln(zero)).ceil();
            assert_eq!(
                mimo_preview_for_tolerance(&plant, tol).unwrap(),
                want as usize
            );
        }
    }
    assert!(matches!(
        mimo_preview_for_tolerance(&delay_plant(), 1.5),
        Err(PreviewError::InvalidTolerance { .. })
    ));
    // No unstable zero: the delay suffices, and the stream is then exact.
    let (a, b, _) = delay_matrices();
    let c = DMatrix::from_row_slice(2, 5, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let plant = MimoPlant::discrete(
        MimoStateSpace::new(a, b, c, DMatrix::zeros(0, 0)).unwrap(),
        DT,
    )
    .unwrap();
    assert!(plant
        .zeros()
        .unwrap()
        .iter()
        .all(|z| z.re.hypot(z.im) < 1.0));
    assert_eq!(mimo_preview_for_tolerance(&plant, 1e-12).unwrap(), 2);
    let (k0, k1) = (-50, 400);
    let y = samples(k0, k1);
    let u = exact(&plant, k0, k1);
    let got = MimoPreviewInverse::new(&plant, 2).unwrap().run(&y).unwrap();
    assert!(
        max_diff(&got, &u) < 1e-11 * peak(&u),
        "{:e}",
        max_diff(&got, &u)
    );
}
