//! One closed-loop run of a model/plant pair with one of the generic controllers: what the
//! scenario layer, the command line and the Python package call for any plant, through
//! [`DynSystem::closed_loop`](crate::system::DynSystem::closed_loop).

use std::sync::Arc;

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimAdd, DimSum, OVector, U0, U1};

use super::table::{FeedforwardTable, Tabulated};
use super::{
    lqr_at_rest, simulate_recorded, CausalInversion, Feedback, FeedbackOnly, Metrics,
    SimIntegrator, SimOptions, SimResult, SimulationError, StateFeedback, Tracking,
};
use crate::inversion::{invert, InversionOptions, Observer, StableInverse};
use crate::reference::{Reference, Trajectory};

use crate::system::{DynInverse, NormalForm};

crate::named_enum! {
    /// Which controller.
    #[derive(Default)]
    pub enum ControllerKind: "controller" {
        /// Tracking: `u_d` from the stable inverse plus feedback (law (25) for the robot).
        #[default]
        StableInversion = "stable-inversion",
        /// The same feedback on the quasi-static reference, no feed-forward.
        Pd = "pd",
        /// Input/output linearisation on the robot's reduced model (Figure 3; robot only).
        IoLinearization = "io-linearization",
        /// Classical causal inversion (diverges for a non-minimum-phase system).
        CausalInversion = "causal-inversion",
    }
}

/// The state feedback `K (x_d - x)` of a generic closed loop.
#[derive(Debug, Clone, PartialEq)]
pub enum FeedbackSpec {
    /// The given gains, one per plant state.
    Gains(Vec<f64>),
    /// The LQR design on the linearisation at the start equilibrium, `Q = diag(q)` (empty: the
    /// identity) and `r` ([`lqr_at_rest`]).
    Lqr {
        /// The state weights.
        q: Vec<f64>,
        /// The input weight.
        r: f64,
    },
}

impl FeedbackSpec {
    /// The feedback for `model` along `reference`.
    ///
    /// # Errors
    /// [`SimulationError::GainLength`] for gains of the wrong length; as [`lqr_at_rest`].
    pub fn build<S: NormalForm>(
        &self,
        model: &S,
        reference: &Trajectory,
    ) -> Result<StateFeedback<S::State>, SimulationError>
    where
        DefaultAllocator:
            Allocator<S::State> + Allocator<S::State, S::State> + Allocator<S::Internal>,
    {
        match self {
            FeedbackSpec::Gains(gains) => {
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
            FeedbackSpec::Lqr { q, r } => lqr_at_rest(model, reference.rest().0, q, *r),
        }
    }
}

/// What a closed-loop run needs besides the model, the plant and the feedback.
#[derive(Debug, Clone, Copy)]
pub struct ClosedLoop<'a> {
    /// The controller (`io-linearization` is the robot's and not generic).
    pub controller: ControllerKind,
    /// The desired output.
    pub reference: &'a Trajectory,
    /// The inversion's options (stable inversion).
    pub solver: &'a InversionOptions,
    /// The feedback of the generic controllers.
    pub feedback: &'a FeedbackSpec,
    /// The run.
    pub options: &'a SimOptions,
    /// An inverse of the model along `reference` computed before (reused instead of inverting
    /// again; it must be of the model's type).
    pub inverse: Option<&'a Arc<dyn DynInverse>>,
    /// Whether the run keeps its record on the output grid (`false`: the metrics alone, see
    /// [`simulate_recorded`]; a sweep's rows).
    pub record: bool,
    /// `inverse` sampled at the run's output grid, read there instead of evaluating `inverse`
    /// again (the same values: [`FeedforwardTable`]); ignored without `inverse` or when its
    /// state count is not the model's.
    pub table: Option<&'a FeedforwardTable>,
}

/// A closed-loop run and, for stable inversion, the inverse it used.
#[derive(Debug, Clone)]
pub struct ClosedLoopRun {
    /// The run.
    pub sim: RunRecord,
    /// The stable inverse (stable-inversion controller only).
    pub inverse: Option<Arc<dyn DynInverse>>,
}

/// Run `plant` under one of the generic controllers designed on `model`, with `feedback`:
/// stable inversion (`u_d` of the stable inverse plus feedback), the feedback alone on the
/// quasi-static reference (`pd`), or causal inversion.
///
/// # Errors
/// [`SimulationError`], including the inversion's errors and
/// [`SimulationError::UnavailableController`] for `io-linearization`.
pub fn run_closed_loop<S>(
    model: &S,
    plant: &S,
    feedback: Box<dyn Feedback<S::State>>,
    setup: &ClosedLoop<'_>,
    observer: &mut dyn Observer,
) -> Result<ClosedLoopRun, SimulationError>
where
    S: NormalForm + Clone + std::fmt::Debug + Send + Sync + 'static,
    StableInverse<S, Trajectory>: DynInverse,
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
    let reference = setup.reference;
    let opts = setup.options;
    match setup.controller {
        ControllerKind::StableInversion => {
            let given = setup
                .inverse
                .and_then(|i| i.downcast_ref::<StableInverse<S, Trajectory>>());
            // An inverse given is borrowed, not copied; one computed here is returned.
            let (sim, inverse): (_, Arc<dyn DynInverse>) = match (given, setup.inverse) {
                (Some(inv), Some(shared)) => {
                    let states = model.state_dim().value();
                    let sim = match setup.table.filter(|t| t.states() == states) {
                        Some(table) => {
                            let tabulated = Tabulated { inner: inv, table };
                            let mut c = Tracking::new(tabulated, feedback);
                            simulate_recorded(plant, &mut c, opts, observer, setup.record)?
                        }
                        None => {
                            let mut c = Tracking::new(inv, feedback);
                            simulate_recorded(plant, &mut c, opts, observer, setup.record)?
                        }
                    };
                    (sim, Arc::clone(shared))
                }
                (None, Some(shared)) => {
                    return Err(SimulationError::PlantMismatch {
                        model: crate::system::Plant::kind(model).to_string(),
                        plant: format!("an inverse of the {}", shared.system().kind()),
                    })
                }
                (_, None) => {
                    let inv = invert(model, reference, setup.solver, observer)?;
                    let mut c = Tracking::new(&inv, feedback);
                    let sim = simulate_recorded(plant, &mut c, opts, observer, setup.record)?;
                    (sim, Arc::new(inv))
                }
            };
            Ok(ClosedLoopRun {
                sim: sim.into(),
                inverse: Some(inverse),
            })
        }
        ControllerKind::Pd => {
            let mut c = FeedbackOnly::new(model.clone(), reference.clone(), feedback)?;
            Ok(ClosedLoopRun {
                sim: simulate_recorded(plant, &mut c, opts, observer, setup.record)?.into(),
                inverse: None,
            })
        }
        ControllerKind::CausalInversion => {
            let mut c = CausalInversion::new(model.clone(), reference.clone(), feedback);
            Ok(ClosedLoopRun {
                sim: simulate_recorded(plant, &mut c, opts, observer, setup.record)?.into(),
                inverse: None,
            })
        }
        ControllerKind::IoLinearization => Err(SimulationError::UnavailableController {
            name: setup.controller.name().to_string(),
            system: crate::system::Plant::kind(model).to_string(),
        }),
    }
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
            x: s.x.iter().map(|v| v.iter().copied().collect()).collect(),
            state_names: s.state_names,
            metrics: s.metrics,
            stats: s.stats,
            integrator: s.integrator,
            tolerances: s.tolerances,
            span,
        }
    }
}
