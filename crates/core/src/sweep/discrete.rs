//! Sweeps of a discrete linear plant (`dt` or `discretize` in `[system]`): each variant is the
//! `[system]` table with coefficients changed (`num[i]`, `den[i]`, `A[i][j]`, `B[i]`, `C[i]`,
//! `D`, `gain`, as for a continuous linear plant), run sample by sample as `stinv simulate`
//! runs a discrete plant ([`DiscreteScenario::simulate_on`]): `u[k] = u_ff[k] + K (x_d[k] -
//! x[k])` with the configuration's gains, or open loop without them, from the variant's rest
//! at `y_d(t_start)`. The feedforward is the nominal model's stable inverse, computed once,
//! or with `reinvert` the variant's own.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use super::{Sweep, SweepError, SweepObserver, SweepResult, SweepRow, VariantSet};
use crate::config::Config;
use crate::plants::linear::DiscreteInverse;
use crate::reference::Trajectory;
use crate::scenario::{DiscreteRun, DiscreteScenario};
use crate::simulate::Metrics;

/// The nominal discrete plant and its inverse (none with `reinvert`).
#[derive(Debug, Clone)]
pub(super) struct Nominal {
    scenario: DiscreteScenario,
    inverse: Option<DiscreteInverse<Trajectory>>,
}

impl Nominal {
    /// The nominal problem of a discrete configuration; its inverse unless `reinvert`.
    ///
    /// # Errors
    /// [`SweepError::Config`] for an invalid configuration (a controller other than
    /// `stable-inversion` or `causal-inversion` among them); [`SweepError::Discrete`] (no
    /// variant index) for gains of the wrong length or when the nominal inverse fails.
    pub(super) fn new(config: &Config, reinvert: bool) -> Result<Self, SweepError> {
        let scenario =
            DiscreteScenario::from_config(config)?.ok_or_else(|| SweepError::Unsupported {
                reason: "dt is set but [system] is not a linear plant".into(),
            })?;
        // What would fail every variant alike, before any runs: gains of the wrong length.
        let n = scenario.plant.state_space().n();
        if let Some(g) = scenario.gains.as_ref().filter(|g| g.len() != n) {
            return Err(SweepError::Discrete {
                index: None,
                parameters: String::new(),
                source: Box::new(crate::plants::linear::LinearError::InvalidOption {
                    name: "gains (length)",
                    value: g.len() as f64,
                    reason: "need one gain per plant state",
                }),
            });
        }
        let inverse = if reinvert {
            None
        } else {
            Some(
                scenario
                    .plant
                    .invert(&scenario.trajectory, &scenario.options)
                    .map_err(|e| SweepError::Discrete {
                        index: None,
                        parameters: String::new(),
                        source: Box::new(e),
                    })?,
            )
        };
        Ok(Self { scenario, inverse })
    }
}

/// The metrics of a discrete run: `max_internal` is not measured for a discrete plant (NaN).
fn metrics(run: &DiscreteRun) -> Metrics {
    let final_abs_error = match (run.y.last(), run.yd.last()) {
        (Some(y), Some(yd)) => (y - yd).abs(),
        _ => f64::NAN,
    };
    Metrics {
        max_abs_error: run.max_error,
        rms_error: run.rms_error,
        final_abs_error,
        u_max: run.u_max,
        max_internal: f64::NAN,
        diverged: run.diverged_at.is_some(),
        diverged_at: run.diverged_at,
    }
}

impl Sweep {
    /// Every variant of `set` of the discrete plant `nominal`, in parallel.
    ///
    /// # Errors
    /// [`SweepError::Cancelled`] when the observer stops it.
    pub(super) fn run_discrete(
        &self,
        nominal: &Nominal,
        set: &VariantSet,
        observer: &dyn SweepObserver,
    ) -> Result<SweepResult, SweepError> {
        let total = set.len();
        let flag = AtomicBool::new(false);
        let done = AtomicUsize::new(0);
        let rows: Vec<Option<SweepRow>> = (0..total)
            .into_par_iter()
            .map(|k| {
                if flag.load(Ordering::Relaxed) || observer.cancelled() {
                    flag.store(true, Ordering::Relaxed);
                    return None;
                }
                let row = self.discrete_row(nominal, set, k);
                let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                if observer.variant_done(d, total).is_break() {
                    flag.store(true, Ordering::SeqCst);
                }
                Some(row)
            })
            .collect();
        let rows: Option<Vec<SweepRow>> = rows.into_iter().collect();
        match rows {
            Some(rows) if !flag.load(Ordering::SeqCst) => Ok(SweepResult {
                names: set.names().to_vec(),
                rows,
            }),
            _ => Err(SweepError::Cancelled {
                done: done.load(Ordering::SeqCst),
                total,
            }),
        }
    }

    /// Variant `k`'s row (a failed row when its plant is invalid or its run fails).
    fn discrete_row(&self, nominal: &Nominal, set: &VariantSet, k: usize) -> SweepRow {
        let index = set.first() + k;
        let values = set.rows()[k].clone();
        if let Err(e) = self.check_order(set, k) {
            return SweepRow::failed(index, values, e.to_string());
        }
        let cfg = self.variant_config(set, k);
        let plant = match cfg.discrete_plant() {
            Ok(Some(plant)) => plant,
            Ok(None) => {
                let e = SweepError::Unsupported {
                    reason: format!("variant {index} is not a discrete plant"),
                };
                return SweepRow::failed(index, values, e.to_string());
            }
            Err(source) => {
                let e = SweepError::Variant {
                    index,
                    parameters: set.describe(k),
                    source: Box::new(source),
                };
                return SweepRow::failed(index, values, e.to_string());
            }
        };
        let s = &nominal.scenario;
        let run = match &nominal.inverse {
            Some(inverse) => s.simulate_on(&plant, inverse),
            None => {
                // The variant's own inverse: the model is the plant.
                let own = DiscreteScenario {
                    plant: plant.clone(),
                    ..s.clone()
                };
                own.simulate()
            }
        };
        match run {
            Ok(run) => SweepRow::finished(index, values, metrics(&run)),
            Err(source) => {
                let e = SweepError::Discrete {
                    index: Some(index),
                    parameters: set.describe(k),
                    source: Box::new(source),
                };
                SweepRow::failed(index, values, e.to_string())
            }
        }
    }
}
