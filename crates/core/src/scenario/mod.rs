//! Systems, inverses and closed-loop runs chosen at run time: what the command line and the
//! Python package work with.
//!
//! [`AnySystem`] holds one of the plants a [`Config`] can describe; its methods dispatch to the
//! generic code of [`inversion`](crate::inversion), [`simulate`](crate::simulate) and
//! [`zero_dynamics`](crate::zero_dynamics) with the concrete type, so nothing here is numerics.
//! Results come back with their vectors as `Vec<f64>` (one value per state, named by the plant).

mod discrete;
mod mechanical;

pub use discrete::{DiscreteReport, DiscreteRun, DiscreteScenario, DiscreteSummary};
pub use mechanical::{AnyMechanical, AnyMechanicalInverse};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimAdd, DimSum, OVector, U1};
use serde::Serialize;

use crate::config::{
    Config, ConfigError, ControllerConfig, ControllerKind, SimulationSpec, SystemKind,
};
use crate::inversion::{
    invert, EvalHint, Integrator, InversionError, InversionOptions, Method, Observer,
    PicardProblem, StableInverse, Termination,
};
use crate::plants::linear::LinearPlant;
use crate::plants::robot::{IoLinearization, RobotPlant, Variant};
use crate::plants::{CartPole, MechanicalPlant};
use crate::reference::{Reference, Trajectory};
use crate::simulate::{
    lqr_at_rest, simulate_observed, CausalInversion, Feedback, FeedbackOnly, Metrics,
    SimIntegrator, SimOptions, SimResult, SimulationError, StateFeedback, Tracking,
};
use crate::system::{Jet, NormalForm, Plant};
use crate::zero_dynamics::{ZeroDynamics, ZeroDynamicsError, ZeroDynamicsSummary};

/// The cart-pole's normal form.
pub type CartPolePlant = MechanicalPlant<CartPole>;

/// One of the plants a configuration can describe.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // few, long-lived values: boxing would only add indirection
pub enum AnySystem {
    /// The paper's robot.
    Robot(RobotPlant),
    /// The cart-pole.
    CartPole(CartPolePlant),
    /// A continuous linear plant.
    Linear(LinearPlant),
    /// A mechanical plant given as expressions.
    Mechanical(AnyMechanical),
}

/// Call `$body` with `$s` bound to the concrete system inside an [`AnySystem`].
#[macro_export]
macro_rules! with_system {
    ($system:expr, $s:ident => $body:expr) => {
        match $system {
            $crate::scenario::AnySystem::Robot($s) => $body,
            $crate::scenario::AnySystem::CartPole($s) => $body,
            $crate::scenario::AnySystem::Linear($s) => $body,
            $crate::scenario::AnySystem::Mechanical(m) => {
                $crate::with_mechanical!($crate::scenario::AnyMechanical, m, $s => $body)
            }
        }
    };
}

/// Call `$body` with `$i` bound to the concrete inverse inside an [`AnyInverse`].
#[macro_export]
macro_rules! with_inverse {
    ($inverse:expr, $i:ident => $body:expr) => {
        match $inverse {
            $crate::scenario::AnyInverse::Robot($i) => $body,
            $crate::scenario::AnyInverse::CartPole($i) => $body,
            $crate::scenario::AnyInverse::Linear($i) => $body,
            $crate::scenario::AnyInverse::Mechanical(m) => {
                $crate::with_mechanical!($crate::scenario::AnyMechanicalInverse, m, $i => $body)
            }
        }
    };
}

impl AnySystem {
    /// The model of a configuration (`plant = false`) or the simulated plant (`plant = true`,
    /// with the `[plant]` overrides).
    ///
    /// # Errors
    /// [`ConfigError`] for invalid parameters.
    pub fn from_config(cfg: &Config, plant: bool) -> Result<Self, ConfigError> {
        Ok(match cfg.system.kind {
            SystemKind::Robot => AnySystem::Robot(cfg.robot(plant)?.plant()),
            SystemKind::CartPole => AnySystem::CartPole(cfg.cart_pole(plant)?.plant()?),
            SystemKind::Linear => AnySystem::Linear(cfg.linear_plant()?),
            SystemKind::Mechanical => {
                AnySystem::Mechanical(AnyMechanical::new(&cfg.mechanical_spec(plant)?)?)
            }
        })
    }

