//! `stinv stream`: the preview inverse in a pipe. One reference sample per line on standard
//! input, one input line per sample on standard output, flushed per line; the core's
//! [`PreviewInverse`] does the work.

use std::io::{BufRead, Write};

use anyhow::Context;
use clap::Args;
use stinv::preview::{PreviewError, PreviewInverse};

use crate::common::ModelArgs;

/// Arguments of `stinv stream`.
#[derive(Debug, Args)]
pub struct StreamArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The preview N in samples: the input u[k] is written as soon as y[k + N] has been read
    /// (N at least the plant's delay). At the end of the input the reference is held at its
    /// last value, so every sample read gets its input; blank lines are skipped.
    #[arg(long, value_name = "N")]
    preview: usize,
}

/// A core error of the preview inverse, its plant errors unwrapped (so that the exit status is
/// that of their category: 3 for zeros on the unit circle); the others are invalid input (2).
fn core(e: PreviewError) -> anyhow::Error {
    match e {
        PreviewError::Plant(inner) => inner.into(),
        other => other.into(),
    }
}

/// Write one line and flush it; a closed pipe ends the process quietly.
fn emit(out: &mut impl Write, u: f64) -> anyhow::Result<()> {
    match writeln!(out, "{u}").and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(e).context("writing standard output"),
    }
}

/// Run `stinv stream`.
pub fn run(args: &StreamArgs) -> anyhow::Result<()> {
    let cfg = args.model.load_single_input("stream")?;
    let Some(plant) = cfg.discrete_plant()? else {
        anyhow::bail!(
            "stinv stream needs a discrete linear plant: [system] kind = \"linear\" with dt, or a continuous one with discretize = dt (sampled through a zero-order hold) (got kind '{}'{})",
            cfg.system.kind(),
            if cfg.system.dt().is_none() { ", no dt" } else { "" }
        );
    };
    // The zeros are split with the configuration's own tolerance, as `stinv invert` splits them.
    let tol = stinv::scenario::discrete_options(&cfg.solver, plant.dt())?.hyperbolicity_tol;
    let mut inv =
        PreviewInverse::with_hyperbolicity_tol(&plant, args.preview, tol).map_err(core)?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut last = None;
    for (i, line) in stdin.lock().lines().enumerate() {
        let number = i + 1;
        let line = line.with_context(|| format!("reading line {number} of standard input"))?;
        let text = line.trim();
        if text.is_empty() {
            continue;
        }
        let y: f64 = text.parse().map_err(|_| {
            anyhow::anyhow!(
                "line {number}: '{text}' is not a number (one reference sample per line)"
            )
        })?;
        let u = inv
            .push(y)
            .map_err(|e| anyhow::Error::new(e).context(format!("line {number}")))?;
        if let Some(u) = u {
            emit(&mut out, u)?;
        }
        last = Some(y);
    }
    // End of input: the reference held at its last value until every sample has its input.
    if let Some(y) = last {
        for _ in 0..inv.preview() {
            if let Some(u) = inv.push(y).map_err(core)? {
                emit(&mut out, u)?;
            }
        }
    }
    Ok(())
}
