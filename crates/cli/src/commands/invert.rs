//! `stinv invert`: the stable inverse of the configured trajectory.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use stinv::inversion::{invert, uniform_grid, EvalHint, IterationInfo};
use stinv::model::{NW, NX};
use stinv::Robot;
use stinv::StableInverse;

use crate::common::{print_json, IntegratorArg, MethodArg, ModelArgs};

/// Arguments of `stinv invert`.
#[derive(Debug, Args)]
pub struct InvertArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Solution method; overrides `[solver] method`.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Integrator of the sweeps; overrides `[solver] integrator`.
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Grid spacing of the CSV output (s).
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    dt: f64,
    /// Write t, y_d, the ten desired states and u_d as CSV to this file.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Print one JSON object with the summary instead of text.
    #[arg(long)]
    json: bool,
    /// No progress line on stderr.
    #[arg(long, short)]
    quiet: bool,
}

/// The JSON summary of an inversion.
#[derive(Debug, Serialize)]
pub struct InvertSummary {
    method: String,
    integrator: String,
    variant: String,
    iterations: usize,
    converged: bool,
    termination: String,
    changes: Vec<f64>,
    replay_max_error: Option<f64>,
    u_max: f64,
    t_start: f64,
    t_end: f64,
    rhs_evals: usize,
    steps: usize,
    seconds: f64,
}

impl InvertSummary {
    /// Summarise an inverse.
    pub fn new(inv: &StableInverse<Robot, NW, NX>, seconds: f64) -> anyhow::Result<Self> {
        Ok(Self {
            method: inv.method.name().to_string(),
            integrator: inv.integrator.name().to_string(),
            variant: inv.system().variant().name().to_string(),
            iterations: inv.iterations,
            converged: inv.converged(),
            termination: inv.termination.name().to_string(),
            changes: inv.changes.clone(),
            replay_max_error: inv.replay_max_error,
            u_max: inv.u_max()?,
            t_start: inv.t_start,
            t_end: inv.t_end,
            rhs_evals: inv.rhs_evals,
            steps: inv.steps,
            seconds,
        })
    }
}

/// CSV header of `--out`.
pub const CSV_HEADER: &str =
    "t,y_d,x_p,y_p,theta_l,theta_r,theta_p,dx_p,dy_p,dtheta_l,dtheta_r,dtheta_p,u_d";

/// Write an inverse sampled every `dt` as CSV, row by row.
pub fn write_csv(
    inv: &StableInverse<Robot, NW, NX>,
    dt: f64,
    path: &PathBuf,
) -> anyhow::Result<()> {
    let grid = uniform_grid(inv.t_start, inv.t_end, dt)?;
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut f = std::io::BufWriter::new(file);
    writeln!(f, "{CSV_HEADER}")?;
    let mut hint = EvalHint::default();
    for t in grid {
        let p = inv.eval_hint(t, &mut hint)?;
        write!(f, "{t},{:.17e}", p.yd.y)?;
        for v in p.x.iter() {
            write!(f, ",{v:.17e}")?;
        }
        writeln!(f, ",{:.17e}", p.u)?;
    }
    f.flush()?;
    Ok(())
}

/// Run `stinv invert`.
pub fn run(args: &InvertArgs) -> anyhow::Result<()> {
    let mut cfg = args.model.load()?;
    if let Some(m) = args.method {
        cfg.solver.method = m.into();
    }
    if let Some(i) = args.integrator {
        cfg.solver.integrator = i.into();
    }
    if !(args.dt.is_finite() && args.dt > 0.0) {
        anyhow::bail!("--dt must be finite and > 0, got {}", args.dt);
    }
    let robot = cfg.robot()?;
    let quiet = args.quiet;
    let mut progress = |i: &IterationInfo| {
        if !quiet {
            eprint!(
                "\r{} iteration {:>3}: change {:.3e}  ({} rhs evaluations)   ",
                cfg.solver.method, i.iteration, i.change, i.rhs_evals
            );
        }
    };
    let start = std::time::Instant::now();
    let result = invert(&robot, &cfg.trajectory, &cfg.solver, &mut progress);
    if !quiet {
        eprintln!();
    }
    let inv = result.context("stable inversion failed")?;
    let summary = InvertSummary::new(&inv, start.elapsed().as_secs_f64())?;
    if let Some(path) = &args.out {
        write_csv(&inv, args.dt, path)?;
    }
    if args.json {
        return print_json(&summary);
    }
    outln!("method            {}", summary.method);
    outln!("integrator        {}", summary.integrator);
    outln!("variant           {}", summary.variant);
    outln!(
        "window            [{}, {}] s",
        summary.t_start,
        summary.t_end
    );
    outln!(
        "iterations        {} ({})",
        summary.iterations,
        summary.termination
    );
    match summary.replay_max_error {
        Some(e) => outln!("replay max error  {e:.3e} rad"),
        None => outln!("replay max error  (not run)"),
    }
    outln!("u_max             {:.4} N m", summary.u_max);
    outln!(
        "work              {} rhs evaluations, {} steps, {:.1} ms",
        summary.rhs_evals,
        summary.steps,
        summary.seconds * 1e3
    );
    if let Some(path) = &args.out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}
