//! Accuracy and cost of the closed loop (25) with RODAS4 against DOPRI5 (development aid):
//! `cargo run --release -p stinv --example closed_loop_accuracy`.
use std::time::Instant;

use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::model::{NW, NX};
use stinv::simulate::{simulate, PdGains, SimIntegrator, SimOptions, StableInversionControl};
use stinv::{Robot, Trajectory};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (robot, traj) = (Robot::default(), Trajectory::default());
    let inv = invert::<_, NW, NX>(&robot, &traj, &InversionOptions::default(), &mut NoObserver)?;
    let run = |integrator, rtol: f64, atol: f64| -> Result<_, Box<dyn std::error::Error>> {
        let mut ctrl = StableInversionControl::new(inv.clone(), PdGains::default());
        let opts = SimOptions {
            integrator,
            rtol: Some(rtol),
            atol: Some(atol),
            ..SimOptions::default()
        };
        let start = Instant::now();
        let r = simulate(&robot, &mut ctrl, &traj.breakpoints(), &opts)?;
        Ok((r, start.elapsed().as_secs_f64() * 1e3))
    };
    let (reference, ms) = run(SimIntegrator::Rk45, 1e-8, 1e-10)?;
    println!("rk45 1e-8: {ms:.2} ms, {} steps", reference.stats.accepted);
    for (rtol, atol) in [(1e-4, 1e-6), (1e-5, 1e-7), (1e-6, 1e-8)] {
        let (r, ms) = run(SimIntegrator::Rodas4, rtol, atol)?;
        let dy =
            r.y.iter()
                .zip(&reference.y)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        let (mut du, mut at) = (0.0f64, 0.0);
        for ((a, b), t) in r.u.iter().zip(&reference.u).zip(&r.t) {
            if (a - b).abs() > du {
                (du, at) = ((a - b).abs(), *t);
            }
        }
        println!(
            "rodas4 {rtol:e}: {ms:.2} ms, {} steps, max |dy| {dy:.2e}, max |du| {du:.2e} at t = {at:.3} (u_max {:.1})",
            r.stats.accepted, reference.metrics.u_max
        );
    }
    Ok(())
}
