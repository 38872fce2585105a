//! The accuracy of stinv and dsmc against the closed-form truth: `cargo run --release`.

use stinv_dsmc_bench::{dsmc_samples, relative_error, stinv_samples, times, BenchError};

fn main() -> Result<(), BenchError> {
    let ts = times();
    let s = stinv_samples(&ts)?;
    let d = dsmc_samples(&ts)?;
    println!("max |u - u_truth| / max |u_truth| over 13,001 samples on [-5, 8] s:");
    println!("  stinv {:.2e}", relative_error(&s));
    println!("  dsmc  {:.2e}", relative_error(&d));
    Ok(())
}