    /// The kind.
    pub fn kind(&self) -> SystemKind {
        match self {
            AnySystem::Robot(_) => SystemKind::Robot,
            AnySystem::CartPole(_) => SystemKind::CartPole,
            AnySystem::Linear(_) => SystemKind::Linear,
            AnySystem::Mechanical(_) => SystemKind::Mechanical,
        }
    }

    /// The robot's variant (robot only).
    pub fn variant(&self) -> Option<Variant> {
        match self {
            AnySystem::Robot(p) => Some(p.model().variant()),
            _ => None,
        }
    }

    /// The names of the plant states.
    pub fn state_names(&self) -> Vec<String> {
        with_system!(self, s => s.state_names())
    }

    /// The names of the internal states.
    pub fn internal_names(&self) -> Vec<String> {
        with_system!(self, s => s.internal_names())
    }

    /// The relative degree.
    pub fn relative_degree(&self) -> usize {
        with_system!(self, s => s.relative_degree())
    }

    /// The zero dynamics at the output `at`.
    ///
    /// # Errors
    /// As [`ZeroDynamics::new`].
    pub fn zero_dynamics(
        &self,
        at: f64,
        tol: f64,
    ) -> Result<ZeroDynamicsSummary, ZeroDynamicsError> {
        let variant = self.variant().map(|v| v.name());
        let kind = self.kind().name();
        with_system!(self, s => Ok(ZeroDynamics::new(s, at, tol)?.summary(kind, variant, s.internal_names())))
    }

    /// The stable inverse of `reference`.
    ///
    /// # Errors
    /// As [`invert`].
    pub fn invert(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<AnyInverse, InversionError> {
        Ok(match self {
            AnySystem::Robot(s) => AnyInverse::Robot(invert(s, reference, opts, observer)?),
            AnySystem::CartPole(s) => AnyInverse::CartPole(invert(s, reference, opts, observer)?),
            AnySystem::Linear(s) => AnyInverse::Linear(invert(s, reference, opts, observer)?),
            AnySystem::Mechanical(s) => {
                AnyInverse::Mechanical(s.invert(reference, opts, observer)?)
            }
        })
    }

    /// Where the inverse of `reference` is shown by default, without solving: the inversion's
    /// window (sized from the zero dynamics unless the options fix it), or for a linear plant
    /// the transition padded until the exact tails have decayed
    /// ([`PicardProblem::output_window`]).
    ///
    /// # Errors
    /// As [`PicardProblem::new`].
    pub fn window(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
    ) -> Result<[f64; 2], InversionError> {
        with_system!(self, s => Ok(PicardProblem::new(s, reference, opts)?.output_window()))
    }
}

/// The stable inverse of one of the [`AnySystem`] plants along a [`Trajectory`].
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // few, long-lived values: boxing would only add indirection
pub enum AnyInverse {
    /// Of the robot.
    Robot(StableInverse<RobotPlant, Trajectory>),
    /// Of the cart-pole.
    CartPole(StableInverse<CartPolePlant, Trajectory>),
    /// Of a continuous linear plant.
    Linear(StableInverse<LinearPlant, Trajectory>),
    /// Of a mechanical plant given as expressions.
    Mechanical(AnyMechanicalInverse),
}

/// The sample times of an inverse over its output window (see [`AnyInverse::sample_grid`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleGrid {
    times: Vec<f64>,
    /// Whether this is the inversion's check grid (the samples give `u_max`).
    check: bool,
}

impl SampleGrid {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are none (never, for a grid over a window).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

/// One sample of an inverse, with its vectors as plain lists.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Time.
    pub t: f64,
    /// `(y_d, .., y_d^(r))`.
    pub jet: Jet,
    /// The desired state.
    pub x: Vec<f64>,
    /// The internal state.
    pub w: Vec<f64>,
    /// The nominal input.
    pub u: f64,
}

