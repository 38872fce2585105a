//! Robustness studies at scale: one configuration (the nominal model, the reference, the
//! feedback) run on many plant variants, in parallel.
//!
//! A [`Sweep`] holds the configuration; a [`VariantSet`] the variants (parameter overrides of
//! the plant, as the `[plant] parameters` table would give them), from a full-factorial
//! [`Grid`] or a seeded [`MonteCarlo`] draw. Each variant is one closed loop fed the nominal
//! model's stable inverse, computed **once** for the whole sweep
//! ([`Scenario::run_reusing`]); with `reinvert` the inverse is recomputed for each variant
//! from the variant itself (model = plant), which separates the model error from what the
//! feedback leaves. Each variant gives one [`SweepRow`]: its index, its parameters and the
//! run's [`Metrics`].
//!
//! The variants run in parallel on the current rayon thread pool (every core by default;
//! `ThreadPool::install` to choose), and the rows come back in variant order. Each variant's
//! result depends on its parameters alone, and a Monte Carlo variant's parameters on the seed
//! and its index alone: the rows are the same whatever the thread count, and a set split into
//! [chunks](VariantSet::chunk) run separately (on the workers of a cluster) gives the same rows.
//!
//! Every bad input (an unknown parameter, an empty list, `sd < 0`, `lo > hi`, no samples, a
//! grid beyond [`MAX_VARIANTS`], a value making an invalid plant) is a [`SweepError`] naming
//! it, found before any run.
//!
//! ```
//! use stinv::sweep::{Grid, NoSweepObserver, Sweep};
//! use stinv::Config;
//!
//! let cfg = Config::from_toml_str(r#"
//!     [system]
//!     kind = "cart-pole"
//!     [trajectory]
//!     kind = "septic"
//!     t0 = 1.0
//!     tf = 2.5
//!     height = 0.5
//! "#)?;
//! let sweep = Sweep::new(cfg, false)?;
//! let grid = Grid::new(vec![("m_p".into(), vec![0.09, 0.1, 0.11])])?;
//! let result = sweep.run(&grid.variants(), &NoSweepObserver)?;
//! let e: Vec<f64> = result.rows.iter().map(|r| r.metrics.max_abs_error).collect();
//! assert!(e[1] < e[0] && e[1] < e[2]); // the nominal pole mass tracks best
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
pub mod rng;
mod variants;

pub use error::SweepError;
pub use variants::{
    linspace, parse_param, variants_of, Distribution, Grid, MonteCarlo, ParamSpec, VariantSet,
    MAX_VARIANTS,
};

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{Config, ControllerKind, Role, SystemKind};
use crate::inversion::{IterationInfo, Observer};
use crate::scenario::{system_from_config, DynInverse, DynSystem, Scenario};
use crate::simulate::{Metrics, SimulationError};

/// Receives a sweep's progress and may stop it. Called from the worker threads.
pub trait SweepObserver: Sync {
    /// Called after each finished variant with the number finished so far and the total;
    /// `ControlFlow::Break(())` stops the sweep ([`SweepError::Cancelled`]).
    fn variant_done(&self, done: usize, total: usize) -> ControlFlow<()>;

