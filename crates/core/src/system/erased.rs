//! Type-erased systems and inverses: what front ends (the command line, the Python package, a
//! Rust user's own tool) hold when the plant is chosen at run time.
//!
//! [`DynSystem`] is object safe and implemented for every [`NormalForm`] plant by one blanket
//! implementation, so a plant of any dimension, shipped or the user's own, travels as an
//! `Arc<dyn DynSystem>`: zero dynamics, window, stable inverse and closed loop without a match on
//! its kind. [`DynInverse`] is the same for the stable inverse: its [report](InversionReport), its
//! samples (streamed row by row), its window.
//!
//! # The bound of a generic helper
//!
//! Code generic over a plant `S` (for example a function that inverts and then simulates any
//! plant) needs the nalgebra allocator bounds of the dimensions it touches. The full set, which
//! the blanket implementations of [`DynSystem`] and [`DynInverse`] carry, is:
//!
//! ```text
//! S: NormalForm + Clone + Debug + Send + Sync + 'static,
//! StableInverse<S, Trajectory>: Send + Sync,
//! S::State: DimAdd<U0> + DimAdd<S::Internal>,
//! DefaultAllocator: Allocator<S::State> + Allocator<S::State, S::State>
//!     + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>
//!     + Allocator<DimSum<S::State, U0>> + Allocator<DimSum<S::State, U0>, DimSum<S::State, U0>>
//!     + Allocator<DimSum<S::State, S::Internal>>
//!     + Allocator<DimSum<S::State, S::Internal>, DimSum<S::State, S::Internal>>,
//! ```
//!
//! For `Const<N>` and `Dyn` dimensions every one of them holds. The simpler route is to write the
//! helper against `&dyn DynSystem` (`&plant as &dyn DynSystem` for any plant), which needs no
//! bound at all.
//!
//! ```
//! use stinv::prelude::*;
//!
//! // Any plant, erased: here the shipped cart-pole and a linear plant, side by side.
//! let systems: Vec<std::sync::Arc<dyn DynSystem>> = vec![
//!     std::sync::Arc::new(stinv::plants::CartPole::default().plant()?),
//!     std::sync::Arc::new(stinv::plants::linear::LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 3.0, 2.0])?),
//! ];
//! let reference = Trajectory::septic(1.0, 2.0, 0.0, 0.2)?;
//! for s in &systems {
//!     let inv = s.invert(&reference, &InversionOptions::default(), &mut NoObserver)?;
//!     let report = inv.report()?;
//!     assert!(report.converged, "{}: {report:?}", s.kind());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::any::Any;
use std::fmt::Debug;
use std::ops::ControlFlow;
use std::sync::Arc;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, DimAdd, DimSum, U0};

use crate::inversion::{
    invert, EvalHint, InversionError, InversionOptions, InversionReport, Observer, PicardProblem,
    StableInverse,
};
use crate::plants::robot::RobotPlant;
use crate::reference::Trajectory;
use crate::simulate::{
    run_closed_loop, ClosedLoop, ClosedLoopRun, FeedbackSpec, SimOptions, SimulationError,
};
use crate::system::{Jet, NormalForm, SystemError};
use crate::zero_dynamics::{ZeroDynamics, ZeroDynamicsError, ZeroDynamicsSummary};

