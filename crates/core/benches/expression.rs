//! Criterion benches of plants given as text against the built-in models they describe: the
//! paper's robot (exact inverse, automatic window) and the cart-pole (septic move), and the
//! compilation of the robot's expressions.
//!
//! `cargo bench -p stinv --bench expression`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{U2, U5};
use stinv::config::Config;
use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::plants::expression::{ExpressionPlant, MechanicalSpec};
use stinv::plants::robot::RobotPlant;
use stinv::plants::CartPole;
use stinv::reference::{PaperTrajectory, RestToRest};

fn spec(name: &str) -> MechanicalSpec {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Config::from_file(&path)
        .and_then(|c| c.mechanical_spec(stinv::config::Role::Model))
        .expect("example configuration")
}

fn benches(c: &mut Criterion) {
    let opts = InversionOptions {
        replay: false,
        ..InversionOptions::default()
    };
    let robot_spec = spec("robot_text.toml");
    let mut group = c.benchmark_group("robot_exact");
    group.sample_size(20);
    let built_in = RobotPlant::default();
    let traj = PaperTrajectory::default();
    group.bench_function("built-in", |b| {
        b.iter(|| invert(&built_in, &traj, black_box(&opts), &mut NoObserver))
    });
    let text: ExpressionPlant<U5> = robot_spec.plant_sized().expect("robot text");
    group.bench_function("text", |b| {
        b.iter(|| invert(&text, &traj, black_box(&opts), &mut NoObserver))
    });
    let dynamic = robot_spec.plant().expect("robot text");
    group.bench_function("text-dyn", |b| {
        b.iter(|| invert(&dynamic, &traj, black_box(&opts), &mut NoObserver))
    });
    group.finish();

    let mut group = c.benchmark_group("cart_pole");
    let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5).expect("septic");
    let cart = CartPole {
        b_c: 0.1,
        b_p: 0.002,
        ..CartPole::default()
    }
    .plant()
    .expect("cart-pole");
    group.bench_function("built-in", |b| {
        b.iter(|| invert(&cart, &septic, black_box(&opts), &mut NoObserver))
    });
    let text: ExpressionPlant<U2> = spec("cartpole_text.toml")
        .plant_sized()
        .expect("cart-pole text");
    group.bench_function("text", |b| {
        b.iter(|| invert(&text, &septic, black_box(&opts), &mut NoObserver))
    });
    // The same inverse by the spectral method (Chebyshev collocation).
    let spectral = InversionOptions {
        method: Method::Spectral,
        ..opts
    };
    group.bench_function("built-in-spectral", |b| {
        b.iter(|| invert(&cart, &septic, black_box(&spectral), &mut NoObserver))
    });
    group.bench_function("text-spectral", |b| {
        b.iter(|| invert(&text, &septic, black_box(&spectral), &mut NoObserver))
    });
    group.finish();

    // Parsing, folding and checking the robot's 37 entries (once per plant).
    c.bench_function("compile_robot_text", |b| {
        b.iter(|| black_box(&robot_spec).plant_sized::<U5>())
    });
}

criterion_group!(expression, benches);
criterion_main!(expression);
