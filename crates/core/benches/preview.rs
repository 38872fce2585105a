//! Criterion benches of the streaming preview inverse: the cost of one `push` (one sample) for
//! a 20-state plant with a preview of 200 samples (target: at most 1 us) and a 4-state plant
//! with 20 samples (target: at most 100 ns), and the construction of each; the same for the
//! MIMO stream ([`MimoPreviewInverse`]): a 3-state 2x2 plant with a preview of 50 and a
//! 6-state 3x3 plant with 200.
//!
//! `cargo bench -p stinv --bench preview`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::linear::{DiscretePlant, StateSpace};
use stinv::preview::{MimoPreviewInverse, PreviewInverse};

/// `n` real stable poles in `(-0.9, 0.9)`, `B = 1`, an output row of mixed signs: delay 1,
/// `n - 1` zeros on both sides of the unit circle.
fn plant(n: usize) -> DiscretePlant {
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            -0.9 + 1.8 * (i as f64 + 0.5) / n as f64
        } else {
            0.0
        }
    });
    let b = DVector::from_element(n, 1.0);
    let c = DVector::from_fn(n, |i, _| {
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        s * (1.0 + 0.1 * i as f64)
    });
    let ss = StateSpace::new(a, b, c, 0.0).expect("valid model");
    DiscretePlant::new(ss, 0.01).expect("valid plant")
}

/// The zero-order hold (`dt = 0.01`) of `A = diag(-1, -3, -1)`, `B = [[1, 0], [0, 2], [0, 1]]`,
/// `C = [[1, 1, 0], [1, 0, 1]]`: delays (1, 1), a transmission zero near `e^dt`.
fn mimo_2x2() -> MimoPlant {
    let dt: f64 = 0.01;
    let (p1, p3) = ((-dt).exp(), (-3.0 * dt).exp());
    let (b1, b3) = (1.0 - p1, (1.0 - p3) / 3.0);
    let ss = MimoStateSpace::from_rows(
        &[vec![p1, 0.0, 0.0], vec![0.0, p3, 0.0], vec![0.0, 0.0, p1]],
        &[vec![b1, 0.0], vec![0.0, 2.0 * b3], vec![0.0, b1]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .expect("valid model");
    MimoPlant::discrete(ss, dt).expect("valid plant")
}

/// Six real stable poles, three inputs and outputs (delays (1, 1, 1)): transmission zeros at
/// about 2.40 and a stable complex pair.
fn mimo_3x3() -> MimoPlant {
    let (n, m) = (6, 3);
    let a = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            -0.9 + 1.8 * (i as f64 + 0.5) / n as f64
        } else {
            0.0
        }
    });
    let b = DMatrix::from_fn(n, m, |i, j| {
        if i % m == j {
            1.0
        } else {
            0.3 * ((i + j) % 2) as f64
        }
    });
    let c = DMatrix::from_fn(m, n, |j, i| {
        (0.7 * (i * (j + 1)) as f64 + 1.9 * j as f64).cos()
    });
    let ss = MimoStateSpace::new(a, b, c, DMatrix::zeros(0, 0)).expect("valid model");
    MimoPlant::discrete(ss, 0.01).expect("valid plant")
}

fn mimo_benches(c: &mut Criterion) {
    for (p, preview) in [(mimo_2x2(), 50), (mimo_3x3(), 200)] {
        let (n, m) = (p.n(), p.m());
        let zeros = p.zeros().expect("zeros");
        let unstable = zeros.iter().filter(|z| z.re.hypot(z.im) > 1.0).count();
        eprintln!(
            "{n} states, {m}x{m}: {unstable} of {} zeros unstable",
            zeros.len()
        );
        let mut inv = MimoPreviewInverse::new(&p, preview).expect("valid preview");
        let mut k = 0u64;
        let mut y = vec![0.0; m];
        c.bench_function(
            &format!("mimo push, {n} states {m}x{m}, preview {preview}"),
            |b| {
                b.iter(|| {
                    k += 1;
                    for (i, v) in y.iter_mut().enumerate() {
                        *v = (((k + i as u64) % 1000) as f64) * 1e-3;
                    }
                    black_box(inv.push(black_box(&y)).expect("finite").map(|u| u[0]))
                })
            },
        );
        c.bench_function(
            &format!("mimo new, {n} states {m}x{m}, preview {preview}"),
            |b| b.iter(|| MimoPreviewInverse::new(black_box(&p), preview).expect("valid preview")),
        );
    }
}

fn benches(c: &mut Criterion) {
    for (n, preview) in [(20, 200), (4, 20)] {
        let p = plant(n);
        let zeros = p.zeros().expect("zeros");
        let unstable = zeros.iter().filter(|z| z.re.hypot(z.im) > 1.0).count();
        eprintln!("{n} states: {unstable} of {} zeros unstable", zeros.len());
        let mut inv = PreviewInverse::new(&p, preview).expect("valid preview");
        let mut k = 0u64;
        c.bench_function(&format!("push, {n} states, preview {preview}"), |b| {
            b.iter(|| {
                k += 1;
                let y = ((k % 1000) as f64) * 1e-3;
                black_box(inv.push(black_box(y)).expect("finite"))
            })
        });
        c.bench_function(&format!("new, {n} states, preview {preview}"), |b| {
            b.iter(|| PreviewInverse::new(black_box(&p), preview).expect("valid preview"))
        });
    }
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(30);
    targets = benches, mimo_benches
}
criterion_main!(group);
