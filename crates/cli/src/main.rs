//! `stinv`: stable inversion for output tracking of nonlinear non-minimum-phase plants (the
//! paper's flexible-joint robot on a wobbly platform by default).
//!
//! The command line parses, calls the `stinv` library and prints; it holds no numerics.
//!
//! Exit status: 0 on success; 2 for invalid input (a usage error, a bad parameter, trajectory,
//! option or configuration, or an I/O failure); 3 when the zero dynamics are not hyperbolic (no
//! stable inverse); 4 when the iteration diverged or reached its cap; 5 for a numerical failure
//! along the way (read off the core's [`stinv::diagnostic::Category`]).

/// `println!` that ends the process quietly when stdout is closed (e.g. piped into `head`), and
/// that writes to stderr when stdout carries a `--out -` file.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let written = if crate::common::stdout_taken() {
            writeln!(std::io::stderr(), $($arg)*)
        } else {
            writeln!(std::io::stdout(), $($arg)*)
        };
        if let Err(e) = written {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod commands;
mod common;

use clap::{Parser, Subcommand};

/// Stable inversion for output tracking of nonlinear non-minimum-phase plants. Every command
/// runs the paper's case (Zhao & Chen's flexible-joint robot on a wobbly platform) by default;
/// `--config FILE` reads a TOML file with `[system]` (robot, cart-pole, linear, mechanical),
/// `[parameters]`, `[trajectory]`, `[solver]`, `[controller]`, `[plant]` and `[simulation]`
/// tables. Exit status: 2 invalid input, 3 zero dynamics not hyperbolic, 4 no convergence,
/// 5 numerical failure.
#[derive(Debug, Parser)]
#[command(name = "stinv", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Relative degree and eigenvalues of the linearised zero dynamics (Table 2).
    Eig(commands::eig::EigArgs),
    /// Compute the stable inverse (u_d and the desired state) of a desired output.
    Invert(commands::invert::InvertArgs),
    /// Simulate the closed loop (25) or a comparison controller on the plant.
    Simulate(commands::simulate::SimulateArgs),
    /// Run the closed loop on many plant variants (a grid or Monte Carlo), in parallel.
    Sweep(commands::sweep::SweepArgs),
    /// Learn the feedforward on the true plant (`[plant]`), trial by trial (inversion-based ILC).
    Learn(commands::learn::LearnArgs),
    /// Reproduce the paper: Table 2, both inversions, the four controllers, Figures 2 and 3.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Invert a discrete linear plant online with a finite preview: one reference sample per
    /// line on stdin, one input per line on stdout (flushed per line).
    Stream(commands::stream::StreamArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eig(args) => commands::eig::run(&args),
        Command::Invert(args) => commands::invert::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Sweep(args) => commands::sweep::run(&args),
        Command::Learn(args) => commands::learn::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
        Command::Stream(args) => commands::stream::run(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {}", describe(&e));
        std::process::exit(exit_status(&e));
    }
}

/// The exit status of a failure: that of the category of the first core error in the chain
/// ([`stinv::diagnostic::Category::exit_status`]), 2 for any other error.
fn exit_status(e: &anyhow::Error) -> i32 {
    // The most specific diagnosis: a configuration's invalid plant says why it is invalid.
    let mut diagnosis = e.chain().find_map(stinv::diagnostic::diagnose_dyn);
    while let Some(cause) = diagnosis.as_mut().and_then(|d| d.cause.take()) {
        diagnosis = Some(*cause);
    }
    diagnosis.map_or(2, |d| d.category.exit_status())
}

/// The error and its causes, each cause only if the message before does not already say it
/// (the library's messages embed their causes).
fn describe(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}
