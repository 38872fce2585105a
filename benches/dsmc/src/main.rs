//! The accuracy of stinv and dsmc against the closed-form truth, and a quick timing (the median
//! of 51 runs of each, `std::time::Instant`; the criterion bench is `cargo bench`):
//! `cargo run --release`.

use std::hint::black_box;
use std::time::Instant;

use stinv_dsmc_bench::{
    dsmc_samples, dsmc_setup, relative_error, stinv_samples, stinv_setup, times, BenchError,
};

/// The median time of `runs` calls of `f`, in microseconds.
fn median_us(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[runs / 2]
}

fn main() -> Result<(), BenchError> {
    let ts = times();
    let s = stinv_samples(&ts)?;
    let d = dsmc_samples(&ts)?;
    println!("max |u - u_truth| / max |u_truth| over 13,001 samples on [-5, 8] s:");
    println!("  stinv {:.2e}", relative_error(&s));
    println!("  dsmc  {:.2e}", relative_error(&d));
    let runs = 51;
    let a = median_us(runs, || {
        black_box(stinv_setup().is_ok());
    });
    let b = median_us(runs, || {
        black_box(dsmc_setup().is_ok());
    });
    let c = median_us(runs, || {
        black_box(stinv_samples(&ts).map(|u| u.len()).unwrap_or(0));
    });
    let e = median_us(runs, || {
        black_box(dsmc_samples(&ts).map(|u| u.len()).unwrap_or(0));
    });
    println!("median of {runs} runs (us): set-up, set-up + 13,001 samples");
    println!("  stinv {a:.1} {c:.1}");
    println!("  dsmc  {b:.1} {e:.1}");
    Ok(())
}
