//! `stinv`: stable inversion for tip tracking of a flexible-joint robot on a wobbly platform.
//!
//! The command line parses, calls the `stinv` library and prints; it holds no numerics.

/// `println!` that ends the process quietly when stdout is closed (e.g. piped into `head`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod commands;
mod common;

use clap::{Parser, Subcommand};

/// Stable inversion for output tracking of a flexible-joint robot on a wobbly platform
/// (Zhao & Chen). Every command runs the paper's case by default; `--config FILE` reads a TOML
/// file with `[parameters]` (Table 1 overrides by the paper's names), `[trajectory]`,
/// `[solver]`, `[controller]` and `[plant]` tables.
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
    /// Reproduce the paper: Table 2, both inversions, the four controllers, Figures 2 and 3.
    Reproduce(commands::reproduce::ReproduceArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eig(args) => commands::eig::run(&args),
        Command::Invert(args) => commands::invert::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {}", describe(&e));
        std::process::exit(2);
    }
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
