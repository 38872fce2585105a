//! `stinv invert`: the stable inverse of the configured trajectory.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use stinv::inversion::{Integrator, IterationInfo, Method};
use stinv::scenario::{system_from_config, DynInverse, Role};

use crate::common::{names, print_json, write_atomically, ModelArgs};

/// Arguments of `stinv invert`.
#[derive(Debug, Args)]
pub struct InvertArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Solution method; overrides `[solver] method`.
    #[arg(long, value_parser = names::<Method>(Method::NAMES))]
    method: Option<Method>,
    /// Integrator of the sweeps; overrides `[solver] integrator`.
    #[arg(long, value_parser = names::<Integrator>(Integrator::NAMES))]
    integrator: Option<Integrator>,
    /// Grid spacing of the CSV output (s): rows at `t = k dt`.
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    dt: f64,
    /// The times the CSV covers, `--range A B` (default: the output window, where `u_d` moves);
    /// outside the window `u_d` and the states follow the tails (rest, or a linear plant's
    /// exponentials).
    #[arg(long, num_args = 2, value_names = ["A", "B"], allow_hyphen_values = true)]
    range: Option<Vec<f64>>,
    /// Write t, y_d, the desired states (one column per state, named by the plant) and u_d as
    /// CSV to this file (`-`: standard output, the summary then goes to standard error).
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Print one JSON object with the summary instead of text.
    #[arg(long)]
    json: bool,
    /// Discrete plants: draw each feedforward (the stable inverse and each baseline) fed
    /// through the plant, with the stable inverse's u_d beside it, as `<name>.png` and `.svg`
    /// in this directory.
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
    /// Discrete plants: the desired output as raw samples `y[k]` at `t = k dt` (the plant's
    /// dt) from this CSV file, instead of the configured trajectory: one column, or a header
    /// naming `y` (or `y_d`) and optionally `t` (checked against the grid). No spline.
    #[arg(long, value_name = "FILE.csv")]
    samples: Option<PathBuf>,
    /// No progress line on stderr.
    #[arg(long, short)]
    quiet: bool,
}

/// Write an inverse sampled at `t = k dt` over `range` (default: its output window, a linear
/// plant's tails included) as CSV, row by row (streamed).
pub fn write_csv(
    inv: &dyn DynInverse,
    dt: f64,
    range: Option<[f64; 2]>,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let grid = inv.sample_grid_over(dt, range)?;
    let header: Vec<String> = std::iter::once("t".to_string())
        .chain(std::iter::once("y_d".to_string()))
        .chain(inv.state_names())
        .chain(std::iter::once("u_d".to_string()))
        .collect();
    write_atomically(path, |f| {
        writeln!(f, "{}", header.join(","))?;
        inv.for_each_sample(&grid, |p| -> anyhow::Result<()> {
            write!(f, "{},{:.17e}", p.t, p.jet.y())?;
            for v in &p.x {
                write!(f, ",{v:.17e}")?;
            }
            writeln!(f, ",{:.17e}", p.u)?;
            Ok(())
        })
    })
}

