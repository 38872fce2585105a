//! `reproduce`: the paper's results end to end.
//!
//! Each inverse is computed once: the exact and the paper's inverse of the trajectory, on the
//! paper's window (the transition padded by 1 s) unless the configuration sets another; the
//! closed loops reuse them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use stinv::config::{ConfigError, SystemKind};
use stinv::inversion::{
    invert, InversionError, InversionOptions, Method, NoObserver, StableInverse,
};
use stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use stinv::plants::robot::{IoLinearization, RobotPlant};
use stinv::reference::{Reference, Trajectory};
use stinv::simulate::{
    simulate, CausalInversion, FeedbackOnly, Metrics, SimOptions, SimulationError, Tracking,
};
use stinv::zero_dynamics::{ZeroDynamics, ZeroDynamicsError, ZeroDynamicsSummary};
use stinv::Config;

use crate::figures::{write_tracking_figure, FigureError, TrackingFigure};
use crate::rows::{ControllerRow, InversionRow};
use crate::tables;

/// Errors of the reproduction. The wrapping variants keep the layer's error as their source
/// (not `transparent`), so that a front end finds it in the chain (the CLI's exit status).
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// Zero dynamics.
    #[error("{0}")]
    ZeroDynamics(#[from] ZeroDynamicsError),
    /// Inversion.
    #[error("{0}")]
    Inversion(#[from] InversionError),
    /// Simulation.
    #[error("{0}")]
    Simulation(#[from] SimulationError),
    /// Configuration.
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// Figures.
    #[error("{0}")]
    Figure(#[from] FigureError),
    /// The configuration is not the robot's: the paper's reproduction is about the robot.
    #[error("reproduce runs the paper's robot; this configuration's system is '{kind}' (use invert and simulate for it)")]
    NotTheRobot {
        /// The system's kind.
        kind: String,
    },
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
    /// The closed loop of Figure 2 started at the window start instead (pre-actuation
    /// included).
    pub stable_inversion_from_t0: Metrics,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Write `text` to `path` atomically (a temporary file beside it, renamed once complete).
fn write(path: PathBuf, text: &str, files: &mut Vec<PathBuf>) -> Result<(), ReproduceError> {
    let io = |e: std::io::Error| ReproduceError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(path.file_name().unwrap_or_default());
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let done = std::fs::write(&tmp, text).and_then(|()| std::fs::rename(&tmp, &path));
    if let Err(e) = done {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    files.push(path);
    Ok(())
}

type Inverse = StableInverse<RobotPlant, Trajectory>;

/// Invert with `method` and tabulate it.
fn inversion(
    robot: &RobotPlant,
    traj: &Trajectory,
    opts: &InversionOptions,
    method: Method,
) -> Result<(Inverse, InversionRow), ReproduceError> {
    let opts = InversionOptions { method, ..*opts };
    let start = Instant::now();
    let inv = invert(robot, traj, &opts, &mut NoObserver)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let row = InversionRow {
        method: method.name().to_string(),
        iterations: inv.iterations,
        termination: inv.termination.name().to_string(),
        replay_max_error: inv.replay_max_error.unwrap_or(f64::NAN),
        u_max: inv.u_max()?,
        rhs_evals: inv.rhs_evals,
        milliseconds: ms,
    };
    Ok((inv, row))
}

/// Run the paper's case (or `opts.config`) end to end and write into `out_dir`:
/// `table2.md`, `inversion.md`, `comparison.md`, `summary.json`, and unless `no_figures`
/// `figure2.png`/`.svg` (stable inversion, law (25)) and `figure3.png`/`.svg` (input/output
/// linearisation). Every file is written whole or not at all.
///
/// # Errors
/// [`ReproduceError`]; [`ReproduceError::NotTheRobot`] for another system.
pub fn reproduce(
    out_dir: &Path,
    opts: &ReproduceOptions,
) -> Result<ReproduceSummary, ReproduceError> {
    let cfg = &opts.config;
    if cfg.system.kind() != SystemKind::Robot {
        return Err(ReproduceError::NotTheRobot {
            kind: cfg.system.kind().name().to_string(),
        });
    }
    cfg.validate()?;
    std::fs::create_dir_all(out_dir).map_err(|e| ReproduceError::Io {
        path: out_dir.display().to_string(),
        message: e.to_string(),
    })?;
    let model_robot = cfg.robot(stinv::config::Role::Model)?;
    let model = model_robot.plant();
    let plant = cfg.robot(stinv::config::Role::Plant)?.plant();
    let traj = &cfg.trajectory()?;
    let mut files = Vec::new();

    let zd = ZeroDynamics::new(&model, traj.rest().0, DEFAULT_HYPERBOLICITY_TOL)?.summary(
        "robot",
        Some(model_robot.variant().name()),
        stinv::system::NormalForm::internal_names(&model),
    );
    write(out_dir.join("table2.md"), &tables::table2(&zd), &mut files)?;

    // The paper's window unless the configuration sets one.
    let mut solver = cfg.solver;
    if solver.window.is_none() && solver.padding.is_none() {
        solver.padding = Some(1.0);
    }
    let (exact, exact_row) = inversion(&model, traj, &solver, Method::Exact)?;
    let (paper, paper_row) = inversion(&model, traj, &solver, Method::Paper)?;
    let inversions = vec![exact_row, paper_row];
    write(
        out_dir.join("inversion.md"),
        &tables::inversions(&inversions),
        &mut files,
    )?;

    let sim = cfg.simulation.options([0.5, 3.0]);
    let gains = cfg.controller.pd_gains();
    let row = |controller: &str, metrics: &Metrics| ControllerRow {
        controller: controller.to_string(),
        metrics: metrics.clone(),
    };
    let figure2 = simulate(&plant, &mut Tracking::new(exact.clone(), gains), &sim)?;
    let mut pd =
        FeedbackOnly::new(model.clone(), traj.clone(), gains).map_err(SimulationError::from)?;
    let pd = simulate(&plant, &mut pd, &sim)?;
    let mut io = IoLinearization::new(model_robot, traj.clone(), &cfg.controller.poles)?;
    let figure3 = simulate(&plant, &mut io, &sim)?;
    let mut ci = CausalInversion::new(model.clone(), traj.clone(), gains);
    let causal = simulate(&plant, &mut ci, &sim)?;
    let paper_run = simulate(&plant, &mut Tracking::new(paper.clone(), gains), &sim)?;
    let controllers = vec![
        row("stable-inversion", &figure2.metrics),
        row("pd", &pd.metrics),
        row("io-linearization", &figure3.metrics),
        row("causal-inversion", &causal.metrics),
        row("stable-inversion (paper's inverse)", &paper_run.metrics),
    ];
    let early = SimOptions {
        t_start: sim.t_start.min(exact.t_start),
        ..sim.clone()
    };
    let from_t0 = simulate(&plant, &mut Tracking::new(exact.clone(), gains), &early)?.metrics;
    write(
        out_dir.join("comparison.md"),
        &tables::comparison(&controllers),
        &mut files,
    )?;

    if !opts.no_figures {
        let ud = exact.sample(1e-3)?;
        let fig = TrackingFigure {
            title: "Figure 2: tracking by stable inversion, law (25)",
            t: &figure2.t,
            y: &figure2.y,
            yd: &figure2.yd,
            u: &figure2.u,
            u_d: Some((ud.t.as_slice(), ud.u.as_slice())),
        };
        files.extend(write_tracking_figure(out_dir, "figure2", &fig)?);
        let fig = TrackingFigure {
            title: "Figure 3: tracking by input/output linearisation (reduced model)",
            t: &figure3.t,
            y: &figure3.y,
            yd: &figure3.yd,
            u: &figure3.u,
            u_d: None,
        };
        files.extend(write_tracking_figure(out_dir, "figure3", &fig)?);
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
    let mut ignored = Vec::new();
    write(json_path, &json, &mut ignored)?;
    Ok(summary)
}
