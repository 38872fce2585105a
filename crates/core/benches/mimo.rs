//! Criterion benches of nonlinear plants with several inputs and outputs: the PVTOL aircraft's
//! stable inverse (collocation and Newton on the roll's zero dynamics), alone and with its peak
//! inputs on the 1 ms grid.
//!
//! `cargo bench -p stinv --bench mimo`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stinv::inversion::vector::invert_vector;
use stinv::plants::mimo_mechanical::MimoMechanicalSpec;
use stinv::reference::Trajectory;
use stinv::InversionOptions;

fn benches(c: &mut Criterion) {
    let spec: MimoMechanicalSpec = toml::from_str(
        r#"
        q = ["x", "z", "th"]
        mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        forces = [0, 1, 0]
        input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
        output = ["x", "z"]
        parameters = { eps = 0.1 }
        "#,
    )
    .expect("valid");
    let plant = spec.plant().expect("valid");
    let refs = vec![
        Trajectory::septic(1.0, 3.0, 0.0, 1.0).expect("valid"),
        Trajectory::septic(1.0, 3.0, 0.0, 0.0).expect("valid"),
    ];
    let opts = InversionOptions::default();
    c.bench_function("pvtol_collocation", |b| {
        b.iter(|| invert_vector(&plant, black_box(refs.clone()), &opts).expect("inverts"))
    });
    c.bench_function("pvtol_collocation_u_max", |b| {
        b.iter(|| {
            invert_vector(&plant, black_box(refs.clone()), &opts)
                .expect("inverts")
                .u_max()
                .expect("samples")
        })
    });
}

criterion_group! {
    name = mimo;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(mimo);
