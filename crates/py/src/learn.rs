//! Learning on the true plant: `learn_run` converts the configuration and the options, runs
//! [`stinv::learn::Learning`] with the GIL released (Ctrl-C stops it) and returns the columns.
//! Conversions and delegation only.

use std::ops::ControlFlow;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::inversion::{IterationInfo, Observer};
use stinv::learn::{LearnOptions, Learning, LinearisationKind};

use crate::convert;
use crate::error::Result;

/// Polls Python's signals every so many integration steps (the GIL taken briefly); a pending
/// `KeyboardInterrupt` stops the run and is raised afterwards.
#[derive(Default)]
struct Signals {
    ticks: usize,
    pending: Option<PyErr>,
}

impl Signals {
    fn poll(&mut self) -> ControlFlow<()> {
        if self.pending.is_some() {
            return ControlFlow::Break(());
        }
        self.ticks += 1;
        if self.ticks % 512 != 0 {
            return ControlFlow::Continue(());
        }
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.pending = Some(e);
                ControlFlow::Break(())
            }
        }
    }
}

impl Observer for Signals {
    fn observe(&mut self, _info: &IterationInfo) -> ControlFlow<()> {
        self.poll()
    }
    fn tick(&mut self, _t: f64) -> ControlFlow<()> {
        self.poll()
    }
}

/// Learn the feedforward of `config` (a dict shaped like the TOML file, its `[plant]` the true
/// plant) over at most `trials` updates, the learning filter linearised `linearisation`
/// (`"rest"` or `"trajectory"`). Returns a dict: per trial `trial`, `max_abs_error`,
/// `rms_error`, `u_max`, `diverged`; `best`, `stop`; the best trial's `t`, `u`, `y`, `yd`.
#[pyfunction]
#[pyo3(signature = (config, trials=10, tol=0.01, feedback=true, linearisation="rest"))]
pub fn learn_run<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    trials: usize,
    tol: f64,
    feedback: bool,
    linearisation: &str,
) -> Result<Bound<'py, PyDict>> {
    let cfg = crate::config::config_from_dict(Some(config))?;
    let options = LearnOptions {
        trials,
        tol,
        feedback,
        linearisation: LinearisationKind::parse(linearisation)?,
    };
    let learning = Learning::from_config(&cfg, options)?;
    let mut signals = Signals::default();
    let result = py.detach(|| learning.run(&mut signals));
    if let Some(e) = signals.pending {
        return Err(e.into());
    }
    let result = result?;
    let d = PyDict::new(py);
    let column = |f: fn(&stinv::learn::TrialError) -> f64| -> Vec<f64> {
        result.trials.iter().map(f).collect()
    };
    let trial: Vec<i64> = result.trials.iter().map(|t| t.trial as i64).collect();
    d.set_item("trial", PyArray1::from_vec(py, trial))?;
    d.set_item(
        "max_abs_error",
        convert::vector(py, column(|t| t.max_abs_error)),
    )?;
    d.set_item("rms_error", convert::vector(py, column(|t| t.rms_error)))?;
    d.set_item("u_max", convert::vector(py, column(|t| t.u_max)))?;
    let diverged: Vec<bool> = result.trials.iter().map(|t| t.diverged).collect();
    d.set_item("diverged", PyArray1::from_vec(py, diverged))?;
    d.set_item("best", result.best)?;
    d.set_item("stop", result.stop.name())?;
    d.set_item("t", convert::vector(py, result.t.clone()))?;
    d.set_item("u", convert::vector(py, result.u.clone()))?;
    d.set_item("y", convert::vector(py, result.y.clone()))?;
    d.set_item("yd", convert::vector(py, result.yd.clone()))?;
    Ok(d)
}
