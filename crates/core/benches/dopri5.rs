//! Benchmarks of the Dormand-Prince 5(4) integrator (`stinv::integrate`).
//!
//! Every system is benchmarked the same way by [`bench_system`]: one raw
//! [`dopri5_step`], and a whole adaptive integration with and without dense output.
//! To add a system (e.g. the robot's 10-state plant), write its right-hand side and
//! call `bench_system` for it in [`benches`].
//!
//! Run: `cargo bench -p stinv --bench dopri5`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stinv::integrate::{dopri5, dopri5_step, keep_going, Options, SVector};

/// Number of masses of the chain (state = positions then velocities).
const MASSES: usize = 5;
/// State dimension of the chain.
const NX: usize = 2 * MASSES;

/// Linear damped oscillator chain: unit masses, springs `K` and dampers `C` between
/// neighbours and from the first mass to the wall.
#[inline(always)]
fn chain(_t: f64, y: &SVector<f64, NX>) -> SVector<f64, NX> {
    const K: f64 = 40.0;
    const C: f64 = 0.4;
    let mut d = SVector::<f64, NX>::zeros();
    for i in 0..MASSES {
        let (q, v) = (y[i], y[MASSES + i]);
        let (ql, vl) = if i == 0 {
            (0.0, 0.0)
        } else {
            (y[i - 1], y[MASSES + i - 1])
        };
        let mut a = -K * (q - ql) - C * (v - vl);
        if i + 1 < MASSES {
            a -= K * (q - y[i + 1]) + C * (v - y[MASSES + i + 1]);
        }
        d[i] = v;
        d[MASSES + i] = a;
    }
    d
}

fn chain_y0() -> SVector<f64, NX> {
    let mut y0 = SVector::<f64, NX>::zeros();
    y0[0] = 1.0;
    y0[MASSES + MASSES - 1] = -0.5;
    y0
}

/// Register the standard benchmarks for one system `y' = f(t, y)`, `y(0) = y0`:
/// `{name}/step` (one raw step of size `h_step`), `{name}/integrate_dense` and
/// `{name}/integrate_no_dense` (adaptive over `[0, t1]` at `rtol`, `atol = 1e-3 rtol`),
/// and `{name}/integrate_fixed_no_dense` (fixed steps, as many as the adaptive run
/// attempted), `{name}/dense_eval_hint_1000` and `{name}/dense_eval_search_1000`
/// (1000 dense-output lookups sweeping the span backward, with the cursor and with the
/// binary search).
fn bench_system<const N: usize, F>(
    c: &mut Criterion,
    name: &str,
    f: F,
    y0: SVector<f64, N>,
    t1: f64,
    rtol: f64,
    h_step: f64,
) where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N> + Copy,
{
    let opts = Options::with_tolerances(rtol, 1e-3 * rtol);
    // Print the work once so that per-step costs can be derived from the timings.
    let steps = match dopri5(f, 0.0, y0, t1, &[], &opts, keep_going) {
        Ok(sol) => {
            println!(
                "{name}: t1 = {t1}, rtol = {rtol:e}: {} accepted, {} rejected, {} rhs evals",
                sol.stats.accepted, sol.stats.rejected, sol.stats.rhs_evals
            );
            sol.stats.accepted + sol.stats.rejected
        }
        Err(e) => panic!("{name}: integration failed: {e}"),
    };

    let mut g = c.benchmark_group(name);
    let mut fm = f;
    let k1 = f(0.0, &y0);
    g.bench_function("step", |b| {
        b.iter(|| {
            dopri5_step(
                &mut fm,
                black_box(0.0),
                black_box(&y0),
                black_box(&k1),
                black_box(h_step),
            )
        })
    });
    g.bench_function("integrate_dense", |b| {
        b.iter(|| dopri5(f, 0.0, black_box(y0), black_box(t1), &[], &opts, keep_going))
    });
    let no_dense = Options {
        dense: false,
        ..opts
    };
    g.bench_function("integrate_no_dense", |b| {
        b.iter(|| {
            dopri5(
                f,
                0.0,
                black_box(y0),
                black_box(t1),
                &[],
                &no_dense,
                keep_going,
            )
        })
    });
    // Same number of steps without error control: the difference to
    // `integrate_no_dense` is the cost of the error norm and the step-size controller.
    let fixed = Options {
        fixed_step: Some(t1 / steps.max(1) as f64),
        dense: false,
        ..opts
    };
    g.bench_function("integrate_fixed_no_dense", |b| {
        b.iter(|| {
            dopri5(
                f,
                0.0,
                black_box(y0),
                black_box(t1),
                &[],
                &fixed,
                keep_going,
            )
        })
    });
    // Dense-output lookups: 1000 times sweeping the span backward (as a backward sweep
    // reading a forward solution), with the cursor and with the binary search.
    if let Ok(Some(dense)) = dopri5(f, 0.0, y0, t1, &[], &opts, keep_going).map(|s| s.dense) {
        let ts: Vec<f64> = (0..1000).map(|j| t1 * (1.0 - j as f64 / 999.0)).collect();
        g.bench_function("dense_eval_hint_1000", |b| {
            b.iter(|| {
                let mut hint = 0;
                let mut acc = SVector::<f64, N>::zeros();
                for &t in &ts {
                    acc += dense.eval_hint(black_box(t), &mut hint);
                }
                acc
            })
        });
        g.bench_function("dense_eval_search_1000", |b| {
            b.iter(|| {
                let mut acc = SVector::<f64, N>::zeros();
                for &t in &ts {
                    if let Ok(y) = dense.eval(black_box(t)) {
                        acc += y;
                    }
                }
                acc
            })
        });
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_system(c, "dopri5_chain10", chain, chain_y0(), 2.5, 1e-9, 1e-3);
    // The lead adds the robot plant here, e.g.
    // bench_system(c, "dopri5_plant10", plant_rhs, plant_y0, 2.5, 1e-9, 1e-3);
}

criterion_group!(dopri5_benches, benches);
criterion_main!(dopri5_benches);
