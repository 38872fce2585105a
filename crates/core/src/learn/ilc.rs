//! The learning loop on a configuration's true plant.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{Correction, LearnError};
use crate::config::{Config, ControllerKind};
use crate::inversion::{InversionOptions, NoObserver, Observer};
use crate::plants::linear::{LinearPlant, StateSpace};
use crate::reference::{Reference, SampledReference, Trajectory};
use crate::scenario::{DynInverse, Scenario};
use crate::simulate::{FeedbackSpec, SimOptions, SimulationError};

/// The most trials one learning run takes.
pub const MAX_TRIALS: usize = 1000;

/// The relative step of the trajectory linearisation's central difference: the output is
/// perturbed by `eps max |E| = STEP * max(max |y_d - y_d(t_start)|, max |E|)` (see
/// [`LinearisationKind::Trajectory`]).
pub const TRAJECTORY_STEP: f64 = 1e-3;

/// The learning filter `L`: the stable inverse of which linearisation of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearisationKind {
    /// The model's linearisation at rest at `y_d(t_start)` (a linear time-invariant plant):
    /// one linear inversion per update.
    #[default]
    Rest,
    /// The model's linearisation along the desired trajectory `(x_d, u_d)` (time-varying):
    /// `L E = d/d eps Inv(y_d + eps E)` at `eps = 0`, the directional derivative of the
    /// model's exact stable inverse, by the central difference
    /// `(Inv(y_d + eps E) - Inv(y_d - eps E)) / (2 eps)`. The step is scale-aware: the output is
    /// perturbed by [`TRAJECTORY_STEP`] times the larger of the motion's size and `max |E|`,
    /// so the truncation error is about `1e-6` of the correction relative to the model's
    /// nonlinearity (`O(eps^2)`), and the inversions run at a tolerance of at most `1e-10` where
    /// the model's inversion reaches it (else at its own), so their error is `1e-7` of it or
    /// `tol / 1e-3` of the motion. Two inversions of the nonlinear model per update.
    Trajectory,
}

impl LinearisationKind {
    /// `rest` or `trajectory`.
    pub fn name(self) -> &'static str {
        match self {
            LinearisationKind::Rest => "rest",
            LinearisationKind::Trajectory => "trajectory",
        }
    }

    /// The kind named `rest` or `trajectory`.
    ///
    /// # Errors
    /// [`LearnError::InvalidChoice`] naming the text.
    pub fn parse(text: &str) -> Result<Self, LearnError> {
        match text {
            "rest" => Ok(LinearisationKind::Rest),
            "trajectory" => Ok(LinearisationKind::Trajectory),
            other => Err(LearnError::InvalidChoice {
                name: "linearisation",
                value: other.to_string(),
                choices: "rest, trajectory",
            }),
        }
    }
}

/// How the learning runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearnOptions {
    /// The number of learning updates (trial 0 is the nominal inverse, so at most
    /// `trials + 1` runs). Default 10; 1 to [`MAX_TRIALS`].
    pub trials: usize,
    /// Stop when a trial's max error falls by less than this fraction of the previous trial's
    /// (or rises). Default `0.01`; in `[0, 1)`.
    pub tol: f64,
    /// Keep the configuration's feedback (`true`, the default) or run open loop (the
    /// feedforward alone: only for a stable plant).
    pub feedback: bool,
    /// The learning filter's linearisation (default [`LinearisationKind::Rest`]).
    #[serde(default)]
    pub linearisation: LinearisationKind,
}

impl Default for LearnOptions {
    fn default() -> Self {
        Self {
            trials: 10,
            tol: 0.01,
            feedback: true,
            linearisation: LinearisationKind::Rest,
        }
    }
}

