//! `stinv sweep`: one configuration run on many plant variants (a grid or Monte Carlo), in
//! parallel, one CSV row per variant.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use stinv::sweep::{parse_param, variants_of, ParamSpec, RowStatus, Sweep, SweepResult};

use crate::common::{write_atomically, ModelArgs};
use stinv_report::figures::{write_sweep_figure, SweepFigure, SweepPlot};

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
    /// Draw figures (PNG and SVG) into this directory, created if missing: for a grid, one
    /// figure per swept parameter, `sweep_<name>`, of max_abs_error against it (every variant
    /// a dot, the worst per value joined: with several parameters, the worst over the others);
    /// for a Monte Carlo run, `sweep_histogram`, the histogram of max_abs_error. Failed
    /// variants are left out and counted.
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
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

/// A file stem for parameter `name`: letters, digits, `_` and `-` kept, anything else `_`.
fn stem_of(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("sweep_{clean}")
}

/// The figures of `result` in `dir` (see `--figures`); the paths written.
fn write_figures(
    result: &SweepResult,
    monte_carlo: bool,
    dir: &std::path::Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let metric = "max_abs_error";
    let y: Vec<f64> = result
        .rows
        .iter()
        .map(|r| r.metrics.max_abs_error)
        .collect();
    let mut written = Vec::new();
    if monte_carlo {
        let title = format!("max |y - y_d| over {} Monte Carlo variants", y.len());
        let fig = SweepFigure {
            title: &title,
            metric,
            plot: SweepPlot::Histogram { values: &y },
        };
        written.extend(write_sweep_figure(dir, "sweep_histogram", &fig)?);
        return Ok(written);
    }
    let diverged: Vec<bool> = result.rows.iter().map(|r| r.metrics.diverged).collect();
    for (j, name) in result.names.iter().enumerate() {
        let x: Vec<f64> = result.rows.iter().map(|r| r.values[j]).collect();
        let title = format!("max |y - y_d| against {name}");
        let fig = SweepFigure {
            title: &title,
            metric,
            plot: SweepPlot::Against {
                parameter: name,
                x: &x,
                y: &y,
                diverged: &diverged,
            },
        };
        written.extend(write_sweep_figure(dir, &stem_of(name), &fig)?);
    }
    Ok(written)
}

/// Run `stinv sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    if args.out.as_deref().is_some_and(crate::common::is_stdout) {
        crate::common::take_stdout();
    }
    let cfg = args.model.load_single_input("sweep")?;
    let set = variants_of(args.params.clone(), args.samples, args.seed)?;
    let sweep = Sweep::new(cfg, args.reinvert)?;
    let monte_carlo = args
        .params
        .iter()
        .any(|(_, s)| matches!(s, ParamSpec::Distribution(_)));
    if let Some(dir) = &args.figures {
        // Before the run: a long sweep must not end in a directory that cannot be made.
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--figures {}: cannot create the directory", dir.display()))?;
    }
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
    if let Some(dir) = &args.figures {
        for p in write_figures(&result, monte_carlo, dir)? {
            outln!("wrote             {}", p.display());
        }
    }
    Ok(())
}