    /// Polled between the integration steps of every run: `true` stops the sweep (an
    /// interrupt flag). By default never.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Any closure `Fn(done, total)` observes and never stops the sweep.
impl<F: Fn(usize, usize) + Sync> SweepObserver for F {
    fn variant_done(&self, done: usize, total: usize) -> ControlFlow<()> {
        self(done, total);
        ControlFlow::Continue(())
    }
}

/// A progress closure that may stop the sweep: `CancellableSweep(|done, total| ..)`.
#[derive(Debug, Clone, Copy)]
pub struct CancellableSweep<F>(pub F);

impl<F: Fn(usize, usize) -> ControlFlow<()> + Sync> SweepObserver for CancellableSweep<F> {
    fn variant_done(&self, done: usize, total: usize) -> ControlFlow<()> {
        (self.0)(done, total)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSweepObserver;

impl SweepObserver for NoSweepObserver {
    fn variant_done(&self, _done: usize, _total: usize) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// One variant's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The variant's index (its position in the whole sweep).
    pub index: usize,
    /// Its parameter values, in the order of [`SweepResult::names`].
    pub values: Vec<f64>,
    /// The closed loop's metrics (`max_abs_error`, `rms_error`, `final_abs_error`, `u_max`,
    /// `diverged`, ..., as `simulate`'s).
    pub metrics: Metrics,
}

/// The rows of a sweep, in variant order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// The parameter names.
    pub names: Vec<String>,
    /// One row per variant.
    pub rows: Vec<SweepRow>,
}

/// A configuration swept over plant variants (see the module).
#[derive(Debug, Clone)]
pub struct Sweep {
    config: Config,
    template: Scenario,
    reinvert: bool,
}

/// The observer of one run inside a sweep: stops when the sweep is stopped.
struct Stop<'a> {
    flag: &'a AtomicBool,
    outer: &'a dyn SweepObserver,
}

impl Stop<'_> {
    fn check(&self) -> ControlFlow<()> {
        if self.flag.load(Ordering::Relaxed) || self.outer.cancelled() {
            self.flag.store(true, Ordering::Relaxed);
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

impl Observer for Stop<'_> {
    fn observe(&mut self, _info: &IterationInfo) -> ControlFlow<()> {
        self.check()
    }
    fn tick(&mut self, _t: f64) -> ControlFlow<()> {
        self.check()
    }
}

impl Sweep {
    /// The sweep of `config` (its `[plant]` overrides, if any, are the base every variant's
    /// parameters are set on); `reinvert` recomputes the inverse for every variant.
    ///
    /// # Errors
    /// [`SweepError::Config`] for an invalid configuration, [`SweepError::Unsupported`] for a
    /// linear plant (it takes no parameter overrides), [`SweepError::Nominal`] when the
    /// nominal model's window cannot be sized.
    pub fn new(config: Config, reinvert: bool) -> Result<Self, SweepError> {
        if config.system.kind() == SystemKind::Linear {
            return Err(SweepError::Unsupported {
                reason: "a linear plant takes no [plant] parameter overrides; sweep a mechanical, cart-pole or robot plant".into(),
            });
        }
        let mut template = Scenario::from_config(&config)?;
        if !reinvert {
            // The run's span is the nominal model's (its inverse's window): sized once here,
            // not once per variant.
            let opts = template
                .sim_options()
                .map_err(|e| SweepError::Nominal(Box::new(e)))?;
            template.simulation.t_start = Some(opts.t_start);
            template.simulation.t_end = Some(opts.t_end);
        }
        Ok(Self {
            config,
            template,
            reinvert,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Whether the inverse is recomputed for every variant.
    pub fn reinvert(&self) -> bool {
        self.reinvert
    }

    /// Variant `k` of `set` as a configuration: its parameters set in `[plant] parameters`
    /// (what `simulate` on that file runs).
    pub fn variant_config(&self, set: &VariantSet, k: usize) -> Config {
        let mut cfg = self.config.clone();
        for (name, value) in set.names().iter().zip(&set.rows()[k]) {
            cfg.plant.parameters.insert(name.clone(), *value);
        }
        cfg
    }

    /// Check every variant's plant parameters without building or running anything.
    ///
    /// # Errors
    /// [`SweepError::Variant`] naming the first invalid variant (an unknown parameter, a value
    /// the plant refuses).
    pub fn check(&self, set: &VariantSet) -> Result<(), SweepError> {
        (0..set.len()).into_par_iter().try_for_each(|k| {
            let cfg = self.variant_config(set, k);
            cfg.check_system(Role::Plant, false)
                .map_err(|source| SweepError::Variant {
                    index: set.first() + k,
                    parameters: set.describe(k),
                    source: Box::new(source),
                })
        })
    }

    /// Run every variant of `set` in parallel (the current rayon pool), reporting to
    /// `observer`.
    ///
    /// # Errors
    /// As [`check`](Self::check), before any run; [`SweepError::Nominal`] if the nominal
    /// inverse fails; [`SweepError::Run`] naming the variant whose run failed;
    /// [`SweepError::Cancelled`] when the observer stops it.
    pub fn run(
        &self,
        set: &VariantSet,
        observer: &dyn SweepObserver,
    ) -> Result<SweepResult, SweepError> {
        self.check(set)?;
        let total = set.len();
        let flag = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let kind = self.template.controller.kind;
        let cancelled = |done: &AtomicUsize| SweepError::Cancelled {
            done: done.load(Ordering::SeqCst),
            total,
        };
        let nominal: Option<Arc<dyn DynInverse>> = if !self.reinvert
            && kind == ControllerKind::StableInversion
        {
            let t = &self.template;
            let mut stop = Stop {
                flag: &flag,
                outer: observer,
            };
            match t.model.invert(&t.trajectory, &t.solver, &mut stop) {
                Ok(inv) => Some(inv),
                Err(_) if flag.load(Ordering::SeqCst) => return Err(cancelled(&done)),
                Err(e) => return Err(SweepError::Nominal(Box::new(SimulationError::Inversion(e)))),
            }
        } else {
            None
        };
        let results: Vec<Result<SweepRow, SweepError>> = (0..total)
            .into_par_iter()
            .map(|k| {
                if flag.load(Ordering::Relaxed) {
                    return Err(cancelled(&done));
                }
                let row = self.run_one(set, k, kind, nominal.as_ref(), &flag, observer);
                match &row {
                    Ok(_) => {
                        let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                        if observer.variant_done(d, total).is_break() {
                            flag.store(true, Ordering::SeqCst);
                        }
                    }
                    Err(_) => flag.store(true, Ordering::SeqCst),
                }
                row
            })
            .collect();
        let mut rows = Vec::with_capacity(total);
        let mut stopped = false;
        for r in results {
            match r {
                Ok(row) => rows.push(row),
                Err(SweepError::Cancelled { .. }) => stopped = true,
                Err(e) => return Err(e),
            }
        }
        if stopped {
            return Err(cancelled(&done));
        }
        Ok(SweepResult {
            names: set.names().to_vec(),
            rows,
        })
    }

    fn run_one(
        &self,
        set: &VariantSet,
        k: usize,
        kind: ControllerKind,
        nominal: Option<&Arc<dyn DynInverse>>,
        flag: &AtomicBool,
        observer: &dyn SweepObserver,
    ) -> Result<SweepRow, SweepError> {
        let index = set.first() + k;
        let cfg = self.variant_config(set, k);
        let plant: Arc<dyn DynSystem> =
            system_from_config(&cfg, Role::Plant).map_err(|source| SweepError::Variant {
                index,
                parameters: set.describe(k),
                source: Box::new(source),
            })?;
        let mut scenario = self.template.clone();
        if self.reinvert {
            scenario.model = Arc::clone(&plant);
        }
        scenario.plant = plant;
        let mut stop = Stop {
            flag,
            outer: observer,
        };
        match scenario.run_reusing(kind, nominal, &mut stop) {
            Ok(run) => Ok(SweepRow {
                index,
                values: set.rows()[k].clone(),
                metrics: run.sim.metrics,
            }),
            Err(_) if flag.load(Ordering::SeqCst) => Err(SweepError::Cancelled {
                done: 0,
                total: set.len(),
            }),
            Err(source) => Err(SweepError::Run {
                index,
                parameters: set.describe(k),
                source: Box::new(source),
            }),
        }
    }
}