impl LearnOptions {
    /// Check the options.
    ///
    /// # Errors
    /// [`LearnError::InvalidOption`] naming the option and its value.
    pub fn validate(&self) -> Result<(), LearnError> {
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return Err(LearnError::InvalidOption {
                name: "trials",
                value: self.trials as f64,
                reason: "must be between 1 and 1000",
            });
        }
        if !(self.tol.is_finite() && (0.0..1.0).contains(&self.tol)) {
            return Err(LearnError::InvalidOption {
                name: "tol",
                value: self.tol,
                reason: "must be finite and in [0, 1)",
            });
        }
        Ok(())
    }
}

/// Why the learning stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The max error fell by less than `tol` (relative) or rose.
    Stalled,
    /// `trials` updates were made.
    TrialCap,
    /// The last trial's closed loop diverged.
    Diverged,
}

impl StopReason {
    /// `stalled`, `trial-cap` or `diverged`.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Stalled => "stalled",
            StopReason::TrialCap => "trial-cap",
            StopReason::Diverged => "diverged",
        }
    }
}

/// The tracking error of one trial on the run's grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrialError {
    /// The trial (0: the nominal inverse).
    pub trial: usize,
    /// `max |y_d - y|`.
    pub max_abs_error: f64,
    /// The RMS of `y_d - y`.
    pub rms_error: f64,
    /// `max |u|` (feedforward plus feedback).
    pub u_max: f64,
    /// Whether the closed loop diverged.
    pub diverged: bool,
}

/// What a learning run gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnResult {
    /// The error of every trial run, in order.
    pub trials: Vec<TrialError>,
    /// The trial of the smallest max error (whose input [`u`](Self::u) is).
    pub best: usize,
    /// Why the learning stopped.
    pub stop: StopReason,
    /// The run's grid.
    pub t: Vec<f64>,
    /// The best trial's feedforward input on the grid (without the feedback).
    pub u: Vec<f64>,
    /// The best trial's output on the grid.
    pub y: Vec<f64>,
    /// The desired output on the grid.
    pub yd: Vec<f64>,
}

impl LearnResult {
    /// The first trial's max error divided by the best's: how much the learning cut the error.
    pub fn reduction(&self) -> f64 {
        match (self.trials.first(), self.trials.get(self.best)) {
            (Some(first), Some(best)) => first.max_abs_error / best.max_abs_error,
            _ => f64::NAN,
        }
    }
}

/// The best trial so far: its index, grid, feedforward, output and desired output.
struct Best {
    trial: usize,
    t: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    yd: Vec<f64>,
}

/// Learning on a scenario's true plant (see the module).
#[derive(Debug, Clone)]
pub struct Learning {
    scenario: Scenario,
    options: LearnOptions,
    sim: SimOptions,
}

impl Learning {
    /// The learning of a configuration: its model and `[plant]`, reference, feedback, solver
    /// and run.
    ///
    /// # Errors
    /// As [`Learning::new`]; [`LearnError::Config`] for an invalid configuration.
    pub fn from_config(config: &Config, options: LearnOptions) -> Result<Self, LearnError> {
        Self::new(Scenario::from_config(config)?, options)
    }

    /// The learning of a scenario (its `plant` is the true plant, its `model` the one inverted).
    ///
    /// # Errors
    /// [`LearnError::InvalidOption`]; [`LearnError::Unsupported`] for a controller other than
    /// `stable-inversion`; [`LearnError::Nominal`] when the run's span cannot be sized.
    pub fn new(scenario: Scenario, options: LearnOptions) -> Result<Self, LearnError> {
        options.validate()?;
        if scenario.controller.kind != ControllerKind::StableInversion {
            return Err(LearnError::Unsupported {
                reason: format!(
                    "controller '{}' has no stable inverse to learn on; use 'stable-inversion'",
                    scenario.controller.kind.name()
                ),
            });
        }
        let sim = scenario
            .sim_options()
            .map_err(|e| LearnError::Nominal(Box::new(e)))?;
        Ok(Self {
            scenario,
            options,
            sim,
        })
    }

    /// The options.
    pub fn options(&self) -> &LearnOptions {
        &self.options
    }