/// What an inversion reports (what `stinv invert --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseSummary {
    /// `exact` or `paper`.
    pub method: Method,
    /// The sweeps' integrator.
    pub integrator: Integrator,
    /// The system's kind.
    pub system: SystemKind,
    /// The robot's model variant (robot only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// Picard iterations.
    pub iterations: usize,
    /// Whether it converged.
    pub converged: bool,
    /// Why it stopped.
    pub termination: Termination,
    /// The change after each iteration.
    pub changes: Vec<f64>,
    /// The replay's largest `|y - y_d|`.
    pub replay_max_error: Option<f64>,
    /// The replay's segments.
    pub replay_segments: usize,
    /// `max |u_d|` on the check grid.
    pub u_max: f64,
    /// Window start.
    pub t_start: f64,
    /// Window end.
    pub t_end: f64,
    /// The tails' sizes at the window's ends, relative.
    pub tail_start: f64,
    /// See `tail_start`.
    pub tail_end: f64,
    /// Where the results are shown by default (the window, or a linear plant's transition
    /// with its tails).
    pub output_window: [f64; 2],
    /// Why the window was capped, if it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window_note: Option<String>,
    /// Right-hand-side evaluations of the sweeps.
    pub rhs_evals: usize,
    /// Accepted steps of the sweeps.
    pub steps: usize,
}

fn to_vec<D: nalgebra::Dim>(v: &OVector<f64, D>) -> Vec<f64>
where
    DefaultAllocator: Allocator<D>,
{
    v.iter().copied().collect()
}

impl AnyInverse {
    /// The summary (computes `u_max` if not yet known).
    ///
    /// # Errors
    /// As [`StableInverse::u_max`].
    pub fn summary(&self) -> Result<InverseSummary, InversionError> {
        let (system, variant) = match self {
            AnyInverse::Robot(i) => (SystemKind::Robot, Some(i.system().model().variant())),
            AnyInverse::CartPole(_) => (SystemKind::CartPole, None),
            AnyInverse::Linear(_) => (SystemKind::Linear, None),
            AnyInverse::Mechanical(_) => (SystemKind::Mechanical, None),
        };
        with_inverse!(self, i => Ok(InverseSummary {
            method: i.method,
            integrator: i.integrator,
            system,
            variant,
            iterations: i.iterations,
            converged: i.converged(),
            termination: i.termination,
            changes: i.changes.clone(),
            replay_max_error: i.replay_max_error,
            replay_segments: i.replay_segments,
            u_max: i.u_max()?,
            t_start: i.t_start,
            t_end: i.t_end,
            tail_start: i.tail_start,
            tail_end: i.tail_end,
            output_window: i.output_window,
            window_note: i.window_note.clone(),
            rhs_evals: i.rhs_evals,
            steps: i.steps,
        }))
    }

    /// The window `[t_start, t_end]`.
    pub fn window(&self) -> [f64; 2] {
        with_inverse!(self, i => i.window())
    }

    /// Where the inverse is shown by default (the window, or for a linear plant the
    /// transition with its tails).
    pub fn output_window(&self) -> [f64; 2] {
        with_inverse!(self, i => i.output_window)
    }

    /// The names of the plant states.
    pub fn state_names(&self) -> Vec<String> {
        with_inverse!(self, i => i.system().state_names())
    }

    /// The names of the internal states.
    pub fn internal_names(&self) -> Vec<String> {
        with_inverse!(self, i => i.system().internal_names())
    }

    /// `max |u_d|` on the check grid.
    ///
    /// # Errors
    /// As [`StableInverse::u_max`].
    pub fn u_max(&self) -> Result<f64, InversionError> {
        with_inverse!(self, i => i.u_max())
    }

    /// Call `f` with the sample at each of `times` (any order, any time: the tails outside the
    /// window), streaming: nothing is kept.
    ///
    /// # Errors
    /// The inversion's errors ([`InversionError::InvalidTime`] for a NaN time), or `f`'s.
    pub fn for_each_row<E: From<InversionError>>(
        &self,
        times: impl IntoIterator<Item = f64>,
        mut f: impl FnMut(&Row) -> Result<(), E>,
    ) -> Result<(), E> {
        with_inverse!(self, i => {
            let mut hint = EvalHint::default();
            // One row, refilled: no allocation per sample.
            let mut row: Option<Row> = None;
            for t in times {
                if t.is_nan() {
                    return Err(InversionError::InvalidTime { t }.into());
                }
                let p = i.eval_hint(t, &mut hint)?;
                let r = row.get_or_insert_with(|| Row {
                    t,
                    jet: p.jet,
                    x: Vec::with_capacity(p.x.len()),
                    w: Vec::with_capacity(p.w.len()),
                    u: p.u,
                });
                r.t = t;
                r.jet = p.jet;
                r.x.clear();
                r.x.extend(p.x.iter().copied());
                r.w.clear();
                r.w.extend(p.w.iter().copied());
                r.u = p.u;
                f(r)?;
            }
            Ok(())
        })
    }

