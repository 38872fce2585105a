//! Quick timing of the robot's inversion (development aid): `cargo run --release -p stinv
//! --example time_invert -- [exact|paper] [rk45|dop853|auto] [repeats] [anderson] [csv]`.
//! With a fifth argument, also writes `t, u_d` on a 1 ms grid to that file.
use std::io::Write;
use std::time::Instant;

use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::robot::Robot;
use stinv::reference::PaperTrajectory;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).map_or("exact", String::as_str).parse()?;
    let integrator = args.get(2).map_or("auto", String::as_str).parse()?;
    let repeats: usize = args.get(3).map_or(Ok(50), |s| s.parse())?.max(1);
    let anderson: usize = args.get(4).map_or(Ok(2), |s| s.parse())?;
    let opts = InversionOptions {
        anderson,
        integrator,
        replay: false,
        ..InversionOptions::paper_window(method)
    };
    let (plant, traj) = (Robot::default().plant(), PaperTrajectory::default());
    let mut times = Vec::with_capacity(repeats);
    let mut evals = 0;
    let mut last = None;
    for _ in 0..repeats {
        let start = Instant::now();
        let inv = invert(&plant, &traj, &opts, &mut NoObserver)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        evals = inv.rhs_evals;
        last = Some(inv);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{method} {integrator}: median {:.3} ms, min {:.3} ms, {evals} rhs evaluations, {:.0} ns each",
        times[repeats / 2],
        times[0],
        times[0] * 1e6 / evals as f64
    );
    if let (Some(path), Some(inv)) = (args.get(5), last) {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        for p in inv.points(1e-3)? {
            write!(f, "{},{:.17e}", p.t, p.jet.y())?;
            for v in p.x.iter() {
                write!(f, ",{v:.17e}")?;
            }
            writeln!(f, ",{:.17e}", p.u)?;
        }
    }
    Ok(())
}
