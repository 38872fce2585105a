//! Robustness studies at scale: one configuration (the nominal model, the reference, the
//! feedback) run on many plant variants, in parallel.
//!
//! A [`Sweep`] holds the configuration; a [`VariantSet`] the variants (parameter overrides of
//! the plant, as the `[plant] parameters` table would give them), from a full-factorial
//! [`Grid`] or a seeded [`MonteCarlo`] draw. Each variant is one closed loop fed the nominal
//! model's stable inverse, computed **once** for the whole sweep
//! ([`Scenario::run_reusing`]); with `reinvert` the inverse is recomputed for each variant
//! from the variant itself (model = plant), which separates the model error from what the
//! feedback leaves. Each variant gives one [`SweepRow`]: its index, its parameters, the
//! run's [`Metrics`] and its [`RowStatus`].
//!
//! A discrete linear plant (`dt` or `discretize`) is swept over the same coefficients and run
//! sample by sample, as `simulate` runs it (open loop, or with the configuration's gains). A
//! MIMO plant is refused: no closed loop takes one.
//!
//! A variant that fails never stops the sweep: a value the plant refuses (a negative mass), a
//! linear variant of another order ([`SweepError::Order`]: a vanishing `den[0]`) or a run that
//! fails (a re-inversion that does not converge) gives a row with the status
//! [`RowStatus::Failed`], the error's text in [`SweepRow::message`] (naming the variant's
//! index and values) and every metric NaN; the other rows are what they would be without it.
//! What concerns the whole sweep still stops it before any variant runs, with an error naming
//! the value: an invalid configuration, a parameter the plant does not have
//! ([`SweepError::UnknownParameter`]), a nominal inverse that fails ([`SweepError::Nominal`]),
//! what every variant would fail alike ([`SweepError::Setup`]: gains of the wrong length, an
//! invalid simulation option).
//!
//! The variants run in parallel on the current rayon thread pool (every core by default;
//! `ThreadPool::install` to choose), and the rows come back in variant order. Each variant's
//! result depends on its parameters alone, and a Monte Carlo variant's parameters on the seed
//! and its index alone: the rows are the same whatever the thread count, and a set split into
//! [chunks](VariantSet::chunk) run separately (on the workers of a cluster) gives the same rows.
//!
//! Every bad specification (an unknown parameter, an empty list, `sd < 0`, `lo > hi`, no
//! samples, a grid beyond [`MAX_VARIANTS`]) is a [`SweepError`] naming it, found before any
//! run; [`Sweep::check`] finds the variants whose values make an invalid plant, without
//! running anything.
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

mod discrete;
mod error;
mod linear;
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
use crate::inversion::{check_grid, uniform_grid, InversionError, IterationInfo, Observer};
use crate::reference::Reference;
use crate::scenario::{system_from_config, DynInverse, DynSystem, Prepared, Scenario};
use crate::simulate::{
    lqr_gains, FeedbackSpec, FeedforwardTable, Metrics, SimOptions, SimulationError,
};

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

/// How a variant's run ended: the `status` column of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RowStatus {
    /// The run went to the end without diverging.
    Ok,
    /// The run diverged ([`Metrics::diverged`]); its metrics cover the run up to then.
    Diverged,
    /// The variant could not be run (an invalid plant, a failed run or re-inversion): its
    /// metrics are NaN and [`SweepRow::message`] says why.
    Failed,
}

impl RowStatus {
    /// The name written in the `status` column: `ok`, `diverged` or `failed`.
    pub fn name(self) -> &'static str {
        match self {
            RowStatus::Ok => "ok",
            RowStatus::Diverged => "diverged",
            RowStatus::Failed => "failed",
        }
    }
}

impl std::fmt::Display for RowStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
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
    /// `diverged`, ..., as `simulate`'s). For a [failed](RowStatus::Failed) row every float
    /// is NaN, `diverged` is `false` and `diverged_at` is `None`.
    pub metrics: Metrics,
    /// How the run ended.
    pub status: RowStatus,
    /// For a failed row, the error's text (naming the variant's index and values); empty
    /// otherwise.
    pub message: String,
}

impl SweepRow {
    /// The row of a run that went to the end (or diverged: the status follows
    /// `metrics.diverged`).
    pub fn finished(index: usize, values: Vec<f64>, metrics: Metrics) -> Self {
        let status = if metrics.diverged {
            RowStatus::Diverged
        } else {
            RowStatus::Ok
        };
        Self {
            index,
            values,
            metrics,
            status,
            message: String::new(),
        }
    }

