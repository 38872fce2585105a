//! One learning trial: a closed loop fed the nominal stable inverse plus a learned correction,
//! and the model's linearisation at rest (the at-rest learning filter's plant).

use std::sync::Arc;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, DimAdd, DimSum, OVector, U0};

use crate::inversion::{EvalHint, InversionError, Observer, StableInverse};
use crate::plants::linear::LinearPlant;
use crate::reference::{integration_breakpoints, Reference, Trajectory};
use crate::simulate::{simulate_observed, Feedback, Feedforward, SimOptions, SimulationError};
use crate::simulate::{RunRecord, Tracking};
use crate::system::DynInverse;
use crate::system::{jacobians, output_gradient, Jet, NormalForm, SystemError};

/// The learned part of a feedforward, `L E` of the accumulated error `E`: a deviation
/// `(dx, du)` from the nominal inverse.
#[derive(Debug, Clone)]
pub enum Correction {
    /// The stable inverse of the model's linearisation at rest along `E`.
    Rest(Box<StableInverse<LinearPlant, Trajectory>>),
    /// The directional derivative of the model's exact stable inverse along the desired
    /// trajectory, by a central difference: `(Inv(y_d + eps E) - Inv(y_d - eps E)) / (2 eps)`
    /// (the stable inverse of the model's time-varying linearisation along `(x_d, u_d)`, to
    /// `O(eps^2)`).
    Trajectory {
        /// The model's inverse along `y_d + eps E`.
        plus: Arc<dyn DynInverse>,
        /// The model's inverse along `y_d - eps E`.
        minus: Arc<dyn DynInverse>,
        /// The step `eps` (`eps max |E|` is the output's perturbation).
        eps: f64,
    },
}

impl Correction {
    /// `(dx, du)` at each of `times`.
    ///
    /// # Errors
    /// As [`StableInverse::eval`].
    pub fn sample(&self, times: &[f64]) -> Result<Vec<(Vec<f64>, f64)>, InversionError> {
        let rows = |inv: &dyn DynInverse| -> Result<Vec<(Vec<f64>, f64)>, InversionError> {
            let mut out = Vec::with_capacity(times.len());
            inv.for_each_row(times.iter().copied(), |r| {
                out.push((r.x.clone(), r.u));
                Ok::<(), InversionError>(())
            })?;
            Ok(out)
        };
        match self {
            Correction::Rest(inv) => rows(inv.as_ref()),
            Correction::Trajectory { plus, minus, eps } => {
                let (p, m) = (rows(plus.as_ref())?, rows(minus.as_ref())?);
                let h = 0.5 / eps;
                Ok(p.into_iter()
                    .zip(m)
                    .map(|((xp, up), (xm, um))| {
                        let dx = xp.iter().zip(&xm).map(|(a, b)| h * (a - b)).collect();
                        (dx, h * (up - um))
                    })
                    .collect())
            }
        }
    }
}

/// A [`Correction`] with its inverses of the model's concrete type, as a trial evaluates it.
#[derive(Debug)]
pub enum Applied<'a, S: NormalForm>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    /// [`Correction::Rest`].
    Rest(&'a StableInverse<LinearPlant, Trajectory>),
    /// [`Correction::Trajectory`]: `(plus - minus) / (2 eps)`.
    Trajectory {
        /// The inverse along `y_d + eps E`.
        plus: &'a StableInverse<S, Trajectory>,
        /// The inverse along `y_d - eps E`.
        minus: &'a StableInverse<S, Trajectory>,
        /// The step.
        eps: f64,
    },
}

impl<'a, S: NormalForm + 'static> Applied<'a, S>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    /// `correction` for a model of type `S`; `None` when its inverses are of another type.
    pub fn of(correction: &'a Correction) -> Option<Self> {
        match correction {
            Correction::Rest(inv) => Some(Applied::Rest(inv)),
            Correction::Trajectory { plus, minus, eps } => Some(Applied::Trajectory {
                plus: plus.downcast_ref()?,
                minus: minus.downcast_ref()?,
                eps: *eps,
            }),
        }
    }
}

/// The nominal inverse plus an optional correction: `x_d = x_nom + dx`, `u_d = u_nom + du`.
#[derive(Debug)]
pub struct Corrected<'a, S: NormalForm>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    /// The nominal inverse along the desired output.
    pub nominal: &'a StableInverse<S, Trajectory>,
    /// The correction (none on the first trial).
    pub correction: Option<Applied<'a, S>>,
}