    /// The uniform grid `a, a + dt, ..` over the [`output_window`](Self::output_window)
    /// `[a, b]`, checked (a bad `dt`, or more than
    /// [`MAX_GRID_POINTS`](crate::inversion::MAX_GRID_POINTS)), for
    /// [`for_each_sample`](Self::for_each_sample).
    ///
    /// # Errors
    /// As [`uniform_grid`](crate::inversion::uniform_grid).
    pub fn sample_grid(&self, dt: f64) -> Result<SampleGrid, InversionError> {
        let [a, b] = self.output_window();
        let times = crate::inversion::uniform_grid(a, b, dt)?;
        // The check grid: the samples give u_max too.
        let check = with_inverse!(self, i => dt == i.check_dt() && [a, b] == i.window());
        Ok(SampleGrid { times, check })
    }

    /// Call `f` with the sample at each time of `grid` (from [`sample_grid`](Self::sample_grid)),
    /// streaming. When that grid is the check grid (`dt = check_dt` and the output window is the
    /// window), [`u_max`](Self::u_max) is kept from these samples instead of being computed by a
    /// second pass.
    ///
    /// # Errors
    /// As [`AnyInverse::for_each_row`].
    pub fn for_each_sample<E: From<InversionError>>(
        &self,
        grid: &SampleGrid,
        mut f: impl FnMut(&Row) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut u_max = 0.0f64;
        self.for_each_row(grid.times.iter().copied(), |r| {
            u_max = u_max.max(r.u.abs());
            f(r)
        })?;
        if grid.check {
            with_inverse!(self, i => i.keep_u_max(u_max));
        }
        Ok(())
    }

    /// The samples at `times`.
    ///
    /// # Errors
    /// As [`AnyInverse::for_each_row`].
    pub fn rows(&self, times: &[f64]) -> Result<Vec<Row>, InversionError> {
        let mut out = Vec::with_capacity(times.len());
        self.for_each_row(times.iter().copied(), |r| {
            out.push(r.clone());
            Ok::<(), InversionError>(())
        })?;
        Ok(out)
    }
}

/// A closed-loop run with its vectors as plain lists.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// The controller's name.
    pub controller: String,
    /// Output times.
    pub t: Vec<f64>,
    /// Output.
    pub y: Vec<f64>,
    /// Desired output.
    pub yd: Vec<f64>,
    /// Input.
    pub u: Vec<f64>,
    /// Plant states (one list per time).
    pub x: Vec<Vec<f64>>,
    /// The plant's state names.
    pub state_names: Vec<String>,
    /// Metrics.
    pub metrics: Metrics,
    /// Work.
    pub stats: crate::integrate::Stats,
    /// The integrator.
    pub integrator: SimIntegrator,
    /// `(rtol, atol)`.
    pub tolerances: (f64, f64),
    /// The run's span.
    pub span: [f64; 2],
}

impl<X: nalgebra::Dim> From<SimResult<X>> for RunRecord
where
    DefaultAllocator: Allocator<X>,
{
    fn from(s: SimResult<X>) -> Self {
        let span = [
            s.t.first().copied().unwrap_or(f64::NAN),
            s.t.last().copied().unwrap_or(f64::NAN),
        ];
        Self {
            controller: s.controller,
            t: s.t,
            y: s.y,
            yd: s.yd,
            u: s.u,
            x: s.x.iter().map(to_vec).collect(),
            state_names: s.state_names,
            metrics: s.metrics,
            stats: s.stats,
            integrator: s.integrator,
            tolerances: s.tolerances,
            span,
        }
    }
}

/// A run and, for stable inversion, the inverse it used.
#[derive(Debug, Clone)]
pub struct ScenarioResult {
    /// The closed-loop run.
    pub sim: RunRecord,
    /// The stable inverse (stable-inversion controller only).
    pub inverse: Option<AnyInverse>,
}

/// Everything a closed-loop run needs.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The model the controller is designed on.
    pub model: AnySystem,
    /// The simulated plant.
    pub plant: AnySystem,
    /// The desired output.
    pub trajectory: Trajectory,
    /// Inversion options (stable-inversion controller).
    pub solver: InversionOptions,
    /// The controller.
    pub controller: ControllerConfig,
    /// The run.
    pub simulation: SimulationSpec,
}

