//! Quick timing of the inversion (development aid): `cargo run --release -p stinv --example
//! time_invert -- [exact|paper] [rk45|dop853|auto] [repeats] [anderson]`.
use std::time::Instant;

use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::model::{NW, NX};
use stinv::{Robot, Trajectory};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).map_or("exact", String::as_str).parse()?;
    let integrator = args.get(2).map_or("auto", String::as_str).parse()?;
    let repeats: usize = args.get(3).map_or(Ok(50), |s| s.parse())?.max(1);
    let anderson: usize = args.get(4).map_or(Ok(2), |s| s.parse())?;
    let opts = InversionOptions {
        anderson,
        method,
        integrator,
        replay: false,
        ..InversionOptions::default()
    };
    let (robot, traj) = (Robot::default(), Trajectory::default());
    let mut times = Vec::with_capacity(repeats);
    let mut evals = 0;
    for _ in 0..repeats {
        let start = Instant::now();
        let inv = invert::<_, NW, NX>(&robot, &traj, &opts, &mut NoObserver)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        evals = inv.rhs_evals;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{method} {integrator}: median {:.3} ms, min {:.3} ms, {evals} rhs evaluations, {:.0} ns each",
        times[repeats / 2],
        times[0],
        times[0] * 1e6 / evals as f64
    );
    Ok(())
}