impl<S: NormalForm> Feedforward<S::State> for Corrected<'_, S>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    type Hint = (EvalHint, EvalHint, EvalHint);

    #[inline]
    fn desired(&self, t: f64, hint: &mut Self::Hint) -> Option<(OVector<f64, S::State>, f64)> {
        let p = self.nominal.eval_hint(t, &mut hint.0).ok()?;
        let (mut x, mut u) = (p.x, p.u);
        match &self.correction {
            None => {}
            Some(Applied::Rest(c)) => {
                let q = c.eval_hint(t, &mut hint.1).ok()?;
                if q.x.len() != x.len() {
                    return None;
                }
                for i in 0..x.len() {
                    x[i] += q.x[i];
                }
                u += q.u;
            }
            Some(Applied::Trajectory { plus, minus, eps }) => {
                let a = plus.eval_hint(t, &mut hint.1).ok()?;
                let b = minus.eval_hint(t, &mut hint.2).ok()?;
                let h = 0.5 / eps;
                x += (a.x - b.x) * h;
                u += h * (a.u - b.u);
            }
        }
        Some((x, u))
    }

    fn output(&self, t: f64) -> f64 {
        self.nominal.reference.y(t)
    }

    /// The nominal reference's: the correction's spline is smooth enough (`C^4`) between its
    /// knots for any relative degree up to 4, and restarting at every sample would be costly.
    fn breakpoints(&self) -> Vec<f64> {
        integration_breakpoints(
            &self.nominal.reference,
            self.nominal.system.relative_degree(),
        )
    }
}

/// What one trial gives: the run and the feedforward input `u_d` on the run's grid.
#[derive(Debug, Clone)]
pub struct TrialRecord {
    /// The closed-loop run.
    pub run: RunRecord,
    /// The feedforward `u_nom + du` at the run's times (without the feedback).
    pub feedforward: Vec<f64>,
}

/// One trial of `plant` with the feedforward [`Corrected`] and `feedback`.
///
/// # Errors
/// As [`simulate_observed`]; [`SimulationError::System`] where the feedforward cannot be
/// evaluated on the grid.
pub fn run_trial<S>(
    plant: &S,
    feedback: Box<dyn Feedback<S::State>>,
    feedforward: Corrected<'_, S>,
    options: &SimOptions,
    observer: &mut dyn Observer,
) -> Result<TrialRecord, SimulationError>
where
    S: NormalForm,
    S::State: DimAdd<U0>,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>
        + Allocator<DimSum<S::State, U0>>
        + Allocator<DimSum<S::State, U0>, DimSum<S::State, U0>>,
{
    let mut controller = Tracking::new(feedforward, feedback).named("learning");
    let sim = simulate_observed(plant, &mut controller, options, observer)?;
    let ff = controller.feedforward();
    let mut hint = Default::default();
    let mut u = Vec::with_capacity(sim.t.len());
    for &t in &sim.t {
        match ff.desired(t, &mut hint) {
            Some((_, ud)) => u.push(ud),
            None => {
                return Err(SimulationError::System(SystemError::new(
                    FeedforwardUndefined { t },
                )))
            }
        }
    }
    Ok(TrialRecord {
        run: sim.into(),
        feedforward: u,
    })
}

/// The learned feedforward cannot be evaluated at a time (the model's evaluation failed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the learned feedforward cannot be evaluated at t = {t}")]
pub struct FeedforwardUndefined {
    /// The time.
    pub t: f64,
}

impl crate::diagnostic::Diagnose for FeedforwardUndefined {
    /// [`Category::Numerical`](crate::diagnostic::Category::Numerical) with the time `t`.
    fn diagnose(&self) -> crate::diagnostic::Diagnosis {
        use crate::diagnostic::{Category, Diagnosis, Field};
        Diagnosis::new(Category::Numerical, self).with("t", Field::Float(self.t))
    }
}

/// A linearisation `(A, b, c, d)`: `dx' = A dx + b du`, `dy = c . dx + d du`.
pub type Linearisation = (DMatrix<f64>, DVector<f64>, DVector<f64>, f64);

/// The linearisation `(A, b, c, d)` of `plant` at its rest state where `y = c0`: exact
/// Jacobians of `x' = f(x, u)` and of `y = h(x, u)` (dual numbers).
///
/// # Errors
/// [`SystemError`] where the plant has no equilibrium there or cannot be evaluated.
pub fn rest_linearisation<S: NormalForm>(plant: &S, c0: f64) -> Result<Linearisation, SystemError>
where
    DefaultAllocator: Allocator<S::State> + Allocator<S::State, S::State> + Allocator<S::Internal>,
{
    let jet = Jet::constant(c0, plant.relative_degree());
    let w = plant.equilibrium(c0).map_err(SystemError::new)?;
    let (_, u) = plant.internal(&w, &jet).map_err(SystemError::new)?;
    let x = plant.full_state(&w, &jet);
    let (a, b) = jacobians(plant, &x, u).map_err(SystemError::new)?;
    let (c, d) = output_gradient(plant, &x, u);
    let n = x.shape_generic().0.value();
    Ok((
        DMatrix::from_fn(n, n, |i, j| a[(i, j)]),
        DVector::from_fn(n, |i, _| b[i]),
        DVector::from_fn(n, |i, _| c[i]),
        d,
    ))
}
