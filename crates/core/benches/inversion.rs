//! Criterion benches of the inversion loop and its parts, on the paper's case.
//!
//! `cargo bench -p stinv --bench inversion`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use stinv::integrate::{dopri5_step, Options};
use stinv::inversion::{
    invert, Integrator, InversionOptions, Method, NoObserver, Part, PicardProblem,
};
use stinv::linalg::split::{Split, DEFAULT_HYPERBOLICITY_TOL};
use stinv::plants::robot::{PdGains, RobotPlant};
use stinv::plants::CartPole;
use stinv::reference::{PaperTrajectory, RestToRest};
use stinv::simulate::{simulate, SimIntegrator, SimOptions, Tracking};
use stinv::system::{Jet, NormalForm, Plant};

const NW: usize = 8;
const NX: usize = 10;

fn benches(c: &mut Criterion) {
    let robot = RobotPlant::default();
    let traj = PaperTrajectory::default();

    // One evaluation of the reference dynamics (16): the inner linear solve.
    let w = SVector::<f64, NW>::from_fn(|i, _| 0.05 * (i as f64 + 1.0).sin());
    let yd = Jet::new(&[1.0, 2.0, 5.0], 2);
    c.bench_function("reference_rhs", |b| {
        b.iter(|| robot.internal(black_box(&w), black_box(&yd)))
    });

    // One DOPRI5 step of the 10-state plant.
    let x = SVector::<f64, NX>::from_fn(|i, _| 0.1 * (i as f64).cos());
    let mut f =
        |_t: f64, x: &SVector<f64, NX>| robot.rhs(x, 1.0).unwrap_or_else(|_| SVector::zeros());
    let k1 = f(0.0, &x);
    c.bench_function("dopri5_step_plant10", |b| {
        b.iter(|| dopri5_step(&mut f, 0.0, black_box(&x), &k1, 1e-3))
    });

    // One backward and one forward sweep of the exact method at its full tolerance.
    let opts = InversionOptions::paper_window(Method::Exact);
    let problem = PicardProblem::new(&robot, &traj, &opts).expect("paper case");
    let sweep_opts: Options = problem.options_at(opts.rtol);
    let zero = problem.zero_half();
    let (unstable, _) = problem
        .sweep(Part::Unstable, &zero, &sweep_opts)
        .expect("sweep");
    c.bench_function("sweep_backward_exact", |b| {
        b.iter(|| problem.sweep(Part::Unstable, black_box(&zero), &sweep_opts))
    });
    c.bench_function("sweep_forward_exact", |b| {
        b.iter(|| problem.sweep(Part::Stable, black_box(&unstable), &sweep_opts))
    });

    // The whole methods, without and with the replay check.
    let mut group = c.benchmark_group("invert");
    group.sample_size(20);
    // Each method with its default integrator (paper: RK45, exact: DOP853), then the other one.
    let cases = [
        (Method::Paper, Integrator::Auto),
        (Method::Exact, Integrator::Auto),
        (Method::Paper, Integrator::Dop853),
        (Method::Exact, Integrator::Rk45),
    ];
    for (method, integrator) in cases {
        for replay in [false, true] {
            if replay && integrator != Integrator::Auto {
                continue;
            }
            let o = InversionOptions {
                replay,
                integrator,
                ..InversionOptions::paper_window(method)
            };
            let name = format!(
                "{}{}{}",
                method.name(),
                match integrator {
                    Integrator::Auto => String::new(),
                    other => format!("-{}", other.name()),
                },
                if replay { "+replay" } else { "" }
            );
            group.bench_function(name, |b| {
                b.iter(|| invert(&robot, &traj, black_box(&o), &mut NoObserver))
            });
        }
    }
    // The robot with the automatic window (tails below 1e-6: [-1.26, 11.9] s).
    group.bench_function("exact-auto-window", |b| {
        let o = InversionOptions {
            replay: false,
            ..InversionOptions::default()
        };
        b.iter(|| invert(&robot, &traj, black_box(&o), &mut NoObserver))
    });
    // The cart-pole: a septic move of 0.5 m over [1, 2.5] s, automatic window.
    let cart = CartPole::default().plant().expect("default cart-pole");
    let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5).expect("septic");
    for replay in [false, true] {
        let o = InversionOptions {
            replay,
            ..InversionOptions::default()
        };
        let name = if replay {
            "cart-pole+replay"
        } else {
            "cart-pole"
        };
        group.bench_function(name, |b| {
            b.iter(|| invert(&cart, &septic, black_box(&o), &mut NoObserver))
        });
    }
    group.finish();

    // A closed-loop simulation over [0.5, 3] s with law (25) (inverse computed once, outside):
    // DOPRI5 at the default tolerances, and RODAS4 at the tolerances that reproduce its output
    // to ~6e-8 rad (rtol 1e-5) and ~8e-9 rad (rtol 1e-6).
    let inv = invert(
        &robot,
        &traj,
        &InversionOptions::paper_window(Method::Exact),
        &mut NoObserver,
    )
    .expect("paper case");
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    group.bench_function("stable_inversion_0.5_to_3", |b| {
        b.iter(|| {
            let mut ctrl = Tracking::new(inv.clone(), PdGains::default());
            simulate(&robot, &mut ctrl, &SimOptions::default())
        })
    });
    for (rtol, atol) in [(1e-5, 1e-7), (1e-6, 1e-8)] {
        let o = SimOptions {
            integrator: SimIntegrator::Rodas4,
            rtol: Some(rtol),
            atol: Some(atol),
            ..SimOptions::default()
        };
        group.bench_function(
            format!("stable_inversion_0.5_to_3_rodas4_rtol{rtol:e}"),
            |b| {
                b.iter(|| {
                    let mut ctrl = Tracking::new(inv.clone(), PdGains::default());
                    simulate(&robot, &mut ctrl, black_box(&o))
                })
            },
        );
    }
    group.finish();

    // `stinv eig`: linearisation by AD plus the eigendecomposition.
    c.bench_function("eig_linearisation_and_split", |b| {
        b.iter(|| {
            let a = robot.linearisation(black_box(0.0)).expect("linearisation");
            Split::new(&a, DEFAULT_HYPERBOLICITY_TOL)
        })
    });
}

criterion_group!(inversion, benches);
criterion_main!(inversion);
