//! Criterion: stinv and dsmc, set-up alone and set-up + 13,001 samples of `u_d` (`cargo bench`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stinv_dsmc_bench::{dsmc_samples, dsmc_setup, stinv_samples, stinv_setup, times};

fn benches(c: &mut Criterion) {
    let ts = times();
    c.bench_function("stinv_setup", |b| {
        b.iter(|| stinv_setup().map(|inv| black_box(inv.window())).is_ok())
    });
    c.bench_function("dsmc_setup", |b| {
        b.iter(|| dsmc_setup().map(|r| black_box(r.order())).is_ok())
    });
    c.bench_function("stinv_setup_and_13001_samples", |b| {
        b.iter(|| stinv_samples(black_box(&ts)).map(|u| u.len()).unwrap_or(0))
    });
    c.bench_function("dsmc_setup_and_13001_samples", |b| {
        b.iter(|| dsmc_samples(black_box(&ts)).map(|u| u.len()).unwrap_or(0))
    });
}

criterion_group! {
    name = side_by_side;
    config = Criterion::default().sample_size(30);
    targets = benches
}
criterion_main!(side_by_side);
