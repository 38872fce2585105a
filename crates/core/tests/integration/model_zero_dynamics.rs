//! Zero dynamics and Table 2, checked against independent truths.

use nalgebra::U8;
use stinv::linalg::split::{Split, DEFAULT_HYPERBOLICITY_TOL};
use stinv::plants::robot::{Parameters, Robot, RobotPlant, Variant};
use stinv::system::{internal_jacobian, Jet, NormalForm};
use stinv::zero_dynamics::ZeroDynamics;

/// Table 2 of the paper, `(re, |im|)`.
const TABLE2: [(f64, f64); 4] = [
    (-1.40, 22.76),
    (-1.41, 22.82),
    (6.12, 29.84),
    (-9.91, 27.47),
];

fn robot(variant: Variant) -> RobotPlant {
    Robot::new(Parameters::default(), variant)
        .expect("Table 1 is valid")
        .plant()
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn assert_table2(split: &Split<U8>) {
    let mut pairs: Vec<(f64, f64)> = split
        .eigenvalues
        .iter()
        .filter(|e| e.im > 0.0)
        .map(|e| (round2(e.re), round2(e.im)))
        .collect();
    assert_eq!(
        pairs.len(),
        4,
        "four complex pairs: {:?}",
        split.eigenvalues
    );
    pairs.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut expected = TABLE2.to_vec();
    expected.sort_by(|a, b| a.1.total_cmp(&b.1));
    for (got, want) in pairs.iter().zip(expected.iter()) {
        assert!(
            (got.0 - want.0).abs() < 1e-9 && (got.1 - want.1).abs() < 1e-9,
            "eigenvalue {got:?} != Table 2 {want:?}"
        );
    }
    assert_eq!(split.n_stable, 6);
    assert_eq!(split.n_unstable(), 2);
}

#[test]
fn table2_for_both_variants_and_at_the_final_output() {
    for variant in [Variant::Printed, Variant::Lagrangian] {
        for at in [0.0, 2.0, -1.0] {
            let a = robot(variant).linearisation(at).unwrap();
            let split = Split::new(&a, DEFAULT_HYPERBOLICITY_TOL).unwrap();
            assert_table2(&split);
            // The report says the same, with the relative degree and 1/I_p.
            let zd = ZeroDynamics::new(&robot(variant), at, DEFAULT_HYPERBOLICITY_TOL).unwrap();
            assert_table2(&zd.split);
            assert_eq!(zd.relative_degree, 2);
            assert!((zd.decoupling - 0.2).abs() < 1e-15);
            // The plant's own poles: a rigid-body mode at 0 (the link angle at zero input).
            assert!(
                zd.poles
                    .iter()
                    .any(|p| p.re.abs() < 1e-9 && p.im.abs() < 1e-9),
                "{:?}",
                zd.poles
            );
        }
    }
}

#[test]
fn linearisation_at_another_output_is_rotated_not_equal() {
    let r = robot(Variant::Printed);
    let a0 = r.linearisation(0.0).unwrap();
    let a2 = r.linearisation(2.0).unwrap();
    assert!((a0 - a2).amax() > 1e-3, "the eigenvectors must differ");
    // Rotating (x_p, y_p) and (x_p', y_p') by c conjugates the linearisation at 0 into the one at c.
    let c = 2.0f64;
    let mut q = nalgebra::SMatrix::<f64, 8, 8>::identity();
    for off in [0, 4] {
        q[(off, off)] = c.cos();
        q[(off, off + 1)] = -c.sin();
        q[(off + 1, off)] = c.sin();
        q[(off + 1, off + 1)] = c.cos();
    }
    let rotated = q * a0 * q.transpose();
    assert!((rotated - a2).amax() < 1e-9 * a0.amax());
}

#[test]
fn x_p_pair_is_the_platform_oscillator() {
    // At the origin the x_p equation decouples: M s^2 + b1 s + k1 = 0.
    let p = Parameters::default();
    let disc = p.b1 * p.b1 - 4.0 * p.mass_total * p.k1;
    let re = -p.b1 / (2.0 * p.mass_total);
    let im = (-disc).sqrt() / (2.0 * p.mass_total);
    let a = robot(Variant::Printed).linearisation(0.0).unwrap();
    let split = Split::new(&a, DEFAULT_HYPERBOLICITY_TOL).unwrap();
    let found = split
        .eigenvalues
        .iter()
        .any(|e| (e.re - re).abs() < 1e-10 && (e.im - im).abs() < 1e-10);
    assert!(found, "({re}, {im}) not in {:?}", split.eigenvalues);
    assert!((re + 1.4).abs() < 1e-12);
}

#[test]
fn split_block_diagonalises() {
    for at in [0.0, 2.0] {
        let a = robot(Variant::Printed).linearisation(at).unwrap();
        let split = Split::new(&a, DEFAULT_HYPERBOLICITY_TOL).unwrap();
        assert!(split.off_diagonal_residual(&a) < 1e-12);
        let b = split.transformed(&a);
        // The stable block is Hurwitz, the unstable one anti-Hurwitz: trace signs.
        let tr_s: f64 = (0..6).map(|i| b[(i, i)]).sum();
        let tr_u: f64 = (6..8).map(|i| b[(i, i)]).sum();
        assert!(tr_s < 0.0 && tr_u > 0.0);
        assert!(split.condition > 1.0 && split.condition < 1e6);
    }
}

#[test]
fn ad_jacobian_matches_central_differences() {
    let r = robot(Variant::Printed);
    for k in 0..5 {
        let s = k as f64;
        let w = nalgebra::SVector::<f64, 8>::from_fn(|i, _| 0.05 * (s + 1.7 * i as f64).sin());
        let yd = Jet::new(&[0.4 * s, 1.0 - 0.3 * s, 2.0 * (s - 2.0)], 2);
        let jac = internal_jacobian(&r, &w, &yd).unwrap();
        let h = 1e-6;
        for j in 0..8 {
            let mut wp = w;
            let mut wm = w;
            wp[j] += h;
            wm[j] -= h;
            let fp = r.internal(&wp, &yd).unwrap().0;
            let fm = r.internal(&wm, &yd).unwrap().0;
            let fd = (fp - fm) / (2.0 * h);
            for i in 0..8 {
                let scale = 1.0 + jac[(i, j)].abs();
                assert!(
                    (fd[i] - jac[(i, j)]).abs() < 1e-6 * scale,
                    "J[{i},{j}]: AD {} vs FD {}",
                    jac[(i, j)],
                    fd[i]
                );
            }
        }
    }
}
