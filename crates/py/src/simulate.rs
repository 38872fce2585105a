//! Closed loops: a configuration's run (`simulate`, as `stinv simulate --config`), the run of
//! held systems (`System.simulate`), and the paper's reproduction (`reproduce`). Every run
//! releases the GIL and honours Ctrl-C.

use std::ops::ControlFlow;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::config::ControllerKind;
use stinv::inversion::{self, InversionOptions, IterationInfo};
use stinv::scenario::{DynSystem, MimoScenario, Scenario};

use crate::convert;
use crate::error::Result;

/// An observer that honours Ctrl-C (any pending Python signal): checked after every iteration
/// of an inversion and, at most every 20 ms, between the steps of a closed-loop run. The first
/// exception stops the run and is raised.
#[derive(Default)]
struct Interrupts {
    pending: Option<PyErr>,
    last: Option<std::time::Instant>,
}

impl Interrupts {
    fn check(&mut self) -> ControlFlow<()> {
        self.last = Some(std::time::Instant::now());
        Python::attach(|py| {
            if let Err(e) = py.check_signals() {
                self.pending = Some(e);
            }
        });
        if self.pending.is_some() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

impl inversion::Observer for Interrupts {
    fn observe(&mut self, _info: &IterationInfo) -> ControlFlow<()> {
        self.check()
    }

    fn tick(&mut self, _t: f64) -> ControlFlow<()> {
        match self.last {
            Some(last) if last.elapsed() < std::time::Duration::from_millis(20) => {
                ControlFlow::Continue(())
            }
            _ => self.check(),
        }
    }
}

/// Simulate the closed loop of the configuration (a dict shaped like the TOML file) with
/// `controller` (`stable-inversion`, `pd`, `io-linearization`, `causal-inversion`); returns a
/// dict of arrays (`t, y, y_d, u, x`) and metrics. Runs with the GIL released.
#[pyfunction]
#[pyo3(signature = (config=None, controller="stable-inversion"))]
pub fn simulate<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyDict>>,
    controller: &str,
) -> Result<Bound<'py, PyDict>> {
    let cfg = crate::config::config_from_dict(config)?;
    let kind: ControllerKind = controller.parse()?;
    if let Some(mut sc) = MimoScenario::from_config(&cfg)? {
        sc.controller.kind = kind;
        return run_mimo(py, &sc);
    }
    let scenario = Scenario::from_config(&cfg)?;
    run_scenario(py, &scenario, kind)
}

/// The closed loop `u = u_d + K (x_d - x)` of a plant with several inputs (GIL released):
/// a dict of `t`, `y`, `y_d`, `u` (each `N x m`), `x`, `x_d` (`N x n`), `gains` (`m x n`),
/// the names, and the metrics per output and per input.
pub fn run_mimo<'py>(py: Python<'py>, sc: &MimoScenario) -> Result<Bound<'py, PyDict>> {
    let run = py.detach(|| sc.simulate())?;
    let report = run.report(sc);
    let sim = &run.sim;
    let d = PyDict::new(py);
    d.set_item("controller", report.controller)?;
    d.set_item("feedback", report.feedback)?;
    d.set_item("system", report.system)?;
    d.set_item("t", convert::vector(py, sim.t.clone()))?;
    d.set_item("y", convert::matrix(py, &sim.y))?;
    d.set_item("y_d", convert::matrix(py, &sim.yd))?;
    d.set_item("u", convert::matrix(py, &sim.u))?;
    d.set_item("x", convert::matrix(py, &sim.x))?;
    d.set_item("x_d", convert::matrix(py, &sim.xd))?;
    d.set_item("gains", convert::matrix(py, &sim.gains))?;
    d.set_item("state_names", sim.state_names.clone())?;
    d.set_item("input_names", report.input_names.clone())?;
    d.set_item("output_names", report.output_names.clone())?;
    d.set_item("metrics", convert::to_py(py, &report.metrics)?)?;
    d.set_item("rhs_evals", report.rhs_evals)?;
    d.set_item("steps", report.steps)?;
    d.set_item("integrator", report.integrator)?;
    d.set_item("rtol", report.rtol)?;
    d.set_item("atol", report.atol)?;
    Ok(d)
}

/// The `solver`, `controller` and `simulation` dicts (shaped like the TOML tables) read and
/// validated.
fn sections(
    solver: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyAny>>,
    simulation: Option<&Bound<'_, PyAny>>,
) -> Result<(
    InversionOptions,
    stinv::config::ControllerConfig,
    stinv::config::SimulationSpec,
)> {
    let solver: InversionOptions = crate::config::section("solver", solver)?;
    solver.validate()?;
    let controller: stinv::config::ControllerConfig =
        crate::config::section("controller", controller)?;
    controller.validate()?;
    let simulation: stinv::config::SimulationSpec =
        crate::config::section("simulation", simulation)?;
    simulation.validate()?;
    Ok((solver, controller, simulation))
}