    /// The feedback of every trial: the configuration's gains or LQR design, or none.
    fn feedback(&self) -> FeedbackSpec {
        let c = &self.scenario.controller;
        if !self.options.feedback {
            return FeedbackSpec::Gains(vec![0.0; self.scenario.model.state_dim()]);
        }
        match &c.gains {
            Some(g) => FeedbackSpec::Gains(g.clone()),
            None => FeedbackSpec::Lqr {
                q: c.lqr.q.clone(),
                r: c.lqr.r,
            },
        }
    }

    /// The learning filter's plant: the model's linearisation at rest at `y_d(t_start)`.
    fn filter(&self) -> Result<LinearPlant, LearnError> {
        let at = self.scenario.trajectory.y(self.sim.t_start);
        let (a, b, c, d) =
            self.scenario
                .model
                .rest_linearisation(at)
                .map_err(|e| LearnError::Linearisation {
                    at,
                    source: Box::new(e),
                })?;
        StateSpace::new(a, b, c, d)
            .and_then(LinearPlant::new)
            .map_err(|e| LearnError::Filter {
                at,
                source: Box::new(e),
            })
    }

    /// The correction `L e` of the summed error `e` on the run's grid `t` (`yd` the desired
    /// output there) after trial `k`, by the options' linearisation (`None`: no correction,
    /// for a zero error along the trajectory).
    ///
    /// # Errors
    /// [`LearnError::Update`] for a spline or inversion that fails, as
    /// [`along_trajectory`](Self::along_trajectory); [`LearnError::Linearisation`] and
    /// [`LearnError::Filter`] for the rest linearisation.
    pub fn correction(
        &self,
        t: &[f64],
        yd: &[f64],
        e: &[f64],
        k: usize,
        observer: &mut dyn Observer,
    ) -> Result<Option<Correction>, LearnError> {
        match self.options.linearisation {
            LinearisationKind::Rest => Ok(Some(self.at_rest(&self.filter()?, t, e, k)?)),
            LinearisationKind::Trajectory => self.along_trajectory(t, yd, e, k, observer),
        }
    }

    /// The correction [`LinearisationKind::Rest`] of the summed error `e` on the run's grid
    /// `t`: the stable inverse of `filter` (the model's linearisation at rest) along the
    /// quintic spline of `e`.
    ///
    /// # Errors
    /// [`LearnError::Update`] for a spline or inversion that fails.
    fn at_rest(
        &self,
        filter: &LinearPlant,
        t: &[f64],
        e: &[f64],
        k: usize,
    ) -> Result<Correction, LearnError> {
        // The filter's problem is linear: the exact sweeps solve it directly, and the replay
        // (a second pass that checks the solution) is not needed: a quarter of the default's
        // time on the cart-pole, the same input to 1e-10.
        let filter_opts = InversionOptions {
            method: crate::inversion::Method::Exact,
            replay: false,
            ..InversionOptions::default()
        };
        let (kt, ky) = knots(t, e, self.sim.dt);
        let spline =
            SampledReference::quintic(kt, ky).map_err(|e| LearnError::update_reference(k, &e))?;
        let reference = Trajectory::Samples(spline);
        // Where the sweeps do not converge (stiff linearisations, such as the robot's),
        // the default solver (collocation for a linear plant) does.
        let inv = crate::inversion::invert(filter, &reference, &filter_opts, &mut NoObserver)
            .or_else(|_| {
                crate::inversion::invert(
                    filter,
                    &reference,
                    &InversionOptions::default(),
                    &mut NoObserver,
                )
            })
            .map_err(|e| LearnError::update_inversion(k, &e))?;
        Ok(Correction::Rest(Box::new(inv)))
    }

