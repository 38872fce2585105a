//! Criterion benches of the streaming preview inverse: the cost of one `push` (one sample) for
//! a 20-state plant with a preview of 200 samples (target: at most 1 us) and a 4-state plant
//! with 20 samples (target: at most 100 ns), and the construction of each.
//!
//! `cargo bench -p stinv --bench preview`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use stinv::plants::linear::{DiscretePlant, StateSpace};
use stinv::preview::PreviewInverse;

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
    targets = benches
}
criterion_main!(group);
