//! Criterion bench of the receding-horizon preview inverse (issue 24): the cart-pole (the cart
//! moved by 0.5 m over [1, 2] s), blocks of 0.05 s with 5 samples each, previews of 0.5 and
//! 1 s. `exact_inverse` is the exact stable inverse alone, which `receding_horizon` computes
//! first; each `preview_*` group's throughput is its number of block inversions, so the cost
//! per block is `(preview_T - exact_inverse) / inversions` (docs/benchmarks.md).
//!
//! `cargo bench -p stinv --bench receding`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::CartPole;
use stinv::preview::receding_horizon;
use stinv::reference::RestToRest;

fn benches(c: &mut Criterion) {
    let plant = CartPole::default().plant().expect("the default cart-pole");
    let y = RestToRest::septic(1.0, 2.0, 0.0, 0.5).expect("a valid move");
    let opts = InversionOptions::default();
    let mut group = c.benchmark_group("receding_cartpole");
    group.sample_size(10);
    group.bench_function("exact_inverse", |b| {
        b.iter(|| black_box(invert(&plant, &y, &opts, &mut NoObserver).expect("inverts")))
    });
    for preview in [0.5, 1.0] {
        let blocks = receding_horizon(&plant, &y, preview, 0.05, 5, &opts)
            .expect("runs")
            .inversions;
        eprintln!("preview {preview} s: {blocks} block inversions");
        group.throughput(Throughput::Elements(blocks as u64));
        group.bench_function(format!("preview_{preview}s_block_0.05s"), |b| {
            b.iter(|| {
                black_box(receding_horizon(&plant, &y, preview, 0.05, 5, &opts).expect("runs"))
            })
        });
    }
    group.finish();
}

criterion_group!(receding_benches, benches);
criterion_main!(receding_benches);
