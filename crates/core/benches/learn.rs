//! Criterion benches of learning on the true plant: the cart-pole with a 20 % heavier pole.
//! `simulate_once` is one closed loop (the nominal inverse computed too), `learn_2_trials` and
//! `learn_4_trials` whole learning runs (the nominal inverse, then 1 and 3 updates, each a
//! spline of the summed error, a linear inversion and a closed loop): a learning trial costs
//! `(learn_4_trials - learn_2_trials) / 2`.
//!
//! `cargo bench -p stinv --bench learn`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stinv::inversion::NoObserver;
use stinv::learn::{LearnOptions, Learning};
use stinv::scenario::Scenario;
use stinv::Config;

const CART_POLE: &str = r#"
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[plant]
parameters = { m_p = 0.12 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
height = 0.5
"#;

fn benches(c: &mut Criterion) {
    let cfg = Config::from_toml_str(CART_POLE).expect("valid configuration");
    let mut group = c.benchmark_group("learn_cartpole");
    group.sample_size(10);
    let scenario = Scenario::from_config(&cfg).expect("valid scenario");
    group.bench_function("simulate_once", |b| {
        b.iter(|| black_box(scenario.run().expect("runs")))
    });
    for trials in [1, 3] {
        let options = LearnOptions {
            trials,
            tol: 0.0,
            feedback: true,
            ..LearnOptions::default()
        };
        let learning = Learning::from_config(&cfg, options).expect("valid learning");
        group.bench_function(format!("learn_{}_trials", trials + 1), |b| {
            b.iter(|| {
                let r = learning.run(&mut NoObserver).expect("learns");
                assert_eq!(r.trials.len(), trials + 1);
                black_box(r)
            })
        });
    }
    group.finish();
}

criterion_group!(learn, benches);
criterion_main!(learn);