/// A plant chosen at run time: everything the front ends ask of one, object safe.
///
/// Implemented for every [`NormalForm`] plant (the robot, the cart-pole, linear plants, plants
/// given as text, and a user's own); hold it as `Arc<dyn DynSystem>`. Plant-specific
/// capabilities are reached by `<dyn DynSystem>::downcast_ref`, e.g.
/// `<dyn DynSystem>::robot` for the paper's controllers.
pub trait DynSystem: Debug + Send + Sync + 'static {
    /// The plant's kind (`"robot"`, `"cart-pole"`, `"linear"`, `"mechanical"`, or the user's:
    /// [`Plant::kind`](crate::system::Plant::kind)).
    fn kind(&self) -> &'static str;
    /// The names of the plant states.
    fn state_names(&self) -> Vec<String>;
    /// The names of the internal states.
    fn internal_names(&self) -> Vec<String>;
    /// The number of plant states.
    fn state_dim(&self) -> usize;
    /// The number of internal states.
    fn internal_dim(&self) -> usize;
    /// The relative degree.
    fn relative_degree(&self) -> usize;
    /// The right-hand side `x' = f(x, u)` at one state (for checks and plots; the numerics
    /// call the concrete plant).
    ///
    /// # Errors
    /// [`StateLengthError`](crate::system::StateLengthError) (boxed) for an `x` of the wrong
    /// length; the plant's own errors.
    fn rhs(&self, x: &[f64], u: f64) -> Result<Vec<f64>, SystemError>;
    /// The linearised zero dynamics at the constant output `at` (Table 2 for the robot at 0).
    ///
    /// # Errors
    /// As [`ZeroDynamics::new`].
    fn zero_dynamics(&self, at: f64, tol: f64) -> Result<ZeroDynamicsSummary, ZeroDynamicsError>;
    /// Where the inverse of `reference` is shown by default, without solving
    /// ([`PicardProblem::output_window`]).
    ///
    /// # Errors
    /// As [`PicardProblem::new`].
    fn window(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
    ) -> Result<[f64; 2], InversionError>;
    /// The stable inverse of `reference` ([`invert`]).
    ///
    /// # Errors
    /// As [`invert`].
    fn invert(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<Arc<dyn DynInverse>, InversionError>;
    /// The receding-horizon preview inverse of `reference`, its stable part carried from block
    /// to block or recomputed ([`receding_horizon_with`](crate::preview::receding_horizon_with)).
    ///
    /// # Errors
    /// As [`receding_horizon`](crate::preview::receding_horizon).
    fn receding_horizon(
        &self,
        reference: &Trajectory,
        preview: f64,
        block: f64,
        samples_per_block: usize,
        opts: &InversionOptions,
        past: crate::preview::Past,
    ) -> Result<crate::preview::RecedingHorizon, crate::preview::PreviewError>;
    /// A closed-loop run of `plant` (of the same type as `self`, the model) with one of the
    /// generic controllers ([`run_closed_loop`]).
    ///
    /// # Errors
    /// [`SimulationError`], [`SimulationError::PlantMismatch`] when `plant` is not of this
    /// model's type.
    fn closed_loop(
        &self,
        plant: &dyn DynSystem,
        setup: &ClosedLoop<'_>,
        observer: &mut dyn Observer,
    ) -> Result<ClosedLoopRun, SimulationError>;
    /// One trial of inversion-based learning control ([`crate::learn`]): `plant` (of the
    /// model's type) fed `nominal` (an inverse of this model along `reference`) plus the
    /// learned `correction`, under `feedback`.
    ///
    /// # Errors
    /// As [`run_trial`](crate::learn::run_trial); [`SimulationError::PlantMismatch`] when
    /// `plant` or `nominal` is not of this model's type.
    #[allow(clippy::too_many_arguments)]
    fn learning_trial(
        &self,
        plant: &dyn DynSystem,
        nominal: &Arc<dyn DynInverse>,
        correction: Option<&crate::learn::Correction>,
        feedback: &FeedbackSpec,
        reference: &Trajectory,
        options: &SimOptions,
        observer: &mut dyn Observer,
    ) -> Result<crate::learn::TrialRecord, SimulationError>;
    /// The exact linearisation `(A, b, c, d)` at the rest state where `y = c0`
    /// ([`rest_linearisation`](crate::learn::rest_linearisation)).
    ///
    /// # Errors
    /// [`SystemError`] where there is no equilibrium or the plant cannot be evaluated.
    fn rest_linearisation(&self, c0: f64) -> Result<crate::learn::Linearisation, SystemError>;
    /// The concrete plant, for `<dyn DynSystem>::downcast_ref`.
    fn as_any(&self) -> &dyn Any;
}

impl dyn DynSystem {
    /// The concrete plant, if it is a `T`.
    pub fn downcast_ref<T: 'static>(&self) -> Option<&T> {
        self.as_any().downcast_ref()
    }

    /// The paper's robot, if this is it: the capability behind law (25) and input/output
    /// linearisation.
    pub fn robot(&self) -> Option<&RobotPlant> {
        self.downcast_ref()
    }

    /// The robot's model variant (robot only).
    pub fn variant(&self) -> Option<&'static str> {
        self.robot().map(|r| r.model().variant().name())
    }
}

