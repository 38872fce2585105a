//! The cart-pole, end to end: move the cart by 0.5 m over `[1, 2.5]` s with the pendulum held
//! upright, by stable inversion.
//!
//! ```text
//! cargo run --release -p stinv --example cartpole [-- out.csv]
//! ```
//!
//! Prints the zero dynamics (a saddle at `+-sqrt(g/l)`), the window the inversion chose and the
//! size of its tails there, the feedforward's peak force and how early it starts (the
//! non-causal pre-action), and a closed loop with LQR feedback on a plant whose pole is 10 %
//! heavier than the model's. With a file name, writes `t, y_d, x, theta, dx, dtheta, u_d` on a
//! 10 ms grid.

use std::io::Write;

use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::CartPole;
use stinv::reference::RestToRest;
use stinv::simulate::{lqr_at_rest, simulate, SimOptions, Tracking};
use stinv::zero_dynamics::ZeroDynamics;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = CartPole::default();
    let plant = model.plant()?;

    let zd = ZeroDynamics::new(&plant, 0.0, 1e-9)?.summary("cart-pole", None, vec![]);
    let zeros: Vec<String> = zd
        .eigenvalues
        .iter()
        .map(|e| format!("{:+.4}", e.re))
        .collect();
    println!(
        "zero dynamics: {} (sqrt(g/l) = {:.4})",
        zeros.join(", "),
        (model.g / model.l).sqrt()
    );

    let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5)?;
    let inv = invert(
        &plant,
        &septic,
        &InversionOptions::default(),
        &mut NoObserver,
    )?;
    let [w0, w1] = inv.window();
    println!(
        "window [{w0:.3}, {w1:.3}] s, {} iterations, replay error {:.1e}",
        inv.iterations,
        inv.replay_max_error.unwrap_or(f64::NAN)
    );
    let points = inv.points(1e-3)?;
    let peak = points.iter().fold(0.0f64, |m, p| m.max(p.u.abs()));
    let lean = points.iter().fold(0.0f64, |m, p| m.max(p.x[1].abs()));
    let first = points
        .iter()
        .find(|p| p.u.abs() > 1e-3 * peak)
        .map_or(f64::NAN, |p| p.t);
    println!(
        "u_d peak {peak:.4} N, rod lean up to {:.2} deg, |u_d| > 1e-3 of the peak from t = {first:.3} s \
         (the move starts at 1 s)",
        lean.to_degrees()
    );

    // Closed loop: the model's inverse as feedforward, LQR at rest as feedback, on a plant whose
    // pole is 10 % heavier.
    let feedback = lqr_at_rest(&plant, 0.0, &[100.0, 10.0, 1.0, 1.0], 0.1)?;
    let heavier = CartPole {
        m_p: 1.1 * model.m_p,
        ..model
    }
    .plant()?;
    let mut controller = Tracking::new(inv.clone(), feedback);
    let opts = SimOptions {
        t_start: w0,
        t_end: w1,
        ..SimOptions::default()
    };
    let run = simulate(&heavier, &mut controller, &opts)?;
    println!(
        "closed loop on a 10 % heavier pole: max |y - y_d| = {:.2e} m, rms {:.2e} m, max |u| = {:.3} N",
        run.metrics.max_abs_error, run.metrics.rms_error, run.metrics.u_max
    );

    if let Some(path) = std::env::args().nth(1) {
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(out, "t,y_d,x,theta,dx,dtheta,u_d")?;
        for p in inv.points(1e-2)? {
            let x = &p.x;
            writeln!(
                out,
                "{},{},{},{},{},{},{}",
                p.t,
                p.jet.y(),
                x[0],
                x[1],
                x[2],
                x[3],
                p.u
            )?;
        }
        out.flush()?;
        println!("wrote {path}");
    }
    Ok(())
}
