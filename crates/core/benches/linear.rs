//! Criterion benches of the linear plants: a 20-state continuous modal model (relative degree
//! 2, right-half-plane zeros), the issue's `(1 - s)/((s+1)(s+2)(s+3))` and the raw double mass,
//! by the default exponential convolution and (the first two) by the collocation that was the
//! default before it, and a discrete inverse over 1e5 samples.
//!
//! `cargo bench -p stinv --bench linear`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::linear::{DiscreteOptions, DiscretePlant, LinearPlant, StateSpace};
use stinv::reference::Trajectory;

/// Ten lightly damped modes `x'' + 2 z w x' + w^2 x = b u`, output `sum c_i x_i` with mixed
/// signs (a non-collocated sensor): 20 states, relative degree 2, zeros on both sides.
pub fn modal20() -> LinearPlant {
    let n = 20;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    let mut c = DVector::<f64>::zeros(n);
    for i in 0..10 {
        let w = 1.0 + 0.7 * i as f64;
        let z = 0.05;
        a[(2 * i, 2 * i + 1)] = 1.0;
        a[(2 * i + 1, 2 * i)] = -w * w;
        a[(2 * i + 1, 2 * i + 1)] = -2.0 * z * w;
        b[2 * i + 1] = 1.0;
        c[2 * i] = if i % 3 == 1 {
            -0.9
        } else {
            1.0 / (1.0 + i as f64)
        };
    }
    let ss = StateSpace::new(a, b, c, 0.0).expect("valid model");
    LinearPlant::new(ss).expect("valid plant")
}

/// Thirty lightly damped modes `x'' + 2 z w x' + w^2 x = b_i u` of a free-clamped beam
/// (`w_i` growing as `(2 i - 1)^2`, 1 to 84 Hz-like scale), a non-collocated sensor
/// `y = sum c_i x_i` with mixed signs: 60 states, relative degree 2, zeros on both sides.
/// `time` rescales time (1e-3: the model in milliseconds), `io` the input and output
/// (`u -> u / io`, `y -> io y`).
pub fn modal60(time: f64, io: f64) -> LinearPlant {
    let n = 60;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    let mut c = DVector::<f64>::zeros(n);
    for i in 0..30 {
        let k = (2 * i + 1) as f64;
        let w = 0.8 * k * k.sqrt();
        let z = 0.02;
        a[(2 * i, 2 * i + 1)] = time;
        a[(2 * i + 1, 2 * i)] = -w * w * time;
        a[(2 * i + 1, 2 * i + 1)] = -2.0 * z * w * time;
        b[2 * i + 1] = time / io;
        c[2 * i] = io
            * if i % 4 == 1 {
                -0.8
            } else {
                1.0 / (1.0 + i as f64)
            };
    }
    let ss = StateSpace::new(a, b, c, 0.0).expect("valid model");
    LinearPlant::new(ss).expect("valid plant")
}

/// The raw 27 kg / 700 Hz double mass with a 0.2 ms Padé delay of issue 22 (SI
/// coefficients, `crates/core/tests/integration/linear_modal.rs`).
pub fn double_mass() -> LinearPlant {
    LinearPlant::from_tf(
        &[
            -0.05937610115284708,
            -12463.725611112746,
            130574866.22641218,
        ],
        &[
            0.018225,
            183.85315473112686,
            368583.6861225816,
            3525521388.1131287,
            0.0,
            0.0,
        ],
    )
    .expect("valid plant")
}