    /// The correction [`LinearisationKind::Trajectory`] of the summed error `e` on the run's
    /// grid `t` (`yd` the desired output there), after trial `k`: the model's exact inverses
    /// along the splines of `yd +- eps e`, on one window (the union of both automatic windows,
    /// so that both problems share their grid), at the model's solver tolerance or `1e-10`,
    /// whichever is tighter (the model's own where that does not converge), without the
    /// replay. `None` for a zero error.
    ///
    /// # Errors
    /// [`LearnError::Update`] for a spline or inversion that fails; [`LearnError::Cancelled`].
    pub fn along_trajectory(
        &self,
        t: &[f64],
        yd: &[f64],
        e: &[f64],
        k: usize,
        observer: &mut dyn Observer,
    ) -> Result<Option<Correction>, LearnError> {
        let n = t.len().min(yd.len()).min(e.len());
        let size = |v: &[f64], at: f64| v[..n].iter().fold(0.0f64, |m, x| m.max((x - at).abs()));
        let m = size(e, 0.0);
        if m == 0.0 || n == 0 {
            return Ok(None);
        }
        let motion = size(yd, yd[0]);
        let eps = TRAJECTORY_STEP * motion.max(m) / m;
        let s = &self.scenario;
        let mut opts = InversionOptions {
            replay: false,
            tol: s.solver.tol.min(1e-10),
            ..s.solver
        };
        let spline = |sign: f64| -> Result<Trajectory, LearnError> {
            let y: Vec<f64> = (0..n).map(|i| yd[i] + sign * eps * e[i]).collect();
            let (kt, ky) = knots(&t[..n], &y, self.sim.dt);
            SampledReference::quintic(kt, ky)
                .map(Trajectory::Samples)
                .map_err(|e| LearnError::update_reference(k, &e))
        };
        let (plus, minus) = (spline(1.0)?, spline(-1.0)?);
        if opts.window.is_none() {
            let window = |r: &Trajectory| {
                s.model
                    .window(r, &opts)
                    .map_err(|e| LearnError::update_inversion(k, &e))
            };
            let (a, b) = (window(&plus)?, window(&minus)?);
            opts.window = Some([a[0].min(b[0]), a[1].max(b[1])]);
        }
        let mut invert = |r: &Trajectory, opts: &InversionOptions| {
            s.model.invert(r, opts, observer).map_err(|e| match e {
                crate::inversion::InversionError::Cancelled { .. } => {
                    LearnError::Cancelled { trial: k }
                }
                e => LearnError::update_inversion(k, &e),
            })
        };
        // Where the model's inversion does not reach 1e-10 (the robot's stalls near 1e-6),
        // both run at the model's own tolerance.
        let (plus, minus) = match (invert(&plus, &opts), invert(&minus, &opts)) {
            (Ok(p), Ok(m)) => (p, m),
            (Err(e @ LearnError::Cancelled { .. }), _)
            | (_, Err(e @ LearnError::Cancelled { .. })) => return Err(e),
            _ => {
                let own = InversionOptions {
                    tol: s.solver.tol,
                    ..opts
                };
                (invert(&plus, &own)?, invert(&minus, &own)?)
            }
        };
        Ok(Some(Correction::Trajectory { plus, minus, eps }))
    }

    /// Run the trials, reporting the inversion's and the runs' progress to `observer` (which
    /// may stop them).
    ///
    /// # Errors
    /// [`LearnError::Nominal`], [`LearnError::Linearisation`], [`LearnError::Filter`],
    /// [`LearnError::Trial`], [`LearnError::Update`], [`LearnError::Cancelled`].
    pub fn run(&self, observer: &mut dyn Observer) -> Result<LearnResult, LearnError> {
        self.run_each(observer, &mut |_| {})
    }

