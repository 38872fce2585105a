//! Criterion benches of the inversion loop and its parts, on the paper's case.
//!
//! `cargo bench -p stinv --bench inversion`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use stinv::integrate::{dopri5_step, Options};
use stinv::inversion::{
    invert, Half, Integrator, InversionOptions, Method, NoObserver, Part, PicardProblem,
};
use stinv::linalg::split::{Split, DEFAULT_HYPERBOLICITY_TOL};
use stinv::model::{OutputDerivatives, NW, NX};
use stinv::simulate::{simulate, PdGains, SimIntegrator, SimOptions, StableInversionControl};
use stinv::{Robot, Trajectory};

fn benches(c: &mut Criterion) {
    let robot = Robot::default();
    let traj = Trajectory::default();

    // One evaluation of the reference dynamics (16): the inner linear solve.
    let w = SVector::<f64, NW>::from_fn(|i, _| 0.05 * (i as f64 + 1.0).sin());
    let yd = OutputDerivatives {
        y: 1.0,
        dy: 2.0,
        ddy: 5.0,
    };
    c.bench_function("reference_rhs", |b| {
        b.iter(|| robot.reference_rhs(black_box(&w), black_box(&yd)))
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
    let opts = InversionOptions::default();
    let problem = PicardProblem::new::<NX>(&robot, &traj, &opts).expect("paper case");
    let sweep_opts: Options = problem.options_at(opts.rtol);
    let zero = Half::<NW>::zero();
    let (unstable, _) = problem
        .sweep::<NX>(Part::Unstable, &zero, &sweep_opts)
        .expect("sweep");
    c.bench_function("sweep_backward_exact", |b| {
        b.iter(|| problem.sweep::<NX>(Part::Unstable, black_box(&zero), &sweep_opts))
    });
    c.bench_function("sweep_forward_exact", |b| {
        b.iter(|| problem.sweep::<NX>(Part::Stable, black_box(&unstable), &sweep_opts))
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
                method,
                replay,
                integrator,
                ..InversionOptions::default()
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
                b.iter(|| invert::<_, NW, NX>(&robot, &traj, black_box(&o), &mut NoObserver))
            });
        }
    }
    group.finish();

    // A closed-loop simulation over [0.5, 3] s with law (25) (inverse computed once, outside):
    // DOPRI5 at the default tolerances, and RODAS4 at the tolerances that reproduce its output
    // to ~6e-8 rad (rtol 1e-5) and ~8e-9 rad (rtol 1e-6).
    let inv = invert::<_, NW, NX>(&robot, &traj, &InversionOptions::default(), &mut NoObserver)
        .expect("paper case");
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    group.bench_function("stable_inversion_0.5_to_3", |b| {
        b.iter(|| {
            let mut ctrl = StableInversionControl::new(inv.clone(), PdGains::default());
            simulate(
                &robot,
                &mut ctrl,
                &traj.breakpoints(),
                &SimOptions::default(),
            )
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
                    let mut ctrl = StableInversionControl::new(inv.clone(), PdGains::default());
                    simulate(&robot, &mut ctrl, &traj.breakpoints(), black_box(&o))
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
