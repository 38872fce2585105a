//! Criterion benches of sweeps: 100 cart-pole Monte Carlo variants (the nominal inverse once,
//! one closed loop per variant) on 1 and on 2 threads (the variants per second are 100 / the
//! time), and the same re-inverted per variant; and 1,000 variants with the nominal inverse
//! on 1 and 2 threads (issue 25 asks at most 2 s on 2 cores).
//!
//! `cargo bench -p stinv --bench sweep`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stinv::sweep::{Distribution, MonteCarlo, NoSweepObserver, Sweep};
use stinv::Config;

const CART_POLE: &str = r#"
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
height = 0.5
"#;

/// `n` Monte Carlo variants of the pole mass and the rod length.
fn draw(n: usize) -> stinv::sweep::VariantSet {
    MonteCarlo::new(
        vec![
            (
                "m_p".into(),
                Distribution::Normal {
                    mean: 0.1,
                    sd: 0.005,
                },
            ),
            ("l".into(), Distribution::Uniform { lo: 0.48, hi: 0.52 }),
        ],
        n,
        1,
    )
    .expect("valid draw")
    .variants()
}

fn benches(c: &mut Criterion) {
    let cfg = Config::from_toml_str(CART_POLE).expect("valid configuration");
    let set = draw(100);
    let mut group = c.benchmark_group("sweep_cartpole_100");
    group.sample_size(10);
    for reinvert in [false, true] {
        let sweep = Sweep::new(cfg.clone(), reinvert).expect("valid sweep");
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            let name = format!(
                "{}_{threads}_threads",
                if reinvert { "reinvert" } else { "nominal" }
            );
            group.bench_function(name, |b| {
                b.iter(|| {
                    pool.install(|| black_box(sweep.run(&set, &NoSweepObserver).expect("runs")))
                })
            });
        }
    }
    group.finish();
    let set = draw(1000);
    let sweep = Sweep::new(cfg, false).expect("valid sweep");
    let mut group = c.benchmark_group("sweep_cartpole_1000");
    group.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        group.bench_function(format!("nominal_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| black_box(sweep.run(&set, &NoSweepObserver).expect("runs"))))
        });
    }
    group.finish();
}

criterion_group!(sweep_benches, benches);
criterion_main!(sweep_benches);