    /// [`run`](Self::run), calling `each` after every trial with its error.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn run_each(
        &self,
        observer: &mut dyn Observer,
        each: &mut dyn FnMut(&TrialError),
    ) -> Result<LearnResult, LearnError> {
        let s = &self.scenario;
        let nominal: Arc<dyn DynInverse> = s
            .model
            .invert(&s.trajectory, &s.solver, observer)
            .map_err(|e| match e {
                crate::inversion::InversionError::Cancelled { .. } => {
                    LearnError::Cancelled { trial: 0 }
                }
                e => LearnError::Nominal(Box::new(SimulationError::Inversion(e))),
            })?;
        let filter = match self.options.linearisation {
            LinearisationKind::Rest => Some(self.filter()?),
            LinearisationKind::Trajectory => None,
        };
        let feedback = self.feedback();
        let mut correction: Option<Correction> = None;
        let mut accumulated: Vec<f64> = Vec::new();
        let mut trials: Vec<TrialError> = Vec::new();
        let mut best: Option<Best> = None;
        let mut stop = StopReason::TrialCap;
        for k in 0..=self.options.trials {
            let rec = s
                .model
                .learning_trial(
                    &*s.plant,
                    &nominal,
                    correction.as_ref(),
                    &feedback,
                    &s.trajectory,
                    &self.sim,
                    observer,
                )
                .map_err(|e| match e {
                    SimulationError::Cancelled { .. } => LearnError::Cancelled { trial: k },
                    e => LearnError::Trial {
                        trial: k,
                        source: Box::new(e),
                    },
                })?;
            let m = &rec.run.metrics;
            let err = TrialError {
                trial: k,
                max_abs_error: m.max_abs_error,
                rms_error: m.rms_error,
                u_max: m.u_max,
                diverged: m.diverged,
            };
            each(&err);
            let previous = trials.last().map(|p| p.max_abs_error);
            trials.push(err);
            if err.diverged {
                stop = StopReason::Diverged;
                break;
            }
            let improved = best
                .as_ref()
                .is_none_or(|b| err.max_abs_error < trials[b.trial].max_abs_error);
            let run = rec.run;
            let e: Vec<f64> = run.yd.iter().zip(&run.y).map(|(d, y)| d - y).collect();
            if improved {
                best = Some(Best {
                    trial: k,
                    t: run.t.clone(),
                    u: rec.feedforward,
                    y: run.y,
                    yd: run.yd.clone(),
                });
            }
            if let Some(p) = previous {
                let fell = p - err.max_abs_error;
                if fell.is_nan() || fell <= self.options.tol * p {
                    stop = StopReason::Stalled;
                    break;
                }
            }
            if k == self.options.trials {
                break;
            }
            // u_{k+1} = u_k + L e_k with L linear: the correction is L of the summed errors.
            if accumulated.is_empty() {
                accumulated = e;
            } else {
                if accumulated.len() != e.len() {
                    return Err(LearnError::Update {
                        trial: k,
                        reason: format!(
                            "the run gave {} samples, the first {}",
                            e.len(),
                            accumulated.len()
                        ),
                    });
                }
                for (a, v) in accumulated.iter_mut().zip(&e) {
                    *a += v;
                }
            }
            correction = match &filter {
                Some(filter) => Some(self.at_rest(filter, &run.t, &accumulated, k)?),
                None => self.along_trajectory(&run.t, &run.yd, &accumulated, k, observer)?,
            };
        }
        let Some(Best {
            trial: best,
            t,
            u,
            y,
            yd,
        }) = best
        else {
            // Only a diverged trial 0.
            return Err(LearnError::NominalDiverged {
                bound: self.sim.divergence_bound,
            });
        };
        Ok(LearnResult {
            trials,
            best,
            stop,
            t,
            u,
            y,
            yd,
        })
    }
}

/// The spline's knots from the run's grid: the grid ends at `t_end` exactly, which may lie a
/// sliver after the last multiple of `dt`; an interval much shorter than the others makes the
/// interpolating spline ring, so the sample before a last interval shorter than `dt / 2` is
/// dropped.
fn knots(t: &[f64], y: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(y.len());
    let (mut kt, mut ky) = (t[..n].to_vec(), y[..n].to_vec());
    if n >= 3 && kt[n - 1] - kt[n - 2] < 0.5 * dt {
        kt.remove(n - 2);
        ky.remove(n - 2);
    }
    (kt, ky)
}
