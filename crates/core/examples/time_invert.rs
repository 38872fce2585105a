//! Quick timing of an inversion (development aid): `cargo run --release -p stinv --example
//! time_invert -- [exact|paper] [rk45|dop853|auto] [repeats] [anderson] [csv|-] [robot|cart-pole]`.
//! The robot inverts the paper's trajectory on the paper's window; the cart-pole a septic move of
//! 0.5 m over [1, 2.5] s on the automatic window. With a fifth argument other than `-`, also
//! writes `t, y_d, x, u_d` on a 1 ms grid to that file.
use std::io::Write;
use std::time::Instant;

use nalgebra::U2;
use stinv::config::Config;
use stinv::inversion::{invert, InversionOptions, NoObserver, StableInverse};
use stinv::plants::expression::ExpressionPlant;
use stinv::plants::robot::Robot;
use stinv::plants::CartPole;
use stinv::reference::{PaperTrajectory, Reference, RestToRest};
use stinv::system::NormalForm;

/// The errors of this example.
type Error = Box<dyn std::error::Error>;

fn time<S, R>(
    system: &S,
    reference: &R,
    opts: &InversionOptions,
    repeats: usize,
) -> Result<(Vec<f64>, StableInverse<S, R>), Error>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<S::State>
        + nalgebra::allocator::Allocator<S::State, S::State>
        + nalgebra::allocator::Allocator<S::Internal>
        + nalgebra::allocator::Allocator<S::Internal, S::Internal>,
{
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let start = Instant::now();
        let inv = invert(system, reference, opts, &mut NoObserver)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        last = Some(inv);
    }
    times.sort_by(f64::total_cmp);
    Ok((times, last.ok_or("no repeat")?))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).map_or("exact", String::as_str).parse()?;
    let integrator = args.get(2).map_or("auto", String::as_str).parse()?;
    let repeats: usize = args.get(3).map_or(Ok(50), |s| s.parse())?.max(1);
    let anderson: usize = args.get(4).map_or(Ok(2), |s| s.parse())?;
    let system = args.get(6).map_or("robot", String::as_str);
    let opts = InversionOptions {
        anderson,
        integrator,
        replay: false,
        ..InversionOptions::paper_window(method)
    };
    let csv = args.get(5).filter(|p| p.as_str() != "-");
    let (times, evals, rows) = match system {
        "cart-pole" => {
            let opts = InversionOptions {
                padding: None,
                ..opts
            };
            let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5)?;
            let (times, inv) = time(&CartPole::default().plant()?, &septic, &opts, repeats)?;
            let rows = if csv.is_some() {
                rows(&inv)?
            } else {
                Vec::new()
            };
            (times, inv.rhs_evals, rows)
        }
        "cart-pole-text" => {
            let opts = InversionOptions {
                padding: None,
                ..opts
            };
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/cartpole_text.toml");
            let plant: ExpressionPlant<U2> = Config::from_file(&path)?
                .mechanical_spec(stinv::config::Role::Model)?
                .plant_sized()?;
            let septic = RestToRest::septic(1.0, 2.5, 0.0, 0.5)?;
            let (times, inv) = time(&plant, &septic, &opts, repeats)?;
            let start = Instant::now();
            let rows = rows(&inv)?;
            println!(
                "sampling {} points: {:.3} ms",
                rows.len(),
                start.elapsed().as_secs_f64() * 1e3
            );
            (times, inv.rhs_evals, rows)
        }
        _ => {
            let (times, inv) = time(
                &Robot::default().plant(),
                &PaperTrajectory::default(),
                &opts,
                repeats,
            )?;
            let rows = if csv.is_some() {
                rows(&inv)?
            } else {
                Vec::new()
            };
            (times, inv.rhs_evals, rows)
        }
    };
    println!(
        "{method} {integrator}: median {:.3} ms, min {:.3} ms, {evals} rhs evaluations, {:.0} ns each",
        times[repeats / 2],
        times[0],
        times[0] * 1e6 / evals as f64
    );
    if let Some(path) = csv {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        for r in rows {
            writeln!(
                f,
                "{}",
                r.iter()
                    .map(|v| format!("{v:.17e}"))
                    .collect::<Vec<_>>()
                    .join(",")
            )?;
        }
    }
    Ok(())
}

/// `t, y_d, x.., u_d` on the window's 1 ms grid.
fn rows<S, R>(inv: &StableInverse<S, R>) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>>
where
    S: NormalForm,
    R: Reference,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<S::State>
        + nalgebra::allocator::Allocator<S::State, S::State>
        + nalgebra::allocator::Allocator<S::Internal>
        + nalgebra::allocator::Allocator<S::Internal, S::Internal>,
{
    Ok(inv
        .points(1e-3)?
        .into_iter()
        .map(|p| {
            std::iter::once(p.t)
                .chain(std::iter::once(p.jet.y()))
                .chain(p.x.iter().copied())
                .chain(std::iter::once(p.u))
                .collect()
        })
        .collect())
}
