//! `stinv`: stable inversion for tip tracking of a flexible-joint robot on a wobbly platform.
//!
//! The command line parses, calls the `stinv` library and prints; it holds no numerics.

mod commands;
mod common;

use clap::{Parser, Subcommand};

/// Stable inversion for output tracking of a flexible-joint robot on a wobbly platform
/// (Zhao & Chen). Every command runs the paper's case by default; `--config FILE` reads a TOML
/// file with `[parameters]` (Table 1 overrides by the paper's names), `[trajectory]`,
/// `[solver]`, `[controller]` and `[plant]` tables.
#[derive(Debug, Parser)]
#[command(name = "stinv", version, about, long_about = None, propagate_version = true)]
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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eig(args) => commands::eig::run(&args),
        Command::Invert(args) => commands::invert::run(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