fn benches(c: &mut Criterion) {
    let plant = modal20();
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).expect("valid");
    // The inverse and its peak input on the 1 ms check grid (what a front end reports); the
    // default method (auto: the exponential convolution for a linear plant) against the
    // collocation that was the default before it.
    let auto = InversionOptions {
        replay: false,
        ..InversionOptions::default()
    };
    let spectral = InversionOptions {
        method: Method::Spectral,
        ..auto
    };
    let g = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).expect("valid");
    for (name, plant) in [("linear20", &plant), ("linear_tf3", &g)] {
        for (method, opts) in [("auto_modal", &auto), ("spectral", &spectral)] {
            c.bench_function(&format!("{name}_{method}"), |bch| {
                bch.iter(|| {
                    let inv =
                        invert(black_box(plant), &traj, opts, &mut NoObserver).expect("inverts");
                    inv.u_max().expect("samples")
                })
            });
        }
    }
    // The 60-state model, unscaled and scaled (time in ms and us, input and output by 1e+-6):
    // the same inverse, the cost should be the same.
    for (name, time, io, t_unit) in [
        ("linear60", 1.0, 1.0, 1.0),
        ("linear60_ms", 1e-3, 1.0, 1e3),
        ("linear60_us", 1e-6, 1.0, 1e6),
        ("linear60_io1e6", 1.0, 1e6, 1.0),
        ("linear60_io1e-6", 1.0, 1e-6, 1.0),
    ] {
        let p = modal60(time, io);
        let tr = Trajectory::septic(t_unit, 2.0 * t_unit, 0.0, io).expect("valid");
        // The check grid in the model's own time unit (1 ms of the unscaled model).
        let opts = InversionOptions {
            check_dt: 1e-3 * t_unit,
            ..auto
        };
        c.bench_function(&format!("{name}_auto_modal"), |bch| {
            bch.iter(|| {
                let inv = invert(black_box(&p), &tr, &opts, &mut NoObserver).expect("inverts");
                inv.u_max().expect("samples")
            })
        });
    }
    // The first inversion of a plant (its zero dynamics split, a 58 x 58 eigendecomposition,
    // included); the variants above reuse the split a plant keeps.
    let tr = Trajectory::septic(1.0, 2.0, 0.0, 1.0).expect("valid");
    c.bench_function("linear60_first_inversion", |bch| {
        bch.iter_batched(
            || modal60(1.0, 1.0),
            |p| {
                let inv = invert(&p, &tr, &auto, &mut NoObserver).expect("inverts");
                inv.u_max().expect("samples")
            },
            criterion::BatchSize::SmallInput,
        )
    });
    let dm = double_mass();
    let move_ = Trajectory::septic(0.0, 0.05, 0.0, 1e-3).expect("valid");
    c.bench_function("double_mass_auto_modal", |bch| {
        bch.iter(|| {
            let inv = invert(black_box(&dm), &move_, &auto, &mut NoObserver).expect("inverts");
            inv.u_max().expect("samples")
        })
    });

    // Discrete: the transition [1, 2] s sampled at dt = 1e-5: 1e5 samples.
    let d =
        DiscretePlant::from_tf(&[1.0, -1.5, 0.44], &[1.0, -1.4, 0.63, -0.09], 1e-5).expect("valid");
    let dopts = DiscreteOptions::default();
    c.bench_function("discrete_1e5_inverse", |bch| {
        bch.iter(|| {
            let inv = d.invert(black_box(&traj), &dopts).expect("inverts");
            black_box(inv.computed_inputs().len());
            inv
        })
    });
}

/// The 2 x 2 plant of issue 23 (`G = [[1/(s+1), 2/(s+3)], [1/(s+1), 1/(s+1)]]`, a
/// transmission zero at +1) and the 20-state modal model as a MIMO plant with `m = 1`: the
/// exact inverse by modal convolution, with its peak inputs on the 1 ms grid over the window
/// (what `stable_inverse` reports).
fn mimo_benches(c: &mut Criterion) {
    let ss = MimoStateSpace::from_rows(
        &[
            vec![-1.0, 0.0, 0.0],
            vec![0.0, -3.0, 0.0],
            vec![0.0, 0.0, -1.0],
        ],
        &[vec![1.0, 0.0], vec![0.0, 2.0], vec![0.0, 1.0]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .expect("valid");
    let plant = MimoPlant::continuous(ss).expect("valid");
    let refs = vec![
        Trajectory::septic(1.0, 2.0, 0.0, 1.0).expect("valid"),
        Trajectory::septic(1.0, 2.0, 0.0, 0.0).expect("valid"),
    ];
    let opts = InversionOptions::default();
    c.bench_function("mimo2x2_modal", |bch| {
        bch.iter(|| {
            let inv = plant
                .invert(black_box(refs.clone()), &opts)
                .expect("inverts");
            inv.u_max().expect("samples")
        })
    });
    let siso = modal20();
    let ss = siso.state_space();
    let n = ss.n();
    let m20 = MimoStateSpace::new(
        ss.a().clone(),
        DMatrix::from_column_slice(n, 1, ss.b().as_slice()),
        DMatrix::from_row_slice(1, n, ss.c().as_slice()),
        DMatrix::zeros(1, 1),
    )
    .expect("valid");
    let m20 = MimoPlant::continuous(m20).expect("valid");
    let one = vec![Trajectory::septic(1.0, 2.0, 0.0, 1.0).expect("valid")];
    c.bench_function("linear20_modal", |bch| {
        bch.iter(|| {
            let inv = m20.invert(black_box(one.clone()), &opts).expect("inverts");
            inv.u_max().expect("samples")
        })
    });
}

criterion_group! {
    name = linear;
    config = Criterion::default().sample_size(20);
    targets = benches, mimo_benches
}
criterion_main!(linear);