    /// The row of a variant that could not be run: NaN metrics and `message`.
    pub fn failed(index: usize, values: Vec<f64>, message: String) -> Self {
        Self {
            index,
            values,
            metrics: Metrics {
                max_abs_error: f64::NAN,
                rms_error: f64::NAN,
                final_abs_error: f64::NAN,
                u_max: f64::NAN,
                max_internal: f64::NAN,
                diverged: false,
                diverged_at: None,
            },
            status: RowStatus::Failed,
            message,
        }
    }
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
    reinvert: bool,
    engine: Engine,
}

/// How a sweep's variants run: closed loops in continuous time, or sample by sample.
#[derive(Debug, Clone)]
enum Engine {
    Continuous(Box<Continuous>),
    Discrete(Box<discrete::Nominal>),
}

/// What the continuous variants share.
#[derive(Debug, Clone)]
struct Continuous {
    template: Scenario,
    /// The run's options, shared by every variant (`None` with `reinvert`: each variant's
    /// inverse has its own window).
    options: Option<SimOptions>,
    /// The generic controllers' feedback, designed once on the nominal model (the LQR gains
    /// as `Gains`) unless `reinvert` designs it on each variant.
    feedback: FeedbackSpec,
}

/// The largest [`FeedforwardTable`] a sweep keeps, in numbers (32 MB).
const MAX_TABLE: usize = 4 << 20;