impl Scenario {
    /// The scenario of a configuration.
    ///
    /// # Errors
    /// [`ConfigError`] for invalid values.
    pub fn from_config(cfg: &Config) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            model: AnySystem::from_config(cfg, false)?,
            plant: AnySystem::from_config(cfg, true)?,
            trajectory: cfg.trajectory()?,
            solver: cfg.solver,
            controller: cfg.controller.clone(),
            simulation: cfg.simulation.clone(),
        })
    }

    /// The run's options: the robot's unset times are the paper's `[0.5, 3]` s, other plants'
    /// the inverse's window.
    ///
    /// # Errors
    /// As [`AnySystem::window`].
    pub fn sim_options(&self) -> Result<SimOptions, SimulationError> {
        let window = match self.model {
            AnySystem::Robot(_) => [0.5, 3.0],
            _ => self.model.window(&self.trajectory, &self.solver)?,
        };
        Ok(self.simulation.options(window))
    }

    /// Run with the configured controller.
    ///
    /// # Errors
    /// As [`Scenario::run_with`].
    pub fn run(&self) -> Result<ScenarioResult, SimulationError> {
        self.run_with(self.controller.kind, &mut crate::inversion::NoObserver)
    }

    /// Run with the controller `kind`, reporting inversion progress to `observer`.
    ///
    /// # Errors
    /// [`SimulationError`], including the inversion's errors, a controller not available for
    /// the plant, and gains of the wrong length.
    pub fn run_with(
        &self,
        kind: ControllerKind,
        observer: &mut dyn Observer,
    ) -> Result<ScenarioResult, SimulationError> {
        let opts = self.sim_options()?;
        match (&self.model, &self.plant) {
            (AnySystem::Robot(m), AnySystem::Robot(p)) => {
                if kind == ControllerKind::IoLinearization {
                    let mut c = IoLinearization::new(
                        *m.model(),
                        self.trajectory.clone(),
                        &self.controller.poles,
                    )?;
                    let sim = simulate_observed(p, &mut c, &opts, observer)?;
                    return Ok(ScenarioResult {
                        sim: sim.into(),
                        inverse: None,
                    });
                }
                let fb: Box<dyn Feedback<nalgebra::U10>> = match &self.controller.gains {
                    Some(g) => Box::new(state_feedback(m, g)?),
                    None => Box::new(self.controller.pd_gains()),
                };
                let (sim, inv) = self.run_generic(m, p, fb, kind, &opts, observer)?;
                Ok(ScenarioResult {
                    sim,
                    inverse: inv.map(AnyInverse::Robot),
                })
            }
            (AnySystem::CartPole(m), AnySystem::CartPole(p)) => {
                let fb = Box::new(self.default_feedback(m)?);
                let (sim, inv) = self.run_generic(m, p, fb, kind, &opts, observer)?;
                Ok(ScenarioResult {
                    sim,
                    inverse: inv.map(AnyInverse::CartPole),
                })
            }
            (AnySystem::Linear(m), AnySystem::Linear(p)) => {
                let fb = Box::new(self.default_feedback(m)?);
                let (sim, inv) = self.run_generic(m, p, fb, kind, &opts, observer)?;
                Ok(ScenarioResult {
                    sim,
                    inverse: inv.map(AnyInverse::Linear),
                })
            }
            (AnySystem::Mechanical(m), AnySystem::Mechanical(p)) => {
                // Model and plant come from one specification: the same size.
                macro_rules! pair {
                    ($($v:ident),*) => {
                        match (m, p) {
                            $((AnyMechanical::$v(m), AnyMechanical::$v(p)) => {
                                let fb = Box::new(self.default_feedback(m)?);
                                let (sim, inv) = self.run_generic(m, p, fb, kind, &opts, observer)?;
                                Ok(ScenarioResult {
                                    sim,
                                    inverse: inv.map(|i| AnyInverse::Mechanical(AnyMechanicalInverse::$v(i))),
                                })
                            })*
                            _ => Err(SimulationError::UnavailableController {
                                name: kind.name().to_string(),
                                system: "a plant of another size than its model".to_string(),
                            }),
                        }
                    };
                }
                pair!(N2, N3, N4, N5, N6, Dyn)
            }
            (model, _) => Err(SimulationError::UnavailableController {
                name: kind.name().to_string(),
                system: model.kind().name().to_string(),
            }),
        }
    }

    /// A run of one of the generic controllers on a plant of type `S`, with the scenario's
    /// trajectory and solver options.
    #[allow(clippy::type_complexity)]
    fn run_generic<S>(
        &self,
        model: &S,
        plant: &S,
        feedback: Box<dyn Feedback<S::State>>,
        kind: ControllerKind,
        opts: &SimOptions,
        observer: &mut dyn Observer,
    ) -> Result<(RunRecord, Option<StableInverse<S, Trajectory>>), SimulationError>
    where
        S: NormalForm + Clone,
        S::State: DimAdd<nalgebra::U0> + DimAdd<S::Internal>,
        DefaultAllocator: Allocator<S::State>
            + Allocator<S::State, S::State>
            + Allocator<S::Internal>
            + Allocator<S::Internal, S::Internal>
            + Allocator<DimSum<S::State, nalgebra::U0>>
            + Allocator<DimSum<S::State, nalgebra::U0>, DimSum<S::State, nalgebra::U0>>
            + Allocator<DimSum<S::State, S::Internal>>
            + Allocator<DimSum<S::State, S::Internal>, DimSum<S::State, S::Internal>>,
    {
        match kind {
            ControllerKind::StableInversion => {
                let inv = invert(model, &self.trajectory, &self.solver, observer)?;
                let mut c = Tracking::new(inv.clone(), feedback);
                let sim = simulate_observed(plant, &mut c, opts, observer)?;
                Ok((sim.into(), Some(inv)))
            }
            ControllerKind::Pd => {
                let mut c = FeedbackOnly::new(model.clone(), self.trajectory.clone(), feedback)?;
                Ok((
                    simulate_observed(plant, &mut c, opts, observer)?.into(),
                    None,
                ))
            }
            ControllerKind::CausalInversion => {
                let mut c = CausalInversion::new(model.clone(), self.trajectory.clone(), feedback);
                Ok((
                    simulate_observed(plant, &mut c, opts, observer)?.into(),
                    None,
                ))
            }
            ControllerKind::IoLinearization => Err(SimulationError::UnavailableController {
                name: kind.name().to_string(),
                system: "plant".to_string(),
            }),
        }
    }

    /// The feedback of a plant other than the robot: the configured gains, or the LQR design on
    /// the linearisation at the start equilibrium.
    fn default_feedback<S>(&self, model: &S) -> Result<StateFeedback<S::State>, SimulationError>
    where
        S: NormalForm,
        DefaultAllocator:
            Allocator<S::State> + Allocator<S::State, S::State> + Allocator<S::Internal>,
    {
        if let Some(g) = &self.controller.gains {
            return state_feedback(model, g);
        }
        let spec = &self.controller.lqr;
        lqr_at_rest(model, self.trajectory.rest().0, &spec.q, spec.r)
    }
}

/// State feedback from a list of gains, checked against the plant's dimension.
fn state_feedback<S: NormalForm>(
    model: &S,
    gains: &[f64],
) -> Result<StateFeedback<S::State>, SimulationError>
where
    DefaultAllocator: Allocator<S::State>,
{
    let dim = model.state_dim();
    if gains.len() != dim.value() {
        return Err(SimulationError::GainLength {
            got: gains.len(),
            states: dim.value(),
        });
    }
    Ok(StateFeedback::new(
        OVector::<f64, S::State>::from_fn_generic(dim, U1, |i, _| gains[i]),
    ))
}

impl<X: nalgebra::Dim> Feedback<X> for Box<dyn Feedback<X>>
where
    DefaultAllocator: Allocator<X>,
{
    #[inline]
    fn feedback(&self, x_d: &OVector<f64, X>, x: &OVector<f64, X>) -> f64 {
        (**self).feedback(x_d, x)
    }
    fn gains(&self) -> OVector<f64, X> {
        (**self).gains()
    }
}

/// The controller's name is checked against the plant: `io-linearization` only for the robot.
pub fn controller_available(system: SystemKind, kind: ControllerKind) -> bool {
    kind != ControllerKind::IoLinearization || system == SystemKind::Robot
}
