//! Sweeps: the variants drawn in Rust (`sweep_variants`, on the client), then run in parallel
//! (`sweep_run`, locally or one chunk per Dask task). Conversions and delegation only.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stinv::sweep::{variants_of, ParamSpec, Sweep, SweepObserver, VariantSet};

use crate::convert;
use crate::error::{Error, Result};

/// The variants of `plant`, a dict `{name: [values..]}` (a grid, the first name varying
/// slowest) or `{name: {"kind": "normal", "mean": .., "sd": ..}}` (Monte Carlo of `samples`,
/// seeded): `(names, values)` with `values` an `(n, len(names))` array.
#[pyfunction]
#[pyo3(signature = (plant, samples=None, seed=0))]
pub fn sweep_variants<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyDict>,
    samples: Option<usize>,
    seed: u64,
) -> Result<(Vec<String>, Bound<'py, PyArray2<f64>>)> {
    let mut specs = Vec::with_capacity(plant.len());
    for (key, value) in plant.iter() {
        let name: String = key
            .extract()
            .map_err(|_| Error::type_error(format!("plant: keys must be str, got {key}")))?;
        let json = convert::to_json(&name, &value)?;
        let spec: ParamSpec = serde_json::from_value(json).map_err(|e| {
            Error::from(stinv::sweep::SweepError::Parse {
                spec: format!("{name} = {value}"),
                reason: format!("expected a list of numbers or a distribution ({e})"),
            })
        })?;
        specs.push((name, spec));
    }
    let set = variants_of(specs, samples, seed)?;
    let width = set.names().len();
    Ok((set.names().to_vec(), convert::rows(py, set.rows(), width)))
}

/// Progress and interrupts of a sweep running on another thread: the calling (main) thread
/// polls Python's signals and the progress callback, and sets `cancel`.
#[derive(Default)]
struct Shared {
    cancel: AtomicBool,
    done: AtomicUsize,
}

impl SweepObserver for Shared {
    fn variant_done(&self, done: usize, _total: usize) -> ControlFlow<()> {
        self.done.fetch_max(done, Ordering::SeqCst);
        if self.cancel.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Run the variants `values` (rows, one per variant, numbered from `first`) of the parameters
/// `names` on the configuration `config` (a dict shaped like the TOML file), in parallel, the
/// GIL released; `progress(done, total)` is called on this thread. Returns a dict of columns:
/// `index`, `names`, `values`, the metrics (NaN for a failed variant), `status` (`ok`,
/// `diverged`, `failed`) and `message` (a failed variant's error, else empty).
#[pyfunction]
#[pyo3(signature = (config, names, values, first=0, reinvert=false, progress=None))]
pub fn sweep_run<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    names: Vec<String>,
    values: PyReadonlyArray2<'py, f64>,
    first: usize,
    reinvert: bool,
    progress: Option<Py<PyAny>>,
) -> Result<Bound<'py, PyDict>> {
    if let Some(cb) = &progress {
        if !cb.bind(py).is_callable() {
            return Err(Error::type_error("progress must be callable or None"));
        }
    }
    let cfg = crate::config::config_from_dict(Some(config))?;
    let rows: Vec<Vec<f64>> = values
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect();
    let set = VariantSet::new(names, rows, first)?;
    let sweep = Sweep::new(cfg, reinvert)?;
    let shared = Shared::default();
    let total = set.len();
    let mut pending: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(|| sweep.run(&set, &shared));
            let mut shown = 0usize;
            while !worker.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(20));
                Python::attach(|py| {
                    if pending.is_some() {
                        return;
                    }
                    let done = shared.done.load(Ordering::SeqCst);
                    if let Some(cb) = progress.as_ref().filter(|_| done != shown) {
                        shown = done;
                        if let Err(e) = cb.call1(py, (done, total)) {
                            pending = Some(e);
                        }
                    }
                    if pending.is_none() {
                        if let Err(e) = py.check_signals() {
                            pending = Some(e);
                        }
                    }
                    if pending.is_some() {
                        shared.cancel.store(true, Ordering::SeqCst);
                    }
                });
            }
            worker.join()
        })
    });
    if let Some(e) = pending {
        return Err(e.into());
    }
    let result = result.map_err(|_| {
        Error::new(
            crate::error::Kind::Numerical,
            "a sweep worker thread panicked",
        )
    })??;
    let d = PyDict::new(py);
    let index: Vec<i64> = result.rows.iter().map(|r| r.index as i64).collect();
    let values: Vec<Vec<f64>> = result.rows.iter().map(|r| r.values.clone()).collect();
    d.set_item("index", PyArray1::from_vec(py, index))?;
    d.set_item("names", result.names.clone())?;
    d.set_item("values", convert::rows(py, &values, result.names.len()))?;
    let column = |f: fn(&stinv::simulate::Metrics) -> f64| -> Vec<f64> {
        result.rows.iter().map(|r| f(&r.metrics)).collect()
    };
    d.set_item(
        "max_abs_error",
        convert::vector(py, column(|m| m.max_abs_error)),
    )?;
    d.set_item("rms_error", convert::vector(py, column(|m| m.rms_error)))?;
    d.set_item(
        "final_abs_error",
        convert::vector(py, column(|m| m.final_abs_error)),
    )?;
    d.set_item("u_max", convert::vector(py, column(|m| m.u_max)))?;
    d.set_item(
        "max_internal",
        convert::vector(py, column(|m| m.max_internal)),
    )?;
    let diverged: Vec<bool> = result.rows.iter().map(|r| r.metrics.diverged).collect();
    d.set_item("diverged", PyArray1::from_vec(py, diverged))?;
    let status: Vec<&str> = result.rows.iter().map(|r| r.status.name()).collect();
    d.set_item("status", status)?;
    let message: Vec<&str> = result.rows.iter().map(|r| r.message.as_str()).collect();
    d.set_item("message", message)?;
    Ok(d)
}
