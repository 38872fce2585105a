//! `stinv sweep`: one configuration run on many plant variants (a grid or Monte Carlo), in
//! parallel, one CSV row per variant.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use stinv::sweep::{parse_param, variants_of, ParamSpec, RowStatus, Sweep, SweepResult};

use crate::common::{write_atomically, ModelArgs};

/// Arguments of `stinv sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// A plant parameter to vary, `name=values`: one value `0.1`, a list `0.08,0.1,0.12`, a
    /// range `lo:hi:n` (n values, ends included), or a distribution `normal(mean,sd)`,
    /// `uniform(lo,hi)`, `lognormal(mu,sigma)` (with --samples). Repeat for more parameters;
    /// lists make the full factorial grid (the first parameter varies slowest).
    #[arg(long = "param", value_name = "NAME=VALUES", value_parser = param, required = true)]
    params: Vec<(String, ParamSpec)>,
    /// The number of Monte Carlo samples (parameters given as distributions).
    #[arg(long)]
    samples: Option<usize>,
    /// The seed of the Monte Carlo draw (variant k's values depend on the seed and k only).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Recompute the inverse for every variant from the variant itself (model = plant),
    /// instead of feeding every variant the nominal model's inverse.
    #[arg(long)]
    reinvert: bool,
    /// Write one row per variant (index, the parameters, max_abs_error, rms_error,
    /// final_abs_error, u_max, max_internal, diverged, status, message) as CSV to this file
    /// (`-`: standard output). A variant that could not be run has the status `failed`, NaN
    /// metrics and the error as its message (quoted); the others `ok` or `diverged`.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress line on stderr (it is shown only when stderr is a terminal).
    #[arg(long, short)]
    quiet: bool,
}

fn param(text: &str) -> Result<(String, ParamSpec), String> {
    parse_param(text).map_err(|e| e.to_string())
}

/// A CSV field: empty as is, else in double quotes with its quotes doubled (RFC 4180).
fn quoted(text: &str) -> String {
    if text.is_empty() {
        String::new()
    } else {
        format!("\"{}\"", text.replace('"', "\"\""))
    }
}

/// The CSV of a sweep: floats in Rust's shortest round-trip form (read back bit for bit).
fn write_csv(result: &SweepResult, path: &std::path::Path) -> anyhow::Result<()> {
    write_atomically(path, |f| {
        writeln!(
            f,
            "index,{},max_abs_error,rms_error,final_abs_error,u_max,max_internal,diverged,status,message",
            result.names.join(",")
        )?;
        for row in &result.rows {
            write!(f, "{}", row.index)?;
            for v in &row.values {
                write!(f, ",{v:?}")?;
            }
            let m = &row.metrics;
            writeln!(
                f,
                ",{:?},{:?},{:?},{:?},{:?},{},{},{}",
                m.max_abs_error,
                m.rms_error,
                m.final_abs_error,
                m.u_max,
                m.max_internal,
                m.diverged,
                row.status,
                quoted(&row.message)
            )?;
        }
        Ok(())
    })
}

/// Run `stinv sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    if args.out.as_deref().is_some_and(crate::common::is_stdout) {
        crate::common::take_stdout();
    }
    let cfg = args.model.load()?;
    let set = variants_of(args.params.clone(), args.samples, args.seed)?;
    let sweep = Sweep::new(cfg, args.reinvert)?;
    let show = !args.quiet && std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if show && (done == total || done % 16 == 0) {
            eprint!("\rsweep: {done} / {total} variants   ");
        }
    };
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        anyhow::ensure!(n > 0, "--threads {n}: at least 1 thread");
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("starting the worker threads")?;
    let start = std::time::Instant::now();
    let result = pool.install(|| sweep.run(&set, &progress));
    if show {
        eprintln!();
    }
    let result = result.context("sweep failed")?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(path) = &args.out {
        write_csv(&result, path)?;
    }
    let worst = result
        .rows
        .iter()
        .filter(|r| r.status != RowStatus::Failed)
        .max_by(|a, b| a.metrics.max_abs_error.total_cmp(&b.metrics.max_abs_error));
    let diverged = result.rows.iter().filter(|r| r.metrics.diverged).count();
    outln!("variants          {}", result.rows.len());
    outln!("parameters        {}", result.names.join(", "));
    if let Some(w) = worst {
        let values: Vec<String> = result
            .names
            .iter()
            .zip(&w.values)
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        outln!(
            "worst max |e|     {:.3e} (variant {}: {})",
            w.metrics.max_abs_error,
            w.index,
            values.join(", ")
        );
    }
    outln!("diverged          {diverged}");
    let failed: Vec<_> = result
        .rows
        .iter()
        .filter(|r| r.status == RowStatus::Failed)
        .collect();
    if let Some(first) = failed.first() {
        outln!(
            "failed            {} (first: {})",
            failed.len(),
            first.message
        );
    } else {
        outln!("failed            0");
    }
    outln!(
        "time              {:.3} s on {} threads",
        seconds,
        pool.current_num_threads()
    );
    if let Some(path) = &args.out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}
