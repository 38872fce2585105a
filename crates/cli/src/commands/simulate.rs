//! `stinv simulate`: one closed-loop run.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use serde::Serialize;
use stinv::inversion::NoObserver;
use stinv::simulate::{ControllerKind, Metrics, SimIntegrator, SimResult};

use crate::common::{print_json, MethodArg, ModelArgs};

/// `--controller` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Law (25): u_d of the stable inverse plus PD feedback on theta_r - theta_p.
    StableInversion,
    /// The same PD feedback on the output reference, no feed-forward.
    Pd,
    /// Input/output linearisation on the reduced model neglecting the platform rotation (Figure 3).
    IoLinearization,
    /// Classical inversion: the reference dynamics integrated forward in time (diverges).
    CausalInversion,
}

impl From<ControllerArg> for ControllerKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::StableInversion => ControllerKind::StableInversion,
            ControllerArg::Pd => ControllerKind::Pd,
            ControllerArg::IoLinearization => ControllerKind::IoLinearization,
            ControllerArg::CausalInversion => ControllerKind::CausalInversion,
        }
    }
}

/// `--integrator` values of `stinv simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SimIntegratorArg {
    /// Dormand-Prince 5(4), the paper's (default; defaults rtol 1e-8, atol 1e-10).
    Rk45,
    /// The L-stable Rosenbrock method RODAS4, for the stiff loop (defaults rtol 1e-5, atol 1e-7).
    Rodas4,
}

impl From<SimIntegratorArg> for SimIntegrator {
    fn from(i: SimIntegratorArg) -> Self {
        match i {
            SimIntegratorArg::Rk45 => SimIntegrator::Rk45,
            SimIntegratorArg::Rodas4 => SimIntegrator::Rodas4,
        }
    }
}

/// Arguments of `stinv simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Controller; overrides `[controller] kind`.
    #[arg(long, value_enum)]
    controller: Option<ControllerArg>,
    /// Inversion method of the stable-inversion controller; overrides `[solver] method`.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Integrator of the closed loop; overrides `[simulation] integrator` (tolerances left unset
    /// take its defaults).
    #[arg(long, value_enum)]
    integrator: Option<SimIntegratorArg>,
    /// Write t, y, y_d, u and the ten plant states as CSV to this file.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Print one JSON object with the metrics instead of text.
    #[arg(long)]
    json: bool,
}

/// The JSON summary of a run.
#[derive(Debug, Serialize)]
struct SimulateSummary<'a> {
    controller: &'a str,
    method: Option<&'a str>,
    integrator: &'a str,
    rtol: f64,
    atol: f64,
    #[serde(flatten)]
    metrics: Metrics,
    t_start: f64,
    t_end: f64,
    rhs_evals: usize,
    steps: usize,
    seconds: f64,
}

/// CSV header of `--out`.
pub const CSV_HEADER: &str =
    "t,y,y_d,u,x_p,y_p,theta_l,theta_r,theta_p,dx_p,dy_p,dtheta_l,dtheta_r,dtheta_p";

fn write_csv(sim: &SimResult, path: &PathBuf) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut f = std::io::BufWriter::new(file);
    writeln!(f, "{CSV_HEADER}")?;
    for k in 0..sim.t.len() {
        write!(
            f,
            "{:.6},{:.17e},{:.17e},{:.17e}",
            sim.t[k], sim.y[k], sim.yd[k], sim.u[k]
        )?;
        for v in sim.x[k].iter() {
            write!(f, ",{v:.17e}")?;
        }
        writeln!(f)?;
    }
    f.flush()?;
    Ok(())
}

/// Run `stinv simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let mut cfg = args.model.load()?;
    if let Some(m) = args.method {
        cfg.solver.method = m.into();
    }
    if let Some(c) = args.controller {
        cfg.controller.kind = c.into();
    }
    if let Some(i) = args.integrator {
        cfg.simulation.integrator = i.into();
    }
    let scenario = cfg.scenario()?;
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
    let summary = SimulateSummary {
        controller: kind.name(),
        method: (kind == ControllerKind::StableInversion).then(|| scenario.solver.method.name()),
        integrator: sim.integrator.name(),
        rtol: sim.tolerances.0,
        atol: sim.tolerances.1,
        metrics: sim.metrics,
        t_start: scenario.simulation.t_start,
        t_end: sim.t.last().copied().unwrap_or(scenario.simulation.t_start),
        rhs_evals: sim.stats.rhs_evals,
        steps: sim.stats.accepted,
        seconds,
    };
    if args.json {
        return print_json(&summary);
    }
    let m = &sim.metrics;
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
    outln!("max |y - y_d|     {:.3e} rad", m.max_abs_error);
    outln!("rms error         {:.3e} rad", m.rms_error);
    outln!("final |y - y_d|   {:.3e} rad", m.final_abs_error);
    outln!("u_max             {:.4} N m", m.u_max);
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