/// Run `stinv invert`.
pub fn run(args: &InvertArgs) -> anyhow::Result<()> {
    if args.out.as_deref().is_some_and(crate::common::is_stdout) {
        crate::common::take_stdout();
    }
    let mut cfg = args.model.load()?;
    if let Some(m) = args.method {
        cfg.solver.method = m;
    }
    if let Some(i) = args.integrator {
        cfg.solver.integrator = i;
    }
    if let Some(path) = &args.samples {
        if let Some(m) = cfg.system.mimo_outputs() {
            anyhow::bail!(
                "--samples {} gives one output's samples; this plant has {m} outputs",
                path.display()
            );
        }
        let Some(dt) = cfg.system.dt() else {
            anyhow::bail!(
                "--samples {} gives raw samples y[k] for a discrete plant (a [system] with dt or discretize); this plant (kind '{}') is continuous: a [trajectory] kind = \"samples\" fits a spline through samples",
                path.display(),
                cfg.system.kind()
            );
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading --samples {}", path.display()))?;
        let values = stinv::reference::parse_sequence_csv(&text, dt)
            .with_context(|| format!("--samples {}", path.display()))?;
        cfg.trajectory = stinv::config::TrajectorySection::One(stinv::reference::TrajectorySpec {
            kind: Some("sequence".into()),
            values: Some(values),
            dt: Some(dt),
            ..Default::default()
        });
        cfg.validate()?;
    }
    if !(args.dt.is_finite() && args.dt > 0.0) {
        anyhow::bail!("--dt must be finite and > 0, got {:.6e}", args.dt);
    }
    let range = match args.range.as_deref() {
        None => None,
        Some(&[a, b]) if a.is_finite() && b.is_finite() && a <= b => Some([a, b]),
        Some(r) => anyhow::bail!("--range A B must be two finite times with A <= B, got {r:?}"),
    };
    if let Some(sc) = stinv::scenario::MimoScenario::from_config(&cfg)? {
        if args.figures.is_some() {
            anyhow::bail!("--figures on invert draws the baselines of a discrete single-input plant, not of a plant with several inputs");
        }
        return super::mimo::invert(&sc, args.dt, range, args.out.as_deref(), args.json);
    }
    if let Some(sc) = stinv::scenario::DiscreteScenario::from_config(&cfg)? {
        if range.is_some() {
            anyhow::bail!("--range applies to continuous plants: a discrete plant's CSV has one row per sample k, from the first input that moves to the last");
        }
        return super::discrete::invert(
            &sc,
            args.out.as_deref(),
            args.figures.as_deref(),
            args.json,
        );
    }
    if args.figures.is_some() {
        anyhow::bail!("--figures on invert draws the baselines of a discrete plant; for this plant, `stinv simulate --figures DIR` draws the closed loop with u_d");
    }
    let system = system_from_config(&cfg, Role::Model)?;
    let quiet = args.quiet;
    let mut progress = |i: &IterationInfo| {
        if !quiet {
            eprint!(
                "\riteration {:>3}: change {:.3e}  ({} rhs evaluations)   ",
                i.iteration, i.change, i.rhs_evals
            );
        }
    };
    let start = std::time::Instant::now();
    let trajectory = cfg.trajectory()?;
    if args.out.is_some() {
        // A dt too fine for the window is refused before seconds of solving: for the fixed
        // window, or (automatic window) for the transition it always contains.
        let (t0, tf) = stinv::reference::Reference::transition(&trajectory);
        let [a, b] = range
            .or(cfg.solver.fixed_window(&trajectory))
            .unwrap_or([t0, tf]);
        stinv::inversion::check_grid(a, b, args.dt)?;
    }
    let result = system.invert(&trajectory, &cfg.solver, &mut progress);
    if !quiet {
        eprintln!();
    }
    let inv = result.context("stable inversion failed")?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(path) = &args.out {
        write_csv(&*inv, args.dt, range, path)?;
    }
    let summary = inv.report()?;
    if args.json {
        let mut value = serde_json::to_value(&summary)?;
        value["seconds"] = serde_json::json!(seconds);
        return print_json(&value);
    }
    outln!("system            {}", summary.system);
    if let Some(v) = summary.variant {
        outln!("variant           {v}");
    }
    outln!("method            {}", summary.method);
    match summary.integrator {
        Some(integrator) => outln!("integrator        {integrator}"),
        None if summary.method == Method::Modal => {
            outln!("integrator        none (exponential convolution)")
        }
        None => outln!("integrator        none (Chebyshev collocation)"),
    }
    outln!(
        "window            [{}, {}] s",
        summary.t_start,
        summary.t_end
    );
    if let Some(note) = &summary.note {
        outln!("note              {note}");
    }
    outln!(
        "iterations        {} ({})",
        summary.iterations,
        summary.termination
    );
    match summary.replay_max_error {
        Some(e) if summary.replay_segments > 1 => outln!(
            "replay max error  {e:.3e} (restarted from the desired state on {} segments: the plant is unstable)",
            summary.replay_segments
        ),
        Some(e) => outln!("replay max error  {e:.3e}"),
        None => outln!("replay max error  (not run)"),
    }
    if let Some(u_max) = summary.u_max {
        outln!("u_max             {u_max:.4}");
    }
    outln!(
        "work              {} rhs evaluations, {} steps, {:.1} ms",
        summary.rhs_evals,
        summary.steps,
        seconds * 1e3
    );
    if let Some(path) = &args.out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}