impl<S> DynSystem for S
where
    S: NormalForm + Clone + Debug + Send + Sync + 'static,
    StableInverse<S, Trajectory>: Send + Sync,
    S::State: DimAdd<U0> + DimAdd<S::Internal>,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>
        + Allocator<DimSum<S::State, U0>>
        + Allocator<DimSum<S::State, U0>, DimSum<S::State, U0>>
        + Allocator<DimSum<S::State, S::Internal>>
        + Allocator<DimSum<S::State, S::Internal>, DimSum<S::State, S::Internal>>,
{
    fn kind(&self) -> &'static str {
        crate::system::Plant::kind(self)
    }
    fn state_names(&self) -> Vec<String> {
        crate::system::Plant::state_names(self)
    }
    fn internal_names(&self) -> Vec<String> {
        NormalForm::internal_names(self)
    }
    fn state_dim(&self) -> usize {
        nalgebra::Dim::value(&crate::system::Plant::state_dim(self))
    }
    fn internal_dim(&self) -> usize {
        nalgebra::Dim::value(&NormalForm::internal_dim(self))
    }
    fn relative_degree(&self) -> usize {
        NormalForm::relative_degree(self)
    }
    fn rhs(&self, x: &[f64], u: f64) -> Result<Vec<f64>, SystemError> {
        let dim = crate::system::Plant::state_dim(self);
        if x.len() != nalgebra::Dim::value(&dim) {
            return Err(SystemError::new(crate::system::StateLengthError {
                got: x.len(),
                states: nalgebra::Dim::value(&dim),
            }));
        }
        let xv =
            nalgebra::OVector::<f64, S::State>::from_fn_generic(dim, nalgebra::U1, |i, _| x[i]);
        let dx = crate::system::Plant::rhs(self, &xv, u).map_err(SystemError::new)?;
        Ok(dx.iter().copied().collect())
    }
    fn zero_dynamics(&self, at: f64, tol: f64) -> Result<ZeroDynamicsSummary, ZeroDynamicsError> {
        let erased: &dyn DynSystem = self;
        Ok(ZeroDynamics::new(self, at, tol)?.summary(
            DynSystem::kind(self),
            erased.variant(),
            NormalForm::internal_names(self),
        ))
    }
    fn window(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
    ) -> Result<[f64; 2], InversionError> {
        Ok(PicardProblem::new(self, reference, opts)?.output_window())
    }
    fn receding_horizon(
        &self,
        reference: &Trajectory,
        preview: f64,
        block: f64,
        samples_per_block: usize,
        opts: &InversionOptions,
        past: crate::preview::Past,
    ) -> Result<crate::preview::RecedingHorizon, crate::preview::PreviewError> {
        crate::preview::receding_horizon_with(
            self,
            reference,
            preview,
            block,
            samples_per_block,
            opts,
            past,
        )
    }
    fn invert(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<Arc<dyn DynInverse>, InversionError> {
        Ok(Arc::new(invert(self, reference, opts, observer)?))
    }
    fn closed_loop(
        &self,
        plant: &dyn DynSystem,
        setup: &ClosedLoop<'_>,
        observer: &mut dyn Observer,
    ) -> Result<ClosedLoopRun, SimulationError> {
        let Some(plant) = plant.downcast_ref::<S>() else {
            return Err(SimulationError::PlantMismatch {
                model: DynSystem::kind(self).to_string(),
                plant: plant.kind().to_string(),
            });
        };
        let feedback = setup.feedback.build(self, setup.reference)?;
        run_closed_loop(self, plant, Box::new(feedback), setup, observer)
    }
    fn learning_trial(
        &self,
        plant: &dyn DynSystem,
        nominal: &Arc<dyn DynInverse>,
        correction: Option<&crate::learn::Correction>,
        feedback: &FeedbackSpec,
        reference: &Trajectory,
        options: &SimOptions,
        observer: &mut dyn Observer,
    ) -> Result<crate::learn::TrialRecord, SimulationError> {
        let mismatch = |plant: String| SimulationError::PlantMismatch {
            model: DynSystem::kind(self).to_string(),
            plant,
        };
        let Some(plant) = plant.downcast_ref::<S>() else {
            return Err(mismatch(plant.kind().to_string()));
        };
        let Some(nominal) = nominal.downcast_ref::<StableInverse<S, Trajectory>>() else {
            return Err(mismatch(format!(
                "an inverse of the {}",
                nominal.system().kind()
            )));
        };
        let correction = match correction {
            Some(c) => Some(
                crate::learn::Applied::<S>::of(c)
                    .ok_or_else(|| mismatch("a correction of another model".into()))?,
            ),
            None => None,
        };
        let feedback = feedback.build(self, reference)?;
        let feedforward = crate::learn::Corrected {
            nominal,
            correction,
        };
        crate::learn::run_trial(plant, Box::new(feedback), feedforward, options, observer)
    }
    fn rest_linearisation(&self, c0: f64) -> Result<crate::learn::Linearisation, SystemError> {
        crate::learn::rest_linearisation(self, c0)
    }
    fn as_any(&self) -> &dyn Any {
        self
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

/// The sample times of an inverse over its output window (see
/// `<dyn DynInverse>::sample_grid`).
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

/// A stable inverse of a plant chosen at run time: implemented for every
/// [`StableInverse`] of a [`DynSystem`] along a [`Trajectory`].
pub trait DynInverse: Debug + Send + Sync + 'static {
    /// What the inversion reports (computes `u_max` if not yet known).
    ///
    /// # Errors
    /// As [`StableInverse::u_max`].
    fn report(&self) -> Result<InversionReport, InversionError>;
    /// The report without computing `u_max` ([`StableInverse::summary`]).
    fn summary(&self) -> InversionReport;
    /// The window `[t_start, t_end]`.
    fn window(&self) -> [f64; 2];
    /// Where the inverse is shown by default (the window, or for a linear plant the transition
    /// with its tails).
    fn output_window(&self) -> [f64; 2];
    /// The spacing of the check grid (`u_max`).
    fn check_dt(&self) -> f64;
    /// The plant inverted.
    fn system(&self) -> &dyn DynSystem;
    /// `max |u_d|` on the check grid.
    ///
    /// # Errors
    /// As [`StableInverse::u_max`].
    fn u_max(&self) -> Result<f64, InversionError>;
    /// Keep `u_max` computed by a caller's pass over the check grid.
    fn keep_u_max(&self, u_max: f64);
    /// `u_d` alone at `times` ([`StableInverse::inputs_at`]: any order, any time; sorted
    /// times inside the window of a linear plant solved in closed form skip the states).
    ///
    /// # Errors
    /// As [`StableInverse::inputs_at`] ([`InversionError::InvalidTime`] for a NaN time).
    fn inputs_at(&self, times: &[f64]) -> Result<Vec<f64>, InversionError>;
    /// The split's `T` (columns: stable basis, then unstable basis) and the number of stable
    /// coordinates.
    fn split(&self) -> (DMatrix<f64>, usize);
    /// Call `f` with the sample at each of `times` until it breaks (any order, any time: the
    /// tails outside the window), streaming: nothing is kept. The object-safe form of
    /// `<dyn DynInverse>::for_each_row`.
    ///
    /// # Errors
    /// [`InversionError::InvalidTime`] for a NaN time, or an evaluation error.
    fn visit_rows(
        &self,
        times: &mut dyn Iterator<Item = f64>,
        f: &mut dyn FnMut(&Row) -> ControlFlow<()>,
    ) -> Result<(), InversionError>;
    /// The concrete inverse, for `<dyn DynInverse>::downcast_ref`.
    fn as_any(&self) -> &dyn Any;
}

impl<S> DynInverse for StableInverse<S, Trajectory>
where
    S: DynSystem + NormalForm + Clone,
    Self: Send + Sync,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    fn report(&self) -> Result<InversionReport, InversionError> {
        let system: &dyn DynSystem = self.system();
        StableInverse::report(self, system.kind(), system.variant())
    }
    fn summary(&self) -> InversionReport {
        let system: &dyn DynSystem = self.system();
        StableInverse::summary(self, system.kind(), system.variant())
    }
    fn window(&self) -> [f64; 2] {
        StableInverse::window(self)
    }
    fn output_window(&self) -> [f64; 2] {
        self.output_window
    }
    fn check_dt(&self) -> f64 {
        StableInverse::check_dt(self)
    }
    fn system(&self) -> &dyn DynSystem {
        StableInverse::<S, Trajectory>::system(self)
    }
    fn u_max(&self) -> Result<f64, InversionError> {
        StableInverse::u_max(self)
    }
    fn keep_u_max(&self, u_max: f64) {
        StableInverse::keep_u_max(self, u_max);
    }
    fn inputs_at(&self, times: &[f64]) -> Result<Vec<f64>, InversionError> {
        StableInverse::inputs_at(self, times)
    }
    fn split(&self) -> (DMatrix<f64>, usize) {
        let t = &self.t_matrix;
        (
            DMatrix::from_fn(t.nrows(), t.ncols(), |i, j| t[(i, j)]),
            self.n_stable,
        )
    }
    fn visit_rows(
        &self,
        times: &mut dyn Iterator<Item = f64>,
        f: &mut dyn FnMut(&Row) -> ControlFlow<()>,
    ) -> Result<(), InversionError> {
        let mut hint = EvalHint::default();
        // One row, refilled: no allocation per sample.
        let mut row: Option<Row> = None;
        for t in times {
            if t.is_nan() {
                return Err(InversionError::InvalidTime { t });
            }
            let p = self.eval_hint(t, &mut hint)?;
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
            if f(r).is_break() {
                break;
            }
        }
        Ok(())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

impl dyn DynInverse {
    /// The concrete inverse, if it is a `T` (a `StableInverse<RobotPlant, Trajectory>`, say).
    pub fn downcast_ref<T: 'static>(&self) -> Option<&T> {
        self.as_any().downcast_ref()
    }

    /// The names of the plant states.
    pub fn state_names(&self) -> Vec<String> {
        self.system().state_names()
    }

    /// The names of the internal states.
    pub fn internal_names(&self) -> Vec<String> {
        self.system().internal_names()
    }

    /// Call `f` with the sample at each of `times` (any order, any time: the tails outside the
    /// window), streaming: nothing is kept. The first error, the inversion's or `f`'s, ends it.
    ///
    /// # Errors
    /// The inversion's errors ([`InversionError::InvalidTime`] for a NaN time), or `f`'s.
    pub fn for_each_row<E: From<InversionError>>(
        &self,
        times: impl IntoIterator<Item = f64>,
        mut f: impl FnMut(&Row) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut failed: Option<E> = None;
        self.visit_rows(&mut times.into_iter(), &mut |r| match f(r) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                failed = Some(e);
                ControlFlow::Break(())
            }
        })?;
        failed.map_or(Ok(()), Err)
    }

    /// The round grid `k dt` ([`round_grid`](crate::inversion::round_grid)) covering `range`
    /// (default: the [`output_window`](DynInverse::output_window)), checked (a bad `dt` or
    /// range, or more than [`MAX_GRID_POINTS`](crate::inversion::MAX_GRID_POINTS)), for
    /// `for_each_sample`. Any range is valid: outside the window `u_d` and the states follow
    /// the tails (rest, or a linear plant's exponentials).
    ///
    /// # Errors
    /// As [`round_grid`](crate::inversion::round_grid).
    pub fn sample_grid_over(
        &self,
        dt: f64,
        range: Option<[f64; 2]>,
    ) -> Result<SampleGrid, InversionError> {
        let [a, b] = range.unwrap_or_else(|| self.output_window());
        let times = crate::inversion::round_grid(a, b, dt)?;
        // The check grid: the samples give u_max too.
        let [ta, tb] = self.window();
        let check = dt == self.check_dt() && crate::inversion::is_uniform_grid(&times, ta, tb, dt);
        Ok(SampleGrid { times, check })
    }

    /// `sample_grid_over` the output window.
    ///
    /// # Errors
    /// As [`round_grid`](crate::inversion::round_grid).
    pub fn sample_grid(&self, dt: f64) -> Result<SampleGrid, InversionError> {
        self.sample_grid_over(dt, None)
    }

    /// Call `f` with the sample at each time of `grid` (from `sample_grid`),
    /// streaming. When that grid is the check grid (`dt = check_dt` and the output window is the
    /// window), [`u_max`](DynInverse::u_max) is kept from these samples instead of being
    /// computed by a second pass.
    ///
    /// # Errors
    /// As `for_each_row`.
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
            self.keep_u_max(u_max);
        }
        Ok(())
    }

    /// The samples at `times`.
    ///
    /// # Errors
    /// As `for_each_row`.
    pub fn rows(&self, times: &[f64]) -> Result<Vec<Row>, InversionError> {
        let mut out = Vec::with_capacity(times.len());
        self.for_each_row(times.iter().copied(), |r| {
            out.push(r.clone());
            Ok::<(), InversionError>(())
        })?;
        Ok(out)
    }
}