/// What every variant's run shares.
#[derive(Clone, Copy)]
struct Shared<'a> {
    kind: ControllerKind,
    nominal: Option<&'a Arc<dyn DynInverse>>,
    table: Option<&'a FeedforwardTable>,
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
    /// What every variant shares is prepared and checked here, once: the run's options (the
    /// nominal model's window) and the feedback (the LQR design on the nominal model, unless
    /// `reinvert`). An error there would fail every variant alike, so it stops the sweep
    /// before any run instead of giving a failed row per variant.
    ///
    /// # Errors
    /// [`SweepError::Config`] for an invalid configuration (a MIMO plant among them: no
    /// closed loop takes one), [`SweepError::Nominal`] when the nominal model's window cannot
    /// be sized, [`SweepError::Discrete`] when a discrete plant's nominal inverse fails, [`SweepError::Setup`] for what would fail every variant: an invalid simulation
    /// option (an `x0` of the wrong length among them), controller gains or LQR weights of the
    /// wrong length for the plant, an LQR design without a stabilising solution.
    pub fn new(config: Config, reinvert: bool) -> Result<Self, SweepError> {
        if config.system.dt().is_some() {
            let engine = Engine::Discrete(Box::new(discrete::Nominal::new(&config, reinvert)?));
            return Ok(Self {
                config,
                reinvert,
                engine,
            });
        }
        let mut template = Scenario::from_config(&config)?;
        let setup = |e: SimulationError| SweepError::Setup(Box::new(e));
        // The run's span is the nominal model's (its inverse's window): sized once here, not
        // once per variant (with `reinvert`, each variant sizes its own).
        let opts = template
            .sim_options()
            .map_err(|e| SweepError::Nominal(Box::new(e)))?;
        opts.validate().map_err(setup)?;
        let states = template.model.state_dim();
        if let Some(x0) = &opts.x0 {
            if x0.len() != states {
                return Err(setup(SimulationError::StateLength {
                    got: x0.len(),
                    states,
                }));
            }
        }
        let kind = template.controller.kind;
        let mut feedback = template.feedback_spec();
        let generic = kind != ControllerKind::IoLinearization
            && !(template.model.robot().is_some() && template.controller.gains.is_none());
        if generic {
            match &feedback {
                FeedbackSpec::Gains(g) if g.len() != states => {
                    return Err(setup(SimulationError::GainLength {
                        got: g.len(),
                        states,
                    }))
                }
                FeedbackSpec::Lqr { q, .. } if !q.is_empty() && q.len() != states => {
                    return Err(setup(SimulationError::GainLength {
                        got: q.len(),
                        states,
                    }))
                }
                FeedbackSpec::Lqr { q, r } if !reinvert => {
                    // The design every variant's loop uses (the model is the nominal one):
                    // the same numbers as `lqr_at_rest` on it, computed once.
                    let (a, b, _, _) = template
                        .model
                        .rest_linearisation(template.trajectory.rest().0)
                        .map_err(|e| setup(SimulationError::System(e)))?;
                    feedback = FeedbackSpec::Gains(lqr_gains(&a, &b, q, *r).map_err(setup)?);
                }
                _ => {}
            }
        }
        let options = if reinvert {
            None
        } else {
            template.simulation.t_start = Some(opts.t_start);
            template.simulation.t_end = Some(opts.t_end);
            Some(opts)
        };
        Ok(Self {
            config,
            reinvert,
            engine: Engine::Continuous(Box::new(Continuous {
                template,
                options,
                feedback,
            })),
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
    /// (what `simulate` on that file runs). A continuous linear plant takes no `[plant]`
    /// overrides: its variant is the `[system]` table with the coefficients changed (`num[i]`,
    /// `den[i]`, `A[i][j]`, `B[i]`, `C[i]`, `D`, and `gain`, a factor on the output), which
    /// that file would also take as its model.
    pub fn variant_config(&self, set: &VariantSet, k: usize) -> Config {
        let mut cfg = self.config.clone();
        if let Some(section) = self.config.system.linear() {
            let varied = linear::with_coefficients(section, set.names(), &set.rows()[k]);
            cfg.system = crate::config::SystemSpec::Linear(varied);
            return cfg;
        }
        for (name, value) in set.names().iter().zip(&set.rows()[k]) {
            cfg.plant.parameters.insert(name.clone(), *value);
        }
        cfg
    }

    /// The role under which a variant configuration's plant is built and checked (a linear
    /// variant is its `[system]` table, the model's).
    fn plant_role(&self) -> Role {
        if self.config.system.linear().is_some() {
            Role::Model
        } else {
            Role::Plant
        }
    }

    /// The names of the plant's parameters a sweep may vary and their description (`None`:
    /// any name, the plant checks it).
    fn parameter_names(&self) -> Option<(Vec<String>, String)> {
        let own = |names: &[&str]| {
            let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
            let describe = names.join(", ");
            Some((names, describe))
        };
        match self.config.system.kind() {
            SystemKind::Robot => own(&crate::plants::robot::PARAMETER_NAMES),
            SystemKind::CartPole => own(&crate::plants::cartpole::CART_POLE_PARAMETERS),
            SystemKind::Mechanical => self.config.system.parameters().map(|p| {
                let names: Vec<String> = p.keys().cloned().collect();
                let describe = names.join(", ");
                (names, describe)
            }),
            SystemKind::Linear => self.config.system.linear().map(linear::coefficient_names),
        }
    }

    /// Check that the plant has every parameter of `set` (whatever the values).
    ///
    /// # Errors
    /// [`SweepError::UnknownParameter`] naming the first parameter it does not have.
    pub fn check_names(&self, set: &VariantSet) -> Result<(), SweepError> {
        let Some((known, describe)) = self.parameter_names() else {
            return Ok(());
        };
        match set.names().iter().find(|n| !known.contains(n)) {
            Some(name) => Err(SweepError::UnknownParameter {
                name: name.clone(),
                system: self.config.system.kind().to_string(),
                known: describe,
            }),
            None => Ok(()),
        }
    }

    /// Check every variant's plant parameters without building or running anything (a
    /// pre-flight: [`run`](Self::run) does not call it, it gives such a variant a failed row).
    ///
    /// # Errors
    /// As [`check_names`](Self::check_names); [`SweepError::Variant`] naming the first invalid
    /// variant (a value the plant refuses); [`SweepError::Order`] for a linear variant of
    /// another order than the nominal plant's (a vanishing `den[0]`).
    pub fn check(&self, set: &VariantSet) -> Result<(), SweepError> {
        self.check_names(set)?;
        (0..set.len()).into_par_iter().try_for_each(|k| {
            self.check_order(set, k)?;
            let cfg = self.variant_config(set, k);
            cfg.check_system(self.plant_role(), false)
                .map_err(|source| SweepError::Variant {
                    index: set.first() + k,
                    parameters: set.describe(k),
                    source: Box::new(source),
                })
        })
    }

    /// Run every variant of `set` in parallel (the current rayon pool), reporting to
    /// `observer`. A variant that cannot be run (a value the plant refuses, a failed run)
    /// gives a [failed](RowStatus::Failed) row and the others go on (see the module).
    ///
    /// # Errors
    /// As [`check_names`](Self::check_names), before any run; [`SweepError::Nominal`] if the
    /// nominal inverse fails; [`SweepError::Cancelled`] when the observer stops it.
    pub fn run(
        &self,
        set: &VariantSet,
        observer: &dyn SweepObserver,
    ) -> Result<SweepResult, SweepError> {
        self.check_names(set)?;
        let c = match &self.engine {
            Engine::Continuous(c) => c,
            Engine::Discrete(d) => return self.run_discrete(d, set, observer),
        };
        let total = set.len();
        let flag = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let kind = c.template.controller.kind;
        let cancelled = |done: &AtomicUsize| SweepError::Cancelled {
            done: done.load(Ordering::SeqCst),
            total,
        };
        let nominal: Option<Arc<dyn DynInverse>> = if !self.reinvert
            && kind == ControllerKind::StableInversion
        {
            let t = &c.template;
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
        // The nominal inverse at the output grid, which every variant's run reads.
        let table = match (&nominal, &c.options) {
            (Some(inv), Some(opts)) => Self::table(c, inv.as_ref(), opts)?,
            _ => None,
        };
        // `None`: stopped (the observer or an interrupt); a failed variant is a row.
        let results: Vec<Option<SweepRow>> = (0..total)
            .into_par_iter()
            .map(|k| {
                if flag.load(Ordering::Relaxed) {
                    return None;
                }
                let shared = Shared {
                    kind,
                    nominal: nominal.as_ref(),
                    table: table.as_ref(),
                };
                let row = self.run_one(c, set, k, &shared, &flag, observer)?;
                let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                if observer.variant_done(d, total).is_break() {
                    flag.store(true, Ordering::SeqCst);
                }
                Some(row)
            })
            .collect();
        let rows: Option<Vec<SweepRow>> = results.into_iter().collect();
        match rows {
            Some(rows) if !flag.load(Ordering::SeqCst) => Ok(SweepResult {
                names: set.names().to_vec(),
                rows,
            }),
            _ => Err(cancelled(&done)),
        }
    }

    /// The nominal inverse sampled at the output grid of `opts` (`None` for a grid too large
    /// to keep: the runs then evaluate the inverse there themselves).
    ///
    /// # Errors
    /// [`SweepError::Nominal`] where the nominal inverse cannot be evaluated on the grid.
    fn table(
        c: &Continuous,
        inverse: &dyn DynInverse,
        opts: &SimOptions,
    ) -> Result<Option<FeedforwardTable>, SweepError> {
        let nominal = |e: InversionError| SweepError::Nominal(Box::new(e.into()));
        let points = check_grid(opts.t_start, opts.t_end, opts.dt).map_err(nominal)? + 1;
        let states = c.template.model.state_dim();
        if points.saturating_mul(states + 2) > MAX_TABLE {
            return Ok(None);
        }
        let grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).map_err(nominal)?;
        FeedforwardTable::sample(inverse, &grid)
            .map(Some)
            .map_err(nominal)
    }

    /// A linear variant must keep the nominal plant's order.
    ///
    /// # Errors
    /// [`SweepError::Order`] naming the vanishing coefficient.
    fn check_order(&self, set: &VariantSet, k: usize) -> Result<(), SweepError> {
        let Some(nominal) = self.config.system.linear() else {
            return Ok(());
        };
        let varied = linear::with_coefficients(nominal, set.names(), &set.rows()[k]);
        match linear::order_change(nominal, &varied) {
            Some(reason) => Err(SweepError::Order {
                index: set.first() + k,
                parameters: set.describe(k),
                reason,
            }),
            None => Ok(()),
        }
    }

    /// Variant `k`'s row; `None` when the sweep was stopped during its run.
    fn run_one(
        &self,
        c: &Continuous,
        set: &VariantSet,
        k: usize,
        shared: &Shared<'_>,
        flag: &AtomicBool,
        observer: &dyn SweepObserver,
    ) -> Option<SweepRow> {
        let Shared {
            kind,
            nominal,
            table,
        } = *shared;
        let index = set.first() + k;
        let values = set.rows()[k].clone();
        if let Err(e) = self.check_order(set, k) {
            return Some(SweepRow::failed(index, values, e.to_string()));
        }
        let cfg = self.variant_config(set, k);
        let plant: Arc<dyn DynSystem> = match system_from_config(&cfg, self.plant_role()) {
            Ok(plant) => plant,
            Err(source) => {
                let e = SweepError::Variant {
                    index,
                    parameters: set.describe(k),
                    source: Box::new(source),
                };
                return Some(SweepRow::failed(index, values, e.to_string()));
            }
        };
        let mut scenario = c.template.clone();
        if self.reinvert {
            scenario.model = Arc::clone(&plant);
        }
        scenario.plant = plant;
        let mut stop = Stop {
            flag,
            outer: observer,
        };
        let opts = match &c.options {
            Some(opts) => opts.clone(),
            None => match scenario.sim_options() {
                Ok(opts) => opts,
                Err(source) => {
                    let e = SweepError::Run {
                        index,
                        parameters: set.describe(k),
                        source: Box::new(source),
                    };
                    return Some(SweepRow::failed(index, values, e.to_string()));
                }
            },
        };
        let prepared = Prepared {
            options: &opts,
            feedback: &c.feedback,
            record: false,
            table,
        };
        match scenario.run_prepared(kind, nominal, &prepared, &mut stop) {
            Ok(run) => Some(SweepRow::finished(index, values, run.sim.metrics)),
            Err(_) if flag.load(Ordering::SeqCst) => None,
            Err(source) => {
                let e = SweepError::Run {
                    index,
                    parameters: set.describe(k),
                    source: Box::new(source),
                };
                Some(SweepRow::failed(index, values, e.to_string()))
            }
        }
    }
}
