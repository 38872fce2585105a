//! `reproduce`: the paper's results end to end.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use stinv::model::{NW, NX};
use stinv::simulate::{ControllerKind, Metrics, Scenario, SimulationError};
use stinv::zero_dynamics::{ZeroDynamics, ZeroDynamicsError, ZeroDynamicsSummary};
use stinv::{Config, Robot};

use crate::figures::{write_tracking_figure, FigureError, TrackingFigure};
use crate::tables;

/// Errors of the reproduction.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// Zero dynamics.
    #[error(transparent)]
    ZeroDynamics(#[from] ZeroDynamicsError),
    /// Inversion.
    #[error(transparent)]
    Inversion(#[from] stinv::inversion::InversionError),
    /// Simulation.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// Configuration.
    #[error(transparent)]
    Config(#[from] stinv::config::ConfigError),
    /// Figures.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// Files.
    #[error("cannot write {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
}

/// Options of [`reproduce`].
#[derive(Debug, Clone, Default)]
pub struct ReproduceOptions {
    /// The configuration (default: the paper's case).
    pub config: Config,
    /// Skip the figures (tables and JSON only).
    pub no_figures: bool,
}

/// One inversion method's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InversionRow {
    /// Method name.
    pub method: String,
    /// Iterations.
    pub iterations: usize,
    /// Termination reason.
    pub termination: String,
    /// Replay error (rad).
    pub replay_max_error: f64,
    /// `max |u_d|`.
    pub u_max: f64,
    /// Right-hand-side evaluations of the sweeps.
    pub rhs_evals: usize,
    /// Wall time (ms), including the replay.
    pub milliseconds: f64,
}

/// One controller's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerRow {
    /// Controller name.
    pub controller: String,
    /// Its metrics.
    pub metrics: Metrics,
}

/// Everything `reproduce` computed (also written as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproduceSummary {
    /// Table 2.
    pub zero_dynamics: ZeroDynamicsSummary,
    /// Both inversion methods.
    pub inversions: Vec<InversionRow>,
    /// The four controllers (stable inversion with the exact inverse), plus stable inversion
    /// with the paper's inverse.
    pub controllers: Vec<ControllerRow>,
    /// The closed loop of Figure 2 started at t = 0 instead of 0.5 (pre-actuation included).
    pub stable_inversion_from_t0: Metrics,
    /// Files written.
    pub files: Vec<PathBuf>,
}

fn write(path: PathBuf, text: &str, files: &mut Vec<PathBuf>) -> Result<(), ReproduceError> {
    std::fs::write(&path, text).map_err(|e| ReproduceError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    files.push(path);
    Ok(())
}

fn inversion_row(
    robot: &Robot,
    cfg: &Config,
    method: Method,
) -> Result<InversionRow, ReproduceError> {
    let opts = InversionOptions {
        method,
        ..cfg.solver
    };
    let start = Instant::now();
    let inv = invert::<_, NW, NX>(robot, &cfg.trajectory, &opts, &mut NoObserver)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(InversionRow {
        method: method.name().to_string(),
        iterations: inv.iterations,
        termination: inv.termination.name().to_string(),
        replay_max_error: inv.replay_max_error.unwrap_or(f64::NAN),
        u_max: inv.u_max()?,
        rhs_evals: inv.rhs_evals,
        milliseconds: ms,
    })
}

/// Run the paper's case (or `opts.config`) end to end and write into `out_dir`:
/// `table2.md`, `inversion.md`, `comparison.md`, `summary.json`, and unless `no_figures`
/// `figure2.png`/`.svg` (stable inversion, law (25)) and `figure3.png`/`.svg` (input/output
/// linearisation).
///
/// # Errors
/// [`ReproduceError`].
pub fn reproduce(
    out_dir: &Path,
    opts: &ReproduceOptions,
) -> Result<ReproduceSummary, ReproduceError> {
    std::fs::create_dir_all(out_dir).map_err(|e| ReproduceError::Io {
        path: out_dir.display().to_string(),
        message: e.to_string(),
    })?;
    let cfg = &opts.config;
    let robot = cfg.robot()?;
    let mut files = Vec::new();

    let zd =
        ZeroDynamics::new(&robot, cfg.trajectory.y_start(), DEFAULT_HYPERBOLICITY_TOL)?.summary();
    write(out_dir.join("table2.md"), &tables::table2(&zd), &mut files)?;

    let inversions = vec![
        inversion_row(&robot, cfg, Method::Exact)?,
        inversion_row(&robot, cfg, Method::Paper)?,
    ];
    write(
        out_dir.join("inversion.md"),
        &tables::inversions(&inversions),
        &mut files,
    )?;

    let base: Scenario = cfg.scenario()?;
    let mut controllers = Vec::new();
    let mut figure2 = None;
    let mut figure3 = None;
    for kind in ControllerKind::ALL {
        let mut sc = base.clone();
        sc.solver.method = Method::Exact;
        let r = sc.run_with(kind, &mut NoObserver)?;
        controllers.push(ControllerRow {
            controller: kind.name().to_string(),
            metrics: r.sim.metrics,
        });
        match kind {
            ControllerKind::StableInversion => figure2 = Some(r),
            ControllerKind::IoLinearization => figure3 = Some(r),
            _ => {}
        }
    }
    let mut paper_sc = base.clone();
    paper_sc.solver.method = Method::Paper;
    let paper_run = paper_sc.run_with(ControllerKind::StableInversion, &mut NoObserver)?;
    controllers.push(ControllerRow {
        controller: "stable-inversion (paper's inverse)".to_string(),
        metrics: paper_run.sim.metrics,
    });
    let mut early = base.clone();
    early.solver.method = Method::Exact;
    early.simulation.t_start = early
        .simulation
        .t_start
        .min(cfg.solver.window_for(&cfg.trajectory)[0]);
    let from_t0 = early
        .run_with(ControllerKind::StableInversion, &mut NoObserver)?
        .sim
        .metrics;
    write(
        out_dir.join("comparison.md"),
        &tables::comparison(&controllers),
        &mut files,
    )?;

    if !opts.no_figures {
        if let Some(r) = &figure2 {
            let ud = r.inverse.as_ref().map(|inv| inv.sample(1e-3)).transpose()?;
            let fig = TrackingFigure {
                title: "Figure 2: tracking by stable inversion, law (25)",
                t: &r.sim.t,
                y: &r.sim.y,
                yd: &r.sim.yd,
                u: &r.sim.u,
                u_d: ud.as_ref().map(|s| (s.t.as_slice(), s.u.as_slice())),
            };
            files.extend(write_tracking_figure(out_dir, "figure2", &fig)?);
        }
        if let Some(r) = &figure3 {
            let fig = TrackingFigure {
                title: "Figure 3: tracking by input/output linearisation (reduced model)",
                t: &r.sim.t,
                y: &r.sim.y,
                yd: &r.sim.yd,
                u: &r.sim.u,
                u_d: None,
            };
            files.extend(write_tracking_figure(out_dir, "figure3", &fig)?);
        }
    }
    let mut summary = ReproduceSummary {
        zero_dynamics: zd,
        inversions,
        controllers,
        stable_inversion_from_t0: from_t0,
        files,
    };
    let json_path = out_dir.join("summary.json");
    summary.files.push(json_path.clone());
    let json = serde_json::to_string_pretty(&summary).map_err(|e| ReproduceError::Io {
        path: json_path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(&json_path, json).map_err(|e| ReproduceError::Io {
        path: json_path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(summary)
}
