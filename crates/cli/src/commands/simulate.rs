//! `stinv simulate`: one closed-loop run.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use stinv::config::ControllerKind;
use stinv::inversion::{Method, NoObserver};
use stinv::scenario::{RunRecord, Scenario};
use stinv::simulate::{Metrics, SimIntegrator};
use stinv_report::figures::{write_figure_with_units, TrackingFigure, Units};

use crate::common::{names, print_json, write_atomically, ModelArgs};

/// Arguments of `stinv simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Controller; overrides `[controller] kind`.
    #[arg(long, value_parser = names::<ControllerKind>(ControllerKind::NAMES))]
    controller: Option<ControllerKind>,
    /// Inversion method of the stable-inversion controller; overrides `[solver] method`.
    #[arg(long, value_parser = names::<Method>(Method::NAMES))]
    method: Option<Method>,
    /// Integrator of the closed loop; overrides `[simulation] integrator` (tolerances left unset
    /// take its defaults: rk45 1e-8/1e-10, rodas4 1e-5/1e-7).
    #[arg(long, value_parser = names::<SimIntegrator>(SimIntegrator::NAMES))]
    integrator: Option<SimIntegrator>,
    /// Write t, y, y_d, u and the plant states as CSV to this file (`-`: standard output, the
    /// summary then goes to standard error).
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Print one JSON object with the metrics instead of text.
    #[arg(long)]
    json: bool,
    /// Draw the run (y and y_d, the error, u and the stable inverse's u_d) as
    /// `<controller>.png` and `.svg` in this directory.
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
}

/// The JSON summary of a run.
#[derive(Debug, Serialize)]
struct SimulateSummary<'a> {
    system: &'a str,
    controller: &'a str,
    method: Option<&'a str>,
    integrator: &'a str,
    rtol: f64,
    atol: f64,
    #[serde(flatten)]
    metrics: &'a Metrics,
    t_start: f64,
    t_end: f64,
    rhs_evals: usize,
    steps: usize,
    seconds: f64,
}

fn write_csv(sim: &RunRecord, path: &std::path::Path) -> anyhow::Result<()> {
    write_atomically(path, |f| {
        writeln!(f, "t,y,y_d,u,{}", sim.state_names.join(","))?;
        for k in 0..sim.t.len() {
            write!(
                f,
                "{},{:.17e},{:.17e},{:.17e}",
                sim.t[k], sim.y[k], sim.yd[k], sim.u[k]
            )?;
            for v in &sim.x[k] {
                write!(f, ",{v:.17e}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    })
}

/// Run `stinv simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    if args.out.as_deref().is_some_and(crate::common::is_stdout) {
        crate::common::take_stdout();
    }
    let mut cfg = args.model.load()?;
    if let Some(m) = args.method {
        cfg.solver.method = m;
    }
    if let Some(c) = args.controller {
        cfg.controller.kind = c;
    }
    if let Some(i) = args.integrator {
        cfg.simulation.integrator = i;
    }
    if cfg.system.mimo_outputs().is_some() {
        if args.figures.is_some() {
            anyhow::bail!("--figures on simulate draws single-input runs, not a plant with several inputs (write --out and plot its columns)");
        }
        let Some(sc) = stinv::scenario::MimoScenario::from_config(&cfg)? else {
            anyhow::bail!(
                "the configuration's plant has several inputs but could not be read as one"
            );
        };
        return super::mimo::simulate(&sc, args.out.as_deref(), args.json);
    }
    if let Some(sc) = stinv::scenario::DiscreteScenario::from_config(&cfg)? {
        return super::discrete::simulate(
            &sc,
            args.out.as_deref(),
            args.figures.as_deref(),
            args.json,
        );
    }
    let scenario = Scenario::from_config(&cfg)?;
    let kind = scenario.controller.kind;
    let start = std::time::Instant::now();
    let result = scenario
        .run_with(kind, &mut NoObserver)
        .context("closed-loop simulation failed")?;
    let seconds = start.elapsed().as_secs_f64();
    let sim = &result.sim;
    if let Some(path) = &args.out {
        write_csv(sim, path)?;
    }
    if let Some(dir) = &args.figures {
        let u_d: Option<Vec<f64>> = match &result.inverse {
            Some(inv) => Some(inv.rows(&sim.t)?.iter().map(|r| r.u).collect()),
            None => None,
        };
        let title = format!("{} on the {} plant", kind.name(), scenario.model.kind());
        let fig = TrackingFigure {
            title: &title,
            t: &sim.t,
            y: &sim.y,
            yd: &sim.yd,
            u: &sim.u,
            u_d: u_d.as_deref().map(|u| (sim.t.as_slice(), u)),
        };
        let units = if scenario.model.robot().is_some() {
            Units::ROBOT
        } else {
            Units::NONE
        };
        for p in write_figure_with_units(dir, kind.name(), &fig, &units)? {
            outln!("wrote             {}", p.display());
        }
    }
    let summary = SimulateSummary {
        system: scenario.model.kind(),
        controller: kind.name(),
        method: (kind == ControllerKind::StableInversion).then(|| scenario.solver.method.name()),
        integrator: sim.integrator.name(),
        rtol: sim.tolerances.0,
        atol: sim.tolerances.1,
        metrics: &sim.metrics,
        t_start: sim.span[0],
        t_end: sim.span[1],
        rhs_evals: sim.stats.rhs_evals,
        steps: sim.stats.accepted,
        seconds,
    };
    if args.json {
        return print_json(&summary);
    }
    let m = &sim.metrics;
    outln!("system            {}", summary.system);
    outln!("controller        {}", summary.controller);
    if let Some(method) = summary.method {
        outln!("inverse           {method}");
    }
    outln!(
        "integrator        {} (rtol {:e}, atol {:e})",
        summary.integrator,
        summary.rtol,
        summary.atol
    );
    outln!(
        "span              [{}, {}] s",
        summary.t_start,
        summary.t_end
    );
    outln!("max |y - y_d|     {:.3e}", m.max_abs_error);
    outln!("rms error         {:.3e}", m.rms_error);
    outln!("final |y - y_d|   {:.3e}", m.final_abs_error);
    outln!("u_max             {:.4}", m.u_max);
    outln!("max internal      {:.3e}", m.max_internal);
    match m.diverged_at {
        Some(t) => outln!("diverged          yes, at t = {t:.4} s"),
        None => outln!("diverged          no"),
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
