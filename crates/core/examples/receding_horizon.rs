//! The receding-horizon preview inverse of the nonlinear plants: how `u_T` degrades with the
//! preview `T` (`max |u_T - u_d| / max |u_d|`) and what a block costs (wall time per exact
//! inversion, on this machine; a measurement, asserted nowhere), with the stable part carried
//! from block to block (the default) and recomputed from the past, for the cart-pole (a septic
//! move of 0.5 m over [1, 2] s) and the paper's robot (its trajectory of 2 over [1, 2] s).
//!
//! `cargo run --release -p stinv --example receding_horizon`

use std::time::Instant;

use stinv::inversion::InversionOptions;
use stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use stinv::plants::robot::Robot;
use stinv::plants::CartPole;
use stinv::preview::{receding_horizon_with, Past};
use stinv::reference::{RestToRest, Trajectory};
use stinv::zero_dynamics::ZeroDynamics;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let opts = InversionOptions::default();
    let cart = CartPole::default().plant()?;
    let robot = Robot::default().plant();
    let cart_ref = Trajectory::Polynomial(RestToRest::septic(1.0, 2.0, 0.0, 0.5)?);
    let robot_ref = Trajectory::paper(1.0, 2.0, 2.0)?;
    let block = 0.05f64;
    println!("| plant | sigma (1/s) | T (s) | stable part | max abs(u_T - u_d) / max abs(u_d) | e^(-sigma T) | inversions | ms per block |");
    println!("|---|---|---|---|---|---|---|---|");
    // sigma: the smallest real part of the unstable zeros, at the start's rest.
    let sigma = |z: Vec<f64>| {
        z.into_iter()
            .filter(|r| *r > 0.0)
            .fold(f64::INFINITY, f64::min)
    };
    let tol = DEFAULT_HYPERBOLICITY_TOL;
    let s_cart = sigma(
        ZeroDynamics::new(&cart, 0.0, tol)?
            .split
            .eigenvalues
            .iter()
            .map(|e| e.re)
            .collect(),
    );
    let s_robot = sigma(
        ZeroDynamics::new(&robot, 0.0, tol)?
            .split
            .eigenvalues
            .iter()
            .map(|e| e.re)
            .collect(),
    );
    let pasts = [(Past::Carried, "carried"), (Past::Recomputed, "recomputed")];
    for t in [0.1, 0.25, 0.5, 1.0, 1.5] {
        for (past, label) in pasts {
            let start = Instant::now();
            let r = receding_horizon_with(&cart, &cart_ref, t, block.min(t), 5, &opts, past)?;
            let ms = start.elapsed().as_secs_f64() * 1e3 / r.inversions.max(1) as f64;
            println!(
                "| cart-pole | {s_cart:.3} | {t} | {label} | {:.3e} | {:.3e} | {} | {ms:.2} |",
                r.relative_error(),
                (-s_cart * t).exp(),
                r.inversions
            );
        }
    }
    for t in [0.1, 0.25, 0.5, 1.0] {
        for (past, label) in pasts {
            let start = Instant::now();
            let r = receding_horizon_with(&robot, &robot_ref, t, block.min(t), 5, &opts, past)?;
            let ms = start.elapsed().as_secs_f64() * 1e3 / r.inversions.max(1) as f64;
            println!(
                "| robot | {s_robot:.3} | {t} | {label} | {:.3e} | {:.3e} | {} | {ms:.2} |",
                r.relative_error(),
                (-s_robot * t).exp(),
                r.inversions
            );
        }
    }
    Ok(())
}
