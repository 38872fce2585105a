//! `stinv learn`: inversion-based iterative learning on the configuration's true plant
//! (`[plant]`), one CSV row per trial.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use stinv::inversion::NoObserver;
use stinv::learn::{LearnOptions, LearnResult, Learning, LinearisationKind};

use crate::common::{write_atomically, ModelArgs};

/// Arguments of `stinv learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The number of learning updates (trial 0 is the nominal inverse; 1 to 1000).
    #[arg(long, default_value_t = LearnOptions::default().trials)]
    trials: usize,
    /// Stop when a trial's max error falls by less than this fraction of the previous one's.
    #[arg(long, default_value_t = LearnOptions::default().tol)]
    tol: f64,
    /// Learn the feedforward alone, without the configuration's feedback (stable plants only).
    #[arg(long)]
    open_loop: bool,
    /// The learning filter: the stable inverse of the model's linearisation at rest (`rest`)
    /// or along the desired trajectory (`trajectory`: two inversions of the model per update).
    #[arg(long, default_value = LearnOptions::default().linearisation.name(), value_name = "rest|trajectory")]
    linearisation: String,
    /// Write one row per trial (trial, max_abs_error, rms_error, u_max, diverged) as CSV to
    /// this file (`-`: standard output).
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Write the best trial's feedforward (t, u, y, yd) as CSV to this file.
    #[arg(long, value_name = "FILE.csv")]
    input: Option<PathBuf>,
}

/// The CSV of the trials: floats in Rust's shortest round-trip form.
fn write_trials(result: &LearnResult, path: &std::path::Path) -> anyhow::Result<()> {
    write_atomically(path, |f| {
        writeln!(f, "trial,max_abs_error,rms_error,u_max,diverged")?;
        for t in &result.trials {
            writeln!(
                f,
                "{},{:?},{:?},{:?},{}",
                t.trial, t.max_abs_error, t.rms_error, t.u_max, t.diverged
            )?;
        }
        Ok(())
    })
}

/// The CSV of the best trial's feedforward on the grid.
fn write_input(result: &LearnResult, path: &std::path::Path) -> anyhow::Result<()> {
    write_atomically(path, |f| {
        writeln!(f, "t,u,y,yd")?;
        for i in 0..result.t.len() {
            writeln!(
                f,
                "{:?},{:?},{:?},{:?}",
                result.t[i], result.u[i], result.y[i], result.yd[i]
            )?;
        }
        Ok(())
    })
}

/// Run `stinv learn`.
pub fn run(args: &LearnArgs) -> anyhow::Result<()> {
    for path in [&args.out, &args.input].into_iter().flatten() {
        if crate::common::is_stdout(path) {
            crate::common::take_stdout();
        }
    }
    let cfg = args.model.load_single_input("learn")?;
    let options = LearnOptions {
        trials: args.trials,
        tol: args.tol,
        feedback: !args.open_loop,
        linearisation: LinearisationKind::parse(&args.linearisation)?,
    };
    let learning = Learning::from_config(&cfg, options)?;
    let start = std::time::Instant::now();
    let result = learning.run(&mut NoObserver).context("learning failed")?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(path) = &args.out {
        write_trials(&result, path)?;
    }
    if let Some(path) = &args.input {
        write_input(&result, path)?;
    }
    for t in &result.trials {
        outln!(
            "trial {:>4}     max |e| {:.3e}   rms {:.3e}{}",
            t.trial,
            t.max_abs_error,
            t.rms_error,
            if t.diverged { "   diverged" } else { "" }
        );
    }
    outln!(
        "best            trial {} ({:.1}x below trial 0)",
        result.best,
        result.reduction()
    );
    outln!("stopped         {}", result.stop.name());
    outln!(
        "time            {:.3} s ({:.1} ms per trial)",
        seconds,
        1e3 * seconds / result.trials.len() as f64
    );
    for path in [&args.out, &args.input].into_iter().flatten() {
        outln!("wrote           {}", path.display());
    }
    Ok(())
}