/// A [`MimoScenario`] of a held plant (`input_names`: its inputs' names, `None` for
/// `u_d_0, u_d_1, ..`): `trajectories` one per output, `solver`,
/// `controller_table` and `simulation` dicts shaped like the TOML tables.
pub fn mimo_held<'py>(
    py: Python<'py>,
    model: stinv::scenario::MimoModel,
    input_names: Option<Vec<String>>,
    trajectories: Vec<Bound<'py, PyAny>>,
    solver: Option<&Bound<'py, PyAny>>,
    controller_table: Option<&Bound<'py, PyAny>>,
    simulation: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyDict>> {
    let references = trajectories
        .iter()
        .map(convert::trajectory_arg)
        .collect::<Result<Vec<stinv::reference::Trajectory>>>()?;
    let (solver, controller, simulation) = sections(solver, controller_table, simulation)?;
    let sc = MimoScenario {
        model,
        references,
        solver,
        input_names,
        controller,
        simulation,
    };
    run_mimo(py, &sc)
}

/// The closed loop of `model` on `plant` (`None`: the model itself), both held systems
/// (compiled once, when they were made), tracking `trajectory` with `controller`. `solver`,
/// `controller_table` and `simulation` are dicts shaped like the TOML tables. Returns the dict
/// of [`simulate`].
#[allow(clippy::too_many_arguments)]
pub fn run_held<'py>(
    py: Python<'py>,
    model: Arc<dyn DynSystem>,
    plant: Option<Arc<dyn DynSystem>>,
    trajectory: &Bound<'py, PyAny>,
    solver: Option<&Bound<'py, PyAny>>,
    controller_table: Option<&Bound<'py, PyAny>>,
    simulation: Option<&Bound<'py, PyAny>>,
    controller: &str,
) -> Result<Bound<'py, PyDict>> {
    let kind: ControllerKind = controller.parse()?;
    let plant = plant.unwrap_or_else(|| Arc::clone(&model));
    let (solver, controller, simulation) = sections(solver, controller_table, simulation)?;
    let scenario = Scenario {
        model,
        plant,
        trajectory: convert::trajectory_arg(trajectory)?,
        solver,
        controller,
        simulation,
    };
    run_scenario(py, &scenario, kind)
}

/// Run a scenario with `kind` (GIL released, Ctrl-C honoured) and return the run as a dict.
pub fn run_scenario<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    kind: ControllerKind,
) -> Result<Bound<'py, PyDict>> {
    let mut interrupts = Interrupts::default();
    let result = py.detach(|| scenario.run_with(kind, &mut interrupts));
    if let Some(e) = interrupts.pending {
        return Err(e.into());
    }
    let result = result?;
    let sim = result.sim;
    let d = PyDict::new(py);
    let nx = sim.state_names.len();
    d.set_item("controller", kind.name())?;
    d.set_item("t", convert::vector(py, sim.t))?;
    d.set_item("y", convert::vector(py, sim.y))?;
    d.set_item("y_d", convert::vector(py, sim.yd))?;
    d.set_item("u", convert::vector(py, sim.u))?;
    d.set_item("x", convert::rows(py, &sim.x, nx))?;
    d.set_item("state_names", sim.state_names.clone())?;
    d.set_item("system", scenario.model.kind())?;
    d.set_item("metrics", convert::to_py(py, &sim.metrics)?)?;
    d.set_item("rhs_evals", sim.stats.rhs_evals)?;
    d.set_item("steps", sim.stats.accepted)?;
    d.set_item("integrator", sim.integrator.name())?;
    d.set_item("rtol", sim.tolerances.0)?;
    d.set_item("atol", sim.tolerances.1)?;
    if let Some(inv) = result.inverse {
        let summary = inv.summary();
        d.set_item("replay_max_error", summary.replay_max_error)?;
        d.set_item("iterations", summary.iterations)?;
    }
    Ok(d)
}

/// Reproduce the paper into `out_dir` (as `stinv reproduce`); returns the summary dict.
#[pyfunction]
#[pyo3(signature = (out_dir, config=None, no_figures=false))]
pub fn reproduce<'py>(
    py: Python<'py>,
    out_dir: std::path::PathBuf,
    config: Option<&Bound<'py, PyDict>>,
    no_figures: bool,
) -> Result<Bound<'py, PyAny>> {
    let config = crate::config::config_from_dict(config)?;
    let summary = py.detach(|| {
        stinv_report::reproduce(
            &out_dir,
            &stinv_report::ReproduceOptions { config, no_figures },
        )
    })?;
    convert::to_py(py, &summary)
}
