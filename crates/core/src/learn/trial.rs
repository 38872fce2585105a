//! One learning trial: a closed loop fed the nominal stable inverse plus a learned correction,
//! and the model's linearisation at rest (the learning filter's plant).

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, DimAdd, DimSum, OVector, U0};

use crate::inversion::{EvalHint, Observer, StableInverse};
use crate::plants::linear::LinearPlant;
use crate::reference::{integration_breakpoints, Reference, Trajectory};
use crate::simulate::{simulate_observed, Feedback, Feedforward, SimOptions, SimulationError};
use crate::simulate::{RunRecord, Tracking};
use crate::system::{jacobians, output_gradient, Jet, NormalForm, SystemError};

/// The learned part of a feedforward: the stable inverse of the model's linearisation at rest
/// along the accumulated error (a deviation `(dx, du)` from the nominal inverse).
pub type Correction = StableInverse<LinearPlant, Trajectory>;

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
    pub correction: Option<&'a Correction>,
}

impl<S: NormalForm> Feedforward<S::State> for Corrected<'_, S>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    type Hint = (EvalHint, EvalHint);

    #[inline]
    fn desired(&self, t: f64, hint: &mut Self::Hint) -> Option<(OVector<f64, S::State>, f64)> {
        let p = self.nominal.eval_hint(t, &mut hint.0).ok()?;
        let (mut x, mut u) = (p.x, p.u);
        if let Some(c) = self.correction {
            let q = c.eval_hint(t, &mut hint.1).ok()?;
            if q.x.len() != x.len() {
                return None;
            }
            for i in 0..x.len() {
                x[i] += q.x[i];
            }
            u += q.u;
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
