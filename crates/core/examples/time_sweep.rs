//! Quick timing of a sweep (development aid, for profiling): `cargo run --release -p stinv
//! --example time_sweep -- [variants] [threads] [repeats]`. The cart-pole of the sweep bench
//! (septic 0.5 m over [1, 2.5] s), Monte Carlo variants of `m_p` and `l`, the nominal inverse
//! once; prints the time of each repeat and the sum of the rows' `max_abs_error`.
use std::time::Instant;

use stinv::sweep::{Distribution, MonteCarlo, NoSweepObserver, Sweep};
use stinv::Config;

/// The errors of this example.
type Error = Box<dyn std::error::Error>;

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

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: usize| -> Result<usize, Error> {
        Ok(args
            .get(i)
            .map(|s| s.parse())
            .transpose()?
            .unwrap_or(default))
    };
    let (n, threads, repeats) = (arg(0, 1000)?, arg(1, 1)?, arg(2, 3)?);
    let set = MonteCarlo::new(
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
    )?
    .variants();
    let sweep = Sweep::new(Config::from_toml_str(CART_POLE)?, false)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    for _ in 0..repeats {
        let start = Instant::now();
        let result = pool.install(|| sweep.run(&set, &NoSweepObserver))?;
        let secs = start.elapsed().as_secs_f64();
        let sum: f64 = result.rows.iter().map(|r| r.metrics.max_abs_error).sum();
        println!(
            "{n} variants on {threads} threads: {secs:.3} s (sum of max_abs_error {sum:.15e})"
        );
    }
    Ok(())
}
